//! Integration tests, one binary (rapier links once).

mod cli;
mod common;
mod inputs;
mod paper;
mod rigid;
mod worlds;
