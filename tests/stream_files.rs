//! Stream files: PDDLStream's example corpus, malformed files with exact positions, cross-checks
//! against a domain, and optimistic instantiation of the tamp-pick-place example end to end.

// The helpers below are only called from tests; clippy's in-test allowance does not reach them.
#![allow(clippy::panic)]

use std::path::{Path, PathBuf};
use std::sync::Arc;

use imagine_tamp::pddl::ast::{Domain, Problem, StreamFile};
use imagine_tamp::pddl::{
    Diagnostic, Diagnostics, SourceFile, check_streams, declare_implicit_predicates, lower_domain,
    lower_problem, lower_stream,
};
use imagine_tamp::search::{SearchConfig, search};
use imagine_tamp::task::ground;
use imagine_tamp::task::optimistic::{OptimisticOptions, idle_streams, instantiate};

/// Reads a file, naming it by its path relative to `base` (so messages are stable).
fn source(base: &Path, relative: &str) -> Arc<SourceFile> {
    let text = std::fs::read_to_string(base.join(relative))
        .unwrap_or_else(|e| panic!("cannot read {relative}: {e}"));
    SourceFile::new(relative, text)
}

fn project(relative: &str) -> Arc<SourceFile> {
    source(Path::new(env!("CARGO_MANIFEST_DIR")), relative)
}

fn tamp_domain() -> Domain {
    let (domain, _) = lower_domain(&project("domains/tamp-pick-place/domain.pddl"))
        .unwrap_or_else(|e| panic!("example domain must lower:\n{e}"));
    domain
}

fn tamp_problem() -> Problem {
    let (problem, _) = lower_problem(&project("problems/tamp-pick-place/problem.pddl"))
        .unwrap_or_else(|e| panic!("example problem must lower:\n{e}"));
    problem
}

fn tamp_streams() -> StreamFile {
    let (streams, warnings) = lower_stream(&project("streams/tamp-pick-place.pddl"))
        .unwrap_or_else(|e| panic!("example stream file must lower:\n{e}"));
    assert!(warnings.is_empty(), "{warnings:?}");
    streams
}

fn first_error(diagnostics: &Diagnostics) -> &Diagnostic {
    diagnostics
        .first_error()
        .unwrap_or_else(|| panic!("expected an error in {diagnostics}"))
}

// ---------------------------------------------------------------------------------------------
// Malformed stream files: rejected by lowering alone, at an exact position.

/// (file under tests/data/streams, line, column, message, a note that must be present or "").
const MALFORMED: &[(&str, usize, usize, &str, &str)] = &[
    (
        "optimizer.pddl",
        7,
        3,
        "unsupported stream construct :optimizer (PDDLStream optimizers are not supported)",
        "",
    ),
    (
        "unknown_key.pddl",
        5,
        5,
        "unknown stream key `:output`",
        "expected `:inputs`, `:domain`, `:fluents`, `:outputs` or `:certified`",
    ),
    (
        "duplicate_key.pddl",
        5,
        5,
        "duplicate `:inputs`",
        "first given at tests/data/streams/duplicate_key.pddl:3:5",
    ),
    (
        "duplicate_stream.pddl",
        4,
        12,
        "duplicate stream `sample-grasp`",
        "first declared at tests/data/streams/duplicate_stream.pddl:2:12",
    ),
    (
        "output_is_input.pddl",
        5,
        15,
        "output `?p` of stream `sample-pose` is also an input",
        "the input is declared at tests/data/streams/output_is_input.pddl:3:17",
    ),
    (
        "domain_variable_not_input.pddl",
        4,
        41,
        "variable `?g` in the `:domain` of stream `inverse-kinematics` is not an input",
        "declared: ?b ?p",
    ),
    (
        "certified_variable_unbound.pddl",
        6,
        41,
        "variable `?q` in the `:certified` of stream `sample-grasp` is not an input or output",
        "declared: ?b ?g",
    ),
    (
        "input_not_in_domain.pddl",
        3,
        18,
        "`?q2` of stream `plan-motion` appears in no `:domain` fact",
        "",
    ),
    (
        "negated_domain.pddl",
        4,
        30,
        "`not` is not allowed in `:domain`",
        "",
    ),
    (
        "stray_atom.pddl",
        3,
        35,
        "expected a declaration, found `:`",
        "expected `(:stream ...)`, `(:function ...)`, `(:predicate ...)` or `(:rule ...)`",
    ),
    (
        // The `)` missing after `(block ?b` is only noticed at the end of the file, where the
        // `(define` is left open.
        "unclosed.pddl",
        1,
        1,
        "unbalanced parenthesis: this `(` is never closed",
        "1 list(s) still open at end of file",
    ),
    (
        "not_a_stream_file.pddl",
        1,
        9,
        "expected a stream file `(stream NAME)`, found a domain file",
        "",
    ),
    (
        "function_head_constant.pddl",
        2,
        35,
        "expected a parameter variable `?x`, found `q-home`",
        "",
    ),
];

#[test]
fn malformed_stream_files_are_rejected_at_the_culprit() {
    for &(name, line, col, message, note) in MALFORMED {
        let relative = format!("tests/data/streams/{name}");
        let file = project(&relative);
        let err = match lower_stream(&file) {
            Ok(_) => panic!("{name}: accepted, expected `{message}`"),
            Err(e) => e,
        };
        let d = first_error(&err);
        assert_eq!(d.message, message, "{name}:\n{d}");
        assert_eq!(d.line_col(), (line, col), "{name}:\n{d}");
        if !note.is_empty() {
            assert!(
                d.notes.iter().any(|n| n == note),
                "{name}: note `{note}` missing:\n{d}"
            );
        }
        // The rendering names the file and points a caret at the culprit.
        let text = d.to_string();
        assert!(
            text.starts_with(&format!("{relative}:{line}:{col}: error: ")),
            "{text}"
        );
        assert!(text.contains('^'), "{text}");
    }
}

// ---------------------------------------------------------------------------------------------
// Cross-checks against the tamp-pick-place domain.

/// (stream file under tests/data/streams, file of the error, line, column, message, note).
const MISFIT: &[(&str, &str, usize, usize, &str, &str)] = &[
    (
        "undeclared_predicate.pddl",
        "tests/data/streams/undeclared_predicate.pddl",
        6,
        17,
        "undeclared predicate `grasp-of`",
        "predicates must be declared in the domain's `(:predicates ...)`",
    ),
    (
        "wrong_arity.pddl",
        "tests/data/streams/wrong_arity.pddl",
        6,
        21,
        "wrong number of arguments for `pose`: expected 2 arguments, found 1",
        "`pose` is declared at domains/tamp-pick-place/domain.pddl:14:5",
    ),
    (
        "undeclared_fluent.pddl",
        "tests/data/streams/undeclared_fluent.pddl",
        5,
        23,
        "undeclared predicate `at-grasp` in `:fluents` of stream `plan-motion`",
        "",
    ),
    (
        "missing_cost_function.pddl",
        "domains/tamp-pick-place/domain.pddl",
        41,
        41,
        "cost function `travel-distance` of action `move` is neither declared in the domain nor computed by a stream",
        "",
    ),
    (
        "cost_function_arity.pddl",
        "domains/tamp-pick-place/domain.pddl",
        41,
        41,
        "cost function `travel-distance` takes 1 argument but action `move` gives it 2",
        "`travel-distance` is computed by the stream `(:function ...)` at tests/data/streams/cost_function_arity.pddl:2:14 with 1 parameter",
    ),
    (
        "undeclared_test_predicate.pddl",
        "tests/data/streams/undeclared_test_predicate.pddl",
        2,
        16,
        "test predicate `grasp-collides` is not declared in the domain",
        "",
    ),
];

#[test]
fn stream_files_that_do_not_fit_the_domain_are_rejected_at_the_culprit() {
    let domain = tamp_domain();
    for &(name, file, line, col, message, note) in MISFIT {
        let relative = format!("tests/data/streams/{name}");
        let (streams, _) = lower_stream(&project(&relative))
            .unwrap_or_else(|e| panic!("{name} is well formed on its own:\n{e}"));
        let err = match check_streams(&domain, &streams) {
            Ok(_) => panic!("{name}: accepted, expected `{message}`"),
            Err(e) => e,
        };
        let d = first_error(&err);
        assert_eq!(d.message, message, "{name}:\n{d}");
        assert_eq!(d.location.file.name(), file, "{name}:\n{d}");
        assert_eq!(d.line_col(), (line, col), "{name}:\n{d}");
        if !note.is_empty() {
            assert!(
                d.notes.iter().any(|n| n == note),
                "{name}: note `{note}` missing:\n{d}"
            );
        }
    }
}

#[test]
fn example_stream_file_fits_its_domain() {
    let domain = tamp_domain();
    let streams = tamp_streams();
    let warnings = check_streams(&domain, &streams).unwrap_or_else(|e| panic!("{e}"));
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(streams.streams.len(), 5);
    assert_eq!(streams.rules.len(), 1);
    assert_eq!(streams.predicates.len(), 1);
    assert_eq!(streams.functions.len(), 1);
    // The domain leaves travel-distance to the stream file.
    assert!(
        domain
            .undeclared_functions
            .iter()
            .any(|f| f.name.text == "travel-distance")
    );
}

// ---------------------------------------------------------------------------------------------
// PDDLStream's examples.

fn corpus() -> Option<PathBuf> {
    let shared = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared"));
    if !shared.exists() {
        println!("skipping: ../shared not found");
        return None;
    }
    Some(shared.join("corpora/pddlstream/examples"))
}

/// Every stream file of the corpus and the domain it belongs to. Folders with one domain pair
/// with it. `cashpoint` names its domain `domain0.pddl`; `pybullet/tamp` has two domains for
/// the same streams (`domain.pddl` with derived predicates and `domain_cond_eff.pddl` with
/// conditional effects) and both are checked. `continuous_tamp/stream.pddl` belongs to
/// `continuous_tamp/domain.pddl` (the sibling `strips_domain.pddl` is a compiled variant
/// without the stream predicates' derived rules and is not paired).
const CORPUS_STREAMS: &[(&str, &[&str])] = &[
    (
        "advanced/exogenous/stream.pddl",
        &["advanced/exogenous/domain.pddl"],
    ),
    (
        "advanced/fluent/stream.pddl",
        &["advanced/fluent/domain.pddl"],
    ),
    (
        "continuous_tamp/stream.pddl",
        &["continuous_tamp/domain.pddl"],
    ),
    (
        "continuous_tamp/ffrob/stream.pddl",
        &["continuous_tamp/ffrob/domain.pddl"],
    ),
    (
        "continuous_tamp/idtmp/stream.pddl",
        &["continuous_tamp/idtmp/domain.pddl"],
    ),
    (
        "continuous_tamp/rmmp/stream.pddl",
        &["continuous_tamp/rmmp/domain.pddl"],
    ),
    ("discrete_tamp/stream.pddl", &["discrete_tamp/domain.pddl"]),
    ("kitchen/stream.pddl", &["kitchen/domain.pddl"]),
    ("motion/stream.pddl", &["motion/domain.pddl"]),
    ("pybullet/namo/stream.pddl", &["pybullet/namo/domain.pddl"]),
    ("retired/drake/stream.pddl", &["retired/drake/domain.pddl"]),
];

/// Corpus stream files that must be rejected, with the position and message.
/// `pr2_frame` has a stray `: TODO: domain conditions` after a declaration (outside a
/// comment), which PDDLStream's own parser rejects too.
const CORPUS_REJECTED: &[(&str, usize, usize, &str)] = &[
    (
        "cashpoint/optimizer.pddl",
        7,
        3,
        "unsupported stream construct :optimizer (PDDLStream optimizers are not supported)",
    ),
    (
        "continuous_tamp/optimizer/optimizer.pddl",
        26,
        3,
        "unsupported stream construct :optimizer (PDDLStream optimizers are not supported)",
    ),
    (
        "continuous_tamp/optimizer/optimizer_hard.pddl",
        23,
        3,
        "unsupported stream construct :optimizer (PDDLStream optimizers are not supported)",
    ),
    (
        "pybullet/retired/pr2_frame/stream.pddl",
        27,
        31,
        "`?t` of test predicate `btrajcollision` appears in no `:domain` fact",
    ),
];

#[test]
fn corpus_stream_files_lower_and_fit_their_domains() {
    let Some(base) = corpus() else { return };
    for &(stream_path, domains) in CORPUS_STREAMS {
        let streams = match lower_stream(&source(&base, stream_path)) {
            Ok((s, _)) => s,
            Err(e) => panic!("{stream_path} must lower:\n{e}"),
        };
        assert!(
            !streams.streams.is_empty() || !streams.predicates.is_empty(),
            "{stream_path}"
        );
        for &domain_path in domains {
            let domain = match lower_domain(&source(&base, domain_path)) {
                Ok((d, _)) => d,
                Err(e) => panic!("{domain_path} must lower:\n{e}"),
            };
            if let Err(e) = check_streams(&domain, &streams) {
                panic!("{stream_path} must fit {domain_path}:\n{e}");
            }
        }
    }
}

/// Corpus stream files that use facts their domain never declares (e.g. `advanced/defer`'s
/// `(Region ?r)`, supplied by PDDLStream's Python problem code), with the first such use.
/// PDDLStream accepts them; so does [`declare_implicit_predicates`], with a warning there.
const CORPUS_IMPLICIT: &[(&str, &str, usize, usize, &str)] = &[
    (
        "advanced/defer/stream.pddl",
        "advanced/defer/domain.pddl",
        4,
        29,
        "region",
    ),
    (
        "cashpoint/stream.pddl",
        "cashpoint/domain0.pddl",
        5,
        34,
        "cash",
    ),
    (
        "continuous_tamp/unfactored/stream.pddl",
        "continuous_tamp/unfactored/domain.pddl",
        4,
        14,
        "placeable",
    ),
    (
        "discrete_belief/stream.pddl",
        "discrete_belief/domain.pddl",
        4,
        11,
        "dist",
    ),
    (
        "discrete_tamp/push/stream.pddl",
        "discrete_tamp/push/domain.pddl",
        14,
        30,
        "goalpose",
    ),
    (
        "pybullet/kuka/stream.pddl",
        "pybullet/kuka/domain.pddl",
        10,
        14,
        "graspable",
    ),
    (
        "pybullet/pr2/stream.pddl",
        "pybullet/pr2/domain.pddl",
        10,
        14,
        "graspable",
    ),
    (
        "pybullet/pr2_belief/stream.pddl",
        "pybullet/pr2_belief/domain.pddl",
        7,
        35,
        "observable",
    ),
    (
        "pybullet/pr2_rovers/stream.pddl",
        "pybullet/pr2_rovers/domain.pddl",
        6,
        17,
        "reachable",
    ),
    (
        "pybullet/retired/pr2_rel/stream.pddl",
        "pybullet/retired/pr2_rel/domain.pddl",
        3,
        11,
        "bconf",
    ),
    (
        "pybullet/turtlebot_rovers/stream.pddl",
        "pybullet/turtlebot_rovers/domain.pddl",
        27,
        49,
        "imagerange",
    ),
    (
        "pybullet/tamp/stream.pddl",
        "pybullet/tamp/domain.pddl",
        10,
        14,
        "graspable",
    ),
];

#[test]
fn corpus_stream_files_with_undeclared_facts_fit_once_those_are_declared_implicitly() {
    let Some(base) = corpus() else { return };
    for &(stream_path, domain_path, line, col, predicate) in CORPUS_IMPLICIT {
        let (streams, _) = lower_stream(&source(&base, stream_path)).expect("lowers");
        let (mut domain, _) = lower_domain(&source(&base, domain_path)).expect("domain lowers");
        let err = match check_streams(&domain, &streams) {
            Ok(_) => panic!("{stream_path}: fits without implicit declarations"),
            Err(e) => e,
        };
        assert_eq!(
            first_error(&err).message,
            format!("undeclared predicate `{predicate}`"),
            "{stream_path}"
        );
        let warnings = declare_implicit_predicates(&mut domain, &[&streams], None)
            .unwrap_or_else(|e| panic!("{stream_path}:\n{e}"));
        let first = &warnings[0];
        assert_eq!(first.line_col(), (line, col), "{stream_path}:\n{first}");
        assert!(
            first
                .message
                .starts_with(&format!("predicate `{predicate}` is not declared")),
            "{stream_path}:\n{first}"
        );
        if let Err(e) = check_streams(&domain, &streams) {
            panic!("{stream_path} must fit {domain_path} after implicit declarations:\n{e}");
        }
    }
}

#[test]
fn corpus_stream_files_with_unsupported_constructs_are_rejected_precisely() {
    let Some(base) = corpus() else { return };
    for &(path, line, col, message) in CORPUS_REJECTED {
        let err = match lower_stream(&source(&base, path)) {
            Ok(_) => panic!("{path}: accepted, expected `{message}`"),
            Err(e) => e,
        };
        let d = first_error(&err);
        assert_eq!(d.message, message, "{path}:\n{d}");
        assert_eq!(d.line_col(), (line, col), "{path}:\n{d}");
    }
}

/// The turtlebots stream file is well formed, but its domain is temporal (durative actions),
/// which domain lowering rejects; the stream file is checked alone.
#[test]
fn temporal_corpus_domain_leaves_its_stream_file_checked_alone() {
    let Some(base) = corpus() else { return };
    let (streams, _) = lower_stream(&source(&base, "pybullet/turtlebots/stream.pddl"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(streams.predicates.len(), 3);
    assert!(lower_domain(&source(&base, "pybullet/turtlebots/domain.pddl")).is_err());
}

/// Every stream file in the corpus is covered by one of the lists above.
#[test]
fn corpus_stream_lists_cover_every_file() {
    let Some(base) = corpus() else { return };
    let manifest = std::fs::read_to_string(base.join("../MANIFEST.csv")).expect("manifest");
    let mut listed: Vec<&str> = CORPUS_STREAMS.iter().map(|(p, _)| *p).collect();
    listed.extend(CORPUS_REJECTED.iter().map(|(p, ..)| *p));
    listed.extend(CORPUS_IMPLICIT.iter().map(|(p, ..)| *p));
    listed.push("pybullet/turtlebots/stream.pddl");
    let mut in_manifest = 0;
    for line in manifest.lines() {
        let mut fields = line.split(',');
        let (Some(path), Some(kind)) = (fields.next(), fields.next()) else {
            continue;
        };
        if !kind.starts_with("stream") {
            continue;
        }
        in_manifest += 1;
        let path = path.trim_start_matches("examples/");
        assert!(listed.contains(&path), "{path} is not covered");
    }
    assert_eq!(in_manifest, listed.len());
}

// ---------------------------------------------------------------------------------------------
// Optimistic instantiation of the example, grounded.

#[test]
fn optimistic_example_grounds_actions_over_placeholders() {
    let domain = tamp_domain();
    let problem = tamp_problem();
    let streams = tamp_streams();
    let opt = instantiate(&domain, &problem, &streams, &OptimisticOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(!opt.truncated);
    assert!(idle_streams(&opt).is_empty(), "{:?}", idle_streams(&opt));

    let names: Vec<&str> = opt.placeholders.iter().map(|p| p.name.as_str()).collect();
    // Round 1: the two region poses, the grasp, the home-to-home motion.
    assert_eq!(names[..4], ["#p0", "#p1", "#g0", "#t0"]);
    let q0 = opt.placeholder("#q0").expect("#q0");
    assert_eq!(q0.stream, "inverse-kinematics");
    assert_eq!(q0.inputs, ["a", "p-init", "#g0"]);
    assert_eq!(q0.level, 2);
    let q2 = opt.placeholder("#q2").expect("#q2");
    assert_eq!(q2.inputs, ["a", "#p1", "#g0"]);
    let p1 = opt.placeholder("#p1").expect("#p1");
    assert_eq!(
        (p1.stream.as_str(), p1.inputs.as_slice()),
        (
            "sample-pose",
            &["a".to_string(), "goal-zone".to_string()][..]
        )
    );

    let task = ground(&domain, &opt.problem).unwrap_or_else(|e| panic!("{e}"));
    let actions: Vec<String> = task.actions.iter().map(|a| a.pddl()).collect();
    for expected in [
        "(pick a p-init #g0 #q0)",
        "(place a #p1 #g0 #q2)",
        "(move q-home #t1 #q0)",
        "(move #q0 #t7 #q2)",
    ] {
        assert!(
            actions.iter().any(|a| a == expected),
            "{expected} missing from {actions:?}"
        );
    }
    // Moves cost the optimistic default, manipulation its declared 1.
    let mv = task
        .actions
        .iter()
        .find(|a| a.pddl() == "(move q-home #t1 #q0)")
        .expect("move");
    assert_eq!(mv.cost, 1.0);
}

#[test]
fn optimistic_level_bound_truncates_and_is_recorded() {
    let domain = tamp_domain();
    let problem = tamp_problem();
    let streams = tamp_streams();
    let opts = OptimisticOptions {
        max_level: 1,
        ..OptimisticOptions::default()
    };
    let opt = instantiate(&domain, &problem, &streams, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert!(opt.truncated);
    // Motions from a level-2 configuration are no longer sampled.
    assert!(opt.placeholders.iter().all(|p| p.level <= 2));
    assert!(
        opt.placeholders
            .iter()
            .filter(|p| p.stream == "plan-motion")
            .all(|p| p.inputs.iter().all(|i| !i.starts_with("#q")))
    );
    let capped = OptimisticOptions {
        max_instances: 3,
        ..OptimisticOptions::default()
    };
    let opt = instantiate(&domain, &problem, &streams, &capped).unwrap_or_else(|e| panic!("{e}"));
    assert!(opt.truncated);
    assert_eq!(opt.instances, 3);
}

#[test]
fn optimistic_example_top_skeleton_binds_placeholders() {
    let domain = tamp_domain();
    let problem = tamp_problem();
    let streams = tamp_streams();
    let opt = instantiate(&domain, &problem, &streams, &OptimisticOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let task = ground(&domain, &opt.problem).unwrap_or_else(|e| panic!("{e}"));
    let result = search(&task, &SearchConfig::top_k(3)).unwrap_or_else(|e| panic!("{e}"));
    let best = result.plans.first().expect("a skeleton");
    assert_eq!(
        best.pddl(&task),
        [
            "(move q-home #t1 #q0)",
            "(pick a p-init #g0 #q0)",
            "(move #q0 #t7 #q2)",
            "(place a #p1 #g0 #q2)",
        ]
    );
    // Two optimistic moves at the default cost 1 plus pick and place.
    assert_eq!(best.cost, 4.0);
    // The placeholders of the skeleton are recorded with the stream instance to refine.
    let t7 = opt.placeholder("#t7").expect("#t7");
    assert_eq!(
        (t7.stream.as_str(), t7.inputs.as_slice()),
        ("plan-motion", &["#q0".to_string(), "#q2".to_string()][..])
    );
    // It is the unique cheapest skeleton.
    assert!(
        result.plans.iter().skip(1).all(|p| p.cost > best.cost),
        "{:?}",
        result.plans
    );
}

#[test]
fn negatively_used_test_predicate_is_optimistically_false() {
    let domain = tamp_domain();
    let problem = tamp_problem();
    let streams = tamp_streams();
    let opt = instantiate(&domain, &problem, &streams, &OptimisticOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let init = &opt.problem.init;
    assert!(init.iter().all(|a| a.predicate.text != "traj-collides"));
    // The positive test stream is assumed to succeed on every configuration.
    let reachable = init
        .iter()
        .filter(|a| a.predicate.text == "reachable")
        .count();
    let confs = init.iter().filter(|a| a.predicate.text == "conf").count();
    assert_eq!(reachable, confs);
    assert_eq!(confs, 4, "q-home and three IK solutions");
    // Every pair of configurations gets an optimistic travel distance.
    let distances: Vec<_> = opt
        .problem
        .init_values
        .iter()
        .filter(|v| v.function.name.text == "travel-distance")
        .collect();
    assert_eq!(distances.len(), 16);
    assert!(distances.iter().all(|v| v.value == 1.0));
}

/// `continuous_tamp/stream.pddl` computes `Duration`, which no action of its domain uses
/// (the domain's use is commented out): accepted with a warning at the function.
#[test]
fn corpus_unused_stream_cost_function_is_a_warning() {
    let Some(base) = corpus() else { return };
    let (streams, _) = lower_stream(&source(&base, "continuous_tamp/stream.pddl"))
        .unwrap_or_else(|e| panic!("{e}"));
    let (domain, _) = lower_domain(&source(&base, "continuous_tamp/domain.pddl"))
        .unwrap_or_else(|e| panic!("{e}"));
    let warnings = check_streams(&domain, &streams).unwrap_or_else(|e| panic!("{e}"));
    let messages: Vec<String> = warnings
        .iter()
        .map(|w| format!("{}: {}", w.position(), w.message))
        .collect();
    assert_eq!(
        messages,
        [
            "continuous_tamp/stream.pddl:42:15: cost function `duration` is not used by any action of the domain"
        ]
    );
}
