//! Grounding: a lowered domain and problem become a [`GroundTask`].
//!
//! The pipeline: normalise (negation normal form, quantifiers, fresh derived predicates,
//! flattened effects) → stratify the derived predicates → explore relaxed reachability from
//! the initial state, instantiating only the actions and axioms whose positive conditions
//! can be reached → number the reachable atoms and build the actions, sorted by name so the
//! same input always gives the same task.

use std::sync::Arc;

use crate::pddl::ast::{Domain, Problem};
use crate::pddl::source::Location;

use super::axioms::stratify;
use super::error::GroundError;
use super::ground_task::GroundTask;
use super::instantiate::{RuleMap, build_task};
use super::normalize::{LiftedAtom, NormalTask, PredKind, normalize};
use super::reachability::{Exploration, ExploreLimits, LimitExceeded, Rule, explore_within};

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

/// Bounds grounding checks while it works.
#[derive(Clone, Copy, Debug)]
pub struct GroundLimits {
    /// Most reachable facts, and most ground actions and axioms (default 20 million).
    pub max_instances: usize,
    /// Most memory by grounding's own estimate, bytes (default 1 GiB).
    pub memory_bytes: usize,
    /// When to give up (default: never).
    pub deadline: Option<std::time::Instant>,
}

impl Default for GroundLimits {
    fn default() -> Self {
        let explore = ExploreLimits::default();
        GroundLimits {
            max_instances: explore.max_facts,
            memory_bytes: explore.memory,
            deadline: None,
        }
    }
}

/// [`ground`] within `limits`: the relaxed exploration stops at the binding that reaches
/// one, so a task too large to ground costs a bounded amount of work and memory.
pub fn ground_within(
    domain: &Domain,
    problem: &Problem,
    limits: &GroundLimits,
) -> Result<GroundTask, GroundError> {
    Ok(analyse_within(domain, problem, limits)?.task)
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
    analyse_within(domain, problem, &GroundLimits::default())
}

/// [`analyse`] within `limits`.
pub(crate) fn analyse_within(
    domain: &Domain,
    problem: &Problem,
    limits: &GroundLimits,
) -> Result<Analysis, GroundError> {
    let normal = normalize(domain, problem)?;
    let strata = stratify(&normal)?;
    let (rules, map) = build_rules(&normal);
    let init = normal.init.iter().map(|(p, args)| {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(*p);
        key.extend_from_slice(args);
        key
    });
    let explore_limits = ExploreLimits {
        max_facts: limits.max_instances,
        memory: limits.memory_bytes,
        deadline: limits.deadline,
    };
    let location = || Location {
        file: Arc::clone(&problem.file),
        span: problem.name.span,
    };
    let exploration = explore_within(&rules, init, &explore_limits).map_err(|cut| match cut {
        LimitExceeded::Instances => GroundError::TooManyInstances {
            what: "the reachable facts and actions".to_string(),
            limit: limits.max_instances,
            location: location(),
        },
        LimitExceeded::Memory => GroundError::MemoryBudget {
            bytes: limits.memory_bytes,
            location: location(),
        },
        LimitExceeded::Time => GroundError::TimeLimit {
            location: location(),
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
        let vars: Vec<_> = action
            .params
            .iter()
            .map(|v| Arc::clone(&v.domain))
            .collect();
        let pre = &action.precondition;
        let mut heads = Vec::new();
        let mut effect_rules = Vec::new();
        let action_rule = rules.len();
        rules.push(Rule {
            vars: vars.clone(),
            body: pre.pos.clone(),
            eq: pre.eq.clone(),
            neq: pre.neq.clone(),
            forbidden: static_atoms(normal, &pre.neg),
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
                forbidden: static_atoms(normal, &pre.neg)
                    .into_iter()
                    .chain(static_atoms(normal, &c.neg))
                    .collect(),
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
            forbidden: static_atoms(normal, &axiom.body.neg),
            heads: vec![axiom.head.clone()],
            record: Some(axiom.vars.len()),
        });
    }
    (rules, map)
}

/// The atoms of `atoms` whose predicate is static.
fn static_atoms(normal: &NormalTask, atoms: &[LiftedAtom]) -> Vec<LiftedAtom> {
    atoms
        .iter()
        .filter(|a| normal.pred_kind(a.pred) == PredKind::Static)
        .cloned()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::{SourceFile, check_problem, lower_domain, lower_problem};
    use crate::task::GroundTask;

    fn task_of(domain: &str, problem: &str) -> Result<GroundTask, GroundError> {
        let (d, p) = parse(domain, problem);
        ground(&d, &p)
    }

    fn parse(domain: &str, problem: &str) -> (Domain, Problem) {
        let (d, _) = lower_domain(&SourceFile::new("d.pddl", domain)).unwrap();
        let (p, _) = lower_problem(&SourceFile::new("p.pddl", problem)).unwrap();
        check_problem(&d, &p).unwrap();
        (d, p)
    }

    fn action<'t>(task: &'t GroundTask, pddl: &str) -> &'t crate::task::GroundAction {
        task.actions
            .iter()
            .find(|a| a.pddl() == pddl)
            .unwrap_or_else(|| panic!("no ground action {pddl}"))
    }

    fn atoms(task: &GroundTask, ids: &[crate::task::AtomId]) -> Vec<String> {
        ids.iter()
            .map(|a| task.atoms[a.index()].to_string())
            .collect()
    }

    const ROOMS: &str = "(define (domain rooms)
      (:requirements :adl)
      (:types room key)
      (:predicates (at ?r - room) (door ?a ?b - room) (locked ?r - room) (has ?k - key)
                   (opens ?k - key ?r - room) (lit ?r - room))
      (:action go
        :parameters (?a ?b - room)
        :precondition (and (at ?a) (door ?a ?b) (not (locked ?b)))
        :effect (and (at ?b) (not (at ?a))))
      (:action unlock
        :parameters (?r - room)
        :precondition (exists (?k - key) (and (has ?k) (opens ?k ?r)))
        :effect (not (locked ?r)))
      (:action light-all
        :parameters ()
        :precondition (forall (?r - room) (not (locked ?r)))
        :effect (forall (?r - room) (lit ?r))))";

    const ROOMS_PROBLEM: &str = "(define (problem p)
      (:domain rooms)
      (:objects hall study attic - room k1 - key)
      (:init (at hall) (door hall study) (door study hall) (door study attic)
             (locked study) (locked attic) (has k1) (opens k1 study))
      (:goal (at study)))";

    #[test]
    fn static_atoms_are_pruned_and_unreachable_instances_dropped() {
        let task = task_of(ROOMS, ROOMS_PROBLEM).unwrap();
        let names: Vec<String> = task.actions.iter().map(|a| a.pddl()).collect();
        // `door` is static: only the three doors give `go` instances; `(go attic ...)`
        // needs `(at attic)`, which is reachable only if attic can be unlocked (it cannot).
        assert_eq!(
            names,
            [
                "(go hall study)",
                "(go study attic)",
                "(go study hall)",
                "(light-all)",
                "(unlock study)"
            ]
        );
        assert!(
            task.atoms
                .iter()
                .all(|a| a.predicate != "door" && a.predicate != "opens")
        );
        let go = action(&task, "(go hall study)");
        assert_eq!(atoms(&task, &go.precondition.pos), ["(at hall)"]);
        assert_eq!(atoms(&task, &go.precondition.neg), ["(locked study)"]);
        // No key opens the attic: the existential is unreachable, so no instance.
        assert!(task.actions.iter().all(|a| a.pddl() != "(unlock attic)"));
    }

    #[test]
    fn existential_preconditions_become_derived_atoms_and_foralls_expand() {
        let task = task_of(ROOMS, ROOMS_PROBLEM).unwrap();
        let unlock = action(&task, "(unlock study)");
        let pre = atoms(&task, &unlock.precondition.pos);
        assert_eq!(pre.len(), 1);
        assert!(pre[0].starts_with("(@exists"), "{pre:?}");
        assert!(task.atoms[unlock.precondition.pos[0].index()].derived);
        // forall (?r) (not (locked ?r)): one negative literal per room that can be locked.
        let light = action(&task, "(light-all)");
        assert_eq!(
            atoms(&task, &light.precondition.neg),
            ["(locked attic)", "(locked study)"]
        );
        // forall in the effect: one add per room.
        assert_eq!(
            atoms(&task, &light.effects[0].add),
            ["(lit attic)", "(lit hall)", "(lit study)"]
        );
        let state = task.initial_state();
        assert!(task.applicable(unlock, &state));
        assert!(!task.applicable(light, &state));
    }

    #[test]
    fn disjunction_and_implication_compile_to_axioms() {
        let domain = "(define (domain d)
          (:requirements :adl)
          (:predicates (p) (q) (r) (done))
          (:action set-p :parameters () :precondition (and) :effect (p))
          (:action set-q :parameters () :precondition (and) :effect (q))
          (:action act
            :parameters ()
            :precondition (and (or (p) (q)) (imply (r) (p)))
            :effect (done)))";
        let with_r = "(define (problem x) (:domain d) (:init (r)) (:goal (done)))";
        let task = task_of(domain, with_r).unwrap();
        assert!(task.has_axioms());
        let act = action(&task, "(act)");
        assert!(
            act.precondition
                .pos
                .iter()
                .all(|a| task.atoms[a.index()].derived)
        );
        let after_q = task.apply(action(&task, "(set-q)"), &task.initial_state());
        // (r) is static and true, so the implication needs (p).
        assert!(!task.applicable(act, &after_q));
        let after_pq = task.apply(action(&task, "(set-p)"), &after_q);
        assert!(task.applicable(act, &after_pq));

        let without_r = "(define (problem x) (:domain d) (:init) (:goal (done)))";
        let task = task_of(domain, without_r).unwrap();
        let act = action(&task, "(act)");
        assert!(!task.applicable(act, &task.initial_state()));
        let after_q = task.apply(action(&task, "(set-q)"), &task.initial_state());
        assert!(task.applicable(act, &after_q));
    }

    #[test]
    fn negative_cycle_through_derived_predicates_is_an_error_naming_it() {
        let domain = "(define (domain d)
          (:requirements :adl :derived-predicates)
          (:predicates (a) (b) (base))
          (:derived (a) (and (base) (not (b))))
          (:derived (b) (not (a)))
          (:action noop :parameters () :precondition (a) :effect (base)))";
        let problem = "(define (problem x) (:domain d) (:init) (:goal (a)))";
        let err = task_of(domain, problem).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, GroundError::Unstratifiable { .. }), "{msg}");
        assert!(msg.contains("`a`") && msg.contains("`b`"), "{msg}");
        assert!(msg.starts_with("d.pddl:"), "{msg}");
    }

    #[test]
    fn stratified_negation_puts_layers_in_order() {
        let domain = "(define (domain d)
          (:requirements :adl :derived-predicates)
          (:types n)
          (:predicates (edge ?x ?y - n) (reach ?x - n) (cut ?x - n) (start ?x - n) (go))
          (:derived (reach ?x - n) (or (start ?x) (exists (?y - n) (and (reach ?y) (edge ?y ?x)))))
          (:derived (cut ?x - n) (not (reach ?x)))
          (:action toggle :parameters () :precondition (and) :effect (go)))";
        let problem = "(define (problem x) (:domain d) (:objects u v w - n)
          (:init (start u) (edge u v)) (:goal (and (reach v) (cut w))))";
        let task = task_of(domain, problem).unwrap();
        assert!(task.axiom_layers.len() >= 2);
        let state = task.initial_state();
        assert!(task.is_goal(&state));
    }

    const COSTS: &str = "(define (domain c)
      (:requirements :typing :action-costs)
      (:types place)
      (:predicates (at ?p - place) (road ?a ?b - place))
      (:functions (total-cost) (len ?a ?b - place))
      (:action drive
        :parameters (?a ?b - place)
        :precondition (and (at ?a) (road ?a ?b))
        :effect (and (at ?b) (not (at ?a)) (increase (total-cost) (len ?a ?b))))
      (:action honk :parameters () :precondition (and)
        :effect (increase (total-cost) 2)))";

    #[test]
    fn costs_come_from_init_values_and_metric() {
        let problem = "(define (problem p) (:domain c) (:objects x y - place)
          (:init (at x) (road x y) (= (len x y) 7) (= (total-cost) 0))
          (:goal (at y)) (:metric minimize (total-cost)))";
        let task = task_of(COSTS, problem).unwrap();
        assert!(task.has_costs);
        assert_eq!(action(&task, "(drive x y)").cost, 7.0);
        assert_eq!(action(&task, "(honk)").cost, 2.0);
        // Without the metric every action costs one.
        let unit = problem.replace("(:metric minimize (total-cost))", "");
        let task = task_of(COSTS, &unit).unwrap();
        assert!(!task.has_costs);
        assert!(task.actions.iter().all(|a| a.cost == 1.0));
    }

    #[test]
    fn missing_cost_value_names_the_function_and_action() {
        let problem = "(define (problem p) (:domain c) (:objects x y - place)
          (:init (at x) (road x y) (road y x) (= (len x y) 7) (= (total-cost) 0))
          (:goal (at y)) (:metric minimize (total-cost)))";
        let err = task_of(COSTS, problem).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, GroundError::MissingCostValue { .. }), "{msg}");
        assert!(
            msg.contains("(len y x)") && msg.contains("(drive y x)"),
            "{msg}"
        );
    }

    #[test]
    fn unreachable_goal_atoms_stay_in_the_goal() {
        let problem = "(define (problem p) (:domain c) (:objects x y z - place)
          (:init (at x) (road x y) (= (len x y) 1))
          (:goal (and (at z) (road y x))))";
        let task = task_of(COSTS, problem).unwrap();
        assert_eq!(atoms(&task, &task.goal.pos), ["(at z)", "(road y x)"]);
        assert!(!task.is_goal(&task.initial_state()));
    }

    /// PDDLStream's continuous_tamp `place`: a universal quantifier over untyped variables
    /// whose body is a disjunction. Expanded per assignment, each disjunction axiom ranged
    /// over every object for the action's variables: 70⁴ bindings, past the instance limit.
    #[test]
    fn a_universal_quantifier_over_a_disjunction_of_untyped_variables_grounds_without_every_binding()
     {
        let domain = "(define (domain d) (:requirements :adl)
          (:predicates (pose ?b ?p) (at ?b ?p) (cfree ?b ?p ?o ?q) (placed ?b))
          (:action place :parameters (?b ?p)
            :precondition (and (pose ?b ?p)
              (forall (?o ?q) (imply (and (pose ?o ?q) (at ?o ?q)) (cfree ?b ?p ?o ?q))))
            :effect (placed ?b)))";
        let padding: String = (0..64).map(|i| format!(" x{i}")).collect();
        let search = |cfree: &str| {
            let problem = format!(
                "(define (problem p) (:domain d) (:objects a c p1 p2 p3{padding})
                  (:init (pose a p1) (pose a p2) (pose c p3) (at c p3) {cfree})
                  (:goal (placed a)))"
            );
            let task = task_of(domain, &problem).unwrap_or_else(|e| panic!("{e}"));
            let config = crate::search::SearchConfig::default();
            let result = crate::search::search(&task, &config).unwrap();
            result
                .plans
                .first()
                .map(|plan| plan.pddl(&task))
                .unwrap_or_default()
        };
        assert_eq!(search("(cfree a p2 c p3)"), ["(place a p2)"]);
        // c at p3 collides with every pose of a: no placement holds.
        assert!(search("").is_empty());
    }

    #[test]
    fn grounding_is_deterministic() {
        let a = task_of(ROOMS, ROOMS_PROBLEM).unwrap();
        let b = task_of(ROOMS, ROOMS_PROBLEM).unwrap();
        assert_eq!(a.atoms, b.atoms);
        assert_eq!(a.actions, b.actions);
        assert_eq!(a.axiom_layers, b.axiom_layers);
        let mut sorted = a.atoms.clone();
        sorted.sort_by(|x, y| x.predicate.cmp(&y.predicate).then(x.args.cmp(&y.args)));
        assert_eq!(sorted, a.atoms);
    }
}
