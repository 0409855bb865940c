//! The delete relaxation of a ground task: negative literals and deletes dropped, each
//! axiom a zero-cost operator. An action with few conditional effects becomes one operator
//! per set of its effects that may fire together (precondition ∪ their conditions → all
//! their adds), each its own relaxed action; with many, each conditional effect is an
//! operator (precondition ∪ condition) and the action's operators share one cost. Any real plan stays a relaxed plan of no greater cost, so heuristics computed
//! on it are admissible.

use super::successors::action_cost;
use crate::task::GroundTask;

/// Most conditional effects of an action encoded as one operator per subset of them.
pub const MAX_VARIANT_EFFECTS: usize = 3;

/// Whether an operator came from an action's effect, an axiom or the goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelaxedOrigin {
    /// From the effects of this action (conditional effects give one operator each).
    Action(u32),
    /// From an axiom.
    Axiom,
    /// The artificial goal operator.
    Goal,
}

/// One relaxed operator.
#[derive(Clone, Debug)]
pub struct RelaxedOperator {
    /// Facts that must be reached (never empty: [`RelaxedTask::TRUE`] stands in).
    pub pre: Vec<u32>,
    /// Facts reached.
    pub add: Vec<u32>,
    /// Cost: the action's cost.
    pub cost: f64,
    /// The action's cost shared evenly among the operators of its group, so that charging
    /// every operator one application fires costs no more than the action (a cost
    /// partition); the full cost for operators alone in their group.
    pub shared_cost: f64,
    /// Where it came from.
    pub origin: RelaxedOrigin,
    /// Operators of one group are effects of one action application and share its cost
    /// (`None`: free, for axioms and the goal).
    pub group: Option<u32>,
}

/// The relaxed task over facts `0..atoms`, then one "atom is false" fact per fluent atom
/// that occurs negated in a condition (made true by the operators that delete it), then
/// the artificial `TRUE` and `GOAL` facts. Tracking negated atoms keeps goals such as
/// `(not (ispoint p))` informative without losing admissibility: a real plan makes `¬a`
/// true only by deleting `a`.

#[derive(Clone, Debug)]
pub struct RelaxedTask {
    /// Number of facts, artificial ones included.
    pub num_facts: usize,
    /// The operators that can lie on a path to the goal (the others are dropped).
    pub ops: Vec<RelaxedOperator>,
    /// `pre_start[f]..pre_start[f + 1]` indexes `pre_ops`: operators with `f` in `pre`.
    pub pre_start: Vec<u32>,
    /// Operators by precondition fact.
    pub pre_ops: Vec<u32>,
    /// `add_start[f]..add_start[f + 1]` indexes `add_ops`: operators adding `f`.
    pub add_start: Vec<u32>,
    /// Operators by added fact.
    pub add_ops: Vec<u32>,
    /// True when some action effect is conditional.
    pub has_conditional_effects: bool,
    /// Number of cost groups: one per operator of an action with at most
    /// [`MAX_VARIANT_EFFECTS`] conditional effects (an operator per set of effects that may
    /// fire together), one per action with more.
    pub num_groups: usize,
    /// `negated_fact[a]`: the fact standing for `¬a`, if `a` occurs negated.
    pub negated_fact: Vec<Option<u32>>,
    /// `(atom, fact)` for every tracked negated atom.
    pub negated: Vec<(u32, u32)>,
}

impl RelaxedTask {
    /// The fact that always holds.
    pub fn true_fact(&self) -> u32 {
        (self.num_facts - 2) as u32
    }

    /// The fact reached when the goal is.
    pub fn goal_fact(&self) -> u32 {
        (self.num_facts - 1) as u32
    }

    /// Builds the relaxation of `task`.
    pub fn new(task: &GroundTask) -> Self {
        let atoms = task.atoms.len();
        let mut negated_fact: Vec<Option<u32>> = vec![None; atoms];
        let mut negated = Vec::new();
        {
            let mut note = |c: &crate::task::Conjunction| {
                for a in &c.neg {
                    let i = a.index();
                    if !task.atoms[i].derived && negated_fact[i].is_none() {
                        let f = (atoms + negated.len()) as u32;
                        negated_fact[i] = Some(f);
                        negated.push((a.0, f));
                    }
                }
            };
            note(&task.goal);
            for action in &task.actions {
                note(&action.precondition);
                for e in &action.effects {
                    note(&e.condition);
                }
            }
            for ax in task.axiom_layers.iter().flatten() {
                note(&ax.body);
            }
        }
        let base_facts = atoms + negated.len();
        let true_fact = base_facts as u32;
        let goal_fact = base_facts as u32 + 1;
        let num_facts = base_facts + 2;
        let lits = |c: &crate::task::Conjunction| -> Vec<u32> {
            c.pos
                .iter()
                .map(|a| a.0)
                .chain(c.neg.iter().filter_map(|a| negated_fact[a.index()]))
                .collect()
        };
        let adds = |e: &crate::task::CondEffect| -> Vec<u32> {
            e.add
                .iter()
                .map(|a| a.0)
                .chain(e.del.iter().filter_map(|a| negated_fact[a.index()]))
                .collect()
        };
        let norm = |v: &mut Vec<u32>| {
            v.sort_unstable();
            v.dedup();
            if v.is_empty() {
                v.push(true_fact);
            }
        };
        let mut ops = Vec::new();
        let mut has_conditional_effects = false;
        let mut num_groups: u32 = 0;
        for (i, action) in task.actions.iter().enumerate() {
            let cost = action_cost(task, action);
            let origin = RelaxedOrigin::Action(i as u32);
            let base = lits(&action.precondition);
            let mut unconditional_add = Vec::new();
            let mut conditional: Vec<(Vec<u32>, Vec<u32>)> = Vec::new();
            for e in &action.effects {
                if e.condition.is_empty() {
                    unconditional_add.extend(adds(e));
                    continue;
                }
                has_conditional_effects = true;
                let add = adds(e);
                if !add.is_empty() {
                    conditional.push((lits(&e.condition), add));
                }
            }
            if conditional.len() <= MAX_VARIANT_EFFECTS {
                // One operator per set of conditional effects that may fire together, each
                // its own action of the relaxation: the cheapest faithful encoding.
                for subset in 0..1usize << conditional.len() {
                    let mut pre = base.clone();
                    let mut add = unconditional_add.clone();
                    for (j, (cond, eff)) in conditional.iter().enumerate() {
                        if subset & (1 << j) != 0 {
                            pre.extend_from_slice(cond);
                            add.extend_from_slice(eff);
                        }
                    }
                    if add.is_empty() {
                        continue;
                    }
                    norm(&mut pre);
                    add.sort_unstable();
                    add.dedup();
                    ops.push(RelaxedOperator {
                        pre,
                        add,
                        cost,
                        shared_cost: cost,
                        origin,
                        group: Some(num_groups),
                    });
                    num_groups += 1;
                }
                continue;
            }
            // Many conditional effects: one operator per effect, all charged as one action.
            let group = Some(num_groups);
            num_groups += 1;
            let first_op = ops.len();
            for (cond, mut add) in conditional {
                let mut pre = base.clone();
                pre.extend(cond);
                norm(&mut pre);
                add.sort_unstable();
                add.dedup();
                ops.push(RelaxedOperator {
                    pre,
                    add,
                    cost,
                    shared_cost: cost,
                    origin,
                    group,
                });
            }
            if !unconditional_add.is_empty() {
                let mut pre = base;
                norm(&mut pre);
                unconditional_add.sort_unstable();
                unconditional_add.dedup();
                ops.push(RelaxedOperator {
                    pre,
                    add: unconditional_add,
                    cost,
                    shared_cost: cost,
                    origin,
                    group,
                });
            }
            let made = ops.len() - first_op;
            if made > 1 {
                for op in &mut ops[first_op..] {
                    op.shared_cost = cost / made as f64;
                }
            }
        }
        for layer in &task.axiom_layers {
            for ax in layer {
                let mut pre = lits(&ax.body);
                norm(&mut pre);
                ops.push(RelaxedOperator {
                    pre,
                    add: vec![ax.head.0],
                    cost: 0.0,
                    shared_cost: 0.0,
                    origin: RelaxedOrigin::Axiom,
                    group: None,
                });
            }
        }
        let mut goal_pre = lits(&task.goal);
        norm(&mut goal_pre);
        ops.push(RelaxedOperator {
            pre: goal_pre,
            add: vec![goal_fact],
            cost: 0.0,
            shared_cost: 0.0,
            origin: RelaxedOrigin::Goal,
            group: None,
        });
        let ops = relevant_only(num_facts, goal_fact, ops);
        let (pre_start, pre_ops) = index(num_facts, &ops, |op| &op.pre);
        let (add_start, add_ops) = index(num_facts, &ops, |op| &op.add);
        RelaxedTask {
            num_facts,
            ops,
            pre_start,
            pre_ops,
            add_start,
            add_ops,
            has_conditional_effects,
            num_groups: num_groups as usize,
            negated_fact,
            negated,
        }
    }

    /// Operators with `fact` in their precondition.
    #[inline]
    pub fn ops_with_pre(&self, fact: u32) -> &[u32] {
        let f = fact as usize;
        &self.pre_ops[self.pre_start[f] as usize..self.pre_start[f + 1] as usize]
    }

    /// Operators adding `fact`.
    #[inline]
    pub fn ops_adding(&self, fact: u32) -> &[u32] {
        let f = fact as usize;
        &self.add_ops[self.add_start[f] as usize..self.add_start[f + 1] as usize]
    }
}

/// The operators that add a fact from which the goal can be reached (backward from
/// `goal_fact` through preconditions). The others never lie on a path to the goal, so
/// h_max and LM-cut are the same without them, and cheaper.
fn relevant_only(
    num_facts: usize,
    goal_fact: u32,
    ops: Vec<RelaxedOperator>,
) -> Vec<RelaxedOperator> {
    let (add_start, add_ops) = index(num_facts, &ops, |op| &op.add);
    let mut relevant_fact = vec![false; num_facts];
    let mut relevant_op = vec![false; ops.len()];
    let mut stack = vec![goal_fact];
    relevant_fact[goal_fact as usize] = true;
    while let Some(f) = stack.pop() {
        let f = f as usize;
        for &o in &add_ops[add_start[f] as usize..add_start[f + 1] as usize] {
            if std::mem::replace(&mut relevant_op[o as usize], true) {
                continue;
            }
            for &p in &ops[o as usize].pre {
                if !std::mem::replace(&mut relevant_fact[p as usize], true) {
                    stack.push(p);
                }
            }
        }
    }
    ops.into_iter()
        .zip(relevant_op)
        .filter_map(|(op, keep)| keep.then_some(op))
        .collect()
}

/// A compressed fact → operator index over the lists `field` selects.
fn index(
    num_facts: usize,
    ops: &[RelaxedOperator],
    field: impl Fn(&RelaxedOperator) -> &Vec<u32>,
) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; num_facts + 1];
    for op in ops {
        for &f in field(op) {
            start[f as usize + 1] += 1;
        }
    }
    for f in 0..num_facts {
        start[f + 1] += start[f];
    }
    let mut fill = start.clone();
    let mut list = vec![0u32; start[num_facts] as usize];
    for (i, op) in ops.iter().enumerate() {
        for &f in field(op) {
            list[fill[f as usize] as usize] = i as u32;
            fill[f as usize] += 1;
        }
    }
    (start, list)
}
