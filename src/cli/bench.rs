//! `imagine-tamp bench motion [--problems N] [--seed S] [--json]`: the motion-planning study
//! (seeded reach problems in the shelf and tabletop scenes; success rate, median and
//! 95th-percentile planning time, path length, dense-check violations, and what a
//! long-budget RRT-Connect solves).
//!
//! Exit codes: 0 when the study ran, 2 bad input (unreadable scene, bad numbers).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use imagine_tamp::geometry::Scene;
use imagine_tamp::motion::bench::{MotionBenchConfig, MotionBenchReport, run_motion_bench};
use serde_json::json;

use super::{EXIT_BAD_INPUT, EXIT_OK};

/// Prints a line, ignoring a closed stdout instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// Arguments of `bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    command: Bench,
}

/// The studies.
#[derive(Debug, clap::Subcommand)]
pub enum Bench {
    /// Motion planning on seeded reach problems in the shelf and tabletop scenes.
    Motion(MotionArgs),
}

/// Arguments of `bench motion`.
#[derive(Debug, clap::Args)]
pub struct MotionArgs {
    /// Number of reach problems.
    #[arg(long, default_value_t = 200)]
    problems: usize,
    /// Seed of the problems and the planner.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Scene files to use instead of the shipped shelf and tabletop (repeatable).
    #[arg(long, value_name = "FILE")]
    scene: Vec<PathBuf>,
    /// Skip the long-budget RRT-Connect baseline.
    #[arg(long)]
    no_baseline: bool,
    /// Baseline iteration budget per problem.
    #[arg(long, default_value_t = 50_000)]
    baseline_iterations: usize,
    /// Baseline wall-clock cap per problem, seconds.
    #[arg(long, default_value_t = 20.0)]
    baseline_seconds: f64,
    /// Optimiser seeds per motion (default: the planner's).
    #[arg(long)]
    seeds: Option<usize>,
    /// Waypoints per optimised trajectory (default: the planner's).
    #[arg(long)]
    waypoints: Option<usize>,
    /// Optimiser iteration budget per seed (default: the planner's).
    #[arg(long)]
    iterations: Option<usize>,
    /// Print one line per problem.
    #[arg(long)]
    verbose: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    match args.command {
        Bench::Motion(args) => motion(&args),
    }
}

fn motion(args: &MotionArgs) -> anyhow::Result<ExitCode> {
    let mut config = MotionBenchConfig::shipped(args.problems, args.seed)?;
    if !args.scene.is_empty() {
        let mut scenes = Vec::with_capacity(args.scene.len());
        for path in &args.scene {
            match Scene::load(path) {
                Ok(scene) => scenes.push((path.display().to_string(), scene)),
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(ExitCode::from(EXIT_BAD_INPUT));
                }
            }
        }
        config.scenes = scenes;
    }
    if !(args.baseline_seconds.is_finite() && args.baseline_seconds > 0.0) {
        eprintln!("error: --baseline-seconds must be a positive number");
        return Ok(ExitCode::from(EXIT_BAD_INPUT));
    }
    if let Some(seeds) = args.seeds {
        config.planner.optimizer.seeds = seeds;
    }
    if let Some(waypoints) = args.waypoints {
        config.planner.optimizer.waypoints = waypoints;
    }
    if let Some(iterations) = args.iterations {
        config.planner.optimizer.max_iterations = iterations;
    }
    config.baseline = !args.no_baseline;
    config.baseline_iterations = args.baseline_iterations;
    config.baseline_time_limit = Duration::from_secs_f64(args.baseline_seconds);
    let report = match run_motion_bench(&config) {
        Ok(report) => report,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    if args.json {
        say!("{}", json!(report));
    } else {
        print_text(&report, args.verbose);
    }
    Ok(ExitCode::from(EXIT_OK))
}

fn print_text(r: &MotionBenchReport, verbose: bool) {
    say!(
        "problems {}: solved {} ({:.1} %) — direct {}, optimised {}, sampling fallback {}",
        r.problems,
        r.solved,
        100.0 * r.success_rate,
        r.direct,
        r.optimized,
        r.sampled
    );
    say!(
        "planning time: median {:.1} ms, p95 {:.1} ms, mean {:.1} ms (median of solved {:.1} ms)",
        1e3 * r.median_time_s,
        1e3 * r.p95_time_s,
        1e3 * r.mean_time_s,
        1e3 * r.median_time_solved_s
    );
    if let (Some(median), Some(p95)) = (r.median_cpu_time_s, r.p95_cpu_time_s) {
        say!(
            "processor time (all threads): median {:.1} ms, p95 {:.1} ms",
            1e3 * median,
            1e3 * p95
        );
    }
    say!(
        "median joint-space path length: {:.3} rad",
        r.median_path_length
    );
    say!(
        "dense re-check at {} rad: {} returned trajectories in collision",
        r.check_resolution,
        r.collisions
    );
    match (r.baseline_solved, r.solvable, r.success_of_solvable) {
        (Some(baseline), Some(solvable), Some(share)) => {
            say!(
                "baseline RRT-Connect ({} iterations, {:.0} s cap): solved {} ({:.1} %); \
                 solvable {}; planner solved {:.1} % of solvable",
                r.baseline_iterations,
                r.baseline_time_limit_s,
                baseline,
                100.0 * baseline as f64 / r.problems.max(1) as f64,
                solvable,
                100.0 * share
            );
        }
        _ => say!("baseline: skipped"),
    }
    for (k, o) in r.outcomes.iter().enumerate() {
        if let Some(e) = &o.error {
            say!("  problem {k}: {e}");
        } else if verbose {
            say!(
                "  problem {k}: {:?}, {:.1} ms (cpu {:.1} ms), {} optimiser iterations, {} \
                 sampling iterations, {:.2} rad{}{}",
                o.method,
                1e3 * o.time_s,
                1e3 * o.cpu_time_s.unwrap_or(f64::NAN),
                o.optimizer_iterations,
                o.sampling_iterations,
                o.path_length,
                if o.collision { ", COLLIDES" } else { "" },
                match o.baseline_solved {
                    Some(false) => ", baseline failed",
                    _ => "",
                }
            );
        }
    }
}
