//! Grounding keeps its limits while it works: a task whose relaxed exploration would
//! enumerate 30⁸ bindings stops at the binding that reaches the instance limit, the memory
//! budget or the deadline, with an error naming the problem, instead of running for minutes
//! and gigabytes (regressions of the 8-parameter action and of `plan --time-limit 2`
//! letting grounding run 14.6 s).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;
use std::time::Instant;

use imagine_tamp::pddl::ast::{Domain, Problem};
use imagine_tamp::pddl::source::SourceFile;
use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem};
use imagine_tamp::task::{GroundError, GroundLimits, ground_within};

const BIN: &str = env!("CARGO_BIN_EXE_imagine-tamp");

const WIDE_DOMAIN: &str = "(define (domain wide)
  (:requirements :strips)
  (:predicates (done ?a ?b ?c ?d ?e ?f ?g ?h) (goal-reached))
  (:action mark
    :parameters (?a ?b ?c ?d ?e ?f ?g ?h)
    :precondition (and)
    :effect (done ?a ?b ?c ?d ?e ?f ?g ?h)))";

fn wide_problem() -> String {
    let objects: Vec<String> = (0..30).map(|i| format!("o{i}")).collect();
    format!(
        "(define (problem wide-30) (:domain wide) (:objects {}) (:init) (:goal (goal-reached)))",
        objects.join(" ")
    )
}

fn wide() -> (Domain, Problem) {
    let dfile = SourceFile::new("wide.pddl", WIDE_DOMAIN.to_string());
    let pfile = SourceFile::new("wide-30.pddl", wide_problem());
    let (domain, _) = lower_domain(&dfile).unwrap();
    let (problem, _) = lower_problem(&pfile).unwrap();
    check_problem(&domain, &problem).unwrap();
    (domain, problem)
}

#[test]
fn an_eight_parameter_action_over_30_objects_stops_at_the_instance_limit() {
    let (domain, problem) = wide();
    let limits = GroundLimits {
        max_instances: 100_000,
        ..GroundLimits::default()
    };
    match ground_within(&domain, &problem, &limits) {
        Err(e @ GroundError::TooManyInstances { limit: 100_000, .. }) => {
            assert!(e.to_string().starts_with("wide-30.pddl:1:"), "{e}");
        }
        other => panic!("expected the instance limit, got {other:?}"),
    }
}

#[test]
fn an_eight_parameter_action_over_30_objects_stops_at_the_memory_budget() {
    let (domain, problem) = wide();
    let limits = GroundLimits {
        memory_bytes: 16 << 20,
        ..GroundLimits::default()
    };
    match ground_within(&domain, &problem, &limits) {
        Err(e @ GroundError::MemoryBudget { .. }) => {
            assert!(e.to_string().contains("more than 16 MiB"), "{e}");
        }
        other => panic!("expected the memory budget, got {other:?}"),
    }
}

#[test]
fn grounding_stops_at_its_deadline() {
    let (domain, problem) = wide();
    let limits = GroundLimits {
        deadline: Some(Instant::now()),
        ..GroundLimits::default()
    };
    match ground_within(&domain, &problem, &limits) {
        Err(GroundError::TimeLimit { .. }) => {}
        other => panic!("expected the time limit, got {other:?}"),
    }
}

#[test]
fn plan_time_limit_covers_grounding() {
    let dir = std::env::temp_dir().join(format!("imt-ground-limit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("domain.pddl"), WIDE_DOMAIN).unwrap();
    std::fs::write(dir.join("problem.pddl"), wide_problem()).unwrap();
    let out = Command::new(BIN)
        .arg("plan")
        .arg(dir.join("domain.pddl"))
        .arg(dir.join("problem.pddl"))
        .args(["--time-limit", "0.2"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{said}");
    assert!(said.contains("was reached while grounding"), "{said}");
    let _ = std::fs::remove_dir_all(&dir);
}
