//! "Why is there no plan?": what relaxed reachability says about an unsolvable task.
//!
//! When deletes are ignored, reachable facts only grow; a goal atom outside that fixpoint can
//! never hold, and an action schema with no reachable instance can never fire. Both are
//! named in PDDL syntax, each dead schema with the first precondition atom that stops it. If
//! the relaxed goal is reachable, the obstacle lies in how actions interact (deletes,
//! negative conditions), which only search can find out.

use std::fmt;

use crate::pddl::ast::{Domain, Problem};

use super::ground::{Analysis, analyse};
use super::ground_task::{AtomId, GroundTask};
use super::normalize::NormalTask;
use super::reachability::{Rule, UNBOUND, join_atoms};
use super::state::StateBits;

/// Why an action schema has no reachable instance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Blocker {
    /// No reachable fact matches this precondition atom at all.
    NeverReachable {
        /// The atom, lifted, in PDDL syntax (e.g. `(holding ?x)`).
        atom: String,
    },
    /// Each atom up to this one matches some reachable fact, but no reachable facts match
    /// this one together with the atoms before it.
    NotTogether {
        /// The first atom that cannot be matched jointly with the earlier ones.
        atom: String,
    },
    /// The positive preconditions can be matched, but never together with the equalities,
    /// parameter types and negated static facts.
    OtherConditions,
    /// The precondition is false for every binding (e.g. `(= a b)` for distinct objects).
    StaticallyFalse,
}

/// An action schema that can never fire, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeadAction {
    /// The schema's name.
    pub schema: String,
    /// What blocks it.
    pub blocker: Blocker,
}

/// What relaxed reachability says about a task without a plan.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Explanation {
    /// Goal literals that no sequence of actions can make true even with deletes ignored,
    /// in PDDL syntax (e.g. `(on a b)`, `(not (broken v))`).
    pub unreachable_goals: Vec<String>,
    /// Action schemas with no relaxed-reachable instance.
    pub dead_actions: Vec<DeadAction>,
    /// Stream names that produced no instance (filled by the caller via
    /// [`Explanation::with_empty_streams`]).
    pub empty_streams: Vec<String>,
    /// States the search exhausted, when the caller knows
    /// ([`Explanation::with_states_exhausted`]).
    pub states_exhausted: Option<usize>,
    /// Set when the domain and problem could not be grounded again for the analysis.
    pub grounding_error: Option<String>,
}

impl Explanation {
    /// True when the goal is reachable with deletes ignored: the obstacle is interaction.
    pub fn goal_relaxed_reachable(&self) -> bool {
        self.unreachable_goals.is_empty() && self.grounding_error.is_none()
    }

    /// Records how many states the search exhausted before giving up.
    pub fn with_states_exhausted(mut self, states: usize) -> Self {
        self.states_exhausted = Some(states);
        self
    }

    /// Records the streams that produced no instance (hook for stream-based planning).
    pub fn with_empty_streams(mut self, streams: impl IntoIterator<Item = String>) -> Self {
        self.empty_streams.extend(streams);
        self
    }
}

impl fmt::Display for Explanation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(e) = &self.grounding_error {
            return write!(f, "no plan; the task could not be analysed: {e}");
        }
        if self.unreachable_goals.is_empty() {
            write!(
                f,
                "the goal is reachable when deletes are ignored, so the obstacle is \
                 interaction between actions"
            )?;
            match self.states_exhausted {
                Some(n) => write!(f, "; the search exhausted {n} states")?,
                None => write!(f, "; a complete search finds no plan")?,
            }
        } else {
            write!(
                f,
                "the goal cannot be reached even when deletes are ignored; never reachable: {}",
                self.unreachable_goals.join(", ")
            )?;
        }
        if !self.dead_actions.is_empty() {
            write!(f, "\naction schemas that can never fire:")?;
            for d in &self.dead_actions {
                write!(f, "\n  {}: ", d.schema)?;
                match &d.blocker {
                    Blocker::NeverReachable { atom } => {
                        write!(f, "precondition {atom} is never reachable")?
                    }
                    Blocker::NotTogether { atom } => write!(
                        f,
                        "precondition {atom} is never reachable together with the conditions before it"
                    )?,
                    Blocker::OtherConditions => write!(
                        f,
                        "its precondition atoms are reachable, but never with its equalities, \
                         parameter types and negated static facts"
                    )?,
                    Blocker::StaticallyFalse => write!(f, "its precondition is always false")?,
                }
            }
        }
        if !self.empty_streams.is_empty() {
            write!(
                f,
                "\nstreams with no instances: {}",
                self.empty_streams.join(", ")
            )?;
        }
        Ok(())
    }
}

/// Explains why `task` (grounded from `domain` and `problem`) has no plan.
///
/// Stable entry point for the `plan` command: call it when search finds no plan, then add
/// what only the caller knows with [`Explanation::with_states_exhausted`] and
/// [`Explanation::with_empty_streams`]. Grounds the pair again internally to see the static
/// facts and lifted schemas; never fails (a grounding error is reported inside).
pub fn explain_unsolvable(domain: &Domain, problem: &Problem, task: &GroundTask) -> Explanation {
    let analysis = match analyse(domain, problem) {
        Ok(a) => a,
        Err(e) => {
            return Explanation {
                grounding_error: Some(e.to_string()),
                ..Explanation::default()
            };
        }
    };
    Explanation {
        unreachable_goals: unreachable_goals(&analysis.normal, task),
        dead_actions: dead_actions(domain, &analysis, task),
        ..Explanation::default()
    }
}

/// Goal literals outside the delete-relaxed fixpoint of `task`.
fn unreachable_goals(normal: &NormalTask, task: &GroundTask) -> Vec<String> {
    let reached = relaxed_fixpoint(task);
    let name = |id: AtomId| {
        let Some(atom) = task.atoms.get(id.index()) else {
            return format!("atom #{}", id.0);
        };
        // Compiled atoms print as the goal subformula they stand for.
        if atom.predicate.starts_with('@') {
            if let Some(text) = normal
                .preds
                .iter()
                .find(|p| p.name == atom.predicate)
                .and_then(|p| p.origin.as_ref())
                .map(|(file, span)| super::normalize::squash_whitespace(file.slice(*span)))
            {
                return text;
            }
        }
        atom.to_string()
    };
    let mut out: Vec<String> = task
        .goal
        .pos
        .iter()
        .filter(|a| !reached.contains(a.index()))
        .map(|&a| name(a))
        .collect();
    // A negated goal atom that starts true and that no reachable action deletes stays true.
    for &a in &task.goal.neg {
        let derived = task.atoms.get(a.index()).is_some_and(|x| x.derived);
        if derived || !task.init.contains(a.index()) {
            continue;
        }
        let deletable = task.actions.iter().any(|act| {
            act.precondition
                .pos
                .iter()
                .all(|p| reached.contains(p.index()))
                && act.effects.iter().any(|e| {
                    e.del.contains(&a)
                        && e.condition.pos.iter().all(|p| reached.contains(p.index()))
                })
        });
        if !deletable {
            out.push(format!("(not {})", name(a)));
        }
    }
    out
}

/// Atoms reachable from the initial state when deletes and negative conditions are ignored.
fn relaxed_fixpoint(task: &GroundTask) -> StateBits {
    let mut reached = task.init.clone();
    let holds = |c: &super::Conjunction, s: &StateBits| c.pos.iter().all(|a| s.contains(a.index()));
    loop {
        let mut changed = false;
        for action in &task.actions {
            if !holds(&action.precondition, &reached) {
                continue;
            }
            for e in &action.effects {
                if holds(&e.condition, &reached) {
                    for a in &e.add {
                        if !reached.contains(a.index()) {
                            reached.insert(a.index());
                            changed = true;
                        }
                    }
                }
            }
        }
        for ax in task.axiom_layers.iter().flatten() {
            if !reached.contains(ax.head.index()) && holds(&ax.body, &reached) {
                reached.insert(ax.head.index());
                changed = true;
            }
        }
        if !changed {
            return reached;
        }
    }
}

/// The schemas of `domain` without a ground instance in `task`, each with its blocker.
fn dead_actions(domain: &Domain, analysis: &Analysis, task: &GroundTask) -> Vec<DeadAction> {
    let normal = &analysis.normal;
    let facts = &analysis.exploration.facts;
    let mut out = Vec::new();
    for action in &domain.actions {
        let name = action.name.text.as_str();
        if task.actions.iter().any(|a| a.schema == name) {
            continue;
        }
        let impossible = normal.impossible_actions.iter().any(|n| n == name);
        let Some((ai, schema)) = normal
            .actions
            .iter()
            .enumerate()
            .find(|(_, s)| s.name == name && !impossible)
        else {
            out.push(DeadAction {
                schema: name.to_string(),
                blocker: Blocker::StaticallyFalse,
            });
            continue;
        };
        let Some(rule) = analysis
            .map
            .action_rule
            .get(ai)
            .and_then(|&r| analysis.rules.get(r))
        else {
            continue;
        };
        let mut blocker = Blocker::OtherConditions;
        for k in 0..rule.body.len() {
            if matches_prefix(facts, rule, k + 1) {
                continue;
            }
            let Some(atom) = rule.body.get(k) else { break };
            let text = normal.lifted_text(atom, &schema.params);
            let alone = matches_prefix(
                facts,
                &Rule {
                    body: vec![atom.clone()],
                    ..rule.clone()
                },
                1,
            );
            blocker = if alone {
                Blocker::NotTogether { atom: text }
            } else {
                Blocker::NeverReachable { atom: text }
            };
            break;
        }
        out.push(DeadAction {
            schema: name.to_string(),
            blocker,
        });
    }
    out
}

/// True if the first `k` body atoms of `rule` match reachable facts jointly.
fn matches_prefix(facts: &super::reachability::FactTable, rule: &Rule, k: usize) -> bool {
    let prefix = Rule {
        body: rule.body.iter().take(k).cloned().collect(),
        ..rule.clone()
    };
    let mut binding = vec![UNBOUND; prefix.vars.len()];
    let mut remaining: Vec<usize> = (0..prefix.body.len()).collect();
    let mut found = false;
    join_atoms(facts, &prefix, &mut binding, &mut remaining, &mut |_| {
        found = true;
        // One match answers the question.
        false
    });
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::{SourceFile, check_problem, lower_domain, lower_problem};
    use crate::task::ground;

    const DOMAIN: &str = "(define (domain keys)
      (:requirements :typing :negative-preconditions)
      (:types room key)
      (:predicates (at ?r - room) (door ?a ?b - room) (has ?k - key) (fits ?k - key ?r - room)
                   (open ?r - room) (key-in ?k - key ?r - room) (alarm))
      (:action take
        :parameters (?k - key ?r - room)
        :precondition (and (at ?r) (key-in ?k ?r))
        :effect (and (has ?k) (not (key-in ?k ?r))))
      (:action unlock
        :parameters (?k - key ?r - room)
        :precondition (and (has ?k) (fits ?k ?r))
        :effect (open ?r))
      (:action go
        :parameters (?a ?b - room)
        :precondition (and (at ?a) (door ?a ?b) (open ?b) (not (alarm)))
        :effect (and (at ?b) (not (at ?a))))
      (:action trip :parameters () :precondition (and) :effect (alarm)))";

    fn explain(problem: &str) -> Explanation {
        let (d, _) = lower_domain(&SourceFile::new("d.pddl", DOMAIN)).unwrap();
        let (p, _) = lower_problem(&SourceFile::new("p.pddl", problem)).unwrap();
        check_problem(&d, &p).unwrap();
        let task = ground(&d, &p).unwrap();
        explain_unsolvable(&d, &p, &task)
    }

    #[test]
    fn names_unreachable_goal_atoms_and_the_blocking_precondition() {
        // The only key lies in the vault, which needs the key: nothing is ever unlocked.
        let e = explain(
            "(define (problem p) (:domain keys)
              (:objects hall vault - room k - key)
              (:init (at hall) (door hall vault) (key-in k vault) (fits k vault))
              (:goal (at vault)))",
        );
        assert_eq!(e.unreachable_goals, ["(at vault)"]);
        assert!(!e.goal_relaxed_reachable());
        let by_schema: Vec<(&str, &Blocker)> = e
            .dead_actions
            .iter()
            .map(|d| (d.schema.as_str(), &d.blocker))
            .collect();
        assert_eq!(
            by_schema,
            [
                (
                    "take",
                    &Blocker::NotTogether {
                        atom: "(key-in ?k ?r)".into()
                    }
                ),
                (
                    "unlock",
                    &Blocker::NeverReachable {
                        atom: "(has ?k)".into()
                    }
                ),
                (
                    "go",
                    &Blocker::NeverReachable {
                        atom: "(open ?b)".into()
                    }
                ),
            ]
        );
        let text = e.to_string();
        assert!(text.contains("never reachable: (at vault)"), "{text}");
        assert!(
            text.contains("unlock: precondition (has ?k) is never reachable"),
            "{text}"
        );
    }

    #[test]
    fn relaxed_reachable_goal_points_at_interaction() {
        // The goal is reachable ignoring the negative precondition (not (alarm)); the alarm
        // is on from the start and nothing switches it off.
        let e = explain(
            "(define (problem p) (:domain keys)
              (:objects hall vault - room k - key)
              (:init (at hall) (door hall vault) (key-in k hall) (fits k vault) (alarm))
              (:goal (at vault)))",
        )
        .with_states_exhausted(4)
        .with_empty_streams(["sample-grasp".to_string()]);
        assert!(e.goal_relaxed_reachable());
        assert!(e.dead_actions.is_empty());
        let text = e.to_string();
        assert!(
            text.starts_with(
                "the goal is reachable when deletes are ignored, so the obstacle is \
                 interaction between actions; the search exhausted 4 states"
            ),
            "{text}"
        );
        assert!(
            text.ends_with("streams with no instances: sample-grasp"),
            "{text}"
        );
    }
}
