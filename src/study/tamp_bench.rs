//! The TAMP rearrangement benchmark (`imagine-tamp bench tamp`): seeded rearrangement
//! problems ([`crate::scenario::rearrange`]) solved in-process by the TAMP engine on the
//! simulator, exactly as `imagine-tamp solve DIR --json` solves a generated folder.
//!
//! Problem `i` takes the seed `derive_seed(seed, i)` (its low 63 bits); a `ChaCha8Rng` on that seed draws its
//! object count N in 2..=8 and then its obstruction count M in 0..=min(3, N), and the same
//! seed generates the scene and seeds the planner. Problems run one after another, or on a
//! rayon pool of `jobs` threads; trials are sorted by problem index, so what is reported does
//! not depend on the job count (solve times aside, which are wall times and grow when jobs
//! share cores). A problem that fails to generate, to load or panics is a failed trial with
//! its error.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::RunConfig;
use crate::robot::derive_seed;
use crate::scenario::rearrange::{RearrangeSpec, generate_rearrangement};
use crate::scenario::run_config_text::CONFIG_FILE;
use crate::streams::plugin::{PluginOptions, PluginResolver};
use crate::study::run::guarded;
use crate::tamp::{Silent, TampRecord, TampSetup};

use super::error::StudyError;
use super::stats::{Z_95, wilson};

/// Default number of problems.
pub const DEFAULT_PROBLEMS: usize = 50;
/// Object counts drawn, inclusive.
pub const OBJECT_RANGE: (usize, usize) = (2, 8);
/// Most obstructions drawn (and never more than the object count).
pub const MAX_OBSTRUCTIONS: usize = 3;
/// The results file written into `--out`.
pub const TAMP_RESULTS_JSON: &str = "results.json";

/// What to run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TampBenchConfig {
    /// Problems to generate and solve (at least 1).
    pub problems: usize,
    /// Benchmark seed: problem `i` uses the low 63 bits of `derive_seed(seed, i)`.
    pub seed: u64,
    /// Problems solved at once (at least 1; 1 solves them one after another).
    pub jobs: usize,
    /// Where the problem folders are kept (`DIR/problems/problem-NNNN`) and `results.json`
    /// written; `None`: temporary folders, removed afterwards.
    pub out: Option<PathBuf>,
}

impl TampBenchConfig {
    /// The default benchmark for `seed`.
    pub fn new(seed: u64) -> Self {
        TampBenchConfig {
            problems: DEFAULT_PROBLEMS,
            seed,
            jobs: 1,
            out: None,
        }
    }
}

/// One problem of the benchmark, before it is solved.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TampProblem {
    /// Index in the benchmark.
    pub problem: usize,
    /// Objects to put into their goal regions (N).
    pub objects: usize,
    /// Goal regions filled by a blocker (M).
    pub obstructions: usize,
    /// Seed of the scene and of the planner.
    pub seed: u64,
}

impl TampProblem {
    /// Problem `index` of the benchmark seeded with `seed`.
    pub fn draw(seed: u64, index: usize) -> TampProblem {
        // Within `i64::MAX`: the generated run config holds the seed as a TOML integer.
        let seed = derive_seed(seed, index as u64) & i64::MAX as u64;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let objects = rng.random_range(OBJECT_RANGE.0..=OBJECT_RANGE.1);
        let obstructions = rng.random_range(0..=MAX_OBSTRUCTIONS.min(objects));
        TampProblem {
            problem: index,
            objects,
            obstructions,
            seed,
        }
    }

    /// Its folder name under `DIR/problems`.
    pub fn folder_name(&self) -> String {
        format!("problem-{:04}", self.problem)
    }

    /// The command that writes its folder to `dir`.
    pub fn generate_command(&self, dir: &str) -> String {
        format!(
            "imagine-tamp generate rearrange --objects {} --obstructions {} --seed {} --out {dir}",
            self.objects, self.obstructions, self.seed
        )
    }
}

/// One solved (or failed) problem.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TampTrial {
    /// Index in the benchmark.
    pub problem: usize,
    /// N.
    pub objects: usize,
    /// M.
    pub obstructions: usize,
    /// Seed of the scene and of the planner.
    pub seed: u64,
    /// The record's `success`: the goal holds on the world and nothing else moved.
    pub success: bool,
    /// The record's `times.total_s` (`None` when no record was made).
    pub time_s: Option<f64>,
    /// Skeletons refinement tried.
    pub skeletons_tried: usize,
    /// Stream calls, summed over the streams.
    pub stream_calls: u64,
    /// Replans after the first plan.
    pub replans: usize,
    /// Actions executed.
    pub actions: usize,
    /// Why the solve ended (the record's `ended`, or the error).
    pub ended: String,
    /// Goal atoms false on the final state.
    pub false_goals: Vec<String>,
    /// Why no record was made: generation, setup or the engine failed.
    pub error: Option<String>,
    /// The command that regenerates the problem.
    pub generate: String,
}

impl TampTrial {
    /// Why the trial failed: the record's `ended` and the goal atoms that were false.
    pub fn reason(&self) -> String {
        if self.false_goals.is_empty() {
            self.ended.clone()
        } else {
            format!("{}; false: {}", self.ended, self.false_goals.join(" "))
        }
    }
}

/// A failed problem, as the summary lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TampFailure {
    /// Index in the benchmark.
    pub problem: usize,
    /// N.
    pub objects: usize,
    /// M.
    pub obstructions: usize,
    /// Seed of the scene and of the planner.
    pub seed: u64,
    /// Why it failed.
    pub reason: String,
}

/// The benchmark's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TampBenchReport {
    /// Problems run.
    pub problems: usize,
    /// Benchmark seed.
    pub seed: u64,
    /// Share of problems solved.
    pub success_rate: f64,
    /// 95 % Wilson interval of the success rate.
    pub success_ci: [f64; 2],
    /// Median solve time over the problems that made a record, seconds.
    pub median_time_s: f64,
    /// 95th-percentile (nearest rank) solve time, seconds.
    pub p95_time_s: f64,
    /// Mean skeletons tried per problem.
    pub mean_skeletons_tried: f64,
    /// Mean stream calls per problem.
    pub mean_stream_calls: f64,
    /// Every failed problem, in index order.
    pub failures: Vec<TampFailure>,
    /// Every problem, in index order.
    pub trials: Vec<TampTrial>,
}

/// Runs the benchmark `config`; returns its report and the wall time, seconds.
pub fn run_tamp_bench(config: &TampBenchConfig) -> Result<(TampBenchReport, f64), StudyError> {
    if config.problems == 0 {
        return Err(StudyError::ZeroProblems);
    }
    if config.jobs == 0 {
        return Err(StudyError::Jobs("must be at least 1".into()));
    }
    let started = Instant::now();
    let (root, temporary) = match &config.out {
        Some(dir) => (dir.join("problems"), false),
        None => (temporary_root(), true),
    };
    std::fs::create_dir_all(&root).map_err(|e| StudyError::io(&root, e))?;
    let problems: Vec<TampProblem> = (0..config.problems)
        .map(|i| TampProblem::draw(config.seed, i))
        .collect();
    let run = |p: &TampProblem| run_problem(p, &root, temporary);
    let mut trials: Vec<TampTrial> = if config.jobs == 1 {
        // One at a time, each on the global pool (a solve's parallel stream calls start at
        // once from a pool thread, see `runner::on_pool`).
        problems
            .iter()
            .map(|p| crate::runner::on_pool(|| run(p)))
            .collect()
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(config.jobs)
            .build()
            .map_err(|e| StudyError::Jobs(e.to_string()))?;
        pool.install(|| problems.par_iter().map(run).collect())
    };
    trials.sort_by_key(|t| t.problem);
    if temporary {
        let _ = std::fs::remove_dir_all(&root);
    }
    let report = summarise(config.seed, trials);
    if let Some(dir) = &config.out {
        write_results(&report, dir)?;
    }
    Ok((report, started.elapsed().as_secs_f64()))
}

fn temporary_root() -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    std::env::temp_dir().join(format!(
        "imagine-tamp-tamp-bench-{}-{nanos}",
        std::process::id()
    ))
}

/// Generates, solves and records problem `p` in its folder under `root` (removed afterwards
/// when `temporary`).
fn run_problem(p: &TampProblem, root: &Path, temporary: bool) -> TampTrial {
    let dir = root.join(p.folder_name());
    let shown = if temporary {
        "DIR".to_string()
    } else {
        dir.display().to_string()
    };
    let mut trial = TampTrial {
        problem: p.problem,
        objects: p.objects,
        obstructions: p.obstructions,
        seed: p.seed,
        success: false,
        time_s: None,
        skeletons_tried: 0,
        stream_calls: 0,
        replans: 0,
        actions: 0,
        ended: String::new(),
        false_goals: Vec::new(),
        error: None,
        generate: p.generate_command(&shown),
    };
    match guarded(|| solve_problem(p, &dir)) {
        Ok(record) => {
            trial.success = record.success;
            trial.time_s = Some(record.times.total_s);
            trial.skeletons_tried = record.skeletons_tried;
            trial.stream_calls = record.streams.iter().map(|s| s.stats.calls).sum();
            trial.replans = record.replans;
            trial.actions = record.plan.len();
            trial.ended = record.ended.clone();
            trial.false_goals = record
                .goal_atoms
                .iter()
                .filter(|g| !g.holds)
                .map(|g| g.atom.clone())
                .collect();
        }
        Err(e) => {
            trial.ended = format!("error: {e}");
            trial.error = Some(e);
        }
    }
    if temporary {
        let _ = std::fs::remove_dir_all(&dir);
    }
    trial
}

/// Writes problem `p` into `dir` and solves it on the simulator.
fn solve_problem(p: &TampProblem, dir: &Path) -> Result<TampRecord, String> {
    let spec = RearrangeSpec::new(p.objects, p.obstructions, p.seed).map_err(|e| e.to_string())?;
    let generated = generate_rearrangement(&spec).map_err(|e| format!("generation: {e}"))?;
    generated
        .write_to(dir, true)
        .map_err(|e| format!("writing the problem: {e}"))?;
    let config = RunConfig::load(&dir.join(CONFIG_FILE), &[]).map_err(|e| e.to_string())?;
    if !matches!(config.executor, crate::config::ExecutorConfig::Sim(_)) {
        return Err("the benchmark runs on the simulator (executor.kind = \"sim\")".into());
    }
    let resolver = PluginResolver::new(PluginOptions::for_config(&config));
    let setup = TampSetup::from_config(&config, &resolver).map_err(|e| e.to_string())?;
    let mut exec =
        crate::runner::setup::executor_for(&setup.scene, None, &config.planner, &config.executor)
            .map_err(|e| e.to_string())?;
    crate::tamp::solve(&setup, exec.as_mut(), &mut Silent).map_err(|e| e.to_string())
}

/// The median of `sorted` (0 for none).
fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    match (sorted.get(n / 2), n % 2) {
        (None, _) => 0.0,
        (Some(m), 1) => *m,
        (Some(hi), _) => sorted.get(n / 2 - 1).map_or(*hi, |lo| (lo + hi) / 2.0),
    }
}

/// The nearest-rank `p` percentile of `sorted` (0 for none).
fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted.get(rank - 1).copied().unwrap_or(0.0)
}

fn mean(values: impl Iterator<Item = f64>, n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        values.sum::<f64>() / n as f64
    }
}

/// The report of `trials` (in index order).
pub fn summarise(seed: u64, trials: Vec<TampTrial>) -> TampBenchReport {
    let n = trials.len();
    let solved = trials.iter().filter(|t| t.success).count();
    let rate = wilson(solved, n, Z_95);
    let mut times: Vec<f64> = trials
        .iter()
        .filter_map(|t| t.time_s)
        .filter(|t| t.is_finite())
        .collect();
    times.sort_by(f64::total_cmp);
    let failures = trials
        .iter()
        .filter(|t| !t.success)
        .map(|t| TampFailure {
            problem: t.problem,
            objects: t.objects,
            obstructions: t.obstructions,
            seed: t.seed,
            reason: t.reason(),
        })
        .collect();
    TampBenchReport {
        problems: n,
        seed,
        success_rate: rate.rate,
        success_ci: [rate.lower, rate.upper],
        median_time_s: median(&times),
        p95_time_s: percentile(&times, 0.95),
        mean_skeletons_tried: mean(trials.iter().map(|t| t.skeletons_tried as f64), n),
        mean_stream_calls: mean(trials.iter().map(|t| t.stream_calls as f64), n),
        failures,
        trials,
    }
}

/// Writes `results.json` into `dir` (through a temporary name, then renamed); returns its path.
pub fn write_results(report: &TampBenchReport, dir: &Path) -> Result<PathBuf, StudyError> {
    std::fs::create_dir_all(dir).map_err(|e| StudyError::io(dir, e))?;
    let text = serde_json::to_string_pretty(report).map_err(|e| StudyError::io(dir, e))?;
    let path = dir.join(TAMP_RESULTS_JSON);
    let partial = dir.join(format!(".{TAMP_RESULTS_JSON}.partial"));
    std::fs::write(&partial, text + "\n").map_err(|e| StudyError::io(&partial, e))?;
    std::fs::rename(&partial, &path).map_err(|e| StudyError::io(&path, e))?;
    Ok(path)
}

/// The Markdown summary: success rate with its interval, times, means, one line per failure.
pub fn render_markdown(r: &TampBenchReport) -> String {
    let solved = r.trials.iter().filter(|t| t.success).count();
    let mut text = format!(
        "## TAMP rearrangement benchmark (seed {}, {} problems)\n\n\
         | metric | value |\n\
         |---|---|\n\
         | success | {solved}/{} = {:.1} % (95 % CI {:.1}–{:.1} %) |\n\
         | median solve time | {:.2} s |\n\
         | p95 solve time | {:.2} s |\n\
         | mean skeletons tried | {:.2} |\n\
         | mean stream calls | {:.1} |\n",
        r.seed,
        r.problems,
        r.problems,
        100.0 * r.success_rate,
        100.0 * r.success_ci[0],
        100.0 * r.success_ci[1],
        r.median_time_s,
        r.p95_time_s,
        r.mean_skeletons_tried,
        r.mean_stream_calls,
    );
    if r.failures.is_empty() {
        text.push_str("\nNo failures.\n");
    } else {
        text.push_str(&format!("\n### Failures ({})\n\n", r.failures.len()));
        for f in &r.failures {
            text.push_str(&format!(
                "- problem {} (N = {}, M = {}, seed {}): {}\n",
                f.problem, f.objects, f.obstructions, f.seed, f.reason
            ));
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn problems_draw_their_counts_from_the_seed() {
        for i in 0..200 {
            let p = TampProblem::draw(7, i);
            assert_eq!(p, TampProblem::draw(7, i));
            assert!((OBJECT_RANGE.0..=OBJECT_RANGE.1).contains(&p.objects));
            assert!(p.obstructions <= MAX_OBSTRUCTIONS.min(p.objects));
        }
        assert_ne!(TampProblem::draw(7, 0).seed, TampProblem::draw(8, 0).seed);
        assert!((0..200).all(|i| i64::try_from(TampProblem::draw(3, i).seed).is_ok()));
    }

    #[test]
    fn statistics_follow_the_trials() {
        let trial = |i: usize, success: bool, t: f64| TampTrial {
            problem: i,
            objects: 2,
            obstructions: 1,
            seed: i as u64,
            success,
            time_s: Some(t),
            skeletons_tried: 2,
            stream_calls: 10 * i as u64,
            replans: 0,
            actions: 6,
            ended: if success { "goal reached" } else { "no plan" }.into(),
            false_goals: if success {
                vec![]
            } else {
                vec!["(in-region obj1 goal1)".into()]
            },
            error: None,
            generate: String::new(),
        };
        let r = summarise(
            1,
            vec![
                trial(0, true, 1.0),
                trial(1, false, 3.0),
                trial(2, true, 2.0),
                trial(3, true, 4.0),
            ],
        );
        assert_eq!(r.problems, 4);
        assert!((r.success_rate - 0.75).abs() < 1e-12);
        assert!(r.success_ci[0] < 0.75 && r.success_ci[1] > 0.75);
        assert!((r.median_time_s - 2.5).abs() < 1e-12);
        assert!((r.p95_time_s - 4.0).abs() < 1e-12);
        assert!((r.mean_stream_calls - 15.0).abs() < 1e-12);
        assert_eq!(r.failures.len(), 1);
        assert_eq!(
            r.failures[0].reason,
            "no plan; false: (in-region obj1 goal1)"
        );
        let md = render_markdown(&r);
        assert!(
            md.contains("3/4 = 75.0 %") && md.contains("- problem 1 (N = 2, M = 1"),
            "{md}"
        );
    }
}
