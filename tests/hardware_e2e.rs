//! End to end over a real socket: `serve-sim` as its own process, `solve --executor hardware`
//! against it — the same trial record as the in-process simulator, and clear failures with a
//! complete run log when the server dies mid-trajectory or answers too slowly.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::thread;
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_imagine-tamp");
/// A small generated shelf: few occluders keep a debug-build trial short.
const OCCLUDERS: &str = "5";
const SCENE_SEED: &str = "1";
const SEED: &str = "7";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imagine-tamp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// A generated shelf in `dir/scene`.
fn generate(dir: &Path) -> PathBuf {
    let out = dir.join("scene");
    let status = Command::new(BIN)
        .args([
            "generate",
            "shelf",
            "--occluders",
            OCCLUDERS,
            "--seed",
            SCENE_SEED,
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .status()
        .expect("generate runs");
    assert!(status.success(), "generate failed");
    out
}

/// A running `serve-sim` and the lines it prints.
struct Server {
    child: Child,
    address: String,
    lines: mpsc::Receiver<String>,
}

impl Server {
    fn start(scene: &Path, extra: &[&str]) -> Server {
        let mut child = Command::new(BIN)
            .arg("serve-sim")
            .arg(scene)
            .args(["--listen", "127.0.0.1:0", "--seed", SEED, "--once"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("serve-sim starts");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, lines) = mpsc::channel();
        // Drain stdout so the server never blocks on a full pipe.
        thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let first = lines
            .recv_timeout(Duration::from_secs(120))
            .expect("serve-sim prints its address");
        let address = first
            .strip_prefix("listening on ")
            .unwrap_or_else(|| panic!("unexpected first line `{first}`"))
            .to_owned();
        Server {
            child,
            address,
            lines,
        }
    }

    /// Waits until a printed line contains `needle`.
    fn wait_for(&self, needle: &str, timeout: Duration) -> String {
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) if line.contains(needle) => return line,
                Ok(_) => {}
                Err(e) => panic!("serve-sim never printed `{needle}`: {e}"),
            }
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn solve(scene: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .arg("solve")
        .arg(scene)
        .args(["--seed", SEED, "--json"])
        .args(extra)
        .output()
        .expect("solve runs")
}

fn record(output: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&output.stdout);
    serde_json::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "solve printed no JSON record ({e}); stderr:\n{}",
            String::from_utf8_lossy(&output.stderr)
        )
    })
}

/// The fields of a trial record that do not depend on timing.
fn deterministic(r: &serde_json::Value) -> serde_json::Value {
    let iterations: Vec<serde_json::Value> = r["iterations"]
        .as_array()
        .map(|its| {
            its.iter()
                .map(|i| {
                    serde_json::json!({
                        "chosen": i["chosen"],
                        "occluders": i["occluders"],
                        "ghost": i["ghost"],
                        "skeletons_considered": i["skeletons_considered"],
                        "estimated_cost": i["estimated_cost"],
                        "executed": i["executed"],
                    })
                })
                .collect()
        })
        .unwrap_or_default();
    serde_json::json!({
        "success": r["success"],
        "detected": r["detected"],
        "grasped": r["grasped"],
        "replans": r["replans"],
        "occluders_removed": r["occluders_removed"],
        "trajectory_length_m": r["trajectory_length_m"],
        "detections": r["detections"],
        "ended": r["ended"],
        "iterations": iterations,
    })
}

/// Messages in a finished MCAP file (its summary section is read, so a truncated file fails).
fn logged_messages(path: &Path) -> u64 {
    let bytes = std::fs::read(path).expect("run log exists");
    let summary = mcap::Summary::read(&bytes)
        .expect("run log has a valid summary")
        .expect("run log is finished");
    summary.stats.map_or(0, |s| s.message_count)
}

#[test]
fn solve_over_the_protocol_equals_the_in_process_simulator() {
    let dir = scratch("hw-e2e");
    let scene = generate(&dir);
    // Known geometry reads the labelled object poses; primitive completion depth and masks.
    for imagination in ["known-geometry", "primitive-completion"] {
        let kind = format!("imagination.kind={imagination}");
        let in_process = solve(&scene, &["--set", &kind]);
        let expected = record(&in_process);
        let server = Server::start(&scene, &[]);
        let over_wire = solve(&scene, &["--set", &kind, "--connect", &server.address]);
        let actual = record(&over_wire);
        assert_eq!(
            deterministic(&actual),
            deterministic(&expected),
            "{imagination}"
        );
        assert_eq!(
            in_process.status.code(),
            over_wire.status.code(),
            "{}",
            String::from_utf8_lossy(&over_wire.stderr)
        );
        // The trial did run: decisions, executed actions, a moved occluder.
        assert!(expected["replans"].as_u64().is_some_and(|r| r > 0));
        assert!(
            expected["occluders_removed"]
                .as_u64()
                .is_some_and(|n| n > 0)
        );
        // The commands went over the wire: the server saw the grasps.
        server.wait_for("grasp", Duration::from_secs(5));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_server_killed_mid_trajectory_ends_the_run_with_a_complete_log() {
    let dir = scratch("hw-kill");
    let scene = generate(&dir);
    // Real-time pacing keeps the server inside the trajectory long enough to kill it there.
    let mut server = Server::start(&scene, &["--pace", "1"]);
    let log = dir.join("run.mcap");
    let solver = spawn_solve(&scene, &server, &log);
    server.wait_for("execute_trajectory", Duration::from_secs(600));
    server.child.kill().expect("kill serve-sim");
    let output = solver.wait_with_output().expect("solve ends");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("connection to the robot lost during `execute_trajectory`"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(logged_messages(&log) > 0);
    // Regression: protocol.md promised that the failed command is the iteration's outcome,
    // but `--json` printed nothing and the log had no `/planner/*` event.
    let r = record(&output);
    assert_eq!(r["success"], false);
    let ended = r["ended"].as_str().unwrap_or_default();
    assert!(ended.starts_with("robot link lost"), "{ended}");
    let last = r["iterations"]
        .as_array()
        .and_then(|i| i.last())
        .expect("an iteration");
    assert_eq!(last["outcome"], r["ended"], "{last}");
    let bytes = std::fs::read(&log).expect("the run log");
    let mut events = std::collections::BTreeMap::<String, usize>::new();
    for m in mcap::MessageStream::new(&bytes).expect("a finished log") {
        let m = m.expect("readable");
        if m.channel.topic.starts_with("/planner/") {
            *events.entry(m.channel.topic.clone()).or_default() += 1;
        }
    }
    assert_eq!(events.get("/planner/outcome"), Some(&1), "{events:?}");
    assert!(
        events.get("/planner/iteration").is_some_and(|&n| n >= 1),
        "{events:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_reply_slower_than_the_timeout_ends_the_run_with_a_complete_log() {
    let dir = scratch("hw-slow");
    let scene = generate(&dir);
    // Every trajectory takes 50 times its duration; the client waits its duration + 0.5 s.
    let server = Server::start(&scene, &["--pace", "50"]);
    let log = dir.join("run.mcap");
    let output = solve(
        &scene,
        &[
            "--connect",
            &server.address,
            "--set",
            "executor.hardware.command_timeout_s=0.5",
            "--record",
            log.to_str().expect("utf-8 path"),
        ],
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("`execute_trajectory` got no reply within"),
        "{stderr}"
    );
    assert!(logged_messages(&log) > 0);
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn serve_sim_refuses_a_public_address_without_a_token() {
    let output = Command::new(BIN)
        .args(["serve-sim", "--listen", "0.0.0.0:0"])
        .output()
        .expect("serve-sim runs");
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--token"));
}

#[test]
fn solve_without_a_server_fails_clearly() {
    // A port nobody listens on: bind one, then free it.
    let address = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("free port")
        .to_string();
    let output = Command::new(BIN)
        .args([
            "solve",
            "--connect",
            &address,
            "--set",
            "executor.hardware.connect_timeout_s=2",
        ])
        .output()
        .expect("solve runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("cannot connect to the robot"), "{stderr}");
}

/// Starts `solve --connect` against `server` with a run log at `log`.
fn spawn_solve(scene: &Path, server: &Server, log: &Path) -> Child {
    Command::new(BIN)
        .arg("solve")
        .arg(scene)
        .args([
            "--seed",
            SEED,
            "--json",
            "--connect",
            &server.address,
            "--record",
        ])
        .arg(log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("solve runs")
}

/// Regression: SIGINT or SIGTERM during `solve --record` left 232 bytes (an open chunk) from
/// which no reader recovered a message, and SIGKILL lost the whole run.
#[test]
fn an_interrupted_run_finishes_its_log_and_a_killed_one_keeps_all_but_the_last_second() {
    let dir = scratch("interrupted");
    let scene = generate(&dir);
    for (signal, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        // Paced: each motion takes its real duration, so the run is still going when the
        // signal arrives.
        let server = Server::start(&scene, &["--pace", "1"]);
        let log = dir.join(format!("run-{signal}.mcap"));
        let child = spawn_solve(&scene, &server, &log);
        server.wait_for("execute_trajectory", Duration::from_secs(120));
        // SAFETY: signalling a child process this test started.
        unsafe { libc::kill(child.id() as libc::pid_t, signal) };
        let out = child.wait_with_output().expect("solve ends");
        assert_eq!(
            out.status.code(),
            Some(code),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let r = record(&out);
        assert_eq!(r["interrupted"], true, "{r}");
        assert_eq!(r["ended"], "interrupted");
        let bytes = std::fs::read(&log).expect("the run log");
        let summary = mcap::Summary::read(&bytes)
            .expect("a finished MCAP")
            .expect("with its summary");
        assert!(summary.stats.is_some_and(|s| s.message_count > 0));
        let outcomes = mcap::MessageStream::new(&bytes)
            .expect("readable")
            .filter_map(Result::ok)
            .filter(|m| m.channel.topic == "/planner/outcome")
            .count();
        assert_eq!(outcomes, 1);
    }
    // SIGKILL: no chance to finish; the chunks written each second survive.
    let server = Server::start(&scene, &["--pace", "1"]);
    let log = dir.join("run-killed.mcap");
    let mut child = spawn_solve(&scene, &server, &log);
    // The recorder writes its chunk out before each motion is sent, so by the time the
    // server hears of the motion the log on disk holds everything before it.
    server.wait_for("execute_trajectory", Duration::from_secs(120));
    child.kill().expect("SIGKILL");
    let _ = child.wait();
    let bytes = std::fs::read(&log).expect("the run log");
    let recovered = mcap::MessageStream::new(&bytes)
        .expect("a readable start")
        .map_while(Result::ok)
        .count();
    assert!(
        recovered > 0,
        "no message survived the kill ({} bytes)",
        bytes.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
