//! The `dronesim` binary: parse arguments, run the command, print its error
//! and map it to an exit code (0 ok, 1 failed run, 2 bad input).

use clap::Parser;
use dronesim::cli::{args::Cli, commands};
use std::process::ExitCode;

fn main() -> ExitCode {
    match commands::run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.code())
        }
    }
}
