//! Integration tests, one binary (rapier links once).

mod aero;
mod avoidance;
mod bench;
mod browser;
mod cli;
mod common;
mod comms;
mod determinism;
mod first_five;
mod fuzz;
mod golden;
mod inputs;
mod interrupted_commit;
mod laws;
mod mutants_scenario;
mod mutants_theory;
mod paper;
mod prediction;
mod replay;
mod rigid;
mod robustness;
mod sanity;
mod scale;
mod sensing;
mod theory;
