//! PDDLStream's examples as they ship: `check` reads its stream files (declaring the static
//! facts their domains leave undeclared), and `plan --streams` plans the kuka, discrete_tamp
//! and continuous_tamp examples with the problems in `problems/pddlstream/`, printing what
//! each optimistic plan relies on. Needs `../shared` (the corpus); skips without it.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_imagine-tamp");

fn corpus() -> Option<PathBuf> {
    let examples = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/corpora/pddlstream/examples"
    ));
    if !examples.exists() {
        println!("skipping: ../shared/corpora/pddlstream not found");
        return None;
    }
    Some(examples)
}

fn problem(name: &str) -> String {
    format!(
        "{}/problems/pddlstream/{name}/problem.pddl",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// `plan --json --streams` on a corpus example; the JSON and the exit code.
fn plan(example: &str, domain: &str, streams: &str, name: &str) -> (serde_json::Value, i32) {
    let base = corpus().unwrap();
    let out = Command::new(BIN)
        .arg("plan")
        .arg(base.join(example).join(domain))
        .arg(problem(name))
        .arg("--streams")
        .arg(base.join(example).join(streams))
        .arg("--json")
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let json = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("{e}: {stdout}\n{}", String::from_utf8_lossy(&out.stderr)));
    (json, out.status.code().unwrap_or(-1))
}

fn entries(json: &serde_json::Value) -> Vec<String> {
    json["plans"][0]["stream_plan"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            let inputs: Vec<&str> = e["inputs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_str().unwrap())
                .collect();
            format!("{}({})", e["stream"].as_str().unwrap(), inputs.join(", "))
        })
        .collect()
}

#[test]
fn kuka_plans_once_its_undeclared_static_facts_are_declared_implicitly() {
    if corpus().is_none() {
        return;
    }
    let (json, code) = plan("pybullet/kuka", "domain.pddl", "stream.pddl", "kuka");
    assert_eq!(code, 0, "{json}");
    let actions = json["plans"][0]["actions"].as_array().unwrap();
    assert_eq!(actions.last().unwrap(), "(cook celery stove)", "{json}");
    assert!(actions.iter().any(|a| a == "(clean celery sink)"), "{json}");
    // Every placeholder the plan names is made by an instance of its stream plan.
    let made: Vec<&str> = json["plans"][0]["stream_plan"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|e| e["outputs"].as_array().unwrap().iter())
        .map(|v| v.as_str().unwrap())
        .collect();
    for action in actions {
        for arg in action.as_str().unwrap().trim_matches(['(', ')']).split(' ') {
            if arg.starts_with('#') {
                assert!(made.contains(&arg), "{arg} has no stream instance: {json}");
            }
        }
    }
    assert!(
        entries(&json).contains(&"sample-grasp(celery)".to_string()),
        "{json}"
    );
}

#[test]
fn discrete_tamp_shows_the_collision_test_its_plan_assumes() {
    if corpus().is_none() {
        return;
    }
    let (json, code) = plan(
        "discrete_tamp",
        "domain.pddl",
        "stream.pddl",
        "discrete_tamp",
    );
    assert_eq!(code, 0, "{json}");
    assert_eq!(json["plans"][0]["length"], 4, "{json}");
    // b0 goes where b1 stands: only the optimistic collision test lets it.
    let test = json["plans"][0]["stream_plan"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["stream"] == "test-cfree")
        .unwrap_or_else(|| panic!("no test-cfree in {json}"));
    assert_eq!(test["inputs"], serde_json::json!(["p1", "p1"]));
    assert_eq!(test["assumed"], serde_json::json!(["(cfree p1 p1)"]));
}

#[test]
fn continuous_tamp_grounds_in_milliseconds_and_names_the_region_tests_it_assumes() {
    if corpus().is_none() {
        return;
    }
    let (json, code) = plan(
        "continuous_tamp",
        "domain.pddl",
        "stream.pddl",
        "continuous_tamp",
    );
    assert_eq!(code, 0, "{json}");
    // Optimistically both blocks already stand in the red region: the empty plan, resting
    // on two region tests of the initial poses.
    assert_eq!(json["plans"][0]["length"], 0, "{json}");
    assert_eq!(
        entries(&json),
        ["t-region(a, p-a-init, red)", "t-region(b, p-b-init, red)"]
    );
    assert!(
        json["stats"]["ground_actions"].as_u64().unwrap() < 1000,
        "{json}"
    );
}

/// The stream files of the corpus that `check` refuses, with the reason in the first error.
const REFUSED: &[(&str, &str)] = &[
    (
        "pybullet/turtlebots",
        "unsupported requirement :durative-actions",
    ),
    (
        "pybullet/retired/pr2_frame",
        "`?t` of test predicate `btrajcollision` appears in no `:domain` fact",
    ),
];

#[test]
fn check_reads_23_of_the_25_corpus_stream_files_with_their_domains() {
    let Some(base) = corpus() else { return };
    let manifest = std::fs::read_to_string(base.join("../MANIFEST.csv")).unwrap();
    let mut read = 0;
    let mut refused = Vec::new();
    for line in manifest.lines() {
        let mut fields = line.split(',');
        let (Some(path), Some("stream")) = (fields.next(), fields.next()) else {
            continue;
        };
        let stream = base.join(path.trim_start_matches("examples/"));
        let folder = stream.parent().unwrap().to_path_buf();
        let mut domains: Vec<PathBuf> = std::fs::read_dir(&folder)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                let name = p.file_name().unwrap().to_string_lossy();
                name.starts_with("domain") && name.ends_with(".pddl")
            })
            .collect();
        domains.sort();
        let out = Command::new(BIN)
            .arg("check")
            .arg(&domains[0])
            .arg(&stream)
            .output()
            .unwrap();
        let relative = folder.strip_prefix(&base).unwrap().display().to_string();
        if out.status.success() {
            read += 1;
        } else {
            let stderr = String::from_utf8(out.stderr).unwrap();
            let first = stderr
                .lines()
                .find(|l| l.contains(": error: "))
                .unwrap_or_default();
            refused.push((
                relative,
                first.split(": error: ").nth(1).unwrap_or("").to_string(),
            ));
        }
    }
    refused.sort();
    let expected: Vec<(String, String)> = {
        let mut e: Vec<_> = REFUSED
            .iter()
            .map(|(f, m)| (f.to_string(), m.to_string()))
            .collect();
        e.sort();
        e
    };
    assert_eq!(refused, expected);
    assert_eq!(read, 23);
}
