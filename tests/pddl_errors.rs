//! Malformed PDDL: each file under `tests/data/malformed/` must be rejected with its first
//! error at an exact `line:col` and with an exact message; the rendering names the file and
//! points a caret at the culprit. Also: binary input, pathological nesting, very long lines,
//! and the warnings that keep real-world files working.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::sync::Arc;

use imagine_tamp::pddl::sexpr::source_from_bytes;
use imagine_tamp::pddl::{
    Diagnostic, Diagnostics, Severity, SourceFile, check_problem, detect_kind, lower_domain,
    lower_problem, read_source,
};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/malformed")).join(name)
}

fn source(name: &str) -> Arc<SourceFile> {
    read_source(&data(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    /// `file` is a domain file rejected by `lower_domain`.
    Domain,
    /// `file` is a problem file rejected by `lower_problem`.
    Problem,
    /// `file` is a problem that lowers but fails `check_problem` against domain `other`.
    Pair,
    /// Like `Pair`, but the error is in the domain file `other`.
    PairDomainError,
}

struct Case {
    kind: Kind,
    file: &'static str,
    other: Option<&'static str>,
    line: usize,
    col: usize,
    message: &'static str,
}

const CASES: &[Case] = &[
    Case {
        kind: Kind::Domain,
        file: "d01-empty.pddl",
        other: None,
        line: 1,
        col: 1,
        message: "empty file: expected `(define (domain NAME) ...)`",
    },
    Case {
        kind: Kind::Domain,
        file: "d02-comment-only.pddl",
        other: None,
        line: 1,
        col: 1,
        message: "empty file: expected `(define (domain NAME) ...)`",
    },
    Case {
        kind: Kind::Domain,
        file: "d03-unclosed-paren.pddl",
        other: None,
        line: 9,
        col: 3,
        message: "unbalanced parenthesis: this `(` is never closed",
    },
    Case {
        kind: Kind::Domain,
        file: "d04-stray-close-paren.pddl",
        other: None,
        line: 10,
        col: 1,
        message: "unbalanced parenthesis: this `)` closes nothing",
    },
    Case {
        kind: Kind::Domain,
        file: "d05-missing-define.pddl",
        other: None,
        line: 1,
        col: 1,
        message: "missing `(define`: expected `(define (domain NAME) ...)`, found `(domain ...)`",
    },
    Case {
        kind: Kind::Domain,
        file: "d06-missing-name.pddl",
        other: None,
        line: 1,
        col: 9,
        message: "missing domain name: expected `(domain NAME)`",
    },
    Case {
        kind: Kind::Domain,
        file: "d07-problem-given-as-domain.pddl",
        other: None,
        line: 1,
        col: 9,
        message: "expected a domain file `(domain NAME)`, found a problem file",
    },
    Case {
        kind: Kind::Domain,
        file: "d08-trailing-content.pddl",
        other: None,
        line: 10,
        col: 1,
        message: "unexpected content after the `(define ...)`: `(:action ...)`",
    },
    Case {
        kind: Kind::Domain,
        file: "d09-unknown-section.pddl",
        other: None,
        line: 3,
        col: 4,
        message: "unknown domain section `:predicate`",
    },
    Case {
        kind: Kind::Domain,
        file: "d10-unknown-requirement.pddl",
        other: None,
        line: 2,
        col: 26,
        message: "unknown requirement :negated-preconditions",
    },
    Case {
        kind: Kind::Domain,
        file: "d11-durative-requirement.pddl",
        other: None,
        line: 2,
        col: 26,
        message: "unsupported requirement :durative-actions",
    },
    Case {
        kind: Kind::Domain,
        file: "d12-durative-action.pddl",
        other: None,
        line: 4,
        col: 4,
        message: "unsupported requirement :durative-actions",
    },
    Case {
        kind: Kind::Domain,
        file: "d13-numeric-precondition.pddl",
        other: None,
        line: 8,
        col: 36,
        message: "unsupported requirement :numeric-fluents",
    },
    Case {
        kind: Kind::Domain,
        file: "d14-decrease-effect.pddl",
        other: None,
        line: 8,
        col: 36,
        message: "unsupported requirement :numeric-fluents",
    },
    Case {
        kind: Kind::Domain,
        file: "d15-assign-effect.pddl",
        other: None,
        line: 4,
        col: 45,
        message: "unsupported requirement :numeric-fluents",
    },
    Case {
        kind: Kind::Domain,
        file: "d16-increase-other-function.pddl",
        other: None,
        line: 5,
        col: 61,
        message: "unsupported requirement :numeric-fluents",
    },
    Case {
        kind: Kind::Domain,
        file: "d17-fluents-declared-and-used.pddl",
        other: None,
        line: 2,
        col: 26,
        message: "unsupported requirement :fluents",
    },
    Case {
        kind: Kind::Domain,
        file: "d18-preference.pddl",
        other: None,
        line: 7,
        col: 36,
        message: "unsupported requirement :preferences",
    },
    Case {
        kind: Kind::Domain,
        file: "d19-constraints-section.pddl",
        other: None,
        line: 9,
        col: 4,
        message: "unsupported requirement :constraints",
    },
    Case {
        kind: Kind::Domain,
        file: "d20-object-fluent-function.pddl",
        other: None,
        line: 5,
        col: 39,
        message: "unsupported requirement :object-fluents",
    },
    Case {
        kind: Kind::Domain,
        file: "d21-undeclared-predicate.pddl",
        other: None,
        line: 7,
        col: 36,
        message: "undeclared predicate `handempty`",
    },
    Case {
        kind: Kind::Domain,
        file: "d22-wrong-arity.pddl",
        other: None,
        line: 8,
        col: 18,
        message: "wrong number of arguments for `on`: expected 2 arguments, found 1",
    },
    Case {
        kind: Kind::Domain,
        file: "d23-undeclared-type.pddl",
        other: None,
        line: 6,
        col: 23,
        message: "undeclared type `blok`",
    },
    Case {
        kind: Kind::Domain,
        file: "d24-duplicate-action.pddl",
        other: None,
        line: 9,
        col: 12,
        message: "duplicate action `pick`",
    },
    Case {
        kind: Kind::Domain,
        file: "d25-duplicate-predicate.pddl",
        other: None,
        line: 4,
        col: 17,
        message: "duplicate predicate `clear`",
    },
    Case {
        kind: Kind::Domain,
        file: "d26-duplicate-type.pddl",
        other: None,
        line: 3,
        col: 44,
        message: "duplicate type `truck`",
    },
    Case {
        kind: Kind::Domain,
        file: "d27-duplicate-parameter.pddl",
        other: None,
        line: 6,
        col: 40,
        message: "duplicate parameter `?x`",
    },
    Case {
        kind: Kind::Domain,
        file: "d28-duplicate-constant.pddl",
        other: None,
        line: 4,
        col: 33,
        message: "duplicate constant `home`",
    },
    Case {
        kind: Kind::Domain,
        file: "d29-unbound-variable.pddl",
        other: None,
        line: 7,
        col: 44,
        message: "variable `?y` is not bound by a parameter or quantifier",
    },
    Case {
        kind: Kind::Domain,
        file: "d30-constant-type-mismatch.pddl",
        other: None,
        line: 9,
        col: 20,
        message: "type mismatch: `table` has type `place`, expected `block`",
    },
    Case {
        kind: Kind::Domain,
        file: "d31-variable-type-mismatch.pddl",
        other: None,
        line: 8,
        col: 20,
        message: "type mismatch: `?p` has type `place`, expected `block`",
    },
    Case {
        kind: Kind::Domain,
        file: "d32-negative-cost.pddl",
        other: None,
        line: 5,
        col: 62,
        message: "action cost must be a non-negative number, found `-3`",
    },
    Case {
        kind: Kind::Domain,
        file: "d33-cost-not-a-number.pddl",
        other: None,
        line: 5,
        col: 62,
        message: "expected a number or a function `(F ...)` as the cost, found `three`",
    },
    Case {
        kind: Kind::Domain,
        file: "d34-unknown-action-part.pddl",
        other: None,
        line: 7,
        col: 5,
        message: "unknown action part `:preconditions`",
    },
    Case {
        kind: Kind::Domain,
        file: "d35-duplicate-action-part.pddl",
        other: None,
        line: 8,
        col: 5,
        message: "duplicate `:effect`",
    },
    Case {
        kind: Kind::Domain,
        file: "d36-missing-part-value.pddl",
        other: None,
        line: 8,
        col: 12,
        message: "expected a value after `:effect`, found end of list",
    },
    Case {
        kind: Kind::Domain,
        file: "d37-not-with-two-operands.pddl",
        other: None,
        line: 7,
        col: 19,
        message: "`not` expects 1 operand, found 2; unexpected `(on ...)`",
    },
    Case {
        kind: Kind::Domain,
        file: "d38-parameter-not-a-variable.pddl",
        other: None,
        line: 6,
        col: 18,
        message: "expected a variable `?name`, found `x`",
    },
    Case {
        kind: Kind::Domain,
        file: "d39-type-cycle.pddl",
        other: None,
        line: 3,
        col: 11,
        message: "type `a` is its own ancestor (cycle in `(:types ...)`)",
    },
    Case {
        kind: Kind::Domain,
        file: "d40-derived-wrong-arity.pddl",
        other: None,
        line: 4,
        col: 14,
        message: "wrong number of arguments for `above`: expected 2 arguments, found 1",
    },
    Case {
        kind: Kind::Domain,
        file: "d41-derived-in-effect.pddl",
        other: None,
        line: 5,
        col: 46,
        message: "derived predicate `above` cannot be changed by an effect",
    },
    Case {
        kind: Kind::Domain,
        file: "d42-dangling-type-dash.pddl",
        other: None,
        line: 6,
        col: 21,
        message: "expected a type after `-`, found end of list",
    },
    Case {
        kind: Kind::Domain,
        file: "d43-empty-either.pddl",
        other: None,
        line: 6,
        col: 30,
        message: "expected at least one type inside `either`, found end of list",
    },
    Case {
        kind: Kind::Domain,
        file: "d44-uppercase-arity.pddl",
        other: None,
        line: 7,
        col: 18,
        message: "wrong number of arguments for `on`: expected 2 arguments, found 1",
    },
    Case {
        kind: Kind::Domain,
        file: "d45-duplicate-section.pddl",
        other: None,
        line: 3,
        col: 4,
        message: "duplicate section `:predicates`",
    },
    Case {
        kind: Kind::Domain,
        file: "d46-process.pddl",
        other: None,
        line: 3,
        col: 4,
        message: "unsupported requirement :time",
    },
    Case {
        kind: Kind::Domain,
        file: "d47-at-start-condition.pddl",
        other: None,
        line: 7,
        col: 20,
        message: "unsupported requirement :durative-actions",
    },
    Case {
        kind: Kind::Domain,
        file: "d48-forall-undeclared-type.pddl",
        other: None,
        line: 7,
        col: 33,
        message: "undeclared type `cube`",
    },
    Case {
        kind: Kind::Domain,
        file: "d49-not-a-section.pddl",
        other: None,
        line: 3,
        col: 3,
        message: "expected a domain section `(:KEYWORD ...)`, found `clear`",
    },
    Case {
        kind: Kind::Domain,
        file: "d50-action-without-name.pddl",
        other: None,
        line: 3,
        col: 12,
        message: "expected an action name, found `:parameters`",
    },
    Case {
        kind: Kind::Domain,
        file: "d51-condition-is-atom.pddl",
        other: None,
        line: 7,
        col: 19,
        message: "expected a condition `(PREDICATE ...)`, `(and ...)`, `(not ...)`, ..., found `clear`",
    },
    Case {
        kind: Kind::Domain,
        file: "d52-object-fluent-equality.pddl",
        other: None,
        line: 4,
        col: 50,
        message: "unsupported requirement :object-fluents",
    },
    Case {
        kind: Kind::Problem,
        file: "p01-empty.pddl",
        other: None,
        line: 1,
        col: 1,
        message: "empty file: expected `(define (problem NAME) ...)`",
    },
    Case {
        kind: Kind::Problem,
        file: "p02-missing-domain.pddl",
        other: None,
        line: 1,
        col: 1,
        message: "missing `(:domain NAME)`: the problem does not name its domain",
    },
    Case {
        kind: Kind::Problem,
        file: "p03-missing-goal.pddl",
        other: None,
        line: 1,
        col: 1,
        message: "missing `(:goal CONDITION)`",
    },
    Case {
        kind: Kind::Problem,
        file: "p04-unknown-section.pddl",
        other: None,
        line: 3,
        col: 4,
        message: "unknown problem section `:object`",
    },
    Case {
        kind: Kind::Problem,
        file: "p05-duplicate-object.pddl",
        other: None,
        line: 4,
        col: 14,
        message: "duplicate object `b`",
    },
    Case {
        kind: Kind::Problem,
        file: "p06-variable-in-init.pddl",
        other: None,
        line: 4,
        col: 26,
        message: "variable `?x` in `:init`: initial facts must be ground",
    },
    Case {
        kind: Kind::Problem,
        file: "p07-init-value-not-a-number.pddl",
        other: None,
        line: 4,
        col: 24,
        message: "expected a number, found `1.5.2`",
    },
    Case {
        kind: Kind::Problem,
        file: "p08-negative-init-value.pddl",
        other: None,
        line: 4,
        col: 24,
        message: "initial value must be a non-negative number, found `-4`",
    },
    Case {
        kind: Kind::Problem,
        file: "p09-metric-maximize.pddl",
        other: None,
        line: 6,
        col: 12,
        message: "unsupported requirement :numeric-fluents",
    },
    Case {
        kind: Kind::Problem,
        file: "p10-metric-total-time.pddl",
        other: None,
        line: 6,
        col: 21,
        message: "unsupported requirement :numeric-fluents",
    },
    Case {
        kind: Kind::Problem,
        file: "p11-timed-initial-literal.pddl",
        other: None,
        line: 4,
        col: 20,
        message: "unsupported requirement :timed-initial-literals",
    },
    Case {
        kind: Kind::Problem,
        file: "p12-two-goals.pddl",
        other: None,
        line: 5,
        col: 19,
        message: "expected a single goal condition (combine several with `and`), found `(clear ...)`",
    },
    Case {
        kind: Kind::Problem,
        file: "p13-trailing-content.pddl",
        other: None,
        line: 7,
        col: 1,
        message: "unexpected content after the `(define ...)`: `(:goal ...)`",
    },
    Case {
        kind: Kind::Problem,
        file: "p14-domain-given-as-problem.pddl",
        other: None,
        line: 1,
        col: 9,
        message: "expected a problem file `(problem NAME)`, found a domain file",
    },
    Case {
        kind: Kind::Problem,
        file: "p15-numeric-goal.pddl",
        other: None,
        line: 5,
        col: 25,
        message: "unsupported requirement :numeric-fluents",
    },
    Case {
        kind: Kind::Problem,
        file: "p16-preference-metric.pddl",
        other: None,
        line: 6,
        col: 21,
        message: "unsupported requirement :preferences",
    },
    Case {
        kind: Kind::Problem,
        file: "p17-missing-problem-name.pddl",
        other: None,
        line: 1,
        col: 9,
        message: "missing problem name: expected `(problem NAME)`",
    },
    Case {
        kind: Kind::Problem,
        file: "p18-init-not-a-fact.pddl",
        other: None,
        line: 4,
        col: 20,
        message: "expected an initial fact `(PREDICATE OBJECT ...)` or value `(= (FUNCTION ...) NUMBER)`, found `b`",
    },
    Case {
        kind: Kind::Problem,
        file: "p19-constraints.pddl",
        other: None,
        line: 6,
        col: 4,
        message: "unsupported requirement :constraints",
    },
    Case {
        kind: Kind::Pair,
        file: "x01-undeclared-object.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 4,
        col: 27,
        message: "undeclared object `c`",
    },
    Case {
        kind: Kind::Pair,
        file: "x02-init-wrong-arity.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 4,
        col: 10,
        message: "wrong number of arguments for `on`: expected 2 arguments, found 3",
    },
    Case {
        kind: Kind::Pair,
        file: "x03-goal-undeclared-predicate.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 5,
        col: 25,
        message: "undeclared predicate `stacked`",
    },
    Case {
        kind: Kind::Pair,
        file: "x04-object-type-mismatch.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 4,
        col: 16,
        message: "type mismatch: `shelf` has type `place`, expected `block`",
    },
    Case {
        kind: Kind::Pair,
        file: "x05-undeclared-object-type.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 3,
        col: 19,
        message: "undeclared type `blok`",
    },
    Case {
        kind: Kind::Pair,
        file: "x06-undeclared-function.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 4,
        col: 33,
        message: "undeclared function `weight`",
    },
    Case {
        kind: Kind::Pair,
        file: "x07-init-value-wrong-arity.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 4,
        col: 13,
        message: "wrong number of arguments for `dist`: expected 2 arguments, found 1",
    },
    Case {
        kind: Kind::Pair,
        file: "x08-goal-unbound-variable.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 5,
        col: 16,
        message: "variable `?b` is not bound by a parameter or quantifier",
    },
    Case {
        kind: Kind::Pair,
        file: "x09-goal-quantifier-type.pddl",
        other: Some("x00-base-domain.pddl"),
        line: 5,
        col: 24,
        message: "undeclared type `brick`",
    },
    Case {
        kind: Kind::PairDomainError,
        file: "x10-open-constant-problem.pddl",
        other: Some("x10-open-constant-domain.pddl"),
        line: 7,
        col: 42,
        message: "undeclared constant `home`",
    },
];

fn first_error(case: &Case) -> (Diagnostic, Diagnostics) {
    let file = source(case.file);
    let result = match case.kind {
        Kind::Domain => lower_domain(&file).map(|_| ()),
        Kind::Problem => lower_problem(&file).map(|_| ()),
        Kind::Pair | Kind::PairDomainError => {
            let domain_name = case.other.expect("pair needs a domain");
            let (domain, _) = lower_domain(&source(domain_name))
                .unwrap_or_else(|e| panic!("{domain_name} must lower:\n{e}"));
            let (problem, _) =
                lower_problem(&file).unwrap_or_else(|e| panic!("{} must lower:\n{e}", case.file));
            check_problem(&domain, &problem).map(|_| ())
        }
    };
    let Err(all) = result else {
        panic!(
            "{}: accepted, but should fail with `{}`",
            case.file, case.message
        )
    };
    let first = all
        .first_error()
        .unwrap_or_else(|| panic!("{}: failed without an error", case.file))
        .clone();
    (first, all)
}

#[test]
fn there_are_enough_cases() {
    assert!(CASES.len() >= 40, "{}", CASES.len());
    let on_disk = std::fs::read_dir(data(""))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "pddl"))
        })
        .count();
    // Every case file exists; plus the two domain files pairs use.
    assert_eq!(on_disk, CASES.len() + 2);
}

#[test]
fn every_malformed_file_fails_at_the_expected_place_with_the_expected_message() {
    let mut wrong = Vec::new();
    for case in CASES {
        let (first, _) = first_error(case);
        let expected_file = match case.kind {
            Kind::PairDomainError => case.other.unwrap_or(case.file),
            _ => case.file,
        };
        let got = (first.line_col(), first.message.as_str());
        if got != ((case.line, case.col), case.message)
            || !first.location.file.name().ends_with(expected_file)
        {
            wrong.push(format!(
                "{}: expected {}:{} `{}` in {expected_file}\n  got {}:{}:{} `{}`",
                case.file,
                case.line,
                case.col,
                case.message,
                first.location.file.name(),
                got.0.0,
                got.0.1,
                got.1
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn renderings_name_the_file_show_the_line_and_a_caret() {
    for case in CASES {
        let (first, _) = first_error(case);
        let text = first.to_string();
        let head = format!(":{}:{}: error: {}", case.line, case.col, case.message);
        assert!(
            text.lines().next().is_some_and(|l| l.ends_with(&head)),
            "{text}"
        );
        assert!(text.contains(".pddl:"), "{text}");
        let caret = text.lines().nth(3).unwrap_or("");
        assert!(
            caret.trim_start().starts_with('|') && caret.contains('^'),
            "{text}"
        );
    }
}

fn domain_error(name: &str) -> Diagnostic {
    let case = CASES.iter().find(|c| c.file == name).unwrap();
    first_error(case).0
}

#[test]
fn notes_point_at_first_declarations_and_expected_alternatives() {
    let d = domain_error("d24-duplicate-action.pddl");
    assert_eq!(d.notes.len(), 1);
    assert!(
        d.notes[0].starts_with("first declared at ")
            && d.notes[0].ends_with("d24-duplicate-action.pddl:5:12"),
        "{:?}",
        d.notes
    );
    let d = domain_error("d22-wrong-arity.pddl");
    assert!(
        d.notes[0].starts_with("`on` is declared at ")
            && d.notes[0].ends_with("d22-wrong-arity.pddl:4:16"),
        "{:?}",
        d.notes
    );
    let d = domain_error("d09-unknown-section.pddl");
    assert_eq!(
        d.notes,
        [
            "expected one of `:requirements`, `:types`, `:constants`, `:predicates`, `:functions`, `:action` or `:derived`"
        ]
    );
    let d = domain_error("d10-unknown-requirement.pddl");
    assert!(
        d.notes[0].starts_with("supported requirements: :strips :typing"),
        "{:?}",
        d.notes
    );
    let d = domain_error("d45-duplicate-section.pddl");
    assert!(
        d.notes[0].ends_with("d45-duplicate-section.pddl:2:4"),
        "{:?}",
        d.notes
    );
    let d = domain_error("x10-open-constant-problem.pddl");
    assert!(
        d.notes[0].contains("x10-open-constant-problem.pddl"),
        "{:?}",
        d.notes
    );
}

#[test]
fn independent_errors_are_collected_without_cascades() {
    // Syntax: each malformed section is reported on its own.
    let text = "(define (domain d)
  (:requirements :strips :frob)
  (:predicates (on ?x ?y))
  (:action a :parameters (?x) :effect (on ?x ?x) :cost 3)
  (:axiom b))
";
    let err = lower_domain(&SourceFile::new("multi.pddl", text)).unwrap_err();
    let messages: Vec<&str> = err.0.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        [
            "unknown requirement :frob",
            "unknown action part `:cost`",
            "unknown domain section `:axiom`"
        ]
    );
    // Semantics (on a syntactically clean file): each wrong use is reported.
    let text = "(define (domain d)
  (:predicates (on ?x ?y))
  (:action a :parameters (?x) :effect (on ?x))
  (:action b :parameters (?x) :effect (and (off ?x) (on ?x ?z))))
";
    let err = lower_domain(&SourceFile::new("multi.pddl", text)).unwrap_err();
    let messages: Vec<&str> = err.0.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        [
            "wrong number of arguments for `on`: expected 2 arguments, found 1",
            "undeclared predicate `off`",
            "variable `?z` is not bound by a parameter or quantifier"
        ]
    );
    // A broken predicate section stops the semantic pass: no flood of "undeclared predicate".
    let text = "(define (domain d)
  (:predicates (on ?x ?y) (clear x))
  (:action a :parameters (?x) :effect (and (on ?x ?x) (clear ?x))))
";
    let err = lower_domain(&SourceFile::new("one.pddl", text)).unwrap_err();
    assert_eq!(err.0.len(), 1, "{err}");
    assert_eq!(err.0[0].message, "expected a variable `?name`, found `x`");
}

#[test]
fn binary_input_is_rejected_with_its_position() {
    let mut bytes = b"(define (domain d)\n  (:predicates (on ?x".to_vec();
    bytes.extend([0xff, 0xfe, 0x00, 0x9c]);
    bytes.extend(b" ?y)))\n");
    let err = source_from_bytes("bin.pddl", bytes.clone()).unwrap_err();
    assert_eq!(err.line_col(), (2, 22));
    assert_eq!(err.message, "not a text file: invalid UTF-8 at byte 40");
    let dir = std::env::temp_dir().join(format!("imagine-tamp-pddl-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bin.pddl");
    std::fs::write(&path, &bytes).unwrap();
    let err = read_source(&path).unwrap_err();
    assert!(
        err.to_string()
            .contains("bin.pddl:2:22: error: not a text file"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    // NUL bytes are valid UTF-8: they reach the reader as part of an atom and fail there.
    let file = SourceFile::new(
        "nul.pddl",
        "(define (domain d\0x) (:predicates (on)))\n(\0)",
    );
    let err = lower_domain(&file).unwrap_err();
    assert_eq!(
        err.first_error().unwrap().message,
        "unexpected content after the `(define ...)`: `(\u{0})`"
    );
}

#[test]
fn a_megabyte_of_open_parentheses_is_an_error_not_a_crash() {
    let file = SourceFile::new("parens.pddl", "(".repeat(1 << 20));
    let err = lower_domain(&file).unwrap_err();
    let first = err.first_error().unwrap();
    assert_eq!(first.message, "parentheses nested deeper than 256 levels");
    assert_eq!(first.line_col(), (1, 257));
    let err = detect_kind(&file).unwrap_err();
    assert_eq!(err.line_col(), (1, 257));
    // Just below the limit, lowering reports an error instead of recursing without bound.
    let deep = format!(
        "(define (domain d) (:predicates (p)) (:action a :precondition {}(p){}))",
        "(not ".repeat(250),
        ")".repeat(250)
    );
    let err = lower_domain(&SourceFile::new("deep.pddl", deep));
    assert!(err.is_ok() || err.unwrap_err().has_errors());
}

#[test]
fn very_long_lines_report_the_right_column_and_stay_readable() {
    let mut text = String::from("(define (domain d) (:predicates (p ?x)) ");
    for i in 0..20_000 {
        text.push_str(&format!("(:action a{i} :parameters (?x) :effect (p ?x)) "));
    }
    let col = text.chars().count() + 1 + "(:action bad :parameters (?x) :effect ".len();
    text.push_str("(:action bad :parameters (?x) :effect (q ?x)))");
    let err = lower_domain(&SourceFile::new("long.pddl", text)).unwrap_err();
    let first = err.first_error().unwrap();
    assert_eq!(first.message, "undeclared predicate `q`");
    assert_eq!(first.line_col(), (1, col + 1));
    let rendered = first.to_string();
    assert!(
        rendered.lines().all(|l| l.chars().count() < 200),
        "{rendered}"
    );
    assert!(rendered.contains("(q ?x)"));
}

fn warnings_of_domain(text: &str) -> Vec<Diagnostic> {
    match lower_domain(&SourceFile::new("w.pddl", text)) {
        Ok((_, warnings)) => warnings,
        Err(e) => panic!("rejected:\n{e}"),
    }
}

#[test]
fn real_world_leniency_is_a_warning_not_an_error() {
    // PDDLStream style: `:derived`/`exists` with only `:strips :equality` declared, a cost
    // function missing from `:functions`, and a constant the problem declares.
    let w = warnings_of_domain(
        "(define (domain s)
  (:requirements :strips :equality)
  (:predicates (at ?x ?p) (busy ?x) (near ?p ?q))
  (:derived (busy ?x) (exists (?p) (at ?x ?p)))
  (:action go :parameters (?x ?p ?q)
    :precondition (and (at ?x ?p) (near ?p ?q) (not (= ?p ?q)))
    :effect (and (at ?x ?q) (not (at ?x ?p)) (at ?x dock)
                 (increase (total-cost) (distance ?p ?q)))))",
    );
    let messages: Vec<&str> = w.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        [
            "`(:derived ...)` used without declaring `:derived-predicates` in `(:requirements ...)`",
            "`exists` used without declaring `:existential-preconditions` in `(:requirements ...)`",
            "`dock` is used as a constant but not declared in `(:constants ...)`; the problem must declare it",
            "`(increase (total-cost) ...)` used without declaring `:action-costs` in `(:requirements ...)`",
            "cost function `distance` is not declared in `(:functions ...)`; the problem's `:init` or a stream file must supply it",
        ],
    );
    assert!(w.iter().all(|d| d.severity == Severity::Warning));
    // A repeated variable in a predicate declaration, and `:numeric-fluents` used for costs.
    let w = warnings_of_domain(
        "(define (domain r)
  (:requirements :numeric-fluents)
  (:predicates (link ?x ?x))
  (:functions (total-cost) (len ?x))
  (:action a :parameters (?x) :effect (and (link ?x ?x) (increase (total-cost) (len ?x)))))",
    );
    let messages: Vec<&str> = w.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        [
            ":numeric-fluents is declared, but functions are only used as action costs; read as :action-costs",
            "variable `?x` appears twice in the declaration of `link`",
        ]
    );
}

#[test]
fn domain_name_mismatch_is_a_warning() {
    let (domain, _) = lower_domain(&source("x00-base-domain.pddl")).unwrap();
    let problem = SourceFile::new(
        "mismatch.pddl",
        "(define (problem m) (:domain other) (:objects a - block) (:init (clear a)) (:goal (clear a)))",
    );
    let (problem, _) = lower_problem(&problem).unwrap();
    let warnings = check_problem(&domain, &problem).unwrap();
    assert_eq!(warnings.len(), 1);
    assert_eq!(
        warnings[0].message,
        "problem is for domain `other`, but the domain is `base`"
    );
    assert_eq!(warnings[0].line_col(), (1, 30));
}

#[test]
fn problems_resolve_open_domain_constants() {
    let (domain, warnings) = lower_domain(&source("x10-open-constant-domain.pddl")).unwrap();
    assert_eq!(domain.undeclared_constants.len(), 1);
    assert_eq!(warnings.len(), 1);
    let problem = SourceFile::new(
        "declares-home.pddl",
        "(define (problem q) (:domain open) (:objects robot work home) (:init (at robot work)) (:goal (at robot home)))",
    );
    let (problem, _) = lower_problem(&problem).unwrap();
    assert!(check_problem(&domain, &problem).unwrap().is_empty());
}
