//! Grounding: a lowered domain and problem become a [`GroundTask`].
//!
//! The pipeline: [normalise](super::normalize) (NNF, quantifiers, fresh derived predicates,
//! flattened effects) → [stratify](super::axioms) the derived predicates → explore
//! [relaxed reachability](super::reachability) from the initial state, instantiating only
//! the actions and axioms whose positive conditions can be reached → [number the reachable
//! atoms and build the actions](super::instantiate), sorted by name so the same input
//! always gives the same task.

use std::sync::Arc;

use crate::pddl::ast::{Domain, Problem};
use crate::pddl::source::Location;

use super::axioms::stratify;
use super::error::GroundError;
use super::ground_task::GroundTask;
use super::instantiate::{RuleMap, build_task};
use super::normalize::{NormalTask, normalize};
use super::reachability::{Exploration, FACT_LIMIT, Rule, explore};

/// Grounds `domain` bound to `problem`.
///
/// Only relaxed-reachable actions and axioms are instantiated; static atoms are evaluated and
/// removed; every condition of the result is a conjunction of literals. Action costs are the
/// `(increase (total-cost) ...)` amounts when the problem has `(:metric minimize
/// (total-cost))` and 1 otherwise.
///
/// # Errors
/// A [`GroundError`] (with the file location) for undefined cost values, negative costs,
/// cost increases under `when`/`forall`, derived predicates in effects or `:init`,
/// unstratifiable axioms, unknown objects or unbound variables, and instance counts beyond
/// the built-in limits.
pub fn ground(domain: &Domain, problem: &Problem) -> Result<GroundTask, GroundError> {
    Ok(analyse(domain, problem)?.task)
}

/// Everything grounding computed, kept for explanations.
#[derive(Debug)]
pub(crate) struct Analysis {
    /// The normalised task.
    pub normal: NormalTask,
    /// The rules explored.
    pub rules: Vec<Rule>,
    /// Which rule is which.
    pub map: RuleMap,
    /// The reachable facts and instances.
    pub exploration: Exploration,
    /// The ground task.
    pub task: GroundTask,
}

/// Runs the whole grounding pipeline and keeps the intermediate results.
pub(crate) fn analyse(domain: &Domain, problem: &Problem) -> Result<Analysis, GroundError> {
    let normal = normalize(domain, problem)?;
    let strata = stratify(&normal)?;
    let (rules, map) = build_rules(&normal);
    let init = normal.init.iter().map(|(p, args)| {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(*p);
        key.extend_from_slice(args);
        key
    });
    let exploration = explore(&rules, init).map_err(|_| GroundError::TooManyInstances {
        what: "the reachable facts and actions".to_string(),
        limit: FACT_LIMIT,
        location: Location {
            file: Arc::clone(&problem.file),
            span: problem.name.span,
        },
    })?;
    let task = build_task(&normal, &rules, &map, &exploration, &strata)?;
    Ok(Analysis {
        normal,
        rules,
        map,
        exploration,
        task,
    })
}

/// One rule per action (firing its unconditional adds), one per other effect (its
/// condition's atoms join the precondition's) and one per axiom.
fn build_rules(normal: &NormalTask) -> (Vec<Rule>, RuleMap) {
    let mut rules = Vec::new();
    let mut map = RuleMap::default();
    for action in &normal.actions {
        let vars: Vec<_> = action.params.iter().map(|v| Arc::clone(&v.domain)).collect();
        let pre = &action.precondition;
        let mut heads = Vec::new();
        let mut effect_rules = Vec::new();
        let action_rule = rules.len();
        rules.push(Rule {
            vars: vars.clone(),
            body: pre.pos.clone(),
            eq: pre.eq.clone(),
            neq: pre.neq.clone(),
            heads: Vec::new(),
            record: Some(vars.len()),
        });
        for effect in &action.effects {
            let c = &effect.condition;
            let simple =
                effect.vars.is_empty() && c.pos.is_empty() && c.eq.is_empty() && c.neq.is_empty();
            if simple {
                heads.extend(effect.add.iter().cloned());
                effect_rules.push(None);
                continue;
            }
            let mut all_vars = vars.clone();
            all_vars.extend(effect.vars.iter().map(|v| Arc::clone(&v.domain)));
            effect_rules.push(Some(rules.len()));
            rules.push(Rule {
                vars: all_vars,
                body: pre.pos.iter().chain(&c.pos).cloned().collect(),
                eq: pre.eq.iter().chain(&c.eq).copied().collect(),
                neq: pre.neq.iter().chain(&c.neq).copied().collect(),
                heads: effect.add.clone(),
                record: None,
            });
        }
        if let Some(rule) = rules.get_mut(action_rule) {
            rule.heads = heads;
        }
        map.action_rule.push(action_rule);
        map.effect_rule.push(effect_rules);
    }
    for axiom in &normal.axioms {
        map.axiom_rule.push(rules.len());
        rules.push(Rule {
            vars: axiom.vars.iter().map(|v| Arc::clone(&v.domain)).collect(),
            body: axiom.body.pos.clone(),
            eq: axiom.body.eq.clone(),
            neq: axiom.body.neq.clone(),
            heads: vec![axiom.head.clone()],
            record: Some(axiom.vars.len()),
        });
    }
    (rules, map)
}
