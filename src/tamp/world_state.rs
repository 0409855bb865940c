//! The task as the world stands: the user's problem advanced past what was executed, with
//! the poses re-observed, so each replan starts from the observed state and the goal is
//! judged on it.
//!
//! After a refined prefix has run, the facts it left (computed on the problem its
//! refinement bound, [`crate::task::simulate`]) become the new initial state, with these
//! rules, none of which names a predicate:
//! - a value a fact about the state still refers to (the pose an object now rests at, the
//!   grasp it is held with) is *carried*: it becomes an object of the problem with its value;
//! - a static fact about a carried value is kept when its other arguments are objects of the
//!   problem, except a fact some test stream certifies, which is evaluated again on the
//!   value (the next instantiation tests problem objects at once);
//! - every value an object's pose fluent refers to takes the pose the executor reports, and
//!   the test-certified facts about a value that moved are dropped, to be evaluated again.

use std::collections::BTreeSet;

use hashbrown::HashSet;

use crate::geometry::{Pose, Scene};
use crate::pddl::ast::{Atom, Domain, EffectKind, Name, ObjectDecl, Problem, StreamFile, Term};
use crate::pddl::source::Span;
use crate::streams::{Value, ValueTable};
use crate::task::optimistic::{OptimisticOptions, OptimisticProblem, instantiate_with};
use crate::task::{Plan, goal_conjuncts, simulate};

use super::answers::{BoundAnswers, ObservedAnswers, TestEvaluator, is_placeholder};
use super::error::TampError;

/// Poses closer than this (metres, radians) are the same pose.
const SAME_POSE: f64 = 1e-6;

/// The problem as the world stands and the values of its value objects.
#[derive(Clone, Debug)]
pub struct WorldState {
    /// The problem: the user's, with the objects and initial facts of the current state.
    pub problem: Problem,
    /// The values of its value objects.
    pub values: ValueTable,
    /// Values carried so far (names them).
    carried: usize,
}

/// The predicates some test stream or test predicate certifies.
pub fn test_certified(streams: &StreamFile) -> HashSet<String> {
    let mut out: HashSet<String> = streams
        .streams
        .iter()
        .filter(|s| s.outputs.is_empty())
        .flat_map(|s| s.certified.iter().map(|a| a.predicate.text.clone()))
        .collect();
    out.extend(
        streams
            .predicates
            .iter()
            .map(|p| p.head.predicate.text.clone()),
    );
    out
}

/// The predicates some action's effect changes.
fn fluent_predicates(domain: &Domain) -> HashSet<String> {
    let mut out = HashSet::new();
    for action in &domain.actions {
        let mut stack = vec![&action.effect];
        while let Some(e) = stack.pop() {
            match &e.kind {
                EffectKind::And(parts) => stack.extend(parts),
                EffectKind::Forall(_, inner) | EffectKind::When(_, inner) => stack.push(inner),
                EffectKind::Add(a) | EffectKind::Delete(a) => {
                    out.insert(a.predicate.text.clone());
                }
                _ => {}
            }
        }
    }
    out
}

fn atom(predicate: &str, args: &[String]) -> Atom {
    Atom {
        predicate: Name::new(predicate, Span::default()),
        args: args
            .iter()
            .map(|a| Term::Constant(Name::new(a.clone(), Span::default())))
            .collect(),
        span: Span::default(),
    }
}

/// Whether two poses differ.
fn moved(a: &Pose, b: &Pose) -> bool {
    (a.translation.vector - b.translation.vector).norm() > SAME_POSE
        || a.rotation.angle_to(&b.rotation) > SAME_POSE
}

impl WorldState {
    /// The state of the user's `problem` with `values`.
    pub fn new(problem: Problem, values: ValueTable) -> Self {
        WorldState {
            problem,
            values,
            carried: 0,
        }
    }

    /// The state after `executed` (steps over the objects and placeholders of `optimistic`,
    /// each placeholder valued in `bindings`), with every pose the fluent `pose_fluent`
    /// names taken from `observed`. Returns the carried placeholders with their new names.
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &mut self,
        domain: &Domain,
        streams: &StreamFile,
        optimistic: &OptimisticProblem,
        options: &OptimisticOptions,
        executed: &Plan,
        bindings: &ValueTable,
        evaluator: &TestEvaluator<'_>,
        pose_fluent: Option<&str>,
        observed: &Scene,
    ) -> Result<Vec<(String, String)>, TampError> {
        let mut answers = BoundAnswers::new(evaluator, &self.values, optimistic, bindings);
        let bound = instantiate_with(domain, &self.problem, streams, options, &mut answers)
            .map_err(|e| TampError::Engine(e.to_string()))?;
        let facts = simulate(domain, &bound.problem, executed)
            .map_err(|f| TampError::Engine(format!("the executed steps do not apply: {f}")))?;
        let fluents = fluent_predicates(domain);
        let tested = test_certified(streams);
        let carried: BTreeSet<&str> = facts
            .iter()
            .filter(|(p, _)| fluents.contains(p))
            .flat_map(|(_, args)| args.iter().map(String::as_str))
            .filter(|a| is_placeholder(a))
            .collect();
        // New names for the carried placeholders.
        let mut renames: Vec<(String, String)> = Vec::new();
        let taken = |name: &str, problem: &Problem| {
            problem.objects.iter().any(|o| o.name.text == name)
                || domain.constants.iter().any(|o| o.name.text == name)
        };
        for placeholder in &carried {
            let stem = placeholder.trim_start_matches('#');
            let mut name = format!("v-{stem}");
            while taken(&name, &self.problem) || renames.iter().any(|(_, n)| *n == name) {
                self.carried += 1;
                name = format!("v-{stem}-{}", self.carried);
            }
            renames.push((placeholder.to_string(), name));
        }
        let renamed = |arg: &String| -> String {
            renames
                .iter()
                .find(|(from, _)| from == arg)
                .map_or_else(|| arg.clone(), |(_, to)| to.clone())
        };
        let mut init: BTreeSet<(String, Vec<String>)> = BTreeSet::new();
        for (predicate, args) in &facts {
            let placeholders: Vec<&String> = args.iter().filter(|a| is_placeholder(a)).collect();
            if placeholders.iter().any(|p| !carried.contains(p.as_str())) {
                continue;
            }
            if !placeholders.is_empty() && tested.contains(predicate) {
                continue;
            }
            init.insert((predicate.clone(), args.iter().map(renamed).collect()));
        }
        for (from, to) in &renames {
            if let Some(decl) = bound.problem.objects.iter().find(|o| o.name.text == *from) {
                self.problem.objects.push(ObjectDecl {
                    name: Name::new(to.clone(), Span::default()),
                    ty: decl.ty.clone(),
                });
            }
            if let Some(v) = bindings.get(from) {
                self.values.insert(to.clone(), v.clone());
            }
        }
        self.problem.init = init.iter().map(|(p, args)| atom(p, args)).collect();
        self.observe(streams, pose_fluent, observed);
        Ok(renames)
    }

    /// Takes every pose the fluent `pose_fluent` names from `observed`, dropping the
    /// test-certified facts about each value that moved.
    pub fn observe(&mut self, streams: &StreamFile, pose_fluent: Option<&str>, observed: &Scene) {
        let tested = test_certified(streams);
        let mut stale: HashSet<String> = HashSet::new();
        if let Some(fluent) = pose_fluent {
            for fact in &self.problem.init {
                let predicate = &fact.predicate.text;
                let args: Vec<&str> = fact.args.iter().map(|t| t.name().as_str()).collect();
                let [object, value] = args.as_slice() else {
                    continue;
                };
                if predicate != fluent {
                    continue;
                }
                let Some(seen) = observed.find(object).map(|o| *o.pose()) else {
                    continue;
                };
                let changed = match self.values.get(value) {
                    Some(Value::Pose(p)) => moved(p, &seen),
                    _ => false,
                };
                if changed {
                    self.values.insert(value.to_string(), Value::Pose(seen));
                    stale.insert(value.to_string());
                }
            }
        }
        self.problem.init.retain(|fact| {
            !(tested.contains(&fact.predicate.text)
                && fact.args.iter().any(|a| stale.contains(a.name().as_str())))
        });
    }

    /// Each conjunct of the goal and whether it holds on the state, every test and test
    /// predicate evaluated on the state's values.
    pub fn judge(
        &self,
        domain: &Domain,
        streams: &StreamFile,
        evaluator: &TestEvaluator<'_>,
    ) -> Result<Vec<(String, bool)>, TampError> {
        let mut answers = ObservedAnswers {
            evaluator,
            values: &self.values,
        };
        let observed = instantiate_with(
            domain,
            &self.problem,
            streams,
            &OptimisticOptions::default(),
            &mut answers,
        )
        .map_err(|e| TampError::Engine(e.to_string()))?;
        goal_conjuncts(domain, &observed.problem)
            .map_err(|f| TampError::Engine(format!("the goal cannot be evaluated: {f}")))
    }
}
