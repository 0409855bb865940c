//! `imagine-tamp streams`: the default config binds every declared stream of the default
//! domain to a built-in; bad configs exit 2 naming the key.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_imagine-tamp"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_default_config_binds_every_stream_to_a_builtin() {
    let (code, stdout, stderr) = run(&["streams", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let streams = json["streams"].as_array().unwrap();
    let names: Vec<&str> = streams
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "sample-grasp",
            "sample-placement",
            "inverse-kinematics",
            "sample-viewpoint",
            "test-cfree",
            "plan-motion",
            "view-cost",
            "effort"
        ]
    );
    for s in streams {
        let binding = s["binding"].as_str().unwrap();
        assert!(binding.starts_with("builtin:"), "{binding}");
    }
    let ik = streams
        .iter()
        .find(|s| s["name"] == "inverse-kinematics")
        .unwrap();
    assert_eq!(ik["inputs"], serde_json::json!(["?o", "?p", "?g"]));
    assert_eq!(ik["outputs"], serde_json::json!(["?q"]));
    assert_eq!(
        streams.iter().find(|s| s["name"] == "view-cost").unwrap()["binding"],
        "builtin:visibility-cost"
    );
}

#[test]
fn an_unknown_builtin_or_bad_override_exits_2() {
    let (code, _, stderr) = run(&["streams", "--set", "streams.sample-grasp=builtin:teleport"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("stream `sample-grasp`: there is no built-in `teleport`"),
        "{stderr}"
    );
    let (code, _, stderr) = run(&["streams", "--set", "planner"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--set expects KEY=VALUE"), "{stderr}");
}
