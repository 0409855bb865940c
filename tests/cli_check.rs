//! `imagine-tamp check`: summaries on stdout, diagnostics on stderr, exit 0 / 2.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_imagine-tamp");

fn data(name: &str) -> String {
    format!("{}/tests/data/malformed/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn check(files: &[String]) -> Output {
    Command::new(BIN).arg("check").args(files).output().unwrap()
}

#[test]
fn a_good_domain_and_problem_pass_with_one_summary_line_each() {
    let dir = std::env::temp_dir().join(format!("imagine-tamp-cli-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let problem = dir.join("p.pddl");
    std::fs::write(
        &problem,
        "(define (problem p) (:domain base) (:objects a b - block s - place)\n  (:init (at a s) (clear a) (= (dist s table) 2))\n  (:goal (at a table)) (:metric minimize (total-cost)))\n",
    )
    .unwrap();
    // Problem first: pairing is by name, not by argument order.
    let out = check(&[problem.display().to_string(), data("x00-base-domain.pddl")]);
    std::fs::remove_dir_all(&dir).unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    assert!(
        lines[0].starts_with("ok    ")
            && lines[0].ends_with("(problem p for domain base: 3 objects, 3 initial facts)"),
        "{stdout}"
    );
    assert!(
        lines[1].ends_with("x00-base-domain.pddl (domain base: 1 action, 3 predicates)"),
        "{stdout}"
    );
}

#[test]
fn errors_go_to_stderr_with_positions_and_exit_2() {
    let out = check(&[
        data("x00-base-domain.pddl"),
        data("x04-object-type-mismatch.pddl"),
        data("d22-wrong-arity.pddl"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stdout = String::from_utf8(out.stdout).unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stdout.lines().next().unwrap().starts_with("ok    "),
        "{stdout}"
    );
    assert!(
        stdout.contains("error ") && stdout.contains("x04-object-type-mismatch.pddl (1 error)"),
        "{stdout}"
    );
    assert!(stderr.contains("x04-object-type-mismatch.pddl:4:16: error: type mismatch: `shelf` has type `place`, expected `block`"), "{stderr}");
    assert!(
        stderr.contains("d22-wrong-arity.pddl:8:18: error: wrong number of arguments for `on`"),
        "{stderr}"
    );
}

#[test]
fn unreadable_and_unknown_files_are_reported() {
    let out = check(&[
        "/nonexistent/dir/x.pddl".to_string(),
        data("d01-empty.pddl"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.contains("cannot read /nonexistent/dir/x.pddl"),
        "{stdout}"
    );
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains("d01-empty.pddl:1:1: error: empty file"),
        "{stderr}"
    );
}

/// Regression: `imagine-tamp … | head -1` panicked with "failed printing to stdout: Broken
/// pipe" (exit 101) once the reader had gone.
#[test]
fn a_closed_pipe_ends_the_program_quietly() {
    use std::process::Stdio;
    let mut child = Command::new(BIN)
        .args(["robot", "panda", "--fk", "0,-0.785,0,-2.356,0,1.571,0.785"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the program writes.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!said.contains("panicked"), "{said}");
    assert_ne!(out.status.code(), Some(101), "{said}");
}

/// Regression: `plan … --time-limit 1e20` and `bench motion --baseline-seconds 1e20` panicked
/// in `Duration::from_secs_f64` (exit 101); a duration too long to be meant is bad input.
#[test]
fn huge_durations_on_the_command_line_are_errors_not_panics() {
    let root = env!("CARGO_MANIFEST_DIR");
    let runs: [Vec<String>; 2] = [
        vec![
            "plan".into(),
            format!("{root}/domains/blocksworld/domain.pddl"),
            format!("{root}/problems/blocksworld/p01-swap.pddl"),
            "--time-limit".into(),
            "1e20".into(),
        ],
        vec![
            "bench".into(),
            "motion".into(),
            "--baseline-seconds".into(),
            "1e20".into(),
        ],
    ];
    for args in runs {
        let out = Command::new(BIN).args(&args).output().unwrap();
        let said = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {said}");
        assert!(!said.contains("panicked"), "{args:?}: {said}");
        assert!(said.contains("86400"), "{args:?}: {said}");
    }
}

/// Regression: `generate --seed 18446744073709551615` wrote a config that `solve` rejected
/// (`planner.seed` is a TOML integer): every seed flag takes 0 to 2⁶³ − 1.
#[test]
fn a_seed_past_the_toml_integer_range_is_refused_by_every_command() {
    for args in [
        vec![
            "generate",
            "shelf",
            "--seed",
            "18446744073709551615",
            "--out",
            "/nonexistent/x",
        ],
        vec!["solve", "--seed", "9223372036854775808"],
        vec!["bench", "tamp", "--seed=-1"],
    ] {
        let out = Command::new(BIN).args(&args).output().unwrap();
        let said = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {said}");
        assert!(said.contains("is not a seed"), "{args:?}: {said}");
    }
}

/// Regression: a FIFO as any input file hung for ever, and `/dev/zero` as a scene or run
/// config grew to gigabytes.
#[cfg(unix)]
#[test]
fn fifos_devices_and_huge_inputs_are_refused_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("imt-unbounded-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("config.toml");
    let c_path = std::ffi::CString::new(fifo.display().to_string()).unwrap();
    // SAFETY: creating a FIFO at a path this test owns.
    assert_eq!(unsafe { libc::mkfifo(c_path.as_ptr(), 0o600) }, 0);
    let huge = dir.join("huge.toml");
    std::fs::write(&huge, vec![b'#'; 17 << 20]).unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let zero_scene = dir.join("zero.toml");
    std::fs::write(
        &zero_scene,
        format!(
            "[task]\ndomain = \"{root}/domains/pick-and-place/domain.pddl\"\nstreams = \"{root}/streams/pick-and-place.pddl\"\nproblem = \"{root}/problems/pick-place/problem.pddl\"\nscene = \"/dev/zero\"\n"
        ),
    )
    .unwrap();
    for (args, expected) in [
        (
            vec!["solve".to_string(), fifo.display().to_string()],
            "not a regular file",
        ),
        (
            vec!["check".to_string(), fifo.display().to_string()],
            "not a regular file",
        ),
        (
            vec!["solve".to_string(), huge.display().to_string()],
            "limit of 16 MiB",
        ),
        (
            vec!["solve".to_string(), zero_scene.display().to_string()],
            "not a regular file",
        ),
    ] {
        let out = Command::new(BIN).args(&args).output().unwrap();
        let said = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.status.code(), Some(2), "{args:?}: {said}");
        assert!(said.contains(expected), "{args:?}: {said}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
