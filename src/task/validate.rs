//! Plan validation by simulating the lifted semantics, independent of grounding.
//!
//! Each step is checked against the action schema (name, arity, objects and their types),
//! its precondition evaluated on the current state with derived predicates recomputed by a
//! stratified fixpoint, and its effects applied with conditional effects evaluated in the
//! state before the step. Failures name the step and the innermost false literal, e.g.
//! `step 3 (unstack a b): precondition (clear a) is false`.

use std::collections::{HashMap, HashSet};
use std::fmt;

use crate::pddl::ast::{
    Action, Condition, ConditionKind, CostExpr, DerivedPredicate, Domain, Effect, EffectKind,
    Metric, Parameter, Problem, Term, TypeRef,
};
use crate::pddl::types::Universe;

use super::plan_file::{Plan, PlanStep};

/// The result of validating a plan.
#[derive(Clone, Debug, PartialEq)]
pub enum ValidationReport {
    /// Every step applies and the goal holds at the end.
    Valid {
        /// Total cost: summed `total-cost` increases for problems with the metric, the
        /// number of steps otherwise.
        cost: f64,
        /// Number of steps.
        length: usize,
    },
    /// The first reason the plan fails.
    Invalid(PlanFailure),
}

impl ValidationReport {
    /// True for a valid plan.
    pub fn is_valid(&self) -> bool {
        matches!(self, ValidationReport::Valid { .. })
    }

    /// The cost of a valid plan.
    pub fn cost(&self) -> Option<f64> {
        match self {
            ValidationReport::Valid { cost, .. } => Some(*cost),
            ValidationReport::Invalid(_) => None,
        }
    }

    /// Why the plan is invalid.
    pub fn failure(&self) -> Option<&PlanFailure> {
        match self {
            ValidationReport::Valid { .. } => None,
            ValidationReport::Invalid(f) => Some(f),
        }
    }
}

impl fmt::Display for ValidationReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValidationReport::Valid { cost, .. } => write!(f, "valid, cost {}", format_cost(*cost)),
            ValidationReport::Invalid(failure) => write!(f, "{failure}"),
        }
    }
}

/// A cost without a trailing `.0` when it is a whole number.
pub fn format_cost(cost: f64) -> String {
    if cost.fract() == 0.0 && cost.abs() < 1e15 {
        format!("{}", cost as i64)
    } else {
        format!("{cost}")
    }
}

/// Where and why a plan fails.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanFailure {
    /// The failing step (`None` when the steps apply but the goal does not hold, or the
    /// domain's axioms cannot be evaluated).
    pub step: Option<FailedStep>,
    /// Why.
    pub reason: FailureReason,
}

/// The step at which a plan fails.
#[derive(Clone, Debug, PartialEq)]
pub struct FailedStep {
    /// 1-based position in the plan.
    pub index: usize,
    /// The step as written.
    pub step: PlanStep,
}

/// Why a plan fails.
#[derive(Clone, Debug, PartialEq)]
pub enum FailureReason {
    /// No action schema has this name.
    UnknownAction {
        /// The name in the plan.
        action: String,
    },
    /// The step has the wrong number of arguments.
    WrongArity {
        /// The schema.
        action: String,
        /// Its parameter count.
        expected: usize,
        /// The step's argument count.
        found: usize,
    },
    /// An argument is not an object of the problem (or a domain constant).
    UnknownObject {
        /// The argument.
        object: String,
        /// 1-based argument position.
        position: usize,
    },
    /// An argument is not of its parameter's type.
    WrongType {
        /// The argument.
        object: String,
        /// 1-based argument position.
        position: usize,
        /// The parameter, with `?`.
        parameter: String,
        /// The parameter's type.
        expected: String,
    },
    /// The precondition is false; `literal` is the innermost false part, ground.
    PreconditionFalse {
        /// E.g. `(clear a)` or `(not (holding b))`.
        literal: String,
    },
    /// The step's cost needs a function value the problem does not define.
    UndefinedCost {
        /// The ground function term.
        function: String,
    },
    /// After the last step the goal is false; the false goal conjuncts, ground.
    GoalUnsatisfied {
        /// Number of steps applied.
        after: usize,
        /// The false goal parts.
        literals: Vec<String>,
    },
    /// The derived predicates cannot be evaluated (negative cycle).
    Unstratifiable {
        /// A derived predicate on the cycle.
        predicate: String,
    },
}

impl fmt::Display for PlanFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(s) = &self.step {
            write!(f, "step {} {}: ", s.index, s.step)?;
        }
        write!(f, "{}", self.reason)
    }
}

impl fmt::Display for FailureReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FailureReason::UnknownAction { action } => write!(f, "unknown action `{action}`"),
            FailureReason::WrongArity {
                action,
                expected,
                found,
            } => write!(
                f,
                "`{action}` takes {expected} argument{}, found {found}",
                if *expected == 1 { "" } else { "s" }
            ),
            FailureReason::UnknownObject { object, position } => write!(
                f,
                "argument {position} `{object}` is not an object of the problem or domain"
            ),
            FailureReason::WrongType {
                object,
                position,
                parameter,
                expected,
            } => write!(
                f,
                "argument {position} `{object}` is not of type {expected} (parameter {parameter})"
            ),
            FailureReason::PreconditionFalse { literal } => {
                write!(f, "precondition {literal} is false")
            }
            FailureReason::UndefinedCost { function } => write!(
                f,
                "the cost needs {function}, which the problem's :init does not define"
            ),
            FailureReason::GoalUnsatisfied { after, literals } => write!(
                f,
                "goal not satisfied after {after} step{}: {}",
                if *after == 1 { "" } else { "s" },
                literals
                    .iter()
                    .map(|l| format!("{l} is false"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            FailureReason::Unstratifiable { predicate } => write!(
                f,
                "derived predicate `{predicate}` depends on its own negation; \
                 the derived predicates cannot be evaluated"
            ),
        }
    }
}

/// Validates `plan` for `domain` bound to `problem` under the lifted semantics.
pub fn validate(domain: &Domain, problem: &Problem, plan: &Plan) -> ValidationReport {
    match World::checked(domain, problem) {
        Ok(world) => world.run(plan),
        Err(failure) => ValidationReport::Invalid(*failure),
    }
}

/// The facts (derived ones left out) after `plan`'s steps from the initial state, as
/// `(predicate, args)` sorted, without looking at the goal; the first failing step otherwise.
pub fn simulate(
    domain: &Domain,
    problem: &Problem,
    plan: &Plan,
) -> Result<Vec<(String, Vec<String>)>, Box<PlanFailure>> {
    let world = World::checked(domain, problem)?;
    let (state, _) = world.apply_steps(plan)?;
    Ok(world.named_sorted(state.facts.iter()))
}

/// The facts `plan`'s preconditions and the goal rest on, as `(predicate, args)` sorted:
/// each positive atom found true where a step's precondition or the goal was evaluated, the
/// derived ones included together with the facts of the rule instance that derived them,
/// and for a disjunction or existential only the first disjunct or witness that holds.
/// Negative literals rest on no fact. Effect conditions (`when`) are not counted.
///
/// The steps must apply (the first failing one is returned otherwise); the goal need not
/// hold, but only its true parts count.
pub fn supporting_facts(
    domain: &Domain,
    problem: &Problem,
    plan: &Plan,
) -> Result<Vec<(String, Vec<String>)>, Box<PlanFailure>> {
    let world = World::checked(domain, problem)?;
    let mut support = HashSet::new();
    let (state, _) = world.apply_steps_with(plan, Some(&mut support))?;
    world.support(&problem.goal, &mut Vec::new(), &state, &mut support);
    Ok(world.named_sorted(support.iter()))
}

/// Each conjunct of the goal (the goal itself when it is not a conjunction), as written in
/// the problem file, and whether it holds in the initial state.
pub fn goal_conjuncts(
    domain: &Domain,
    problem: &Problem,
) -> Result<Vec<(String, bool)>, Box<PlanFailure>> {
    let world = World::new(domain, problem).map_err(|predicate| {
        Box::new(PlanFailure {
            step: None,
            reason: FailureReason::Unstratifiable { predicate },
        })
    })?;
    let state = world.initial();
    let parts: Vec<&Condition> = match &problem.goal.kind {
        ConditionKind::And(parts) => parts.iter().collect(),
        _ => vec![&problem.goal],
    };
    Ok(parts
        .into_iter()
        .map(|c| {
            let text = problem
                .file
                .slice(c.span)
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ");
            (text, world.holds(c, &mut Vec::new(), &state))
        })
        .collect())
}

/// A positive atom of `condition` — itself, a conjunct, or one inside an existential body
/// that does not rebind `var` — that mentions the variable `var`.
fn positive_atom_with<'c>(
    condition: &'c Condition,
    var: &str,
) -> Option<&'c crate::pddl::ast::Atom> {
    match &condition.kind {
        ConditionKind::Atom(a) => a
            .args
            .iter()
            .any(|t| matches!(t, Term::Variable(v) if v.as_str() == var))
            .then_some(a),
        ConditionKind::And(parts) => parts.iter().find_map(|p| positive_atom_with(p, var)),
        ConditionKind::Exists(params, body) if !params.iter().any(|p| p.var.as_str() == var) => {
            positive_atom_with(body, var)
        }
        _ => None,
    }
}

/// Most condition instances one explanation of a false condition evaluates.
const MAX_FALSITY_WORK: usize = 1 << 20;

/// A ground fact: predicate id then object ids.
type Fact = Box<[u32]>;

/// A state: fluent facts, and the derived facts computed from them.
struct State {
    facts: HashSet<Fact>,
    derived: HashSet<Fact>,
}

/// Variable bindings, innermost last.
type Env<'a> = Vec<(&'a str, u32)>;

/// The domain and problem prepared for simulation.
struct World<'a> {
    domain: &'a Domain,
    problem: &'a Problem,
    universe: Universe,
    objects: HashMap<&'a str, u32>,
    names: Vec<String>,
    preds: HashMap<String, u32>,
    derived_preds: HashSet<u32>,
    /// Derived rules grouped by stratum, lowest first.
    strata: Vec<Vec<&'a DerivedPredicate>>,
    init_values: HashMap<(String, Vec<u32>), f64>,
    has_costs: bool,
}

impl<'a> World<'a> {
    /// Prepares the simulation; `Err` names a derived predicate on a negative cycle.
    fn new(domain: &'a Domain, problem: &'a Problem) -> Result<World<'a>, String> {
        let universe = Universe::new(domain, problem);
        let names: Vec<String> = universe.objects().to_vec();
        let mut objects = HashMap::new();
        for decl in domain.constants.iter().chain(&problem.objects) {
            if let Some(i) = names.iter().position(|n| *n == decl.name.text) {
                objects.entry(decl.name.as_str()).or_insert(i as u32);
            }
        }
        let mut world = World {
            domain,
            problem,
            universe,
            objects,
            names,
            preds: HashMap::new(),
            derived_preds: HashSet::new(),
            strata: Vec::new(),
            init_values: HashMap::new(),
            has_costs: matches!(problem.metric, Some(Metric::MinimizeTotalCost(_))),
        };
        for p in &domain.predicates {
            world.pred(p.name.as_str());
        }
        for d in &domain.derived {
            let id = world.pred(d.predicate.as_str());
            world.derived_preds.insert(id);
        }
        for v in &problem.init_values {
            let args: Option<Vec<u32>> = v
                .function
                .args
                .iter()
                .map(|t| world.objects.get(t.name().as_str()).copied())
                .collect();
            if let Some(args) = args {
                world
                    .init_values
                    .insert((v.function.name.text.clone(), args), v.value);
            }
        }
        world.strata = world.stratify()?;
        Ok(world)
    }

    fn pred(&mut self, name: &str) -> u32 {
        let n = self.preds.len() as u32;
        *self.preds.entry(name.to_string()).or_insert(n)
    }

    fn pred_id(&self, name: &str) -> Option<u32> {
        self.preds.get(name).copied()
    }

    /// Derived rules by stratum: negated derived atoms must come from lower strata.
    fn stratify(&self) -> Result<Vec<Vec<&'a DerivedPredicate>>, String> {
        let derived: HashSet<&str> = self
            .domain
            .derived
            .iter()
            .map(|d| d.predicate.as_str())
            .collect();
        let mut edges: Vec<(&str, &str, bool)> = Vec::new();
        for d in &self.domain.derived {
            let mut uses = Vec::new();
            derived_uses(&d.body, false, &derived, &mut uses);
            edges.extend(
                uses.into_iter()
                    .map(|(q, neg)| (d.predicate.as_str(), q, neg)),
            );
        }
        let mut stratum: HashMap<&str, usize> = derived.iter().map(|&p| (p, 0)).collect();
        let limit = derived.len();
        loop {
            let mut changed = false;
            for &(head, dep, strict) in &edges {
                let need = stratum.get(dep).copied().unwrap_or(0) + usize::from(strict);
                if let Some(s) = stratum.get_mut(head) {
                    if *s < need {
                        if need > limit {
                            return Err(head.to_string());
                        }
                        *s = need;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let top = stratum.values().copied().max().unwrap_or(0);
        let mut layers: Vec<Vec<&DerivedPredicate>> = vec![Vec::new(); top + 1];
        for d in &self.domain.derived {
            let s = stratum.get(d.predicate.as_str()).copied().unwrap_or(0);
            if let Some(layer) = layers.get_mut(s) {
                layer.push(d);
            }
        }
        Ok(layers)
    }

    fn run(&self, plan: &Plan) -> ValidationReport {
        let (state, total) = match self.apply_steps(plan) {
            Ok(done) => done,
            Err(failure) => return ValidationReport::Invalid(*failure),
        };
        if !self.holds(&self.problem.goal, &mut Vec::new(), &state) {
            let mut literals = Vec::new();
            self.goal_failures(&self.problem.goal, &state, &mut literals);
            return ValidationReport::Invalid(PlanFailure {
                step: None,
                reason: FailureReason::GoalUnsatisfied {
                    after: plan.steps.len(),
                    literals,
                },
            });
        }
        ValidationReport::Valid {
            cost: total,
            length: plan.steps.len(),
        }
    }

    /// The initial state, derived facts completed.
    fn initial(&self) -> State {
        let mut state = State {
            facts: HashSet::new(),
            derived: HashSet::new(),
        };
        for atom in &self.problem.init {
            if let Some(f) = self.fact(&atom.predicate.text, &atom.args, &Vec::new()) {
                state.facts.insert(f);
            }
        }
        self.derive(&mut state);
        state
    }

    /// The state after `plan`'s steps and their total cost, or the first failing step.
    fn apply_steps(&self, plan: &Plan) -> Result<(State, f64), Box<PlanFailure>> {
        self.apply_steps_with(plan, None)
    }

    /// [`World::apply_steps`], adding to `support` what each precondition rests on.
    fn apply_steps_with(
        &self,
        plan: &Plan,
        mut support: Option<&mut HashSet<Fact>>,
    ) -> Result<(State, f64), Box<PlanFailure>> {
        let mut state = self.initial();
        let mut total = 0.0;
        for (k, step) in plan.steps.iter().enumerate() {
            let fail = |reason| {
                Box::new(PlanFailure {
                    step: Some(FailedStep {
                        index: k + 1,
                        step: step.clone(),
                    }),
                    reason,
                })
            };
            let Some(action) = self
                .domain
                .actions
                .iter()
                .find(|a| a.name.text == step.action)
            else {
                return Err(fail(FailureReason::UnknownAction {
                    action: step.action.clone(),
                }));
            };
            let env = self.bind(action, step).map_err(fail)?;
            if let Some(literal) = self.failure(&action.precondition, &env, &state) {
                return Err(fail(FailureReason::PreconditionFalse { literal }));
            }
            let mut env = env;
            if let Some(support) = support.as_deref_mut() {
                self.support(&action.precondition, &mut env, &state, support);
            }
            let mut changes = Changes::default();
            self.collect(&action.effect, &mut env, &state, &mut changes)
                .map_err(fail)?;
            for d in &changes.del {
                state.facts.remove(d);
            }
            for a in changes.add {
                state.facts.insert(a);
            }
            self.derive(&mut state);
            total += if self.has_costs { changes.cost } else { 1.0 };
        }
        Ok((state, total))
    }

    /// A fact as its predicate and argument names.
    /// [`World::new`], its failure as the plan's (no step: the domain itself).
    fn checked(domain: &'a Domain, problem: &'a Problem) -> Result<World<'a>, Box<PlanFailure>> {
        World::new(domain, problem).map_err(|predicate| {
            Box::new(PlanFailure {
                step: None,
                reason: FailureReason::Unstratifiable { predicate },
            })
        })
    }

    /// `facts` as `(predicate, args)`, sorted.
    fn named_sorted<'f>(
        &self,
        facts: impl Iterator<Item = &'f Fact>,
    ) -> Vec<(String, Vec<String>)> {
        let mut named: Vec<(String, Vec<String>)> = facts.filter_map(|f| self.named(f)).collect();
        named.sort();
        named
    }

    fn named(&self, fact: &Fact) -> Option<(String, Vec<String>)> {
        let (&p, args) = fact.split_first()?;
        let predicate = self
            .preds
            .iter()
            .find(|(_, id)| **id == p)
            .map(|(name, _)| name.clone())?;
        let args = args
            .iter()
            .map(|&o| self.names.get(o as usize).cloned())
            .collect::<Option<Vec<String>>>()?;
        Some((predicate, args))
    }

    /// Binds the action's parameters to the step's arguments, checking objects and types.
    fn bind(&self, action: &'a Action, step: &PlanStep) -> Result<Env<'a>, FailureReason> {
        if action.params.len() != step.args.len() {
            return Err(FailureReason::WrongArity {
                action: action.name.text.clone(),
                expected: action.params.len(),
                found: step.args.len(),
            });
        }
        let mut env = Vec::with_capacity(action.params.len());
        for (i, (param, arg)) in action.params.iter().zip(&step.args).enumerate() {
            let Some(&o) = self.objects.get(arg.as_str()) else {
                return Err(FailureReason::UnknownObject {
                    object: arg.clone(),
                    position: i + 1,
                });
            };
            if !self.universe.is_of_type(arg, &param.ty) {
                return Err(FailureReason::WrongType {
                    object: arg.clone(),
                    position: i + 1,
                    parameter: param.var.text.clone(),
                    expected: type_text(&param.ty),
                });
            }
            env.push((param.var.as_str(), o));
        }
        Ok(env)
    }

    fn object_of(&self, t: &Term, env: &Env<'_>) -> Option<u32> {
        match t {
            Term::Variable(v) => env
                .iter()
                .rev()
                .find(|(n, _)| *n == v.as_str())
                .map(|&(_, o)| o),
            Term::Constant(c) => self.objects.get(c.as_str()).copied(),
        }
    }

    fn fact(&self, pred: &str, args: &[Term], env: &Env<'_>) -> Option<Fact> {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(self.pred_id(pred)?);
        for t in args {
            key.push(self.object_of(t, env)?);
        }
        Some(key.into())
    }

    fn holds(&self, c: &'a Condition, env: &mut Env<'a>, state: &State) -> bool {
        match &c.kind {
            ConditionKind::True => true,
            ConditionKind::Atom(a) => {
                let Some(f) = self.fact(&a.predicate.text, &a.args, env) else {
                    return false;
                };
                if f.first().is_some_and(|p| self.derived_preds.contains(p)) {
                    state.derived.contains(&f)
                } else {
                    state.facts.contains(&f)
                }
            }
            ConditionKind::Equal(a, b) => match (self.object_of(a, env), self.object_of(b, env)) {
                (Some(x), Some(y)) => x == y,
                _ => false,
            },
            ConditionKind::Not(inner) => !self.holds(inner, env, state),
            ConditionKind::And(cs) => cs.iter().all(|x| self.holds(x, env, state)),
            ConditionKind::Or(cs) => cs.iter().any(|x| self.holds(x, env, state)),
            ConditionKind::Imply(a, b) => !self.holds(a, env, state) || self.holds(b, env, state),
            ConditionKind::Exists(ps, body) => self.quantify_where(
                ps,
                Some((body, state)),
                env,
                &mut |w, env| w.holds(body, env, state),
                true,
            ),
            ConditionKind::Forall(ps, body) => {
                !self.quantify(ps, env, &mut |w, env| !w.holds(body, env, state), true)
            }
        }
    }

    /// The rules deriving `predicate` with their parameters bound to the derived fact `f`'s
    /// arguments.
    fn rule_instances(&self, predicate: &str, f: &Fact) -> Vec<(&'a DerivedPredicate, Env<'a>)> {
        self.strata
            .iter()
            .flatten()
            .filter(|rule| rule.predicate.text == predicate && rule.params.len() + 1 == f.len())
            .map(|rule| {
                let bound = rule
                    .params
                    .iter()
                    .map(|p| p.var.as_str())
                    .zip(f.iter().skip(1).copied())
                    .collect();
                (*rule, bound)
            })
            .collect()
    }

    /// Adds to `out` the facts that `c`, true under `env` in `state`, rests on (see
    /// [`supporting_facts`]). A derived fact is added before its rule is followed, so
    /// recursive rules end.
    fn support(&self, c: &'a Condition, env: &mut Env<'a>, state: &State, out: &mut HashSet<Fact>) {
        match &c.kind {
            ConditionKind::True | ConditionKind::Equal(..) => {}
            ConditionKind::Not(inner) => {
                let mut reasons = HashSet::new();
                self.falsity(inner, env, state, &mut reasons, &mut 0);
                out.extend(reasons);
            }
            ConditionKind::Atom(a) => {
                let Some(f) = self.fact(&a.predicate.text, &a.args, env) else {
                    return;
                };
                let derived = f.first().is_some_and(|p| self.derived_preds.contains(p));
                if !out.insert(f.clone()) || !derived {
                    return;
                }
                for (rule, mut bound) in self.rule_instances(&a.predicate.text, &f) {
                    if self.holds(&rule.body, &mut bound, state) {
                        self.support(&rule.body, &mut bound, state, out);
                        return;
                    }
                }
            }
            ConditionKind::And(cs) => {
                for x in cs {
                    self.support(x, env, state, out);
                }
            }
            ConditionKind::Or(cs) => {
                if let Some(x) = cs.iter().find(|x| self.holds(x, env, state)) {
                    self.support(x, env, state, out);
                }
            }
            ConditionKind::Imply(a, b) => {
                if self.holds(a, env, state) {
                    self.support(b, env, state, out);
                }
            }
            ConditionKind::Exists(ps, body) => {
                self.quantify_where(
                    ps,
                    Some((body, state)),
                    env,
                    &mut |w, env| {
                        let hit = w.holds(body, env, state);
                        if hit {
                            w.support(body, env, state, out);
                        }
                        hit
                    },
                    true,
                );
            }
            ConditionKind::Forall(ps, body) => {
                self.quantify(
                    ps,
                    env,
                    &mut |w, env| {
                        w.support(body, env, state, out);
                        false
                    },
                    false,
                );
            }
        }
    }

    /// Adds to `out` the facts that keep `c`, false under `env` in `state`, false: a false
    /// derived atom rests on what falsifies each instance of its rules, a negated atom on
    /// the atom, a conjunction on its false conjunct that rests on the fewest facts (an
    /// absent fluent, resting on none, is preferred to an assumed test). The closed world's
    /// absent facts rest on nothing. `work` counts evaluated instances; past
    /// [`MAX_FALSITY_WORK`] the explanation stops growing (it may then miss facts, never
    /// add wrong ones).
    fn falsity(
        &self,
        c: &'a Condition,
        env: &mut Env<'a>,
        state: &State,
        out: &mut HashSet<Fact>,
        work: &mut usize,
    ) {
        *work += 1;
        if *work > MAX_FALSITY_WORK {
            return;
        }
        match &c.kind {
            ConditionKind::True | ConditionKind::Equal(..) => {}
            ConditionKind::Not(inner) => self.support(inner, env, state, out),
            ConditionKind::Atom(a) => {
                let Some(f) = self.fact(&a.predicate.text, &a.args, env) else {
                    return;
                };
                if !f.first().is_some_and(|p| self.derived_preds.contains(p)) {
                    return;
                }
                for (rule, mut bound) in self.rule_instances(&a.predicate.text, &f) {
                    self.falsity(&rule.body, &mut bound, state, out, work);
                }
            }
            ConditionKind::And(cs) => {
                let mut best: Option<HashSet<Fact>> = None;
                for x in cs {
                    if self.holds(x, env, state) {
                        continue;
                    }
                    let mut reasons = HashSet::new();
                    self.falsity(x, env, state, &mut reasons, work);
                    if best.as_ref().is_none_or(|b| reasons.len() < b.len()) {
                        let done = reasons.is_empty();
                        best = Some(reasons);
                        if done {
                            break;
                        }
                    }
                }
                out.extend(best.unwrap_or_default());
            }
            ConditionKind::Or(cs) => {
                for x in cs {
                    self.falsity(x, env, state, out, work);
                }
            }
            ConditionKind::Imply(a, b) => {
                self.support(a, env, state, out);
                self.falsity(b, env, state, out, work);
            }
            ConditionKind::Exists(ps, body) => {
                self.quantify(
                    ps,
                    env,
                    &mut |w, env| {
                        w.falsity(body, env, state, out, work);
                        false
                    },
                    false,
                );
            }
            ConditionKind::Forall(ps, body) => {
                self.quantify(
                    ps,
                    env,
                    &mut |w, env| {
                        let false_here = !w.holds(body, env, state);
                        if false_here {
                            w.falsity(body, env, state, out, work);
                        }
                        false_here
                    },
                    true,
                );
            }
        }
    }

    /// True if `test` is true for some assignment of `params` (stopping at the first when
    /// `stop_at_first`); the assignment is pushed on `env` while `test` runs.
    fn quantify(
        &self,
        params: &'a [Parameter],
        env: &mut Env<'a>,
        test: &mut dyn FnMut(&Self, &mut Env<'a>) -> bool,
        stop_at_first: bool,
    ) -> bool {
        self.quantify_where(params, None, env, test, stop_at_first)
    }

    /// [`World::quantify`] for assignments under which `condition` is to hold in a state:
    /// a parameter that a positive atom of the condition mentions takes only the values the
    /// state's facts of that atom give it (a join instead of every object of its type).
    /// Assignments left out make the condition false, so every caller that asks whether the
    /// condition holds sees the same answers.
    fn quantify_where(
        &self,
        params: &'a [Parameter],
        condition: Option<(&'a Condition, &State)>,
        env: &mut Env<'a>,
        test: &mut dyn FnMut(&Self, &mut Env<'a>) -> bool,
        stop_at_first: bool,
    ) -> bool {
        let Some((first, rest)) = params.split_first() else {
            return test(self, env);
        };
        let joined =
            condition.and_then(|(c, state)| self.candidates(first.var.as_str(), c, env, state));
        let objects: Vec<u32> = match joined {
            Some(values) => values
                .into_iter()
                .filter(|&o| {
                    self.names
                        .get(o as usize)
                        .is_some_and(|n| self.universe.is_of_type(n, &first.ty))
                })
                .collect(),
            None => self
                .universe
                .objects_of(&first.ty)
                .iter()
                .filter_map(|name| self.objects.get(&**name).copied())
                .collect(),
        };
        let mut any = false;
        for o in objects {
            env.push((first.var.as_str(), o));
            let hit = self.quantify_where(rest, condition, env, test, stop_at_first);
            env.pop();
            if hit {
                any = true;
                if stop_at_first {
                    return true;
                }
            }
        }
        any
    }

    /// The values `var` can take for `condition` to hold under `env` in `state`: those the
    /// state's facts of a positive atom of the condition (a conjunct, looking into
    /// existential bodies) that mentions `var` give it; `None` when no such atom does.
    fn candidates(
        &self,
        var: &str,
        condition: &'a Condition,
        env: &Env<'a>,
        state: &State,
    ) -> Option<Vec<u32>> {
        let atom = positive_atom_with(condition, var)?;
        let Some(pred) = self.pred_id(atom.predicate.as_str()) else {
            return Some(Vec::new());
        };
        let facts = if self.derived_preds.contains(&pred) {
            &state.derived
        } else {
            &state.facts
        };
        let mut values: Vec<u32> = Vec::new();
        'facts: for fact in facts {
            let Some((&p, args)) = fact.split_first() else {
                continue;
            };
            if p != pred || args.len() != atom.args.len() {
                continue;
            }
            let mut value = None;
            for (term, &o) in atom.args.iter().zip(args) {
                let fits = match term {
                    Term::Variable(v) if v.as_str() == var => {
                        let same = value.is_none_or(|x| x == o);
                        value = Some(o);
                        same
                    }
                    Term::Variable(v) => env
                        .iter()
                        .rev()
                        .find(|(n, _)| *n == v.as_str())
                        .is_none_or(|&(_, bound)| bound == o),
                    Term::Constant(c) => self.objects.get(c.as_str()) == Some(&o),
                };
                if !fits {
                    continue 'facts;
                }
            }
            values.extend(value);
        }
        values.sort_unstable();
        values.dedup();
        Some(values)
    }

    /// The innermost false part of `c` (ground), or `None` when `c` holds.
    fn failure(&self, c: &'a Condition, env: &Env<'a>, state: &State) -> Option<String> {
        let mut env = env.clone();
        if self.holds(c, &mut env, state) {
            return None;
        }
        match &c.kind {
            ConditionKind::And(cs) => cs
                .iter()
                .find_map(|x| self.failure(x, &env, state))
                .or_else(|| Some(self.text(c, &env))),
            ConditionKind::Forall(ps, body) => {
                let mut found = None;
                self.quantify(
                    ps,
                    &mut env,
                    &mut |w, env| {
                        if found.is_none() {
                            found = w.failure(body, env, state);
                        }
                        found.is_some()
                    },
                    true,
                );
                found.or_else(|| Some(self.text(c, &env)))
            }
            _ => Some(self.text(c, &env)),
        }
    }

    /// The false top-level conjuncts of the goal, each as its innermost false part.
    fn goal_failures(&self, c: &'a Condition, state: &State, out: &mut Vec<String>) {
        match &c.kind {
            ConditionKind::And(cs) => cs.iter().for_each(|x| self.goal_failures(x, state, out)),
            _ => {
                if let Some(f) = self.failure(c, &Vec::new(), state) {
                    out.push(f);
                }
            }
        }
    }

    /// Adds the derived facts of `state.facts`, stratum by stratum, to a fixpoint.
    fn derive(&self, state: &mut State) {
        state.derived.clear();
        for layer in &self.strata {
            loop {
                let mut new: Vec<Fact> = Vec::new();
                for rule in layer {
                    let Some(pred) = self.pred_id(rule.predicate.as_str()) else {
                        continue;
                    };
                    let mut env: Env<'a> = Vec::new();
                    let body: &'a Condition = &rule.body;
                    let snapshot: &State = state;
                    self.quantify_where(
                        &rule.params,
                        Some((body, snapshot)),
                        &mut env,
                        &mut |w, env| {
                            let mut key = Vec::with_capacity(env.len() + 1);
                            key.push(pred);
                            key.extend(env.iter().map(|&(_, o)| o));
                            let key: Fact = key.into();
                            if !state.derived.contains(&key) && w.holds(&rule.body, env, state) {
                                new.push(key);
                            }
                            false
                        },
                        false,
                    );
                }
                if new.is_empty() {
                    break;
                }
                state.derived.extend(new);
            }
        }
    }

    /// Collects the effect's adds, deletes and cost, conditions read in `state`.
    fn collect(
        &self,
        e: &'a Effect,
        env: &mut Env<'a>,
        state: &State,
        out: &mut Changes,
    ) -> Result<(), FailureReason> {
        match &e.kind {
            EffectKind::And(es) => {
                for x in es {
                    self.collect(x, env, state, out)?;
                }
            }
            EffectKind::Add(a) => out.add.extend(self.fact(&a.predicate.text, &a.args, env)),
            EffectKind::Delete(a) => out.del.extend(self.fact(&a.predicate.text, &a.args, env)),
            EffectKind::Forall(ps, inner) => {
                let mut result = Ok(());
                self.quantify(
                    ps,
                    env,
                    &mut |w, env| {
                        if result.is_ok() {
                            result = w.collect(inner, env, state, out);
                        }
                        false
                    },
                    false,
                );
                result?;
            }
            EffectKind::When(c, inner) => {
                if self.holds(c, env, state) {
                    self.collect(inner, env, state, out)?;
                }
            }
            EffectKind::IncreaseCost(x) => match x {
                CostExpr::Number(v, _) => out.cost += v,
                CostExpr::Function(ft) => {
                    let args: Vec<u32> = ft
                        .args
                        .iter()
                        .filter_map(|t| self.object_of(t, env))
                        .collect();
                    match self.init_values.get(&(ft.name.text.clone(), args.clone())) {
                        Some(v) => out.cost += v,
                        None if !self.has_costs => {}
                        None => {
                            let mut function = format!("({}", ft.name.text);
                            for o in args {
                                function.push(' ');
                                function.push_str(self.names.get(o as usize).map_or("?", |s| s));
                            }
                            function.push(')');
                            return Err(FailureReason::UndefinedCost { function });
                        }
                    }
                }
            },
        }
        Ok(())
    }

    /// `c` in PDDL syntax with bound variables replaced by their objects.
    fn text(&self, c: &Condition, env: &Env<'_>) -> String {
        let term = |t: &Term| match t {
            Term::Variable(v) => self
                .object_of(t, env)
                .and_then(|o| self.names.get(o as usize).cloned())
                .unwrap_or_else(|| v.text.clone()),
            Term::Constant(n) => n.text.clone(),
        };
        let list = |head: &str, cs: &[Condition]| {
            let mut s = format!("({head}");
            for x in cs {
                s.push(' ');
                s.push_str(&self.text(x, env));
            }
            s + ")"
        };
        let params = |ps: &[Parameter]| {
            ps.iter()
                .map(|p| format!("{} - {}", p.var.text, type_text(&p.ty)))
                .collect::<Vec<_>>()
                .join(" ")
        };
        match &c.kind {
            ConditionKind::True => "(and)".to_string(),
            ConditionKind::Atom(a) => {
                let mut s = format!("({}", a.predicate.text);
                for t in &a.args {
                    s.push(' ');
                    s.push_str(&term(t));
                }
                s + ")"
            }
            ConditionKind::Equal(a, b) => format!("(= {} {})", term(a), term(b)),
            ConditionKind::Not(x) => format!("(not {})", self.text(x, env)),
            ConditionKind::And(cs) => list("and", cs),
            ConditionKind::Or(cs) => list("or", cs),
            ConditionKind::Imply(a, b) => {
                format!("(imply {} {})", self.text(a, env), self.text(b, env))
            }
            ConditionKind::Exists(ps, body) => {
                format!("(exists ({}) {})", params(ps), self.text(body, env))
            }
            ConditionKind::Forall(ps, body) => {
                format!("(forall ({}) {})", params(ps), self.text(body, env))
            }
        }
    }
}

/// The changes one step makes.
#[derive(Default)]
struct Changes {
    add: Vec<Fact>,
    del: Vec<Fact>,
    cost: f64,
}

/// The derived predicates `c` uses, with true for uses under an odd number of negations.
fn derived_uses<'c>(
    c: &'c Condition,
    negated: bool,
    derived: &HashSet<&str>,
    out: &mut Vec<(&'c str, bool)>,
) {
    match &c.kind {
        ConditionKind::True | ConditionKind::Equal(..) => {}
        ConditionKind::Atom(a) => {
            if derived.contains(a.predicate.as_str()) {
                out.push((a.predicate.as_str(), negated));
            }
        }
        ConditionKind::Not(x) => derived_uses(x, !negated, derived, out),
        ConditionKind::And(cs) | ConditionKind::Or(cs) => cs
            .iter()
            .for_each(|x| derived_uses(x, negated, derived, out)),
        ConditionKind::Imply(a, b) => {
            derived_uses(a, !negated, derived, out);
            derived_uses(b, negated, derived, out);
        }
        ConditionKind::Exists(_, x) | ConditionKind::Forall(_, x) => {
            derived_uses(x, negated, derived, out)
        }
    }
}

/// A type in PDDL syntax.
fn type_text(ty: &TypeRef) -> String {
    match ty {
        TypeRef::Object => "object".to_string(),
        TypeRef::Named(n) => n.text.clone(),
        TypeRef::Either(ns) => format!(
            "(either {})",
            ns.iter()
                .map(|n| n.text.as_str())
                .collect::<Vec<_>>()
                .join(" ")
        ),
    }
}
