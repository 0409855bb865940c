//! The study harness (`imagine-tamp bench shelf|…`): statistics against hand-checked values,
//! determinism across job counts, shard + merge equal to one run, the tables' layout, the
//! output files' fields, rerunning one trial with `solve`, and bad arguments.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::path::{Path, PathBuf};
use std::process::Command;

use imagine_tamp::config::Method;
use imagine_tamp::study::output::{CSV_COLUMNS, RESULTS_CSV, RESULTS_JSON, TABLE_MD};
use imagine_tamp::study::{
    NoProgress, RunOptions, Shard, StudyKind, StudyPlan, StudyResults, StudySpec, TrialOutcome,
    TrialTiming, mcnemar_exact, merge, read_results, render, run_study, wilson, write_outputs,
};

const BIN: &str = env!("CARGO_BIN_EXE_imagine-tamp");

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let path =
            std::env::temp_dir().join(format!("imagine-tamp-bench-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        TempDir(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The smallest real study: 2 shelves with 5 occluders, UC vs MC, few particles and a short
/// budget (the same `--set` overrides a user has).
fn tiny_spec() -> StudySpec {
    let mut spec = StudySpec::paper(StudyKind::OccluderSweep, 3);
    spec.trials = 2;
    spec.occluder_levels = vec![5];
    spec.methods = vec![Method::Uc, Method::Mc];
    spec.overrides = vec![
        "planner.particles=64".into(),
        "planner.replan_budget=2".into(),
    ];
    spec
}

fn run(plan: &StudyPlan, jobs: usize, shard: Shard, scenes: Option<PathBuf>) -> StudyResults {
    let options = RunOptions {
        jobs: Some(jobs),
        shard,
        scene_root: scenes,
    };
    run_study(plan, &options, &NoProgress).unwrap()
}

/// What must not depend on the job count or sharding (times may).
fn deterministic(o: &TrialOutcome) -> String {
    format!(
        "{} {} {} {} {} {} {} {} {} {:.9} {} {:?}",
        o.trial,
        o.scene,
        o.seed,
        o.occluders,
        o.variant,
        o.success,
        o.detected,
        o.replans,
        o.occluders_removed,
        o.trajectory_length_m,
        o.iterations,
        o.error
    )
}

fn fingerprint(r: &StudyResults) -> Vec<String> {
    r.outcomes.iter().map(deterministic).collect()
}

#[test]
fn the_statistics_match_hand_checked_values() {
    // 19 discordant pairs all one way: p = 2 / 2^19 = 3.8e-6, as in the paper.
    assert!((mcnemar_exact(0, 19) - 3.814_697_265_625e-6).abs() < 1e-15);
    assert!((mcnemar_exact(16, 0) - 3.051_757_812_5e-5).abs() < 1e-15);
    assert!((mcnemar_exact(9, 0) - 0.003_906_25).abs() < 1e-15);
    assert!((mcnemar_exact(5, 2) - 0.453_125).abs() < 1e-12);
    let w = wilson(42, 50, imagine_tamp::study::stats::Z_95);
    assert!(
        (w.lower - 0.715_2).abs() < 1e-3 && (w.upper - 0.916_6).abs() < 1e-3,
        "{w:?}"
    );
}

#[test]
fn a_tiny_study_is_deterministic_across_jobs_and_shards_and_writes_its_files() {
    let plan = StudyPlan::new(tiny_spec()).unwrap();
    assert_eq!(plan.trial_count(), 4);
    let out = TempDir::new("tiny");
    let one = run(&plan, 1, Shard::ALL, Some(out.0.join("scenes")));
    let two = run(&plan, 2, Shard::ALL, None);
    assert_eq!(one.outcomes.len(), 4);
    assert_eq!(
        fingerprint(&one),
        fingerprint(&two),
        "job count changed results"
    );
    assert!(
        one.outcomes.iter().all(|o| o.error.is_none()),
        "{:?}",
        one.outcomes.iter().map(|o| &o.error).collect::<Vec<_>>()
    );
    // Pairing: both methods ran on the same scene with the same seed.
    assert_eq!(one.outcomes[0].seed, one.outcomes[1].seed);
    assert_eq!(one.outcomes[0].scene, one.outcomes[1].scene);
    assert_ne!(one.outcomes[0].seed, one.outcomes[2].seed);

    // Shards: disjoint halves, written, read back and merged, equal the single run.
    let first = TempDir::new("shard1");
    let second = TempDir::new("shard2");
    let a = run(&plan, 2, "1/2".parse().unwrap(), None);
    let b = run(&plan, 1, "2/2".parse().unwrap(), None);
    assert_eq!(a.outcomes.len() + b.outcomes.len(), 4);
    assert!(a.outcomes.iter().all(|o| o.scene == 0));
    write_outputs(&a, &first.0).unwrap();
    write_outputs(&b, &second.0).unwrap();
    let parts = vec![
        read_results(&second.0.join(RESULTS_JSON)).unwrap(),
        read_results(&first.0.join(RESULTS_JSON)).unwrap(),
    ];
    let merged = merge(parts).unwrap();
    assert_eq!(
        fingerprint(&merged),
        fingerprint(&one),
        "shard + merge differs"
    );
    // The occluder-sweep table holds no measured times: the merged table is the same text.
    assert_eq!(render(&merged), render(&two));
    // Merging a shard twice is refused.
    let again = vec![
        read_results(&first.0.join(RESULTS_JSON)).unwrap(),
        read_results(&first.0.join(RESULTS_JSON)).unwrap(),
    ];
    assert!(
        merge(again)
            .unwrap_err()
            .to_string()
            .contains("more than one shard")
    );

    // The output files.
    let written = write_outputs(&one, &out.0).unwrap();
    for name in [
        RESULTS_CSV,
        RESULTS_JSON,
        TABLE_MD,
        "success.svg",
        "replans.svg",
    ] {
        assert!(written.contains(&out.0.join(name)), "{name} not written");
    }
    let csv = std::fs::read_to_string(out.0.join(RESULTS_CSV)).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), CSV_COLUMNS.join(","));
    assert_eq!(lines.count(), 4);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.0.join(RESULTS_JSON)).unwrap()).unwrap();
    assert_eq!(json["study"], "occluder-sweep");
    let outcomes = json["outcomes"].as_array().unwrap();
    assert_eq!(outcomes.len(), 4);
    for o in outcomes {
        for key in [
            "method",
            "success",
            "replans",
            "occluders_removed",
            "trajectory_length_m",
            "decision_time_s",
            "seed",
            "occluders",
            "scenario",
            "generate",
            "solve",
        ] {
            assert!(!o[key].is_null(), "{key} missing in {o}");
        }
    }
    assert_eq!(json["summary"].as_array().unwrap().len(), 2);
    let table = std::fs::read_to_string(out.0.join(TABLE_MD)).unwrap();
    assert!(
        table.contains("| N_occ |") && table.contains("| 5 |"),
        "{table}"
    );

    // One trial reruns with `solve` from its recorded command, with the same outcome.
    let mc = &one.outcomes[1];
    assert_eq!(mc.method, "mc");
    let scene = out.0.join("scenes").join("scene-0000");
    assert!(
        mc.solve.contains(&scene.display().to_string()),
        "{}",
        mc.solve
    );
    let output = Command::new(BIN)
        .arg("solve")
        .arg(&scene)
        .args(["--method", "mc", "--json"])
        .args([
            "--set",
            "planner.particles=64",
            "--set",
            "planner.replan_budget=2",
        ])
        .output()
        .unwrap();
    let record: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(record["success"], mc.success);
    assert_eq!(record["replans"], mc.replans);
    assert_eq!(record["occluders_removed"], mc.occluders_removed);
    assert_eq!(record["seed"], mc.seed);
}

fn synthetic(kind: StudyKind, trials: usize) -> StudyResults {
    let mut spec = StudySpec::paper(kind, 0);
    spec.trials = trials;
    let plan = StudyPlan::new(spec).unwrap();
    let outcomes = plan
        .trials()
        .map(|t| {
            let v = &plan.variants[t.variant];
            // The last variant always succeeds; the others on even scenes only.
            let success = t.variant + 1 == plan.variants.len() || t.scene.index % 2 == 0;
            TrialOutcome {
                trial: t.index,
                scene: t.scene.index,
                level: t.scene.level,
                scenario: t.scene.scenario.to_string(),
                occluders: t.scene.occluders,
                seed: t.scene.seed,
                variant: v.key.clone(),
                method: v.method.name().into(),
                lambda_vis: v.lambda_vis,
                semantic: "none".into(),
                success,
                detected: success,
                replans: if success { 2 } else { 20 },
                replans_to_detection: success.then_some(1),
                removals_to_detection: success.then_some(t.variant),
                needs_removal: Some(t.scene.index % 3 == 0),
                occluders_removed: t.variant,
                trajectory_length_m: 1.0 + t.variant as f64,
                decision_time_s: 0.5,
                mean_decision_time_s: 0.1,
                iterations: 3,
                ended: String::new(),
                error: None,
                cluster_correct: v.scorer.as_ref().map(|_| true),
                first_ghost_correct: Some(t.scene.index % 2 == 0),
                timing: TrialTiming::default(),
                generate: String::new(),
                solve: String::new(),
            }
        })
        .collect();
    StudyResults {
        plan,
        outcomes,
        runs: Vec::new(),
    }
}

#[test]
fn the_tables_follow_the_papers_layout() {
    // Table I: 38 shelves; UC and Effort succeed on the 19 even ones, MC on all 38:
    // 19 discordant pairs all favouring MC.
    let t1 = render(&synthetic(StudyKind::Shelf, 38));
    assert!(
        t1.contains(
            "| Method | Succ. % [95% CI] ↑ | Traj. Len. (m) | Replans ↓ | Occl. Rem. | t (s) ↓ |"
        ),
        "{t1}"
    );
    assert!(
        t1.contains("| Unit-Cost | 50.0 [35,65] | 1.00 | 11.00 | 0.00 | **0.100** |"),
        "{t1}"
    );
    assert!(
        t1.contains("| Motion-Cost | **100.0 [91,100]** | 3.00 | **2.00** | 2.00 |"),
        "{t1}"
    );
    assert!(
        t1.contains("UC vs MC: 38 paired scenes, 0 only UC, 19 only MC, p = **3.8e-6**"),
        "{t1}"
    );
    // Every third scene hides the target from every view.
    assert!(
        t1.contains("by ground truth at generation: Unit-Cost 7 of 13 detected (54 %), 0 after moving an occluder first; Effort-Only 7 of 13 detected (54 %), 7 after moving an occluder first; Motion-Cost 13 of 13 detected (100 %), 13 after moving an occluder first."),
        "{t1}"
    );
    assert!(
        t1.contains("Target detected within the budget")
            && t1.contains("Unit-Cost 50.0 % [35,65] after 1.00 replans; Effort-Only 50.0 % [35,65] after 1.00 replans; Motion-Cost 100.0 % [91,100] after 1.00 replans."),
        "{t1}"
    );
    let t2 = render(&synthetic(StudyKind::OccluderSweep, 4));
    assert!(t2.contains("| N_occ | Succ. % UC | Succ. % MC | Traj. Len. (m) UC | Traj. Len. (m) MC | Replans UC | Replans MC | p |"), "{t2}");
    assert!(
        t2.contains("| 15 | 50.0 | 100.0 | 1.00 | 2.00 | 11.00 | 2.00 | 0.500 |"),
        "{t2}"
    );
    let t3 = render(&synthetic(StudyKind::VisWeightSweep, 2));
    assert!(
        t3.contains("| λ_vis | Succ. % | Traj. (m) ↓ | Replans ↓ | Occl. Rem. ↓ |"),
        "{t3}"
    );
    assert!(
        t3.contains("| 0.0 (Effort-Only) | 50.0 | **1.00** |"),
        "{t3}"
    );
    assert!(t3.contains("| 2.5 (default) |"), "{t3}");
    let t4 = render(&synthetic(StudyKind::Semantic, 2));
    assert!(t4.contains("| Method | Succ. % ↑ | Cluster acc. % ↑ | 1st-Ghost acc. % ↑ | Replans ↓ | Occl. Rem. ↓ |"), "{t4}");
    assert!(
        t4.contains("| UC (no VLM) | 50.0 | -- | 50.0 | 11.00 | 0.00 |"),
        "{t4}"
    );
    assert!(
        t4.contains("| MC + simulated:0.9 | 100.0 | 100.0 | 50.0 | 2.00 | 3.00 |"),
        "{t4}"
    );
    // An incomplete (merged) study says so.
    let mut part = synthetic(StudyKind::Shelf, 4);
    part.outcomes.retain(|o| o.scene < 2);
    assert!(render(&part).contains("Incomplete: 6 of 12 trials"));
}

fn bench(args: &[&str]) -> (i32, String) {
    let output = Command::new(BIN).arg("bench").args(args).output().unwrap();
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn bad_arguments_give_clear_errors_and_exit_code_2() {
    let cases: [(&[&str], &str); 10] = [
        (&["shelf", "--shard", "0/4"], "--shard expects I/N"),
        (&["shelf", "--shard", "5/4"], "--shard expects I/N"),
        (&["tabletop", "--shard", "two"], "--shard expects I/N"),
        (
            &["shelf", "--methods", "uc,bogus"],
            "unknown method `bogus`",
        ),
        (&["shelf", "--trials", "0"], "--trials must be at least 1"),
        (&["shelf", "--jobs", "0"], "--jobs"),
        (&["occluder-sweep", "--levels", "5,40"], "--levels"),
        (&["semantic", "--semantic", "gemini"], "--semantic"),
        (&["shelf", "--set", "planner.k=0"], "planner.k"),
        (&["shelf", "--set", "executor.kind=hardware"], "executor"),
    ];
    for (args, message) in cases {
        let (code, stderr) = bench(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
    let missing = TempDir::new("missing");
    let (code, stderr) = bench(&["merge", missing.0.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("results.json"), "{stderr}");
    let (code, _) = bench(&["merge"]);
    assert_eq!(code, 2);
}

#[test]
fn merge_refuses_results_of_different_studies() {
    let a = synthetic(StudyKind::Shelf, 2);
    let b = synthetic(StudyKind::Tabletop, 2);
    let e = merge(vec![a, b]).unwrap_err().to_string();
    assert!(e.contains("different studies"), "{e}");
    let dir = TempDir::new("badjson");
    std::fs::create_dir_all(&dir.0).unwrap();
    std::fs::write(dir.0.join(RESULTS_JSON), "{\"format\": 3}").unwrap();
    let e = read_results(&dir.0.join(RESULTS_JSON))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a study's results.json"), "{e}");
    let _: &Path = &dir.0;
}
