//! `imagine-tamp bench motion [--problems N] [--seed S] [--json]`: the motion-planning study
//! (seeded reach problems in the shelf and tabletop scenes; success rate, median and
//! 95th-percentile planning time, path length, dense-check violations, and what a
//! long-budget RRT-Connect solves).
//!
//! `imagine-tamp bench shelf|tabletop|occluder-sweep|vis-weight-sweep|semantic [--trials N]
//! [--seed S] [--methods uc,effort,mc] [--jobs J] [--shard I/N] [--out DIR]`: the paper's
//! Tables I–IV (see `imagine_tamp::study`); `imagine-tamp bench merge DIR...` combines shard
//! outputs.
//!
//! `imagine-tamp bench tamp [--problems P] [--seed S] [--json] [--out DIR] [--jobs J]`: the TAMP
//! engine on seeded rearrangement problems (`imagine_tamp::study::tamp_bench`): success rate
//! with its 95 % Wilson interval, median and p95 solve time, mean skeletons tried and stream
//! calls, and each failure's reason.
//!
//! Exit codes: 0 when the study ran (whatever its trials' outcomes), 2 bad input
//! (unreadable scene, bad numbers, bad options, unreadable results).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use imagine_tamp::geometry::Scene;
use imagine_tamp::motion::bench::{MotionBenchConfig, MotionBenchReport, run_motion_bench};
use imagine_tamp::study::output::RESULTS_JSON;
use imagine_tamp::study::plan::{parse_list, parse_methods, parse_scorers};
use imagine_tamp::study::tamp_bench::{
    DEFAULT_PROBLEMS, TampBenchConfig, render_markdown, run_tamp_bench,
};
use imagine_tamp::study::{
    RunOptions, Shard, StderrBar, StudyError, StudyKind, StudyPlan, StudyResults, StudySpec, merge,
    read_results, render, run_study, write_outputs,
};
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
    /// Table I, shelf: UC, Effort-Only and MC on paired shelves with 9–15 occluders.
    Shelf(StudyArgs),
    /// Table I, tabletop: the same on paired tabletops (hemisphere viewpoints).
    Tabletop(StudyArgs),
    /// Table II: shelves with 5, 8, 12 and 15 occluders, UC vs MC, McNemar p per level.
    OccluderSweep(SweepArgs),
    /// Table III: MC with λ_vis ∈ {0, 0.5, 1, 2.5, 5} and λ_effort = 1 on the Table I shelves.
    VisWeightSweep(WeightArgs),
    /// Table IV: cluster scenes, UC and MC each without and with semantic shaping.
    Semantic(SemanticArgs),
    /// Combine the outputs of `--shard I/N` runs (folders holding results.json).
    Merge(MergeArgs),
    /// The TAMP engine on seeded rearrangement problems (N objects into their goal regions,
    /// M regions blocked).
    Tamp(TampArgs),
}

/// Arguments of `bench tamp`.
#[derive(Debug, clap::Args)]
pub struct TampArgs {
    /// Problems to generate and solve.
    #[arg(long, value_name = "P", default_value_t = DEFAULT_PROBLEMS)]
    problems: usize,
    /// Benchmark seed: problem i uses a seed derived from it and i.
    #[arg(long, value_name = "S", default_value_t = 0, value_parser = super::parse_seed)]
    seed: u64,
    /// Print the results as one JSON object instead of the Markdown summary.
    #[arg(long)]
    json: bool,
    /// Keep the problem folders in DIR/problems and write DIR/results.json.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Problems solved at once (default 1: one after another, so solve times are not
    /// inflated by problems sharing cores); results do not depend on it.
    #[arg(long, value_name = "J", default_value_t = 1)]
    jobs: usize,
}

/// Options every study takes.
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    /// Scenes (paired trials per method; per level for the occluder sweep). Default: the
    /// paper's (50 for Tables I and III, 20 per level for II, 30 for IV).
    #[arg(long, value_name = "N")]
    trials: Option<usize>,
    /// Study seed: scene i uses a seed derived from it and i.
    #[arg(long, value_name = "S", default_value_t = 0, value_parser = super::parse_seed)]
    seed: u64,
    /// Methods to compare, comma-separated (uc, effort, mc).
    #[arg(long, value_name = "LIST")]
    methods: Option<String>,
    /// Parallel trials (default: one per core); results do not depend on it.
    #[arg(long, value_name = "J")]
    jobs: Option<usize>,
    /// Run only the I-th of N disjoint slices of the scenes (1 ≤ I ≤ N), for job arrays.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Write results.csv, results.json, table.md, plots and the scene folders here.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Override a config value for every trial of every method, e.g. `--set planner.k=20`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// Arguments of `bench occluder-sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Occluder counts, comma-separated.
    #[arg(long, value_name = "LIST", default_value = "5,8,12,15")]
    levels: String,
}

/// Arguments of `bench vis-weight-sweep`.
#[derive(Debug, clap::Args)]
pub struct WeightArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// λ_vis values, comma-separated.
    #[arg(long, value_name = "LIST", default_value = "0,0.5,1,2.5,5")]
    weights: String,
}

/// Arguments of `bench semantic`.
#[derive(Debug, clap::Args)]
pub struct SemanticArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Semantic scorers, comma-separated: simulated:ACCURACY or openai (configure the
    /// endpoint with `--set semantic.endpoint=… --set semantic.model=…`).
    #[arg(long, value_name = "LIST", default_value = "simulated:0.9")]
    semantic: String,
}

/// Arguments of `bench merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output folders of the shards (each holding results.json), or results.json files.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Write the merged results.csv, results.json, table.md and plots here.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Arguments of `bench motion`.
#[derive(Debug, clap::Args)]
pub struct MotionArgs {
    /// Number of reach problems.
    #[arg(long, default_value_t = 200)]
    problems: usize,
    /// Seed of the problems and the planner.
    #[arg(long, default_value_t = 0, value_parser = super::parse_seed)]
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
    let outcome = match args.command {
        Bench::Motion(args) => return motion(&args),
        Bench::Shelf(a) => spec(StudyKind::Shelf, &a).and_then(|s| study(s, &a)),
        Bench::Tabletop(a) => spec(StudyKind::Tabletop, &a).and_then(|s| study(s, &a)),
        Bench::OccluderSweep(a) => spec(StudyKind::OccluderSweep, &a.study).and_then(|mut s| {
            s.occluder_levels = parse_list("--levels", &a.levels)?;
            study(s, &a.study)
        }),
        Bench::VisWeightSweep(a) => spec(StudyKind::VisWeightSweep, &a.study).and_then(|mut s| {
            s.weights = parse_list("--weights", &a.weights)?;
            study(s, &a.study)
        }),
        Bench::Semantic(a) => spec(StudyKind::Semantic, &a.study).and_then(|mut s| {
            s.scorers = parse_scorers(&a.semantic)?;
            study(s, &a.study)
        }),
        Bench::Merge(a) => merge_shards(&a),
        Bench::Tamp(a) => tamp(&a),
    };
    match outcome {
        Ok(()) => Ok(ExitCode::from(EXIT_OK)),
        Err(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(EXIT_BAD_INPUT))
        }
    }
}

/// The study `kind` with the options of `args`.
fn spec(kind: StudyKind, args: &StudyArgs) -> Result<StudySpec, StudyError> {
    let mut spec = StudySpec::paper(kind, args.seed);
    if let Some(n) = args.trials {
        spec.trials = n;
    }
    if let Some(m) = &args.methods {
        spec.methods = parse_methods(m)?;
    }
    spec.overrides = args.set.clone();
    Ok(spec)
}

fn study(spec: StudySpec, args: &StudyArgs) -> Result<(), StudyError> {
    let plan = StudyPlan::new(spec)?;
    let shard = match &args.shard {
        Some(s) => s.parse::<Shard>()?,
        None => Shard::ALL,
    };
    if args.jobs == Some(0) {
        return Err(StudyError::Jobs("must be at least 1".into()));
    }
    let options = RunOptions {
        jobs: args.jobs,
        shard,
        scene_root: args.out.as_ref().map(|d| d.join("scenes")),
    };
    let bar = StderrBar::new();
    let results = run_study(&plan, &options, &bar)?;
    finish(&results, args.out.as_deref())
}

fn tamp(args: &TampArgs) -> Result<(), StudyError> {
    let config = TampBenchConfig {
        problems: args.problems,
        seed: args.seed,
        jobs: args.jobs,
        out: args.out.clone(),
    };
    let (report, wall_s) = run_tamp_bench(&config)?;
    if args.json {
        say!("{}", json!(report));
    } else {
        say!("{}", render_markdown(&report));
    }
    eprintln!(
        "{} problems in {wall_s:.1} s wall ({} jobs)",
        report.problems, config.jobs
    );
    if let Some(dir) = &args.out {
        eprintln!(
            "wrote {}",
            dir.join(imagine_tamp::study::tamp_bench::TAMP_RESULTS_JSON)
                .display()
        );
    }
    Ok(())
}

fn merge_shards(args: &MergeArgs) -> Result<(), StudyError> {
    let parts = args
        .dirs
        .iter()
        .map(|d| {
            let path = if d.extension().is_some_and(|e| e == "json") {
                d.clone()
            } else {
                d.join(RESULTS_JSON)
            };
            read_results(&path)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let merged = merge(parts)?;
    finish(&merged, args.out.as_deref())
}

/// Prints the table and the run times; writes the outputs to `out`.
fn finish(results: &StudyResults, out: Option<&Path>) -> Result<(), StudyError> {
    say!("{}", render(results));
    for r in &results.runs {
        eprintln!(
            "shard {}: {} trials in {:.1} s wall ({} jobs; scene generation {:.1} s){}",
            r.shard,
            r.trials,
            r.wall_s,
            r.jobs,
            r.generation_s,
            r.cpu_s
                .map(|c| format!(", {c:.1} s processor time"))
                .unwrap_or_default()
        );
    }
    if let Some(dir) = out {
        let written = write_outputs(results, dir)?;
        for path in written {
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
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
    if !(args.baseline_seconds.is_finite()
        && args.baseline_seconds > 0.0
        && args.baseline_seconds <= imagine_tamp::config::MAX_TIME_LIMIT_S)
    {
        eprintln!(
            "error: --baseline-seconds must be a number of seconds in (0, {}]",
            imagine_tamp::config::MAX_TIME_LIMIT_S
        );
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
