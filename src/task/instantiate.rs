//! Instantiation: the relaxed-reachable rule instances turned into the numbered atoms,
//! actions and axiom layers of a [`GroundTask`].
//!
//! Static atoms are decided against the initial state and dropped from conditions; atoms
//! that are never reachable make positive conditions impossible (the action, effect or
//! axiom is dropped) and negative ones trivially true (the literal is dropped).

use hashbrown::HashMap;
use std::sync::Arc;

use crate::pddl::source::Location;

use super::error::GroundError;
use super::ground_task::{
    AtomId, Axiom, CondEffect, Conjunction, GroundAction, GroundAtom, GroundTask,
};
use super::normalize::{Body, CostTerm, NormalTask, PredKind};
use super::reachability::{Exploration, Rule, UNBOUND, ground_key, join};
use super::state::StateBits;

/// Name of the atom standing for a goal that is statically false.
pub(crate) const FALSE_ATOM: &str = "@false";

/// Which rules of the exploration belong to which part of the normal task.
#[derive(Debug, Default)]
pub(crate) struct RuleMap {
    /// For each action schema, its rule.
    pub action_rule: Vec<usize>,
    /// For each action schema and effect, the effect's own rule (`None` when the effect is
    /// unconditional and fired by the action rule).
    pub effect_rule: Vec<Vec<Option<usize>>>,
    /// For each axiom rule, its rule.
    pub axiom_rule: Vec<usize>,
}

/// The numbered atoms.
struct AtomTable {
    ids: HashMap<Box<[u32]>, AtomId>,
    atoms: Vec<GroundAtom>,
}

impl AtomTable {
    fn get(&self, key: &[u32]) -> Option<AtomId> {
        self.ids.get(key).copied()
    }
}

/// Builds the ground task from the exploration's reachable facts and recorded instances.
pub(crate) fn build_task(
    normal: &NormalTask,
    rules: &[Rule],
    map: &RuleMap,
    exploration: &Exploration,
    strata: &[u32],
) -> Result<GroundTask, GroundError> {
    let facts = &exploration.facts;
    let false_pred = normal.preds.len() as u32;
    let kind = |p: u32| normal.pred_kind(p);

    // Atoms: every reachable non-static fact, plus goal atoms that make an unreachable
    // goal visible instead of silently dropping it.
    let mut keys: Vec<Box<[u32]>> = facts
        .keys()
        .iter()
        .filter(|k| k.first().is_some_and(|&p| kind(p) != PredKind::Static))
        .cloned()
        .collect();
    let mut init_extra: Vec<Box<[u32]>> = Vec::new();
    match &normal.goal {
        None => keys.push(vec![false_pred].into()),
        Some(goal) => {
            for a in &goal.pos {
                let key: Box<[u32]> = ground_key(a, &[]).into();
                // Reachable non-static atoms are in the table already; a reachable static
                // atom is simply true.
                if !facts.contains_key(&key) {
                    keys.push(key);
                }
            }
            for a in &goal.neg {
                let key: Box<[u32]> = ground_key(a, &[]).into();
                if kind(a.pred) == PredKind::Static && facts.contains_key(&key) {
                    keys.push(key.clone());
                    init_extra.push(key);
                }
            }
        }
    }
    let name_of = |p: u32| {
        if p == false_pred {
            FALSE_ATOM
        } else {
            normal.pred_name(p)
        }
    };
    keys.sort_by(|a, b| {
        let (pa, aa) = a.split_first().map_or((0, &[][..]), |(p, r)| (*p, r));
        let (pb, ab) = b.split_first().map_or((0, &[][..]), |(p, r)| (*p, r));
        name_of(pa).cmp(name_of(pb)).then_with(|| {
            aa.iter()
                .map(|&o| normal.object_name(o))
                .cmp(ab.iter().map(|&o| normal.object_name(o)))
        })
    });
    keys.dedup();
    let mut table = AtomTable {
        ids: HashMap::with_capacity(keys.len()),
        atoms: Vec::with_capacity(keys.len()),
    };
    for key in keys {
        let Some((&pred, args)) = key.split_first() else {
            continue;
        };
        let id = AtomId(table.atoms.len() as u32);
        table.atoms.push(GroundAtom {
            predicate: name_of(pred).to_string(),
            args: args
                .iter()
                .map(|&o| normal.object_name(o).to_string())
                .collect(),
            derived: pred != false_pred && kind(pred) == PredKind::Derived,
        });
        table.ids.insert(key, id);
    }

    let mut init = StateBits::new(table.atoms.len());
    for (pred, args) in &normal.init {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(*pred);
        key.extend_from_slice(args);
        if let Some(id) = table.get(&key) {
            init.insert(id.index());
        }
    }
    for key in &init_extra {
        if let Some(id) = table.get(key) {
            init.insert(id.index());
        }
    }

    let ground = Grounder {
        normal,
        exploration,
        table: &table,
    };

    let goal = match &normal.goal {
        None => Conjunction {
            pos: table.get(&[false_pred]).into_iter().collect(),
            neg: Vec::new(),
        },
        Some(body) => ground.goal(body),
    };

    let mut actions = Vec::new();
    for (ai, schema) in normal.actions.iter().enumerate() {
        let Some(&r) = map.action_rule.get(ai) else {
            continue;
        };
        for binding in exploration.records.get(r).into_iter().flatten() {
            if let Some(action) = ground.action(ai, schema, binding, rules, map)? {
                actions.push(action);
            }
        }
    }
    actions.sort_by(|a, b| a.schema.cmp(&b.schema).then_with(|| a.args.cmp(&b.args)));

    let n_layers = strata.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut axiom_layers: Vec<Vec<Axiom>> = vec![Vec::new(); n_layers];
    for (k, rule) in normal.axioms.iter().enumerate() {
        let Some(&r) = map.axiom_rule.get(k) else {
            continue;
        };
        let layer = strata.get(rule.head.pred as usize).copied().unwrap_or(0) as usize;
        for binding in exploration.records.get(r).into_iter().flatten() {
            let Some(head) = table.get(&ground_key(&rule.head, binding)) else {
                continue;
            };
            if let Some(body) = ground.conjunction(&rule.body, binding) {
                if let Some(l) = axiom_layers.get_mut(layer) {
                    l.push(Axiom { head, body });
                }
            }
        }
    }
    for layer in &mut axiom_layers {
        layer.sort_by(|a, b| {
            a.head
                .cmp(&b.head)
                .then_with(|| a.body.pos.cmp(&b.body.pos))
                .then_with(|| a.body.neg.cmp(&b.body.neg))
        });
        layer.dedup();
    }
    axiom_layers.retain(|l| !l.is_empty());

    Ok(GroundTask {
        atoms: table.atoms,
        init,
        goal,
        actions,
        axiom_layers,
        has_costs: normal.has_costs,
    })
}

/// Grounds conditions, effects and costs against the atom table.
struct Grounder<'a> {
    normal: &'a NormalTask,
    exploration: &'a Exploration,
    table: &'a AtomTable,
}

impl Grounder<'_> {
    /// `body` under a complete binding, static and unreachable atoms decided; `None` when it
    /// can never hold.
    fn conjunction(&self, body: &Body, binding: &[u32]) -> Option<Conjunction> {
        let value = |a| super::reachability::resolve(a, binding);
        if body.eq.iter().any(|&(a, b)| value(a) != value(b))
            || body.neq.iter().any(|&(a, b)| value(a) == value(b))
        {
            return None;
        }
        let facts = &self.exploration.facts;
        let mut out = Conjunction::default();
        for a in &body.pos {
            let key = ground_key(a, binding);
            if self.normal.pred_kind(a.pred) == PredKind::Static {
                if !facts.contains_key(&key) {
                    return None;
                }
            } else {
                out.pos.push(self.table.get(&key)?);
            }
        }
        for a in &body.neg {
            let key = ground_key(a, binding);
            if self.normal.pred_kind(a.pred) == PredKind::Static {
                if facts.contains_key(&key) {
                    return None;
                }
            } else if let Some(id) = self.table.get(&key) {
                out.neg.push(id);
            }
        }
        out.pos.sort_unstable();
        out.pos.dedup();
        out.neg.sort_unstable();
        out.neg.dedup();
        if out.pos.iter().any(|p| out.neg.binary_search(p).is_ok()) {
            return None;
        }
        Some(out)
    }

    /// The goal: like [`Self::conjunction`], but literals that can never hold stay in (as
    /// atoms the table was given for them) so that the task is visibly unsolvable.
    fn goal(&self, body: &Body) -> Conjunction {
        let facts = &self.exploration.facts;
        let mut out = Conjunction::default();
        for a in &body.pos {
            let key = ground_key(a, &[]);
            let stat = self.normal.pred_kind(a.pred) == PredKind::Static;
            if stat && facts.contains_key(&key) {
                continue;
            }
            if let Some(id) = self.table.get(&key) {
                out.pos.push(id);
            }
        }
        for a in &body.neg {
            if let Some(id) = self.table.get(&ground_key(a, &[])) {
                out.neg.push(id);
            }
        }
        out.pos.sort_unstable();
        out.pos.dedup();
        out.neg.sort_unstable();
        out.neg.dedup();
        out
    }

    /// The ground action for a recorded binding of schema `ai`, or `None` when a condition
    /// relaxed reachability ignored (a negative static literal) rules it out.
    fn action(
        &self,
        ai: usize,
        schema: &super::normalize::ActionSchema,
        params: &[u32],
        rules: &[Rule],
        map: &RuleMap,
    ) -> Result<Option<GroundAction>, GroundError> {
        let Some(precondition) = self.conjunction(&schema.precondition, params) else {
            return Ok(None);
        };
        let args: Vec<String> = params
            .iter()
            .map(|&o| self.normal.object_name(o).to_string())
            .collect();
        let mut effects: Vec<CondEffect> = Vec::new();
        let mut index: HashMap<Conjunction, usize> = HashMap::new();
        let mut add_effect = |condition: Conjunction, add: Vec<AtomId>, del: Vec<AtomId>| {
            if add.is_empty() && del.is_empty() {
                return;
            }
            let slot = *index.entry(condition.clone()).or_insert_with(|| {
                effects.push(CondEffect {
                    condition,
                    add: Vec::new(),
                    del: Vec::new(),
                });
                effects.len() - 1
            });
            if let Some(e) = effects.get_mut(slot) {
                e.add.extend(add);
                e.del.extend(del);
            }
        };
        for (j, effect) in schema.effects.iter().enumerate() {
            let rule = map
                .effect_rule
                .get(ai)
                .and_then(|v| v.get(j))
                .copied()
                .flatten()
                .and_then(|r| rules.get(r));
            let mut bindings: Vec<Vec<u32>> = Vec::new();
            match rule {
                Some(rule) => {
                    let mut binding = vec![UNBOUND; rule.vars.len()];
                    for (slot, &o) in binding.iter_mut().zip(params) {
                        *slot = o;
                    }
                    let mut remaining: Vec<usize> = (0..rule.body.len()).collect();
                    join(
                        &self.exploration.facts,
                        rule,
                        &mut binding,
                        &mut remaining,
                        &mut |b| {
                            bindings.push(b.to_vec());
                            true
                        },
                    );
                }
                None => bindings.push(params.to_vec()),
            }
            for b in bindings {
                let Some(mut condition) = self.conjunction(&effect.condition, &b) else {
                    continue;
                };
                // The precondition holds whenever the effect is evaluated.
                condition
                    .pos
                    .retain(|a| precondition.pos.binary_search(a).is_err());
                condition
                    .neg
                    .retain(|a| precondition.neg.binary_search(a).is_err());
                let add: Vec<AtomId> = effect
                    .add
                    .iter()
                    .filter_map(|a| self.table.get(&ground_key(a, &b)))
                    .collect();
                let del: Vec<AtomId> = effect
                    .del
                    .iter()
                    .filter_map(|a| self.table.get(&ground_key(a, &b)))
                    .collect();
                add_effect(condition, add, del);
            }
        }
        for e in &mut effects {
            e.add.sort_unstable();
            e.add.dedup();
            e.del.sort_unstable();
            e.del.dedup();
        }
        effects.sort_by_key(|e| !e.condition.is_empty());
        let mut action = GroundAction {
            schema: schema.name.clone(),
            args,
            precondition,
            effects,
            cost: 1.0,
        };
        if self.normal.has_costs {
            action.cost = self.cost(schema, params, &action)?;
        }
        Ok(Some(action))
    }

    /// The summed cost terms of `schema` under `params`.
    fn cost(
        &self,
        schema: &super::normalize::ActionSchema,
        params: &[u32],
        action: &GroundAction,
    ) -> Result<f64, GroundError> {
        let mut total = 0.0;
        for term in &schema.cost {
            let (value, span) = match term {
                CostTerm::Number(v) => (*v, schema.span),
                CostTerm::Function { name, args, span } => {
                    let objects: Vec<u32> = args
                        .iter()
                        .map(|&a| super::reachability::resolve(a, params))
                        .collect();
                    match self
                        .normal
                        .init_values
                        .get(&(name.clone(), objects.clone()))
                    {
                        Some(v) => (*v, *span),
                        None => {
                            let mut function = format!("({name}");
                            for o in &objects {
                                function.push(' ');
                                function.push_str(self.normal.object_name(*o));
                            }
                            function.push(')');
                            return Err(GroundError::MissingCostValue {
                                function,
                                action: action.pddl(),
                                location: self.domain_location(*span),
                            });
                        }
                    }
                }
            };
            if value.is_nan() || value < 0.0 || value.is_infinite() {
                return Err(GroundError::NegativeCost {
                    action: action.pddl(),
                    value,
                    location: self.domain_location(span),
                });
            }
            total += value;
        }
        Ok(total)
    }

    fn domain_location(&self, span: crate::pddl::source::Span) -> Location {
        Location {
            file: Arc::clone(&self.normal.domain_file),
            span,
        }
    }
}
