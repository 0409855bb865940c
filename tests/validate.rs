//! Plan validation on the example domains and on small hand-written ADL domains, through the
//! library and through `imagine-tamp validate`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::path::Path;
use std::process::Command;
use std::sync::Arc;

use imagine_tamp::pddl::ast::{Domain, Problem};
use imagine_tamp::pddl::{SourceFile, check_problem, lower_domain, lower_problem, read_source};
use imagine_tamp::task::{FailureReason, ValidationReport, ground, parse_plan, validate};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn load_files(domain: &str, problem: &str) -> (Domain, Problem) {
    let d = read_source(&Path::new(ROOT).join(domain)).unwrap();
    let p = read_source(&Path::new(ROOT).join(problem)).unwrap();
    lowered(&d, &p)
}

fn load_text(domain: &str, problem: &str) -> (Domain, Problem) {
    lowered(
        &SourceFile::new("domain.pddl", domain),
        &SourceFile::new("problem.pddl", problem),
    )
}

fn lowered(d: &Arc<SourceFile>, p: &Arc<SourceFile>) -> (Domain, Problem) {
    let (domain, _) = lower_domain(d).unwrap_or_else(|e| panic!("{e}"));
    let (problem, _) = lower_problem(p).unwrap_or_else(|e| panic!("{e}"));
    check_problem(&domain, &problem).unwrap_or_else(|e| panic!("{e}"));
    (domain, problem)
}

fn check(domain: &Domain, problem: &Problem, plan: &str) -> ValidationReport {
    let plan = parse_plan(&SourceFile::new("test.plan", plan)).unwrap();
    validate(domain, problem, &plan)
}

fn blocks() -> (Domain, Problem) {
    load_files(
        "domains/blocksworld/domain.pddl",
        "problems/blocksworld/p01-swap.pddl",
    )
}

fn gripper() -> (Domain, Problem) {
    load_files(
        "domains/gripper-costs/domain.pddl",
        "problems/gripper-costs/p01-two-balls.pddl",
    )
}

const BLOCKS_PLAN: &str = "(unstack c b)\n(put-down c)\n(unstack b a)\n(stack b c)\n\
                           (pick-up a)\n(stack a b)\n; cost = 6 (unit cost)\n";

const GRIPPER_PLAN: &str = "(pick ball1 hall left)\n(pick ball2 hall right)\n\
                            (move hall store)\n(move store lab)\n\
                            (drop ball1 lab left)\n(drop ball2 lab right)\n";

#[test]
fn unit_cost_plan_is_valid_with_its_length_as_cost() {
    let (d, p) = blocks();
    let report = check(&d, &p, BLOCKS_PLAN);
    assert_eq!(report.to_string(), "valid, cost 6");
    assert_eq!(
        report,
        ValidationReport::Valid {
            cost: 6.0,
            length: 6
        }
    );
}

#[test]
fn action_costs_are_summed_from_numbers_and_init_values() {
    let (d, p) = gripper();
    let report = check(&d, &p, GRIPPER_PLAN);
    // 1 + 1 + distance(hall, store) 3 + distance(store, lab) 4 + 1 + 1.
    assert_eq!(report.to_string(), "valid, cost 11");
    // The direct corridor is longer.
    let direct = GRIPPER_PLAN.replace("(move hall store)\n(move store lab)", "(move hall lab)");
    assert_eq!(check(&d, &p, &direct).cost(), Some(14.0));
}

#[test]
fn false_precondition_names_the_step_and_literal() {
    let (d, p) = blocks();
    // c is on b: the first false conjunct of (on ?b ?from) (clear ?b) (handempty).
    let report = check(&d, &p, "(unstack b a)\n");
    assert_eq!(
        report.to_string(),
        "step 1 (unstack b a): precondition (clear b) is false"
    );
    // After unstacking c the hand is full.
    let report = check(&d, &p, "(unstack c b)\n(unstack b a)\n");
    assert_eq!(
        report.to_string(),
        "step 2 (unstack b a): precondition (handempty) is false"
    );
    let report = check(
        &d,
        &p,
        "(unstack c b)\n(put-down c)\n(pick-up c)\n(pick-up a)\n",
    );
    assert_eq!(
        report.to_string(),
        "step 4 (pick-up a): precondition (clear a) is false"
    );
}

#[test]
fn unknown_action_wrong_arity_and_unknown_object_are_reported() {
    let (d, p) = blocks();
    assert_eq!(
        check(&d, &p, "(fly c)\n").to_string(),
        "step 1 (fly c): unknown action `fly`"
    );
    assert_eq!(
        check(&d, &p, "(unstack c b)\n(put-down c b)\n").to_string(),
        "step 2 (put-down c b): `put-down` takes 1 argument, found 2"
    );
    let report = check(&d, &p, "(unstack c zz)\n");
    assert_eq!(
        report.failure().map(|f| f.reason.clone()),
        Some(FailureReason::UnknownObject {
            object: "zz".into(),
            position: 2
        })
    );
}

#[test]
fn argument_of_the_wrong_type_is_reported() {
    let (d, p) = gripper();
    assert_eq!(
        check(&d, &p, "(pick ball1 hall ball2)\n").to_string(),
        "step 1 (pick ball1 hall ball2): argument 3 `ball2` is not of type gripper (parameter ?g)"
    );
}

#[test]
fn unsatisfied_goal_lists_the_false_goal_literals() {
    let (d, p) = blocks();
    let report = check(&d, &p, "(unstack c b)\n(put-down c)\n");
    assert_eq!(
        report.to_string(),
        "goal not satisfied after 2 steps: (on a b) is false, (on b c) is false"
    );
    let report = check(&d, &p, "");
    assert!(matches!(
        report.failure().map(|f| &f.reason),
        Some(FailureReason::GoalUnsatisfied { after: 0, literals }) if literals.len() == 2
    ));
}

const BRIEFCASE: &str = "(define (domain briefcase)
  (:requirements :typing :adl)
  (:types place thing)
  (:predicates (case-at ?p - place) (at ?t - thing ?p - place) (in ?t - thing))
  (:action move
    :parameters (?from ?to - place)
    :precondition (and (case-at ?from) (not (= ?from ?to)))
    :effect (and (case-at ?to) (not (case-at ?from))
                 (forall (?t - thing)
                   (when (in ?t) (and (at ?t ?to) (not (at ?t ?from)))))))
  (:action put-in
    :parameters (?t - thing ?p - place)
    :precondition (and (at ?t ?p) (case-at ?p) (not (in ?t)))
    :effect (in ?t))
  (:action take-out
    :parameters (?t - thing)
    :precondition (in ?t)
    :effect (not (in ?t))))";

const BRIEFCASE_PROBLEM: &str = "(define (problem carry)
  (:domain briefcase)
  (:objects home office - place paper pen - thing)
  (:init (case-at home) (at paper home) (at pen home))
  (:goal (and (at paper office) (at pen home) (not (in paper)))))";

#[test]
fn conditional_effects_are_evaluated_in_the_state_before_the_step() {
    let (d, p) = load_text(BRIEFCASE, BRIEFCASE_PROBLEM);
    let plan = "(put-in paper home)\n(move home office)\n(take-out paper)\n";
    assert_eq!(check(&d, &p, plan).to_string(), "valid, cost 3");
    // Without putting the paper in, moving the case leaves it at home.
    let report = check(&d, &p, "(move home office)\n");
    assert_eq!(
        report.to_string(),
        "goal not satisfied after 1 step: (at paper office) is false"
    );
    // Inequality in the precondition.
    assert_eq!(
        check(&d, &p, "(move home home)\n").to_string(),
        "step 1 (move home home): precondition (not (= home home)) is false"
    );
    // The ground task agrees.
    let task = ground(&d, &p).unwrap();
    let mut state = task.initial_state();
    for step in ["put-in paper home", "move home office", "take-out paper"] {
        let action = task
            .actions
            .iter()
            .find(|a| a.pddl() == format!("({step})"))
            .unwrap();
        assert!(task.applicable(action, &state));
        state = task.apply(action, &state);
    }
    assert!(task.is_goal(&state));
}

const TOWER: &str = "(define (domain tower)
  (:requirements :adl :derived-predicates)
  (:types block)
  (:predicates (on ?x ?y - block) (above ?x ?y - block) (free ?x - block)
               (grounded ?x - block) (done))
  (:derived (above ?x ?y - block)
    (or (on ?x ?y) (exists (?z - block) (and (on ?x ?z) (above ?z ?y)))))
  (:derived (free ?x - block) (not (exists (?y - block) (on ?y ?x))))
  (:action put
    :parameters (?x ?y - block)
    :precondition (and (free ?x) (free ?y) (grounded ?x) (not (above ?y ?x)) (not (= ?x ?y)))
    :effect (and (on ?x ?y) (not (grounded ?x))))
  (:action finish
    :parameters (?x ?y - block)
    :precondition (above ?x ?y)
    :effect (done)))";

const TOWER_PROBLEM: &str = "(define (problem three)
  (:domain tower)
  (:objects a b c - block)
  (:init (grounded a) (grounded b) (grounded c))
  (:goal (and (above a c) (done))))";

#[test]
fn derived_predicates_are_recomputed_after_every_step() {
    let (d, p) = load_text(TOWER, TOWER_PROBLEM);
    assert_eq!(
        check(&d, &p, "(put b c)\n(put a b)\n(finish a c)\n").to_string(),
        "valid, cost 3"
    );
    // (free c) is derived false once b is on c.
    assert_eq!(
        check(&d, &p, "(put b c)\n(put a c)\n").to_string(),
        "step 2 (put a c): precondition (free c) is false"
    );
    assert_eq!(
        check(&d, &p, "(finish a c)\n").to_string(),
        "step 1 (finish a c): precondition (above a c) is false"
    );
    let task = ground(&d, &p).unwrap();
    assert!(task.has_axioms());
    let mut state = task.initial_state();
    for step in ["(put b c)", "(put a b)", "(finish a c)"] {
        let action = task.actions.iter().find(|a| a.pddl() == step).unwrap();
        assert!(task.applicable(action, &state), "{step}");
        state = task.apply(action, &state);
    }
    assert!(task.is_goal(&state));
}

fn binary() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_imagine-tamp"));
    cmd.current_dir(ROOT);
    cmd
}

/// A plan file in the temporary folder, removed when the value is dropped (tests run in
/// parallel, so each keeps its own file and none removes a shared folder).
struct PlanFile(std::path::PathBuf);

impl std::ops::Deref for PlanFile {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for PlanFile {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for PlanFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn write_plan(name: &str, text: &str) -> PlanFile {
    let path = std::env::temp_dir().join(format!(
        "imagine-tamp-validate-{}-{name}",
        std::process::id()
    ));
    std::fs::write(&path, text).unwrap();
    PlanFile(path)
}

#[test]
fn cli_prints_valid_with_cost_and_exits_zero() {
    let plan = write_plan("gripper.plan", GRIPPER_PLAN);
    let out = binary()
        .args([
            "validate",
            "domains/gripper-costs/domain.pddl",
            "problems/gripper-costs/p01-two-balls.pddl",
        ])
        .arg(&plan)
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "valid, cost 11"
    );
    assert_eq!(out.status.code(), Some(0));
}

#[test]
fn cli_reports_an_invalid_plan_with_exit_one() {
    let plan = write_plan("bad.plan", "(unstack c b)\n(put-down c)\n(unstack a b)\n");
    let out = binary()
        .args([
            "validate",
            "domains/blocksworld/domain.pddl",
            "problems/blocksworld/p01-swap.pddl",
        ])
        .arg(&plan)
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "step 3 (unstack a b): precondition (on a b) is false"
    );
    // The failing step is also shown in the plan file.
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.plan:3:1"));
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn cli_rejects_a_malformed_plan_file_with_its_position() {
    let plan = write_plan("malformed.plan", "(unstack c b)\n  unstack b a\n");
    let out = binary()
        .args([
            "validate",
            "domains/blocksworld/domain.pddl",
            "problems/blocksworld/p01-swap.pddl",
        ])
        .arg(&plan)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("malformed.plan:2:3: error: expected a step"),
        "{stderr}"
    );
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn cli_rejects_an_unreadable_domain_with_exit_two() {
    let plan = write_plan("empty.plan", "");
    let out = binary()
        .args([
            "validate",
            "domains/no-such/domain.pddl",
            "problems/blocksworld/p01-swap.pddl",
        ])
        .arg(&plan)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such/domain.pddl"));
    assert_eq!(out.status.code(), Some(2));
}
