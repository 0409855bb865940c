//! Rearrangement problems for the TAMP engine (`imagine-tamp generate rearrange`,
//! `imagine-tamp bench tamp`): determinism, validity of the written scene, a solve, the
//! benchmark's JSON and its independence of the job count, and the refusal of bad arguments.
//!
//! Scene checks run on the scene as read back from the written `scene.toml`, so what is
//! verified is what a user gets.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::path::{Path, PathBuf};
use std::process::Command;

use imagine_tamp::config::RunConfig;
use imagine_tamp::geometry::Scene;
use imagine_tamp::runner::setup::executor_for;
use imagine_tamp::scenario::footprint::Footprint;
use imagine_tamp::scenario::rearrange::{
    CENTRE_X, CENTRE_Y, OBJECT_GAP, REGION_GAP, REST_LIFT, SIDE_REGION, TABLE_HEIGHT,
};
use imagine_tamp::scenario::{RearrangeSpec, generate_rearrangement};
use imagine_tamp::streams::plugin::{PluginOptions, PluginResolver};
use imagine_tamp::study::tamp_bench::{TampBenchConfig, TampProblem, run_tamp_bench};
use imagine_tamp::tamp::{Silent, TampSetup};
use nalgebra::Vector2;

const BIN: &str = env!("CARGO_BIN_EXE_imagine-tamp");

/// A fresh, empty folder under the system's temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let path = std::env::temp_dir().join(format!(
            "imagine-tamp-rearrange-{tag}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&path);
        TempDir(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn generate_into(dir: &Path, objects: usize, obstructions: usize, seed: u64) {
    let spec = RearrangeSpec::new(objects, obstructions, seed).unwrap();
    generate_rearrangement(&spec)
        .unwrap()
        .write_to(dir, false)
        .unwrap();
}

fn read_all(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

/// A seed whose first `count` benchmark problems all have two objects and at most one
/// obstruction (the smallest problems, so the solves stay short).
fn small_bench_seed(count: usize) -> u64 {
    (0..100_000)
        .find(|&s| {
            (0..count).all(|i| {
                let p = TampProblem::draw(s, i);
                p.objects == 2 && p.obstructions <= 1
            })
        })
        .unwrap()
}

#[test]
fn the_same_seed_writes_the_same_bytes() {
    let a = TempDir::new("bytes-a");
    let b = TempDir::new("bytes-b");
    generate_into(&a.0, 5, 2, 11);
    generate_into(&b.0, 5, 2, 11);
    let files = read_all(&a.0);
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "config.toml",
            "domain.pddl",
            "problem.pddl",
            "scene.toml",
            "streams.pddl"
        ]
    );
    assert_eq!(files, read_all(&b.0));
    let other = generate_rearrangement(&RearrangeSpec::new(5, 2, 12).unwrap()).unwrap();
    let scene = std::fs::read_to_string(a.0.join("scene.toml")).unwrap();
    assert_ne!(other.scene_toml(), scene, "another seed, another scene");
    // The copies are the shipped files.
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR"));
    assert_eq!(
        std::fs::read(a.0.join("domain.pddl")).unwrap(),
        std::fs::read(shipped.join("domains/pick-and-place/domain.pddl")).unwrap()
    );
    assert_eq!(
        std::fs::read(a.0.join("streams.pddl")).unwrap(),
        std::fs::read(shipped.join("streams/pick-and-place.pddl")).unwrap()
    );
}

#[test]
fn generated_scenes_are_valid_and_load() {
    let dir = TempDir::new("valid");
    let cases = [
        (1, 0, 0),
        (1, 1, 5),
        (2, 1, 1),
        (4, 2, 3),
        (8, 3, 7),
        (8, 8, 2),
        (6, 0, 9),
    ];
    for (objects, obstructions, seed) in cases {
        let folder = dir.0.join(format!("n{objects}-m{obstructions}-s{seed}"));
        generate_into(&folder, objects, obstructions, seed);
        let label = format!("N = {objects}, M = {obstructions}, seed {seed}");
        let scene = Scene::load(&folder.join("scene.toml")).unwrap();
        let movable: Vec<_> = scene.movable_objects().collect();
        assert_eq!(movable.len(), objects + obstructions, "{label}");
        assert_eq!(
            scene.regions().len(),
            objects + usize::from(obstructions > 0),
            "{label}: a goal region per object, and the side region when something blocks"
        );
        for (i, o) in movable.iter().enumerate() {
            let p = o.pose().translation.vector;
            let half = o.shape().half_height_z();
            assert!(
                (p.z - (TABLE_HEIGHT + half + REST_LIFT)).abs() < 1e-9,
                "{label}: {} rests on the table",
                o.name()
            );
            assert!(
                (CENTRE_X.0..=CENTRE_X.1).contains(&p.x) && p.y.abs() <= CENTRE_Y,
                "{label}: {} at ({}, {}) is outside the reach area",
                o.name(),
                p.x,
                p.y
            );
            let fa = Footprint::of(o.shape(), o.pose());
            for other in movable.iter().skip(i + 1) {
                let gap = fa.clearance(&Footprint::of(other.shape(), other.pose()));
                assert!(
                    gap >= OBJECT_GAP - 1e-9,
                    "{label}: {} and {} are {gap} m apart",
                    o.name(),
                    other.name()
                );
            }
            // An object starts outside every region; a blocker inside its goal region only.
            let blocker = o.name().starts_with("blocker");
            let mut inside = 0;
            for r in scene.regions() {
                let centre = r.pose.translation.vector.xy();
                let half = Vector2::new(r.half_extents[0], r.half_extents[1]);
                let rect = Footprint::Rect {
                    center: centre,
                    half,
                    yaw: 0.0,
                };
                if fa.inside_rect(&centre, &half, 0.0, 0.0) {
                    inside += 1;
                    assert!(
                        blocker && r.name != SIDE_REGION,
                        "{label}: {} in {}",
                        o.name(),
                        r.name
                    );
                } else {
                    assert!(
                        fa.clearance(&rect) >= REGION_GAP - 1e-9,
                        "{label}: {} overlaps {}",
                        o.name(),
                        r.name
                    );
                }
            }
            assert_eq!(inside, usize::from(blocker), "{label}: {}", o.name());
        }
        // The folder loads as a TAMP run: the problem checks against the domain and every
        // value object is bound.
        let config = RunConfig::load(&folder.join("config.toml"), &[]).unwrap();
        assert_eq!(config.planner.seed, seed);
        assert_eq!(config.planner.method.name(), "effort");
        assert_eq!(config.values.len(), objects + obstructions);
        let resolver = PluginResolver::new(PluginOptions::for_config(&config));
        let setup = TampSetup::from_config(&config, &resolver).unwrap();
        assert_eq!(
            setup.scene.movable_objects().count(),
            objects + obstructions
        );
    }
}

#[test]
fn the_engine_solves_a_small_rearrangement() {
    let dir = TempDir::new("solve");
    generate_into(&dir.0, 2, 1, 4);
    let config = RunConfig::load(&dir.0.join("config.toml"), &[]).unwrap();
    let resolver = PluginResolver::new(PluginOptions::for_config(&config));
    let setup = TampSetup::from_config(&config, &resolver).unwrap();
    let mut exec = executor_for(&setup.scene, None, &config.planner, &config.executor).unwrap();
    let record = imagine_tamp::tamp::solve(&setup, exec.as_mut(), &mut Silent).unwrap();
    assert!(record.success, "{}: {:?}", record.ended, record.goal_atoms);
    assert_eq!(record.goal_atoms.len(), 2);
    assert!(record.goal_atoms.iter().all(|g| g.holds));
    // The blocker was set aside before its region was filled.
    let blocker = record
        .plan
        .iter()
        .position(|a| a.starts_with("(place blocker1"))
        .expect("the blocker is moved");
    assert!(record.plan.len() >= 6 && blocker < record.plan.len() - 1);
}

#[test]
fn bench_tamp_prints_the_documented_json() {
    let seed = small_bench_seed(3);
    let out = Command::new(BIN)
        .args(["bench", "tamp", "--problems", "3", "--json", "--seed"])
        .arg(seed.to_string())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    for key in [
        "problems",
        "success_rate",
        "success_ci",
        "median_time_s",
        "p95_time_s",
        "mean_skeletons_tried",
        "mean_stream_calls",
        "failures",
        "trials",
    ] {
        assert!(json.get(key).is_some(), "missing `{key}` in {json}");
    }
    assert_eq!(json["problems"], 3);
    assert_eq!(json["trials"].as_array().unwrap().len(), 3);
    let ci = json["success_ci"].as_array().unwrap();
    assert_eq!(ci.len(), 2);
    assert!(ci[0].as_f64().unwrap() <= ci[1].as_f64().unwrap());
    for (i, t) in json["trials"].as_array().unwrap().iter().enumerate() {
        assert_eq!(t["problem"], i);
        assert_eq!(t["objects"], 2);
        assert!(t["error"].is_null(), "{t}");
    }
    for f in json["failures"].as_array().unwrap() {
        for key in ["problem", "objects", "obstructions", "seed", "reason"] {
            assert!(f.get(key).is_some(), "missing `{key}` in failure {f}");
        }
    }
}

#[test]
fn bench_results_do_not_depend_on_the_job_count() {
    let seed = small_bench_seed(2);
    let out = TempDir::new("jobs");
    let run = |jobs: usize, out: Option<PathBuf>| {
        let config = TampBenchConfig {
            problems: 2,
            seed,
            jobs,
            out,
        };
        run_tamp_bench(&config).unwrap().0
    };
    let one = run(1, None);
    let two = run(2, Some(out.0.clone()));
    assert_eq!(one.trials.len(), 2);
    assert!(
        one.trials.iter().all(|t| t.error.is_none()),
        "{:?}",
        one.trials
    );
    for (a, b) in one.trials.iter().zip(&two.trials) {
        assert_eq!(
            (
                a.problem,
                a.seed,
                a.success,
                a.skeletons_tried,
                a.stream_calls,
                &a.ended
            ),
            (
                b.problem,
                b.seed,
                b.success,
                b.skeletons_tried,
                b.stream_calls,
                &b.ended
            )
        );
    }
    // --out keeps the problem folders and writes results.json, and nothing half-written.
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.0.join("results.json")).unwrap())
            .unwrap();
    assert_eq!(written["problems"], 2);
    assert!(out.0.join("problems/problem-0000/config.toml").exists());
    assert!(out.0.join("problems/problem-0001/scene.toml").exists());
    let leftovers: Vec<_> = std::fs::read_dir(&out.0)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Runs the binary with `args`; (exit code, stderr).
fn run_bin(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_arguments_exit_2_with_a_message() {
    let dir = TempDir::new("bad");
    let out = dir.0.to_str().unwrap();
    let cases: [(&[&str], &str); 9] = [
        (
            &[
                "generate",
                "rearrange",
                "--seed",
                "9223372036854775808",
                "--out",
                out,
            ],
            "is not a seed",
        ),
        (
            &["generate", "rearrange", "--objects", "9", "--out", out],
            "1 to 8 objects",
        ),
        (
            &["generate", "rearrange", "--objects", "0", "--out", out],
            "1 to 8 objects",
        ),
        (
            &[
                "generate",
                "rearrange",
                "--objects",
                "2",
                "--obstructions",
                "3",
                "--out",
                out,
            ],
            "0 to 2 obstructions",
        ),
        (
            &["generate", "rearrange", "--occluders", "5", "--out", out],
            "--occluders",
        ),
        (
            &["generate", "shelf", "--objects", "2", "--out", out],
            "--objects",
        ),
        (&["bench", "tamp", "--problems", "0"], "--problems"),
        (&["bench", "tamp", "--jobs", "0"], "--jobs"),
        (&["bench", "tamp", "--problems", "many"], "--problems"),
    ];
    for (args, message) in cases {
        let (code, stderr) = run_bin(args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
    assert!(!dir.0.exists(), "nothing was written");
    // A non-empty folder is refused without --force and overwritten with it.
    let args = [
        "generate",
        "rearrange",
        "--objects",
        "2",
        "--obstructions",
        "1",
        "--out",
        out,
    ];
    let (code, stderr) = run_bin(&args);
    assert_eq!(code, Some(0), "{stderr}");
    let (code, stderr) = run_bin(&args);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("not empty") && stderr.contains("--force"),
        "{stderr}"
    );
    let mut forced = args.to_vec();
    forced.push("--force");
    let (code, stderr) = run_bin(&forced);
    assert_eq!(code, Some(0), "{stderr}");
}
