//! The command line: arguments (clap) and the commands they run.

pub mod args;
pub mod commands;
