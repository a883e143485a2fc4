//! Integration tests, one binary (rapier links once).

mod avoidance;
mod bench;
mod cli;
mod common;
mod inputs;
mod paper;
mod worlds;
