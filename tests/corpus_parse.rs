//! Every corpus file lowers: IPC pairs 01–49 bind cleanly, 50–54 (numeric, temporal,
//! preferences) are rejected with a positioned `unsupported requirement`, and PDDLStream
//! example domains lower unless they really use durative actions or numeric fluents.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use imagine_tamp::pddl::{Diagnostics, check_problem, lower_domain, lower_problem, read_source};

fn shared() -> Option<PathBuf> {
    let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared"));
    if path.is_dir() {
        Some(path)
    } else {
        println!("skipping: ../shared not found");
        None
    }
}

fn ipc_pairs(shared: &Path) -> Vec<(String, PathBuf)> {
    let mut dirs: Vec<(String, PathBuf)> = std::fs::read_dir(shared.join("corpora/ipc"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), e.path()))
        .collect();
    dirs.sort();
    dirs
}

/// Lowers a pair; returns the first error if any.
fn lower_pair(dir: &Path) -> Result<(), Diagnostics> {
    let domain_file = read_source(&dir.join("domain.pddl")).unwrap();
    let problem_file = read_source(&dir.join("problem.pddl")).unwrap();
    let (domain, _) = lower_domain(&domain_file)?;
    let (problem, _) = lower_problem(&problem_file)?;
    check_problem(&domain, &problem)?;
    Ok(())
}

#[test]
fn ipc_supported_pairs_lower_and_bind() {
    let Some(shared) = shared() else { return };
    let pairs = ipc_pairs(&shared);
    assert_eq!(pairs.len(), 54, "corpus changed");
    let mut failures = Vec::new();
    for (id, dir) in &pairs {
        let number: u32 = id[..2].parse().unwrap();
        if number >= 50 {
            continue;
        }
        if let Err(e) = lower_pair(dir) {
            failures.push(format!("{id}:\n{e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn ipc_unsupported_pairs_are_rejected_with_a_position() {
    let Some(shared) = shared() else { return };
    for (id, dir) in ipc_pairs(&shared) {
        let number: u32 = id[..2].parse().unwrap();
        if number < 50 {
            continue;
        }
        let err = lower_pair(&dir).expect_err(&id);
        let first = err.first_error().expect("an error");
        assert!(
            first.message.starts_with("unsupported requirement"),
            "{id}: {first}"
        );
        let (line, col) = first.line_col();
        assert!(line >= 1 && col >= 1);
        assert!(
            first
                .to_string()
                .contains(&format!(":{line}:{col}: error: ")),
            "{first}"
        );
    }
}

#[test]
fn pddlstream_domains_lower_unless_they_need_unsupported_features() {
    let Some(shared) = shared() else { return };
    let root = shared.join("corpora/pddlstream");
    let manifest = std::fs::read_to_string(root.join("MANIFEST.csv")).unwrap();
    let mut checked = 0;
    for line in manifest.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        let (path, kind, features) = (fields[0], fields[1], fields[3]);
        let name = Path::new(path).file_name().unwrap().to_string_lossy();
        if kind != "domain" || !name.starts_with("domain") {
            continue;
        }
        let unsupported =
            features.contains("durative-actions") || features.contains("numeric-fluents");
        let file = read_source(&root.join(path)).unwrap();
        match (lower_domain(&file), unsupported) {
            (Ok(_), false) => {}
            (Err(e), true) => {
                let first = e.first_error().unwrap();
                assert!(
                    first.message.starts_with("unsupported requirement"),
                    "{path}: {first}"
                );
            }
            (Ok(_), true) => panic!("{path}: uses unsupported features but was accepted"),
            (Err(e), false) => panic!("{path}:\n{e}"),
        }
        checked += 1;
    }
    assert!(checked >= 25, "only {checked} domains checked");
}

#[test]
fn pddlstream_problems_bind_to_their_domains() {
    let Some(shared) = shared() else { return };
    let root = shared.join("corpora/pddlstream/examples");
    for (domain, problem) in [
        ("blocksworld/domain.pddl", "blocksworld/problem.pddl"),
        ("ipc/rovers/domain.pddl", "ipc/rovers/problem.pddl"),
        ("ipc/satellites/domain.pddl", "ipc/satellites/problem.pddl"),
    ] {
        let d = read_source(&root.join(domain)).unwrap();
        let p = read_source(&root.join(problem)).unwrap();
        let (d, _) = lower_domain(&d).unwrap_or_else(|e| panic!("{domain}:\n{e}"));
        let (p, _) = lower_problem(&p).unwrap_or_else(|e| panic!("{problem}:\n{e}"));
        check_problem(&d, &p).unwrap_or_else(|e| panic!("{problem}:\n{e}"));
    }
}

#[test]
fn blocks_topk_problems_bind() {
    let Some(shared) = shared() else { return };
    let root = shared.join("corpora/blocks-topk");
    let domain = read_source(&root.join("domain.pddl")).unwrap();
    let (domain, warnings) = lower_domain(&domain).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(domain.actions.len(), 4);
    for n in [4, 5, 6, 8] {
        let p = read_source(&root.join(format!("probBLOCKS-{n}-0.pddl"))).unwrap();
        let (p, _) = lower_problem(&p).unwrap();
        assert_eq!(p.objects.len(), n);
        check_problem(&domain, &p).unwrap();
    }
}

#[test]
fn pddlstream_cashpoint_problem_relies_on_stream_facts() {
    // PDDLStream's cashpoint problem lists `(cash 0)` facts for a predicate its domain does
    // not declare (the streams certify `pcash`/`wcash`); as plain PDDL it is rightly rejected.
    let Some(shared) = shared() else { return };
    let root = shared.join("corpora/pddlstream/examples/cashpoint");
    let (d, _) = lower_domain(&read_source(&root.join("domain0.pddl")).unwrap()).unwrap();
    let (p, _) = lower_problem(&read_source(&root.join("problem0.pddl")).unwrap()).unwrap();
    let err = check_problem(&d, &p).unwrap_err();
    let messages: Vec<&str> = err.0.iter().map(|d| d.message.as_str()).collect();
    assert!(messages.contains(&"undeclared predicate `cash`"), "{err}");
}
