//! What an optimistic plan relies on, as PDDLStream prints it: the stream instances whose
//! placeholder outputs the plan uses (with the instances that make their inputs), and the
//! test instances whose optimistic answers its preconditions and goal rest on.
//!
//! A plan found on an [`OptimisticProblem`] is only as good as these assumptions: a one-step
//! plan may hold only because a collision test was assumed to pass. Refinement runs exactly
//! these instances.

use std::collections::HashSet;

use crate::pddl::ast::Domain;

use super::optimistic::OptimisticProblem;
use super::plan_file::Plan;
use super::validate::{PlanFailure, supporting_facts};

/// One stream instance of a stream plan.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct StreamPlanEntry {
    /// The stream (or test predicate).
    pub stream: String,
    /// Its inputs: problem objects or placeholders.
    pub inputs: Vec<String>,
    /// The placeholders it makes, in `:outputs` order; empty for a test.
    pub outputs: Vec<String>,
    /// For a test: the certified facts the plan rests on, as `(predicate args...)`.
    pub assumed: Vec<String>,
}

impl StreamPlanEntry {
    /// True for a test (no outputs).
    pub fn is_test(&self) -> bool {
        self.outputs.is_empty()
    }
}

impl std::fmt::Display for StreamPlanEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}({})", self.stream, self.inputs.join(", "))?;
        if self.is_test() {
            write!(f, " assumed true: {}", self.assumed.join(" "))
        } else {
            write!(f, " -> {}", self.outputs.join(", "))
        }
    }
}

/// The stream plan of `plan`, a plan of `optimistic.problem`: samplers first, in the order
/// they were instantiated (inputs before the instances that use them), then tests.
///
/// Errors: a step of `plan` does not apply (a plan found on another problem).
pub fn stream_plan(
    domain: &Domain,
    optimistic: &OptimisticProblem,
    plan: &Plan,
) -> Result<Vec<StreamPlanEntry>, Box<PlanFailure>> {
    let support: HashSet<(String, Vec<String>)> =
        supporting_facts(domain, &optimistic.problem, plan)?
            .into_iter()
            .collect();
    let tests: Vec<StreamPlanEntry> = optimistic
        .tests
        .iter()
        .filter_map(|t| {
            let assumed: Vec<String> = t
                .certified
                .iter()
                .filter(|fact| support.contains(*fact))
                .map(|(p, args)| fact_text(p, args))
                .collect();
            (!assumed.is_empty()).then(|| StreamPlanEntry {
                stream: t.stream.clone(),
                inputs: t.inputs.clone(),
                outputs: Vec::new(),
                assumed,
            })
        })
        .collect();
    // Placeholders the plan names, those the tests it rests on take, and their ancestry.
    let mut needed: HashSet<&str> = plan
        .steps
        .iter()
        .flat_map(|s| s.args.iter().map(String::as_str))
        .chain(
            tests
                .iter()
                .flat_map(|t| t.inputs.iter().map(String::as_str)),
        )
        .filter(|name| optimistic.placeholder(name).is_some())
        .collect();
    let mut frontier: Vec<&str> = needed.iter().copied().collect();
    while let Some(name) = frontier.pop() {
        if let Some(p) = optimistic.placeholder(name) {
            for input in &p.inputs {
                if optimistic.placeholder(input).is_some() && needed.insert(input.as_str()) {
                    frontier.push(input.as_str());
                }
            }
        }
    }
    let mut samplers: Vec<(&str, StreamPlanEntry)> = Vec::new();
    for (i, p) in optimistic.placeholders.iter().enumerate() {
        if !needed.contains(p.name.as_str()) {
            continue;
        }
        let key = optimistic
            .placeholder_keys
            .get(i)
            .map_or(p.name.as_str(), String::as_str);
        match samplers.iter_mut().find(|(k, _)| *k == key) {
            Some((_, entry)) => entry.outputs.push(p.name.clone()),
            None => samplers.push((
                key,
                StreamPlanEntry {
                    stream: p.stream.clone(),
                    inputs: p.inputs.clone(),
                    outputs: vec![p.name.clone()],
                    assumed: Vec::new(),
                },
            )),
        }
    }
    Ok(samplers.into_iter().map(|(_, e)| e).chain(tests).collect())
}

fn fact_text(predicate: &str, args: &[String]) -> String {
    let mut s = format!("({predicate}");
    for a in args {
        s.push(' ');
        s.push_str(a);
    }
    s.push(')');
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::{SourceFile, lower_domain, lower_problem, lower_stream};
    use crate::task::optimistic::{OptimisticOptions, instantiate};
    use crate::task::plan_file::PlanStep;

    const DOMAIN: &str = "(define (domain d) (:requirements :strips :negative-preconditions)
  (:predicates (block ?b) (pose ?b ?p) (at ?b ?p) (free ?b ?p ?o ?q) (kin ?b ?p ?q) (conf ?q)
               (moved ?b))
  (:action place :parameters (?b ?p ?q)
    :precondition (and (kin ?b ?p ?q) (forall (?o ?r) (imply (at ?o ?r) (free ?b ?p ?o ?r))))
    :effect (and (at ?b ?p) (moved ?b))))";
    const STREAMS: &str = "(define (stream s)
  (:stream sample-pose :inputs (?b) :domain (block ?b) :outputs (?p) :certified (pose ?b ?p))
  (:stream ik :inputs (?b ?p) :domain (pose ?b ?p) :outputs (?q) :certified (and (conf ?q) (kin ?b ?p ?q)))
  (:stream test-free :inputs (?b ?p ?o ?r) :domain (and (pose ?b ?p) (pose ?o ?r))
   :certified (free ?b ?p ?o ?r)))";
    const PROBLEM: &str = "(define (problem p) (:domain d) (:objects a c p0)
  (:init (block a) (pose c p0) (at c p0)) (:goal (moved a)))";

    fn setup() -> (Domain, OptimisticProblem) {
        let domain = lower_domain(&SourceFile::new("d.pddl", DOMAIN)).unwrap().0;
        let problem = lower_problem(&SourceFile::new("p.pddl", PROBLEM))
            .unwrap()
            .0;
        let streams = lower_stream(&SourceFile::new("s.pddl", STREAMS)).unwrap().0;
        let optimistic =
            instantiate(&domain, &problem, &streams, &OptimisticOptions::default()).unwrap();
        (domain, optimistic)
    }

    #[test]
    fn the_stream_plan_names_the_samplers_used_and_the_tests_assumed() {
        let (domain, optimistic) = setup();
        let made = |stream: &str, inputs: &[&str]| {
            let p = optimistic
                .placeholders
                .iter()
                .find(|p| p.stream == stream && p.inputs == inputs);
            p.map(|p| p.name.clone()).unwrap()
        };
        let pose = made("sample-pose", &["a"]);
        let conf = made("ik", &["a", &pose]);
        let plan = Plan::from_steps(vec![PlanStep::new(
            "place",
            ["a", pose.as_str(), conf.as_str()],
        )]);
        let entries = stream_plan(&domain, &optimistic, &plan).unwrap();
        let text: Vec<String> = entries.iter().map(ToString::to_string).collect();
        assert_eq!(
            text,
            [
                format!("sample-pose(a) -> {pose}"),
                format!("ik(a, {pose}) -> {conf}"),
                format!("test-free(a, {pose}, c, p0) assumed true: (free a {pose} c p0)"),
            ]
        );
    }

    #[test]
    fn a_plan_that_does_not_apply_is_an_error() {
        let (domain, optimistic) = setup();
        let plan = Plan::from_steps(vec![PlanStep::new("place", ["a", "p0", "p0"])]);
        assert!(stream_plan(&domain, &optimistic, &plan).is_err());
    }
}
