//! Admissible goal-distance estimates: blind, h_max and LM-cut, all over the
//! [`RelaxedTask`]. `f64::INFINITY` marks a state from which the goal is unreachable even
//! in the relaxation (a dead end).

use std::collections::BinaryHeap;
use std::fmt;

use super::queue::FactEntry;
use super::relaxed::RelaxedTask;
use crate::task::{GroundTask, StateBits};

/// Which estimate guides the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeuristicKind {
    /// Zero everywhere (uniform-cost search); never detects dead ends.
    Blind,
    /// The costliest precondition chain in the relaxation; handles conditional effects and
    /// axioms.
    HMax,
    /// Landmark-cut. With conditional effects each action's cost is split among its
    /// relaxed operators (admissible cost partitioning) and the result is maxed with h_max.
    LmCut,
}

impl HeuristicKind {
    /// The default estimate for `task`: LM-cut, the most informed admissible estimate
    /// here, with or without conditional effects.
    pub fn automatic(_task: &GroundTask) -> Self {
        HeuristicKind::LmCut
    }

    /// The name used in statistics (`blind`, `hmax`, `lmcut`).
    pub fn name(self) -> &'static str {
        match self {
            HeuristicKind::Blind => "blind",
            HeuristicKind::HMax => "hmax",
            HeuristicKind::LmCut => "lmcut",
        }
    }
}

impl fmt::Display for HeuristicKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Sentinel for "no supporter": the operator is unreachable.
const NO_SUPPORTER: u32 = u32::MAX;

/// A heuristic with its scratch buffers (evaluation allocates nothing).
#[derive(Debug)]
pub struct Heuristic {
    kind: HeuristicKind,
    relaxed: RelaxedTask,
    fact_cost: Vec<f64>,
    unsatisfied: Vec<u32>,
    supporter: Vec<u32>,
    op_cost: Vec<f64>,
    heap: BinaryHeap<FactEntry>,
    in_goal_zone: Vec<bool>,
    in_before_zone: Vec<bool>,
    in_cut: Vec<bool>,
    stack: Vec<u32>,
    cut: Vec<u32>,
    state_facts: Vec<u32>,
}

impl Heuristic {
    /// The heuristic `kind` for `task`.
    pub fn new(task: &GroundTask, kind: HeuristicKind) -> Self {
        let relaxed = RelaxedTask::new(task);
        let nf = relaxed.num_facts;
        let no = relaxed.ops.len();
        Heuristic {
            kind,
            op_cost: relaxed.ops.iter().map(|o| o.cost).collect(),
            relaxed,
            fact_cost: vec![f64::INFINITY; nf],
            unsatisfied: vec![0; no],
            supporter: vec![NO_SUPPORTER; no],
            heap: BinaryHeap::new(),
            in_goal_zone: vec![false; nf],
            in_before_zone: vec![false; nf],
            in_cut: vec![false; no],
            stack: Vec::new(),
            cut: Vec::new(),
            state_facts: Vec::new(),
        }
    }

    /// The estimate in use.
    pub fn kind(&self) -> HeuristicKind {
        self.kind
    }

    /// The estimated cost from `state` (derived atoms completed) to the goal;
    /// `f64::INFINITY` when the relaxation cannot reach it.
    pub fn evaluate(&mut self, state: &StateBits) -> f64 {
        self.state_facts.clear();
        self.state_facts.extend(state.iter().map(|a| a as u32));
        for &(atom, fact) in &self.relaxed.negated {
            if !state.contains(atom as usize) {
                self.state_facts.push(fact);
            }
        }
        self.state_facts.push(self.relaxed.true_fact());
        match self.kind {
            HeuristicKind::Blind => 0.0,
            HeuristicKind::HMax => {
                for (c, op) in self.op_cost.iter_mut().zip(&self.relaxed.ops) {
                    *c = op.cost;
                }
                self.hmax()
            }
            HeuristicKind::LmCut => self.lmcut(),
        }
    }

    /// h_max of the goal under `op_cost`, from `state_facts`; also records each reached
    /// operator's supporter (its precondition reached last, i.e. the costliest).
    fn hmax(&mut self) -> f64 {
        let r = &self.relaxed;
        self.fact_cost.fill(f64::INFINITY);
        for (u, op) in self.unsatisfied.iter_mut().zip(&r.ops) {
            *u = op.pre.len() as u32;
        }
        self.supporter.fill(NO_SUPPORTER);
        self.heap.clear();
        for &f in &self.state_facts {
            if self.fact_cost[f as usize] > 0.0 {
                self.fact_cost[f as usize] = 0.0;
                self.heap.push(FactEntry { cost: 0.0, fact: f });
            }
        }
        let goal = r.goal_fact();
        while let Some(FactEntry { cost, fact }) = self.heap.pop() {
            if cost > self.fact_cost[fact as usize] {
                continue;
            }
            if fact == goal {
                return cost;
            }
            for &op in r.ops_with_pre(fact) {
                let o = op as usize;
                self.unsatisfied[o] -= 1;
                if self.unsatisfied[o] != 0 {
                    continue;
                }
                self.supporter[o] = fact;
                let reached = cost + self.op_cost[o];
                for &a in &r.ops[o].add {
                    if reached < self.fact_cost[a as usize] {
                        self.fact_cost[a as usize] = reached;
                        self.heap.push(FactEntry {
                            cost: reached,
                            fact: a,
                        });
                    }
                }
            }
        }
        f64::INFINITY
    }

    /// LM-cut: repeatedly find a cut of operators separating the state from the goal in the
    /// h_max justification graph, charge its cheapest operator, and discount the cut.
    fn lmcut(&mut self) -> f64 {
        // With conditional effects, h_max under full costs is admissible too and may beat
        // LM-cut under the partitioned costs.
        let floor = if self.relaxed.has_conditional_effects {
            for (c, op) in self.op_cost.iter_mut().zip(&self.relaxed.ops) {
                *c = op.cost;
            }
            let h = self.hmax();
            if h == f64::INFINITY {
                return h;
            }
            h
        } else {
            0.0
        };
        for (c, op) in self.op_cost.iter_mut().zip(&self.relaxed.ops) {
            *c = op.shared_cost;
        }
        let mut total: f64 = 0.0;
        let goal = self.relaxed.goal_fact();
        loop {
            // The goal is popped before facts of equal cost are expanded, so operators that
            // would only be reached after it keep no supporter; complete the pass so every
            // operator reachable at the goal's cost has one.
            let h = self.hmax_complete();
            if h == f64::INFINITY {
                return f64::INFINITY;
            }
            if h <= 0.0 {
                return total.max(floor);
            }
            let r = &self.relaxed;
            // Goal zone: facts from which the goal is reached through zero-cost operators
            // of the justification graph.
            self.in_goal_zone.fill(false);
            self.in_goal_zone[goal as usize] = true;
            self.stack.clear();
            self.stack.push(goal);
            while let Some(f) = self.stack.pop() {
                for &op in r.ops_adding(f) {
                    let o = op as usize;
                    let s = self.supporter[o];
                    if s != NO_SUPPORTER && self.op_cost[o] == 0.0 && !self.in_goal_zone[s as usize]
                    {
                        self.in_goal_zone[s as usize] = true;
                        self.stack.push(s);
                    }
                }
            }
            // Facts reached from the state without entering the goal zone; operators
            // crossing into it form the cut.
            self.in_before_zone.fill(false);
            self.stack.clear();
            for &f in &self.state_facts {
                if !self.in_before_zone[f as usize] {
                    self.in_before_zone[f as usize] = true;
                    self.stack.push(f);
                }
            }
            self.cut.clear();
            while let Some(f) = self.stack.pop() {
                for &op in r.ops_with_pre(f) {
                    let o = op as usize;
                    if self.supporter[o] != f {
                        continue;
                    }
                    for &a in &r.ops[o].add {
                        if self.in_goal_zone[a as usize] {
                            if !self.in_cut[o] {
                                self.in_cut[o] = true;
                                self.cut.push(op);
                            }
                        } else if !self.in_before_zone[a as usize] {
                            self.in_before_zone[a as usize] = true;
                            self.stack.push(a);
                        }
                    }
                }
            }
            let m = self
                .cut
                .iter()
                .map(|&o| self.op_cost[o as usize])
                .fold(f64::INFINITY, f64::min);
            if self.cut.is_empty() || m <= 0.0 || m == f64::INFINITY {
                // Cannot happen for a finite positive h_max; stop rather than loop.
                for &o in &self.cut {
                    self.in_cut[o as usize] = false;
                }
                return (total + h).max(floor);
            }
            total += m;
            for &o in &self.cut {
                self.op_cost[o as usize] -= m;
                self.in_cut[o as usize] = false;
            }
        }
    }

    /// Like `hmax` but runs the fixpoint to the end, returning the goal fact's cost.
    fn hmax_complete(&mut self) -> f64 {
        let r = &self.relaxed;
        self.fact_cost.fill(f64::INFINITY);
        for (u, op) in self.unsatisfied.iter_mut().zip(&r.ops) {
            *u = op.pre.len() as u32;
        }
        self.supporter.fill(NO_SUPPORTER);
        self.heap.clear();
        for &f in &self.state_facts {
            if self.fact_cost[f as usize] > 0.0 {
                self.fact_cost[f as usize] = 0.0;
                self.heap.push(FactEntry { cost: 0.0, fact: f });
            }
        }
        while let Some(FactEntry { cost, fact }) = self.heap.pop() {
            if cost > self.fact_cost[fact as usize] {
                continue;
            }
            for &op in r.ops_with_pre(fact) {
                let o = op as usize;
                self.unsatisfied[o] -= 1;
                if self.unsatisfied[o] != 0 {
                    continue;
                }
                self.supporter[o] = fact;
                let reached = cost + self.op_cost[o];
                for &a in &r.ops[o].add {
                    if reached < self.fact_cost[a as usize] {
                        self.fact_cost[a as usize] = reached;
                        self.heap.push(FactEntry {
                            cost: reached,
                            fact: a,
                        });
                    }
                }
            }
        }
        self.fact_cost[r.goal_fact() as usize]
    }
}
