//! The `dronesim` binary: parse arguments, call the library, map the result
//! to an exit code (0 ok, 1 failed run, 2 bad input).

use clap::Parser;
use dronesim::bench::runner::BenchFailure;
use dronesim::cli::{Cli, Command, RecordExtra, RunArgs};
use dronesim::error::InputError;
use dronesim::output;
use dronesim::scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;

const EXIT_FAILED_RUN: u8 = 1;
const EXIT_BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Check { world }) => match Scenario::from_file(&world) {
            Ok(s) => {
                println!(
                    "{}: ok ({}, {} robots, {} steps)",
                    world.display(),
                    s.name,
                    s.robot_count(),
                    s.step_count()
                );
                ExitCode::SUCCESS
            }
            Err(e) => bad_input(&e),
        },
        Some(Command::Bench(args)) => match dronesim::bench::runner::run_cli(args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(BenchFailure::BadInput(e)) => {
                eprintln!("error: {e}");
                ExitCode::from(EXIT_BAD_INPUT)
            }
            Err(BenchFailure::Failed(e)) => {
                eprintln!("error: {e}");
                ExitCode::from(EXIT_FAILED_RUN)
            }
        },
        None => run_world(cli.run),
    }
}

fn bad_input(e: &InputError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_BAD_INPUT)
}

fn run_world(args: RunArgs) -> ExitCode {
    let Some(world) = args.world else {
        eprintln!("error: no world file given; usage: dronesim WORLD.ron");
        return ExitCode::from(EXIT_BAD_INPUT);
    };
    let loaded = Scenario::from_file(&world)
        .and_then(|s| match args.duration {
            Some(d) => s.with_duration(d),
            None => Ok(s),
        })
        .and_then(|s| match args.record {
            Some(RecordExtra::Attitude) => s.with_attitude_recording(),
            None => Ok(s),
        });
    let scenario = match loaded {
        Ok(s) => s,
        Err(e) => return bad_input(&e),
    };
    let result = dronesim::simulate(&scenario);
    let dir = args.out.unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    let written = match output::write_all(&dir, &result) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: cannot write outputs to {}: {e}", dir.display());
            return ExitCode::from(EXIT_FAILED_RUN);
        }
    };
    if !args.quiet {
        print!("{}", output::format_summary(&result.summary));
        for p in &written {
            println!("  wrote {}", p.display());
        }
    }
    let mut failed = false;
    if let Some(msg) = result.outcome.message() {
        eprintln!("error: run failed: {msg}");
        failed = true;
    }
    for v in result.summary.expectations.iter().filter(|v| !v.passed) {
        eprintln!("error: expectation `{}` failed: {}", v.name, v.detail);
        failed = true;
    }
    if failed {
        ExitCode::from(EXIT_FAILED_RUN)
    } else {
        ExitCode::SUCCESS
    }
}
