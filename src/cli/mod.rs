//! Subcommands. Each lives in its own file; all return the process exit code.
//!
//! Exit codes: 0 success, 1 no plan / invalid plan / failed task, 2 bad input.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod check;
mod generate;
mod plan;
mod render;
mod robot;
mod serve_sim;
mod solve;
mod streams;
mod validate;

/// Exit status: success.
pub const EXIT_OK: u8 = 0;
/// Exit status: no plan exists, the plan is invalid, or the task failed.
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
    /// Check PDDL domain, problem and stream files (kinds told apart by content).
    Check(check::CheckArgs),
    /// Render a scene file to a PNG (shaded view or segmentation).
    Render(render::RenderArgs),
    /// Find the K cheapest distinct loop-free plans (one optimal plan by default).
    Plan(plan::PlanArgs),
    /// Validate a plan file against a domain and problem (prints `valid, cost C`).
    Validate(validate::ValidateArgs),
    /// Inspect a robot (URDF or `panda`): summary, forward kinematics (--fk) or IK (--ik).
    Robot(robot::RobotArgs),
    /// Benchmark studies: the paper's tables (`bench shelf|tabletop|occluder-sweep|
    /// vis-weight-sweep|semantic`, `bench merge`), motion planning (`bench motion`) and the
    /// TAMP engine on rearrangements (`bench tamp`).
    Bench(bench::BenchArgs),
    /// List every declared stream and what it is bound to.
    Streams(streams::StreamsArgs),
    /// Write a seeded shelf, tabletop or cluster scene with a hidden target, or a TAMP
    /// rearrangement (`generate rearrange`), to a folder.
    Generate(generate::GenerateArgs),
    /// Find and fetch the hidden target: one object-search trial on the simulator or a robot.
    Solve(solve::SolveArgs),
    /// Serve the simulator behind the robot protocol (for `solve --executor hardware`).
    ServeSim(serve_sim::ServeSimArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Check(args) => check::run(args),
        Command::Render(args) => render::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Validate(args) => validate::run(args),
        Command::Robot(args) => robot::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Streams(args) => streams::run(args),
        Command::Generate(args) => generate::run(args),
        Command::Solve(args) => solve::run(args),
        Command::ServeSim(args) => serve_sim::run(args),
    }
}

/// The shipped default run config: `problems/object-search/shelf.toml` under the current
/// folder when present (a checkout), else in the source tree this binary was built from.
/// A seed from the command line: 0 to 2⁶³ − 1, the range of a TOML integer, so that every
/// seed `generate` writes into a run config, `solve` reads back.
pub(crate) fn parse_seed(text: &str) -> Result<u64, String> {
    text.parse::<u64>()
        .ok()
        .filter(|&s| i64::try_from(s).is_ok())
        .ok_or_else(|| format!("`{text}` is not a seed: an integer from 0 to {}", i64::MAX))
}

/// Most diagnostics printed for one input: past them a generated file with one mistake
/// repeated would bury the first ones (200,000 type errors for a 100,000-object problem).
pub(crate) const MAX_DIAGNOSTICS_SHOWN: usize = 20;

/// Prints `diagnostics` to stderr, each followed by a blank line, at most
/// [`MAX_DIAGNOSTICS_SHOWN`] of them and then how many more there were.
pub(crate) fn print_diagnostics<T: std::fmt::Display>(diagnostics: impl IntoIterator<Item = T>) {
    let mut more = 0usize;
    for (i, d) in diagnostics.into_iter().enumerate() {
        if i < MAX_DIAGNOSTICS_SHOWN {
            eprintln!("{d}\n");
        } else {
            more += 1;
        }
    }
    if more > 0 {
        eprintln!("… and {more} more\n");
    }
}

pub(crate) fn default_config() -> std::path::PathBuf {
    let relative = std::path::Path::new("problems/object-search/shelf.toml");
    if relative.exists() {
        relative.to_path_buf()
    } else {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
    }
}

/// The resolver for a run: built-ins, and plugin libraries with the config's time limits.
pub(crate) fn stream_resolver(
    config: &imagine_tamp::config::RunConfig,
) -> Box<dyn imagine_tamp::streams::StreamResolver> {
    use imagine_tamp::streams::plugin::{PluginOptions, PluginResolver};
    // Each plugin binding under its own `timeout_s` (10 s when it sets none).
    Box::new(PluginResolver::new(PluginOptions::for_config(config)))
}
