//! Running a study: generate each scene of the shard once, then run every (scene, variant)
//! trial in parallel on a rayon pool of `--jobs` threads, each in-process exactly as
//! `imagine-tamp solve DIR --method M --json` runs it (the generated folder's config with the
//! variant's overrides, streams bound by the plugin resolver, the simulator, a silent narrator
//! and no run log). Results are sorted by trial index, so they do not depend on the job
//! count. A trial that errors or panics is recorded as a failure with its error.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigOverride, RunConfig};
use crate::record::NullRecorder;
use crate::runner::{Narrator, TrialRecord, TrialSetup, run_trial};
use crate::scenario::run_config_text::run_config_text;
use crate::scenario::{ScenarioSpec, ScenarioTruth, generate};
use crate::streams::plugin::{PluginOptions, PluginResolver};

use super::error::StudyError;
use super::outcome::{TrialOutcome, TrialTiming};
use super::plan::{PlannedScene, PlannedTrial, Shard, StudyPlan, Variant};
use super::progress::Progress;
use super::timed_executor::TimedExecutor;

/// How to run a study.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Worker threads (`None`: one per core).
    pub jobs: Option<usize>,
    /// Which slice of the scenes to run.
    pub shard: Shard,
    /// Where the generated scene folders are written and kept (`None`: a temporary folder,
    /// removed afterwards).
    pub scene_root: Option<PathBuf>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            jobs: None,
            shard: Shard::ALL,
            scene_root: None,
        }
    }
}

/// How long a run took.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunTime {
    /// The shard.
    pub shard: Shard,
    /// Worker threads.
    pub jobs: usize,
    /// Trials run.
    pub trials: usize,
    /// Wall time of the whole run (scene generation and trials), seconds.
    pub wall_s: f64,
    /// Of which scene generation, seconds.
    pub generation_s: f64,
    /// Processor time of the process over the run (all threads), seconds, where the
    /// platform tells it.
    pub cpu_s: Option<f64>,
}

/// A study's results: its plan, the trials run and how long they took.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyResults {
    /// The study.
    pub plan: StudyPlan,
    /// Every trial run, in trial-index order.
    pub outcomes: Vec<TrialOutcome>,
    /// One entry per run (one per shard after a merge).
    pub runs: Vec<RunTime>,
}

impl StudyResults {
    /// The number of trials the whole study has.
    pub fn expected_trials(&self) -> usize {
        self.plan.trial_count()
    }
}

/// Checks that the study-wide and per-variant overrides give a usable run config, on the
/// config text `generate` writes for this study's scene family.
pub fn check_overrides(plan: &StudyPlan) -> Result<(), StudyError> {
    let Some(scene) = plan.scenes.first() else {
        return Ok(());
    };
    let spec = ScenarioSpec::new(scene.scenario, scene.occluders, scene.seed)
        .map_err(|e| StudyError::BadOverride(e.to_string()))?;
    let text = run_config_text(&spec, "support");
    let common = plan.common_overrides();
    for variant in &plan.variants {
        let config = RunConfig::from_toml_str(
            &text,
            "config.toml",
            Path::new("."),
            &variant.overrides(&common),
        )
        .map_err(|e| StudyError::BadOverride(e.to_string()))?;
        if !matches!(config.executor, crate::config::ExecutorConfig::Sim(_)) {
            return Err(StudyError::BadOverride(
                "executor.kind: studies run on the simulator (\"sim\")".into(),
            ));
        }
    }
    Ok(())
}

/// A generated scene on disk.
struct PreparedScene {
    dir: PathBuf,
    truth: ScenarioTruth,
    /// Cluster name and the planar centre of its members (cluster scenes).
    cluster_centres: Vec<(String, [f64; 2])>,
    /// Whether no candidate viewpoint shows the target before a removal.
    needs_removal: Option<bool>,
}

/// Runs the shard `options.shard` of `plan`.
pub fn run_study(
    plan: &StudyPlan,
    options: &RunOptions,
    progress: &dyn Progress,
) -> Result<StudyResults, StudyError> {
    check_overrides(plan)?;
    let jobs = match options.jobs {
        Some(0) => return Err(StudyError::Jobs("must be at least 1".into())),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| StudyError::Jobs(e.to_string()))?;
    let (root, temporary) = match &options.scene_root {
        Some(dir) => (dir.clone(), false),
        None => (temporary_root(), true),
    };
    std::fs::create_dir_all(&root).map_err(|e| StudyError::io(&root, e))?;
    let scenes: Vec<&PlannedScene> = plan
        .scenes
        .iter()
        .filter(|s| options.shard.holds(s.index))
        .collect();
    let trials: Vec<PlannedTrial<'_>> = plan
        .trials()
        .filter(|t| options.shard.holds(t.scene.index))
        .collect();
    let common = plan.common_overrides();
    let common_flags = plan.common_flags();
    let cpu_before = crate::motion::bench::process_cpu_time();
    let started = Instant::now();

    let (prepared, outcomes) = pool.install(|| {
        progress.start("scenes generated", scenes.len());
        let prepared: Vec<Result<PreparedScene, String>> = scenes
            .par_iter()
            .map(|s| {
                let r = prepare(s, &root);
                progress.step();
                r
            })
            .collect();
        let generation_s = started.elapsed().as_secs_f64();
        progress.start("trials", trials.len());
        let position = |scene: usize| scenes.iter().position(|s| s.index == scene);
        let mut outcomes: Vec<TrialOutcome> = trials
            .par_iter()
            .map(|t| {
                let scene = position(t.scene.index).and_then(|i| prepared.get(i));
                let variant = &plan.variants[t.variant];
                let outcome = run_one(t, variant, scene, &common, &common_flags, temporary);
                progress.step();
                outcome
            })
            .collect();
        progress.finish();
        outcomes.sort_by_key(|o| o.trial);
        ((prepared, generation_s), outcomes)
    });
    let (prepared, generation_s) = prepared;
    drop(prepared);
    if temporary {
        let _ = std::fs::remove_dir_all(&root);
    }
    let cpu_s = cpu_before
        .zip(crate::motion::bench::process_cpu_time())
        .map(|(a, b)| b.saturating_sub(a).as_secs_f64());
    Ok(StudyResults {
        plan: plan.clone(),
        runs: vec![RunTime {
            shard: options.shard,
            jobs,
            trials: outcomes.len(),
            wall_s: started.elapsed().as_secs_f64(),
            generation_s,
            cpu_s,
        }],
        outcomes,
    })
}

fn temporary_root() -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    std::env::temp_dir().join(format!("imagine-tamp-bench-{}-{nanos}", std::process::id()))
}

/// Generates `scene` into its folder under `root`.
fn prepare(scene: &PlannedScene, root: &Path) -> Result<PreparedScene, String> {
    let spec = ScenarioSpec::new(scene.scenario, scene.occluders, scene.seed)
        .map_err(|e| e.to_string())?;
    let generated = guarded(|| generate(&spec).map_err(|e| e.to_string()))?;
    let dir = root.join(scene.folder_name());
    generated
        .write_to(&dir, true)
        .map_err(|e| format!("writing the scene: {e}"))?;
    let cluster_centres = generated
        .truth
        .clusters
        .iter()
        .filter_map(|c| {
            let points: Vec<[f64; 2]> = c
                .members
                .iter()
                .filter_map(|m| generated.scene.find(m))
                .map(|o| [o.pose().translation.x, o.pose().translation.y])
                .collect();
            (!points.is_empty()).then(|| {
                let n = points.len() as f64;
                let x = points.iter().map(|p| p[0]).sum::<f64>() / n;
                let y = points.iter().map(|p| p[1]).sum::<f64>() / n;
                (c.name.clone(), [x, y])
            })
        })
        .collect();
    let needs_removal = crate::scenario::visibility::hidden_from_every_view(
        &generated.scene,
        &generated.truth.initial_view,
        &crate::streams::StreamParams::default().viewpoints,
        crate::config::PlannerParams::default().min_target_pixels,
    )
    .ok();
    Ok(PreparedScene {
        dir,
        truth: generated.truth,
        cluster_centres,
        needs_removal,
    })
}

/// Runs `f`, turning a panic into an error message.
pub(crate) fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(format!("panicked: {message}"))
        }
    }
}

/// Keeps the narration lines of the semantic scorer.
#[derive(Default)]
struct ScorerLines(Vec<String>);

impl Narrator for ScorerLines {
    fn say(&mut self, line: &str) {
        if line.starts_with("semantic scorer") || line.contains("semantic scorer skipped") {
            self.0.push(line.to_string());
        }
    }
}

/// What a trial ran, before its outcome is known.
fn blank_outcome(
    t: &PlannedTrial<'_>,
    variant: &Variant,
    dir: &str,
    common_flags: &str,
) -> TrialOutcome {
    let scene = t.scene;
    TrialOutcome {
        trial: t.index,
        scene: scene.index,
        level: scene.level,
        scenario: scene.scenario.to_string(),
        occluders: scene.occluders,
        seed: scene.seed,
        variant: variant.key.clone(),
        method: variant.method.name().into(),
        lambda_vis: variant.lambda_vis,
        semantic: variant
            .scorer
            .as_ref()
            .map_or_else(|| "none".into(), |s| s.name()),
        success: false,
        detected: false,
        replans: 0,
        replans_to_detection: None,
        removals_to_detection: None,
        needs_removal: None,
        occluders_removed: 0,
        trajectory_length_m: 0.0,
        decision_time_s: 0.0,
        mean_decision_time_s: 0.0,
        iterations: 0,
        ended: String::new(),
        error: None,
        cluster_correct: None,
        first_ghost_correct: None,
        timing: TrialTiming::default(),
        generate: scene.generate_command(dir),
        solve: format!(
            "imagine-tamp solve {dir} {}{common_flags}",
            variant.solve_flags()
        ),
    }
}

fn run_one(
    t: &PlannedTrial<'_>,
    variant: &Variant,
    scene: Option<&Result<PreparedScene, String>>,
    common: &[ConfigOverride],
    common_flags: &str,
    temporary: bool,
) -> TrialOutcome {
    let started = Instant::now();
    let dir_text = |dir: &Path| {
        if temporary {
            "DIR".to_string()
        } else {
            dir.display().to_string()
        }
    };
    let prepared = match scene {
        Some(Ok(p)) => p,
        Some(Err(e)) => {
            let mut o = blank_outcome(t, variant, "DIR", common_flags);
            o.ended = format!("scene generation failed: {e}");
            o.error = Some(o.ended.clone());
            return o;
        }
        None => {
            let mut o = blank_outcome(t, variant, "DIR", common_flags);
            o.ended = "scene missing".into();
            o.error = Some(o.ended.clone());
            return o;
        }
    };
    let mut outcome = blank_outcome(t, variant, &dir_text(&prepared.dir), common_flags);
    outcome.needs_removal = prepared.needs_removal;
    let overrides = variant.overrides(common);
    let mut timing = TrialTiming::default();
    let result = guarded(|| {
        let config = RunConfig::load(&prepared.dir.join("config.toml"), &overrides)
            .map_err(|e| e.to_string())?;
        let resolver = PluginResolver::new(PluginOptions::for_config(&config));
        let setup = TrialSetup::from_config(&config, &resolver).map_err(|e| e.to_string())?;
        let mut sim = setup
            .simulator(&config.executor)
            .map_err(|e| e.to_string())?;
        timing.setup_s = started.elapsed().as_secs_f64();
        let mut exec = TimedExecutor::new(&mut sim);
        let mut narrator = ScorerLines::default();
        let record = run_trial(&setup, &mut exec, &mut narrator, &mut NullRecorder);
        let times = exec.times();
        timing.execution_s = times.execution_s;
        timing.capture_s = times.capture_s;
        timing.queries_s = times.queries_s;
        record.map(|r| (r, narrator.0)).map_err(|e| e.to_string())
    });
    timing.wall_s = started.elapsed().as_secs_f64();
    match result {
        Ok((record, lines)) => {
            fill(&mut outcome, &record);
            timing.decision_s = record.decision_time_s;
            timing.refinement_s = record.refinement_time_s;
            if !prepared.truth.clusters.is_empty() {
                if variant.scorer.is_some() {
                    outcome.cluster_correct = Some(scorer_named_truth(&lines, &prepared.truth));
                }
                outcome.first_ghost_correct = first_ghost_correct(&record, prepared);
            }
        }
        Err(e) => {
            outcome.ended = format!("error: {e}");
            outcome.error = Some(e);
        }
    }
    timing.other_s = (timing.wall_s
        - timing.setup_s
        - timing.decision_s
        - timing.refinement_s
        - timing.execution_s
        - timing.capture_s
        - timing.queries_s)
        .max(0.0);
    outcome.timing = timing;
    outcome
}

fn fill(outcome: &mut TrialOutcome, record: &TrialRecord) {
    outcome.success = record.success;
    outcome.detected = record.detected;
    outcome.replans = record.replans;
    outcome.replans_to_detection = record.replans_to_detection;
    outcome.removals_to_detection = record.removals_to_detection;
    outcome.occluders_removed = record.occluders_removed;
    outcome.trajectory_length_m = record.trajectory_length_m;
    outcome.decision_time_s = record.decision_time_s;
    outcome.iterations = record.iterations.len();
    outcome.mean_decision_time_s = record.decision_time_s / record.iterations.len().max(1) as f64;
    outcome.ended = record.ended.clone();
}

/// Whether the scorer's (first) answer named the true cluster: its narration lists the
/// members of the cluster it picked, quoted.
fn scorer_named_truth(lines: &[String], truth: &ScenarioTruth) -> bool {
    let Some(line) = lines.iter().find(|l| l.starts_with("semantic scorer")) else {
        return false;
    };
    if line.contains("abstained") {
        return false;
    }
    let picked = truth.clusters.iter().find(|c| {
        !c.members.is_empty() && c.members.iter().all(|m| line.contains(&format!("\"{m}\"")))
    });
    picked.is_some_and(|c| truth.true_cluster.as_deref() == Some(c.name.as_str()))
}

/// Whether the first iteration's ghost stood nearest the true cluster's centre.
fn first_ghost_correct(record: &TrialRecord, scene: &PreparedScene) -> Option<bool> {
    let ghost = record.iterations.first()?.ghost;
    let nearest = scene.cluster_centres.iter().min_by(|a, b| {
        let d = |c: &[f64; 2]| (c[0] - ghost[0]).powi(2) + (c[1] - ghost[1]).powi(2);
        d(&a.1).total_cmp(&d(&b.1))
    })?;
    Some(scene.truth.true_cluster.as_deref() == Some(nearest.0.as_str()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{ClusterTruth, InitialView};

    fn truth() -> ScenarioTruth {
        let cluster = |name: &str, members: &[&str]| ClusterTruth {
            name: name.into(),
            shape: "cube".into(),
            members: members.iter().map(|m| m.to_string()).collect(),
        };
        ScenarioTruth {
            kind: "clusters".into(),
            seed: 1,
            occluders: 6,
            target: "red_cube".into(),
            support: "table.top".into(),
            place_regions: vec!["side_table".into()],
            hiding_occluder: "cube_1".into(),
            true_cluster: Some("left".into()),
            initial_view: InitialView {
                eye: [0.0, 0.0, 1.0],
                look_at: [1.0, 0.0, 0.5],
            },
            clusters: vec![
                cluster("left", &["cube_1", "cube_2"]),
                cluster("right", &["cube_10", "cube_11"]),
            ],
        }
    }

    #[test]
    fn the_scorers_pick_is_read_from_its_narration() {
        let t = truth();
        let said = |s: &str| vec![s.to_string()];
        assert!(scorer_named_truth(
            &said(r#"semantic scorer simulated:0.9: Cluster(["cube_1", "cube_2"])"#),
            &t
        ));
        // `cube_1` is a prefix of `cube_10`: only whole quoted names count.
        assert!(!scorer_named_truth(
            &said(r#"semantic scorer simulated:0.9: Cluster(["cube_10", "cube_11"])"#),
            &t
        ));
        assert!(!scorer_named_truth(
            &said("semantic scorer openai:x abstained: endpoint unreachable"),
            &t
        ));
        assert!(!scorer_named_truth(&[], &t));
    }

    #[test]
    fn panics_become_errors() {
        let r: Result<(), String> = guarded(|| std::panic::panic_any("boom"));
        assert_eq!(r.unwrap_err(), "panicked: boom");
        assert_eq!(guarded(|| Ok::<_, String>(3)).unwrap(), 3);
    }
}
