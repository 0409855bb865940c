//! `solve` on a user's problem file: bad bindings are errors naming `file:line:col` (exit 2),
//! an unsolvable problem ends with exit 1 and says which goal atoms were never reached and
//! which streams never produced.

// The helpers below are only called from tests; clippy's in-test allowance does not reach them.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_imagine-tamp");

/// A copy of `problems/pick-place` in a fresh folder, its paths made absolute, with `edit`
/// applied to each file's text.
fn pick_place_copy(tag: &str, edit: impl Fn(&str, String) -> String) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("imt-tamp-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    for file in ["config.toml", "problem.pddl", "scene.toml"] {
        let text = std::fs::read_to_string(root.join("problems/pick-place").join(file))
            .expect("example file");
        let text = text.replace("../../", &format!("{}/", root.display()));
        std::fs::write(dir.join(file), edit(file, text)).expect("write");
    }
    dir
}

fn solve(dir: &Path) -> Output {
    Command::new(BIN)
        .arg("solve")
        .arg(dir)
        .output()
        .expect("run imagine-tamp")
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn a_problem_object_that_names_nothing_is_an_error_at_its_position() {
    let dir = pick_place_copy("unknown-object", |file, text| {
        if file == "problem.pddl" {
            text.replace("(:objects a table_top", "(:objects a shelf_top table_top")
        } else {
            text
        }
    });
    let out = solve(&dir);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let said = String::from_utf8_lossy(&out.stderr);
    // `(:objects a shelf_top` is on line 6 of the example; the name starts at column 15.
    assert!(said.contains("problem.pddl:6:15"), "{said}");
    assert!(
        said.contains("`shelf_top` names nothing in the scene"),
        "{said}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_pose_of_a_region_is_an_error_naming_the_config_entry() {
    let dir = pick_place_copy("pose-of-region", |file, text| {
        if file == "config.toml" {
            text.replace(
                "p-a = { pose_of = \"a\" }",
                "p-a = { pose_of = \"goal_zone\" }",
            )
        } else {
            text
        }
    });
    let out = solve(&dir);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("config.toml:12:"), "{said}");
    assert!(said.contains("`values.p-a.pose_of`"), "{said}");
    assert!(said.contains("placement region"), "{said}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_configuration_of_the_wrong_length_is_an_error() {
    let dir = pick_place_copy("short-conf", |file, text| match file {
        "config.toml" => text.replace(
            "p-a = { pose_of = \"a\" }",
            "p-a = { pose_of = \"a\" }\nq-home = { conf = [0.0, 1.0] }",
        ),
        "problem.pddl" => text.replace("goal_zone p-a)", "goal_zone p-a q-home)"),
        _ => text,
    });
    let out = solve(&dir);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("`values.q-home.conf`"), "{said}");
    assert!(said.contains("2 joint values given"), "{said}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_value_for_no_problem_object_and_an_unknown_action_are_errors() {
    let dir = pick_place_copy("stray-value", |file, text| {
        if file == "config.toml" {
            text.replace(
                "p-a = { pose_of = \"a\" }",
                "p-a = { pose_of = \"a\" }\np-z = { pose_of = \"a\" }",
            )
        } else {
            text
        }
    });
    let out = solve(&dir);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("declares no object `p-z`"),
        "{}",
        text(&out)
    );
    let dir2 = pick_place_copy("unknown-action", |file, text| {
        if file == "config.toml" {
            format!("{text}\n[actions.grab]\nprimitive = \"grasp\"\n")
        } else {
            text
        }
    });
    let out = solve(&dir2);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("has no action `grab`"), "{said}");
    assert!(said.contains("config.toml:"), "{said}");
    for d in [dir, dir2] {
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn a_goal_region_too_small_for_the_object_fails_and_says_why() {
    let dir = pick_place_copy("tiny-region", |file, text| {
        if file == "scene.toml" {
            text.replace("size = [0.12, 0.12]", "size = [0.04, 0.04]")
        } else {
            text
        }
    });
    let out = solve(&dir);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("goal (in-region a goal_zone) is false on the final state"),
        "{said}"
    );
    assert!(
        said.contains("stream sample-placement never produced"),
        "{said}"
    );
    assert!(
        said.contains("does not fit in region `goal_zone`"),
        "{said}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_problem_file_is_solved_unchanged_on_a_robot_behind_the_protocol() {
    use std::io::{BufRead, BufReader};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let example = root.join("problems/blocked-region");
    let mut server = Command::new(BIN)
        .args(["serve-sim", "--listen", "127.0.0.1:0", "--once"])
        .arg(&example)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("serve-sim");
    let mut first = String::new();
    // Kept open to the end: the server goes on logging to it.
    let mut log = BufReader::new(server.stdout.take().expect("stdout"));
    log.read_line(&mut first).expect("listening line");
    let address = first
        .trim()
        .strip_prefix("listening on ")
        .expect("serve-sim says where it listens")
        .to_string();
    let out = Command::new(BIN)
        .arg("solve")
        .arg(&example)
        .args(["--connect", &address, "--json"])
        .output()
        .expect("solve");
    let _ = server.kill();
    let _ = server.wait();
    drop(log);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let record: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json record");
    assert_eq!(record["success"], true);
    assert_eq!(record["goal_atoms"][0]["holds"], true);
}

#[test]
fn an_action_object_that_stands_for_a_value_is_an_error() {
    let dir = pick_place_copy("object-is-grasp", |file, text| {
        if file == "config.toml" {
            format!("{text}\n[actions.place]\nprimitive = \"release\"\nobject = \"?g\"\n")
        } else {
            text
        }
    });
    let out = solve(&dir);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("`actions.place.object`: `?g` stands for a sampled value"),
        "{said}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn solve_record_logs_a_problem_file_run_frame_by_frame() {
    let dir = pick_place_copy("record", |_, text| text);
    let log = dir.join("run.mcap");
    let out = Command::new(BIN)
        .arg("solve")
        .arg(&dir)
        .arg("--record")
        .arg(&log)
        .output()
        .expect("solve");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("run log:"), "{}", text(&out));
    let bytes = std::fs::read(&log).expect("the run log");
    let mut topics: std::collections::BTreeMap<String, usize> = Default::default();
    let mut outcome = serde_json::Value::Null;
    for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let message = message.expect("a readable message");
        if message.channel.topic == "/planner/outcome" {
            outcome = serde_json::from_slice(&message.data).expect("JSON event");
        }
        *topics.entry(message.channel.topic.clone()).or_default() += 1;
    }
    let count = |t: &str| topics.get(t).copied().unwrap_or(0);
    // pick and place: two motions, one iteration, the first look.
    assert_eq!(count("/robot/trajectory/joints"), 2, "{topics:?}");
    assert_eq!(count("/planner/iteration"), 1, "{topics:?}");
    assert_eq!(count("/cameras/mounted/rgb"), 1, "{topics:?}");
    // The world before planning, after each action and at the end.
    assert!(count("/scene/truth") >= 4, "{topics:?}");
    assert_eq!(outcome["success"], true, "{outcome}");
    assert_eq!(outcome["goal_atoms"][0]["holds"], true, "{outcome}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regression: a scene's `[robot] urdf` was never read: `/nonexistent.urdf` still solved
/// with the built-in Panda.
#[test]
fn a_scene_robot_urdf_that_is_missing_or_of_another_robot_is_an_error() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cases = [
        ("/nonexistent.urdf".to_string(), "cannot read URDF"),
        (
            root.join("tests/data/urdf/iiwa_description/urdf/iiwa14.urdf")
                .display()
                .to_string(),
            "plans for the built-in Panda",
        ),
    ];
    for (i, (urdf, expected)) in cases.iter().enumerate() {
        let dir = pick_place_copy(&format!("urdf-{i}"), |file, text| {
            if file == "scene.toml" {
                text.replacen("[robot]\n", &format!("[robot]\nurdf = \"{urdf}\"\n"), 1)
            } else {
                text
            }
        });
        let out = solve(&dir);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out));
        let said = text(&out);
        assert!(
            said.contains("[robot] urdf") && said.contains(expected),
            "{said}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
    // The Panda's own URDF is accepted.
    let panda = root.join("assets/robots/panda/panda.urdf");
    let dir = pick_place_copy("urdf-panda", |file, text| {
        if file == "scene.toml" {
            text.replacen(
                "[robot]\n",
                &format!("[robot]\nurdf = \"{}\"\n", panda.display()),
                1,
            )
        } else {
            text
        }
    });
    let out = solve(&dir);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regression: `--record` pointed at the run's own `scene.toml` overwrote it.
#[test]
fn solve_refuses_to_record_over_one_of_its_inputs() {
    let dir = pick_place_copy("record-over-input", |_, text| text);
    let scene = dir.join("scene.toml");
    let before = std::fs::read(&scene).expect("scene");
    let out = Command::new(BIN)
        .arg("solve")
        .arg(&dir)
        .arg("--record")
        .arg(&scene)
        .output()
        .expect("solve");
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("input of this run"), "{}", text(&out));
    assert_eq!(std::fs::read(&scene).expect("scene"), before, "untouched");
    let _ = std::fs::remove_dir_all(&dir);
}
