//! Command-line interface (clap).

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "dronesim",
    version,
    about = "Physics-backed multi-drone simulator for 3D target enclosing"
)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// World file (RON) to run.
    #[arg(required = true)]
    pub world: Option<PathBuf>,
    /// Output directory [default: out/<name>/].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override the world's duration (s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Extra recorded columns: `attitude` adds quaternion, body rates, rotor
    /// thrusts and commanded velocity per robot (rigid dynamics only).
    #[arg(long, value_enum)]
    pub record: Option<RecordExtra>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate a world file without running it.
    Check { world: PathBuf },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RecordExtra {
    Attitude,
}
