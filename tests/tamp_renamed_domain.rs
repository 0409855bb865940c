//! A domain written from docs/tamp.md alone, with names different from every shipped one
//! (`grab`/`drop`, `carrying`, `gripper-free`, `lies`, `in-bin`, …), solves on the simulator:
//! the engine reads the pose fluent, the primitives and the arm motions off the domain, not
//! off predicate names.

// The helpers below are only called from tests; clippy's in-test allowance does not reach them.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/tamp/renamed")
}

/// Runs `imagine-tamp solve TARGET --json` and returns the parsed record.
fn solve_json(target: &PathBuf) -> Value {
    let output = Command::new(env!("CARGO_BIN_EXE_imagine-tamp"))
        .arg("solve")
        .arg(target)
        .arg("--json")
        .output()
        .expect("run imagine-tamp");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "solve {} exited with {:?}\nstdout:\n{stdout}\nstderr:\n{stderr}",
        target.display(),
        output.status.code()
    );
    serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}):\n{stdout}\nstderr:\n{stderr}"))
}

fn assert_solved(record: &Value) {
    assert_eq!(record["success"], Value::Bool(true), "record: {record:#}");

    let goals = record["goal_atoms"]
        .as_array()
        .expect("goal_atoms is an array");
    assert_eq!(goals.len(), 2, "two goal conjuncts: {goals:?}");
    for goal in goals {
        assert_eq!(
            goal["holds"],
            Value::Bool(true),
            "goal conjunct false: {goal}"
        );
    }
    let atoms: Vec<&str> = goals.iter().filter_map(|g| g["atom"].as_str()).collect();
    assert!(atoms.contains(&"(in-bin box1 bin1)"), "{atoms:?}");
    assert!(atoms.contains(&"(in-bin box2 bin2)"), "{atoms:?}");

    let plan: Vec<&str> = record["plan"]
        .as_array()
        .expect("plan is an array")
        .iter()
        .map(|a| a.as_str().expect("plan steps are strings"))
        .collect();
    for object in ["box1", "box2"] {
        assert!(
            plan.iter()
                .any(|a| a.starts_with(&format!("(grab {object} "))),
            "no grab of {object} in {plan:?}"
        );
        assert!(
            plan.iter()
                .any(|a| a.starts_with(&format!("(drop {object} "))),
            "no drop of {object} in {plan:?}"
        );
    }

    let disturbed = record["disturbed"]
        .as_array()
        .expect("disturbed is an array");
    assert!(disturbed.is_empty(), "disturbed: {disturbed:?}");
}

#[test]
fn renamed_domain_solves_with_inferred_primitives() {
    let record = solve_json(&data_dir());
    assert_solved(&record);
}

#[test]
fn renamed_domain_solves_with_an_explicit_action_primitive() {
    let record = solve_json(&data_dir().join("config-explicit.toml"));
    assert_solved(&record);
}
