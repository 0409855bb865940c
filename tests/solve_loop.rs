//! The object-search loop end to end: the iteration's problem, one seeded trial per method
//! (reproducible, bounded by its budget), and `solve` as a user runs it.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::path::{Path, PathBuf};
use std::process::Command;

use imagine_tamp::config::{ConfigOverride, RunConfig};
use imagine_tamp::geometry::{Scene, SceneObject};
use imagine_tamp::pddl::{lower_domain, read_source};
use imagine_tamp::record::NullRecorder;
use imagine_tamp::render::Viewpoint;
use imagine_tamp::runner::occluders::occluders_of_target;
use imagine_tamp::runner::{
    PlanningProblem, ProblemState, Silent, TrialRecord, TrialSetup, run_trial,
};
use imagine_tamp::scenario::{ScenarioKind, ScenarioSpec, generate};
use imagine_tamp::streams::{BuiltinResolver, Grasp, GraspKind};
use nalgebra::{Point3, Vector3};

const BIN: &str = env!("CARGO_BIN_EXE_imagine-tamp");

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let path =
            std::env::temp_dir().join(format!("imagine-tamp-solve-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        TempDir(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A generated shelf scenario written to `dir`.
fn scenario(dir: &Path, occluders: usize, seed: u64) -> PathBuf {
    let spec = ScenarioSpec::new(ScenarioKind::Shelf, occluders, seed).unwrap();
    generate(&spec).unwrap().write_to(dir, true).unwrap();
    dir.join("config.toml")
}

fn trial(config: &Path, method: &str, budget: usize) -> TrialRecord {
    let overrides = [
        ConfigOverride {
            key: "planner.method".into(),
            value: method.into(),
        },
        ConfigOverride {
            key: "planner.replan_budget".into(),
            value: budget.to_string(),
        },
    ];
    let config = RunConfig::load(config, &overrides).unwrap();
    let setup = TrialSetup::from_config(&config, &BuiltinResolver).unwrap();
    let mut exec = setup.simulator(&config.executor).unwrap();
    run_trial(&setup, &mut exec, &mut Silent, &mut NullRecorder).unwrap()
}

/// What must not change between two runs with the same seed (times may).
fn outline(r: &TrialRecord) -> Vec<String> {
    let mut out = vec![format!(
        "{} {} {} {} {:.9}",
        r.success, r.detected, r.replans, r.occluders_removed, r.trajectory_length_m
    )];
    for i in &r.iterations {
        out.push(format!(
            "{:?} {:?} {:?} {}",
            i.chosen, i.estimated_cost, i.occluders, i.outcome
        ));
    }
    out
}

#[test]
fn the_iteration_problem_offers_the_objects_hiding_the_ghost_as_occluders() {
    let mut scene = Scene::load(&path("problems/shelf/scene.toml")).unwrap();
    let target = scene.target().unwrap().clone();
    scene.remove(target.id());
    let ghost = SceneObject::new(target.name(), target.shape().clone(), *target.pose());
    let id = scene.insert(ghost).unwrap();
    scene.set_target(Some(id)).unwrap();
    // Looking at the can from the robot's side: the cereal box stands in front of it.
    let centre = target.aabb().center();
    let eye = Point3::new(0.2, centre.y, centre.z + 0.05);
    let camera = Viewpoint::aimed(eye, centre, &Vector3::z(), &Vector3::x())
        .unwrap()
        .camera(64, 64)
        .unwrap();
    let occluders = occluders_of_target(&scene, &[camera], 4);
    assert_eq!(
        occluders.first().map(String::as_str),
        Some("cereal_box"),
        "{occluders:?}"
    );
    assert!(!occluders.iter().any(|o| o == target.name()));

    let (domain, _) =
        lower_domain(&read_source(&path("domains/object-search/domain.pddl")).unwrap()).unwrap();
    let problem = PlanningProblem::object_search(
        &domain,
        &scene,
        &ProblemState {
            target: target.name(),
            target_located: false,
            occluders: &occluders,
            held: None,
            grasp_options: &[],
        },
    )
    .unwrap();
    assert!(
        problem.text.contains("(occluder cereal_box)"),
        "{}",
        problem.text
    );
    assert!(problem.text.contains("(target soup_can)"));
    assert!(!problem.text.contains("(located soup_can)"));
    assert!(problem.text.contains("(located cereal_box)"));
    assert!(problem.values.get("p-soup_can").is_some());
    assert_eq!(
        problem.problem.objects.len(),
        scene.movable_objects().count() * 2 + scene.regions().len()
    );
}

#[test]
fn a_held_object_left_in_the_scene_for_the_streams_rests_nowhere_in_the_problem() {
    let scene = Scene::load(&path("problems/shelf/scene.toml")).unwrap();
    let target = scene.target().unwrap().name().to_string();
    let (domain, _) =
        lower_domain(&read_source(&path("domains/object-search/domain.pddl")).unwrap()).unwrap();
    let grasp = Grasp {
        object_from_tcp: imagine_tamp::geometry::Pose::identity(),
        approach_distance: 0.1,
        width: 0.05,
        kind: GraspKind::Side,
    };
    let problem = PlanningProblem::object_search(
        &domain,
        &scene,
        &ProblemState {
            target: &target,
            target_located: false,
            occluders: &[],
            held: Some(("cereal_box", grasp)),
            grasp_options: &[],
        },
    )
    .unwrap();
    assert!(
        problem.text.contains("(holding cereal_box g-cereal_box)"),
        "{}",
        problem.text
    );
    assert!(
        !problem.text.contains("(at-pose cereal_box"),
        "{}",
        problem.text
    );
    assert!(problem.values.get("p-cereal_box").is_none());
    assert!(problem.values.get("g-cereal_box").is_some());
}

#[test]
fn one_seeded_trial_per_method_is_reproducible_and_within_its_budget() {
    let dir = TempDir::new("methods");
    let config = scenario(&dir.0, 6, 2);
    for method in ["uc", "effort", "mc"] {
        let first = trial(&config, method, 4);
        let again = trial(&config, method, 4);
        assert_eq!(outline(&first), outline(&again), "{method}");
        assert_eq!(first.method, method);
        assert!(
            first.iterations.len() <= 5,
            "{method}: {}",
            first.iterations.len()
        );
        assert_eq!(first.replans, first.iterations.len().saturating_sub(1));
        assert!(!first.iterations.is_empty());
        // Every iteration decided on skeletons of the object-search domain.
        for i in &first.iterations {
            assert!(i.skeletons_considered >= 1, "{method}: {i:?}");
            assert!(i.decision_time_s > 0.0);
        }
        if first.success {
            assert!(first.detected && first.grasped, "{method}");
        }
        // Every completed placement of an occluder is counted; a plan runs its removals up
        // to its look, so an iteration may hold several. The last action of an iteration
        // is listed even when the executor refused its motion; that one moved nothing.
        let refused = |i: &imagine_tamp::runner::IterationRecord| {
            i.outcome.starts_with("motion of") && i.outcome.contains("refused")
        };
        let moved: usize = first
            .iterations
            .iter()
            .map(|i| {
                let places = i
                    .executed
                    .iter()
                    .filter(|a| a.action.starts_with("(place "))
                    .count();
                let last_refused = refused(i)
                    && i.executed
                        .last()
                        .is_some_and(|a| a.action.starts_with("(place "));
                places - usize::from(last_refused)
            })
            .sum();
        assert_eq!(moved, first.occluders_removed, "{method}");
        // An iteration that ends at a removal says so (or that its motion was refused).
        for i in &first.iterations {
            if i.executed
                .last()
                .is_some_and(|a| a.action.starts_with("(place "))
            {
                assert!(
                    i.outcome.contains("moved out of the way") || refused(i),
                    "{method}: {i:?}"
                );
            }
        }
    }
}

#[test]
fn solve_json_prints_the_per_trial_record() {
    let dir = TempDir::new("json");
    scenario(&dir.0, 5, 1);
    let out = Command::new(BIN)
        .args([
            "solve",
            "--json",
            "--set",
            "planner.replan_budget=2",
            "--method",
            "mc",
            "--seed",
            "4",
        ])
        .arg(&dir.0)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let record: serde_json::Value = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("{e}: {text} {}", String::from_utf8_lossy(&out.stderr)));
    for key in [
        "success",
        "replans",
        "occluders_removed",
        "trajectory_length_m",
        "decision_time_s",
        "iterations",
        "streams",
    ] {
        assert!(record.get(key).is_some(), "missing {key}: {text}");
    }
    assert_eq!(record["method"], "mc");
    assert_eq!(record["seed"], 4);
    let success = record["success"].as_bool().unwrap();
    assert_eq!(out.status.code(), Some(if success { 0 } else { 1 }));
    // Replans to detection: the iteration whose capture saw the target, whose outcome says
    // so (or the first look, 0, when it saw it already).
    let iterations = record["iterations"].as_array().unwrap();
    match record["replans_to_detection"].as_u64() {
        Some(n) => {
            assert!(n as usize <= iterations.len(), "{text}");
            if n > 0 {
                let outcome = iterations[n as usize]["outcome"].as_str().unwrap();
                assert!(outcome.contains("target seen"), "{outcome}");
            }
        }
        None => assert!(
            iterations
                .iter()
                .all(|i| !i["outcome"].as_str().unwrap_or("").contains("target seen")),
            "{text}"
        ),
    }
}

#[test]
fn solve_refuses_bad_input_with_exit_code_2() {
    let dir = TempDir::new("bad");
    std::fs::create_dir_all(&dir.0).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "solve".into(),
                dir.0.join("missing.toml").display().to_string(),
            ],
            "missing.toml",
        ),
        (
            vec![
                "solve".into(),
                path("problems/object-search/shelf-hidden-soup.pddl")
                    .display()
                    .to_string(),
            ],
            "run config",
        ),
        (
            vec!["solve".into(), dir.0.display().to_string()],
            "no config.toml",
        ),
        (
            vec!["solve".into(), "--semantic".into(), "psychic:1".into()],
            "unknown scorer `psychic`",
        ),
        (
            vec!["solve".into(), "--method".into(), "fastest".into()],
            "planner.method",
        ),
        (
            vec!["solve".into(), "--set".into(), "planner.k=-3".into()],
            "planner.k",
        ),
        (
            vec![
                "solve".into(),
                "--set".into(),
                "imagination.kind=dreaming".into(),
            ],
            "imagination.kind",
        ),
        (
            vec![
                "solve".into(),
                "--record".into(),
                dir.0.join("no-such-folder/run.mcap").display().to_string(),
            ],
            "--record: cannot create run log",
        ),
    ];
    for (args, expected) in cases {
        let out = Command::new(BIN).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}

#[test]
fn solve_record_writes_an_mcap_with_one_planner_event_per_iteration() {
    let dir = TempDir::new("record");
    scenario(&dir.0, 5, 3);
    let log = dir.0.join("run.mcap");
    let out = Command::new(BIN)
        .args(["solve", "--set", "planner.replan_budget=2", "--record"])
        .arg(&log)
        .arg(&dir.0)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("run log:"), "{stdout}");
    let iterations = stdout
        .lines()
        .filter(|l| l.starts_with("iteration "))
        .count();
    assert!(iterations >= 1, "{stdout}");

    let bytes = std::fs::read(&log).unwrap();
    let mut counts: std::collections::BTreeMap<String, (String, usize)> = Default::default();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let schema = message
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        counts
            .entry(message.channel.topic.clone())
            .or_insert((schema, 0))
            .1 += 1;
    }
    let count = |topic: &str| counts.get(topic).map_or(0, |c| c.1);
    let schema = |topic: &str| counts.get(topic).map(|c| c.0.clone()).unwrap_or_default();
    assert_eq!(count("/planner/iteration"), iterations, "{counts:?}");
    assert_eq!(count("/planner/outcome"), 1);
    // One state snapshot per iteration plus the final one.
    assert_eq!(count("/scene/truth"), iterations + 1);
    assert_eq!(count("/belief/particles"), iterations + 1);
    assert_eq!(schema("/scene/truth"), "foxglove.SceneUpdate");
    assert_eq!(schema("/belief/particles"), "foxglove.PointCloud");
    assert_eq!(schema("/cameras/mounted/rgb"), "foxglove.RawImage");
    // The first look and one capture per executed detect.
    let detects = stdout.matches("(detect ").count();
    assert_eq!(count("/cameras/mounted/rgb"), 1 + detects, "{stdout}");
    assert!(count("/tf") > iterations);
}

#[test]
fn default_solve_finds_the_soup_can_and_clears_its_grasp_first() {
    let out = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["solve", "--method", "mc"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    // The shipped shelf hides the can from the first look, and its grasp is blocked: the
    // can is found, an occluder is moved out of the way, and only then is the can grasped.
    let seen = text.find("target seen").unwrap_or_else(|| panic!("{text}"));
    let moved = text
        .find("moved out of the way")
        .unwrap_or_else(|| panic!("{text}"));
    let grasped = text
        .find("target grasped")
        .unwrap_or_else(|| panic!("{text}"));
    assert!(seen < grasped && moved < grasped, "{text}");
    assert!(!text.contains("start: target seen"), "{text}");
}

#[test]
fn primitive_completion_plans_over_boxes_and_cylinders_fitted_to_the_depth_image() {
    let out = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "solve",
            "--json",
            "--set",
            "imagination.kind=primitive-completion",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let record: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    let executed: Vec<String> = record["iterations"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|i| i["executed"].as_array().unwrap().clone())
        .map(|a| a["action"].as_str().unwrap().to_string())
        .collect();
    // Fitted primitives know no catalogue names: the occluder moved is named by its label.
    let moved = executed
        .iter()
        .find(|a| a.starts_with("(place "))
        .unwrap_or_else(|| panic!("{executed:?}"));
    assert!(moved.starts_with("(place object_"), "{moved}");
    assert_eq!(record["success"], true, "{text}");
}

/// Regression: on some tabletops the first IK solution for the scenario's initial view
/// folded the wrist into the forearm, and the simulator refused to start ("the robot starts
/// in collision: `panda_link5` hits `panda_hand`"), failing whole trials before they began.
#[test]
fn a_tabletop_whose_first_view_ik_self_collides_still_starts_collision_free() {
    let dir = TempDir::new("tabletop-start");
    for seed in [4, 9, 11] {
        let folder = dir.0.join(seed.to_string());
        let spec = ScenarioSpec::new(ScenarioKind::Tabletop, 12, seed).unwrap();
        generate(&spec).unwrap().write_to(&folder, true).unwrap();
        let config = RunConfig::load(&folder.join("config.toml"), &[]).unwrap();
        let setup = TrialSetup::from_config(&config, &BuiltinResolver).unwrap();
        let exec = setup.simulator(&config.executor);
        assert!(exec.is_ok(), "seed {seed}: {:?}", exec.err());
    }
}
