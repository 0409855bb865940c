//! Subcommands. Each lives in its own file; all return the process exit code.
//!
//! Exit codes: 0 success, 1 no plan / invalid plan / failed task, 2 bad input.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod render;

/// Exit status: success.
#[allow(dead_code)]
pub const EXIT_OK: u8 = 0;
/// Exit status: no plan exists, the plan is invalid, or the task failed.
#[allow(dead_code)]
pub const EXIT_FAILED: u8 = 1;
/// Exit status: the input could not be read or is malformed.
pub const EXIT_BAD_INPUT: u8 = 2;

/// Task and motion planning under partial observability.
#[derive(Debug, Parser)]
#[command(name = "imagine-tamp", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Render a scene file to a PNG (shaded view or segmentation).
    Render(render::RenderArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Render(args) => render::run(args),
    }
}
