//! h_max and landmark-cut over the [`RelaxedTask`], in integer costs.
//!
//! LM-cut repeatedly takes the h_max justification graph, finds the operators crossing
//! into the goal zone (a disjunctive action landmark), charges the cheapest of their
//! actions' remaining costs, and lowers those actions' costs. After the first full h_max
//! exploration, later ones are incremental: costs only go down, so only facts reached more
//! cheaply through the discounted operators are revisited.
//!
//! An action with many conditional effects becomes several relaxed operators sharing one
//! cost group (see [`RelaxedTask`]). Costs are kept per group, not per operator: a cut
//! charges each of its groups once, however many of the group's operators it contains,
//! which is a cost partition over actions and so admissible (every plan contains an action
//! of every landmark). Lowering a group's cost lowers all its operators; since that can
//! lower h_max by more than the charge, the result is maxed with the first h_max value,
//! which is admissible on its own.

use super::cost_queue::CostQueue;
use super::relaxed::{RelaxedOrigin, RelaxedTask};

const NONE: u32 = u32::MAX;
/// "Not reached".
pub(crate) const INFINITE: u64 = u64::MAX;

const PLAIN: u8 = 0;
const GOAL_ZONE: u8 = 1;
const BEFORE_GOAL_ZONE: u8 = 2;

/// Compressed rows: `start[i]..start[i + 1]` indexes `items` for row `i`.
#[derive(Clone, Debug, Default)]
struct Rows {
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Rows {
    fn from_lists<'a>(lists: impl Iterator<Item = &'a [u32]>) -> Self {
        let mut start = vec![0u32];
        let mut items = Vec::new();
        for l in lists {
            items.extend_from_slice(l);
            start.push(items.len() as u32);
        }
        Rows { start, items }
    }

    /// Transposes `rows` (over `0..rows.len()`) into rows over `0..columns`.
    fn transpose(&self, columns: usize) -> Self {
        let mut start = vec![0u32; columns + 1];
        for &c in &self.items {
            start[c as usize + 1] += 1;
        }
        for c in 0..columns {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; self.items.len()];
        for r in 0..self.len() {
            for &c in self.row(r) {
                items[fill[c as usize] as usize] = r as u32;
                fill[c as usize] += 1;
            }
        }
        Rows { start, items }
    }

    fn len(&self) -> usize {
        self.start.len() - 1
    }

    #[inline]
    fn row(&self, i: usize) -> &[u32] {
        &self.items[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

/// The relaxed operators in flat arrays, with the scratch space of one evaluation.
#[derive(Debug)]
pub(crate) struct LandmarkCut {
    goal: u32,
    op_pre: Rows,
    op_add: Rows,
    /// Number of preconditions of each operator.
    op_pre_count: Vec<u32>,
    /// The cost group (action) of each operator; the last group is free (axioms, goal).
    op_group: Vec<u32>,
    pre_of: Rows,
    achievers: Rows,
    group_ops: Rows,
    group_base: Vec<u64>,
    // Scratch.
    group_cost: Vec<u64>,
    fact_cost: Vec<u64>,
    status: Vec<u8>,
    unsatisfied: Vec<u32>,
    supporter: Vec<u32>,
    supporter_cost: Vec<u64>,
    queue: CostQueue,
    stack: Vec<u32>,
    zoned: Vec<u32>,
    cut: Vec<u32>,
    cut_groups: Vec<u32>,
    in_cut: Vec<bool>,
    /// Index entries scanned so far: a deterministic measure of the time spent.
    work: u64,
}

impl LandmarkCut {
    /// Prepares `relaxed`, whose action `i` costs `action_cost[i]` (already scaled to
    /// integers).
    pub(crate) fn new(relaxed: &RelaxedTask, action_cost: &[u64]) -> Self {
        let num_facts = relaxed.num_facts;
        let free_group = relaxed.num_groups as u32;
        let op_pre = Rows::from_lists(relaxed.ops.iter().map(|o| &o.pre[..]));
        let op_add = Rows::from_lists(relaxed.ops.iter().map(|o| &o.add[..]));
        let mut group_base = vec![0u64; relaxed.num_groups + 1];
        let op_group: Vec<u32> = relaxed
            .ops
            .iter()
            .map(|o| match (o.group, o.origin) {
                (Some(g), RelaxedOrigin::Action(a)) if g < free_group => {
                    group_base[g as usize] = action_cost.get(a as usize).copied().unwrap_or(0);
                    g
                }
                _ => free_group,
            })
            .collect();
        let groups = group_base.len();
        let group_of_op = Rows::from_lists(op_group.iter().map(std::slice::from_ref));
        let group_ops = group_of_op.transpose(groups);
        let pre_of = op_pre.transpose(num_facts);
        let achievers = op_add.transpose(num_facts);
        let n_ops = relaxed.ops.len();
        let max_cost = action_cost.iter().copied().max().unwrap_or(0);
        LandmarkCut {
            goal: relaxed.goal_fact(),
            op_pre_count: (0..n_ops).map(|o| op_pre.row(o).len() as u32).collect(),
            op_pre,
            op_add,
            op_group,
            pre_of,
            achievers,
            group_ops,
            group_cost: group_base.clone(),
            group_base,
            fact_cost: vec![INFINITE; num_facts],
            status: vec![PLAIN; num_facts],
            unsatisfied: vec![0; n_ops],
            supporter: vec![NONE; n_ops],
            supporter_cost: vec![INFINITE; n_ops],
            queue: CostQueue::for_max_cost(max_cost),
            stack: Vec::new(),
            zoned: Vec::new(),
            cut: Vec::new(),
            cut_groups: Vec::new(),
            in_cut: vec![false; groups],
            work: 0,
        }
    }

    /// Index entries scanned by all evaluations so far (proportional to their time).
    pub(crate) fn work(&self) -> u64 {
        self.work
    }

    #[inline]
    fn op_cost(&self, op: usize) -> u64 {
        self.group_cost[self.op_group[op] as usize]
    }

    /// h_max of the goal from the facts `init` (which hold at cost 0); `None` when the goal
    /// is unreachable in the relaxation.
    pub(crate) fn hmax(&mut self, init: &[u32]) -> Option<u64> {
        self.group_cost.copy_from_slice(&self.group_base);
        self.explore(init, true);
        let h = self.fact_cost[self.goal as usize];
        (h != INFINITE).then_some(h)
    }

    /// The LM-cut value from the facts `init`; `None` for a relaxed dead end.
    pub(crate) fn lmcut(&mut self, init: &[u32]) -> Option<u64> {
        self.group_cost.copy_from_slice(&self.group_base);
        self.explore(init, false);
        let hmax = self.fact_cost[self.goal as usize];
        if hmax == INFINITE {
            return None;
        }
        let mut total: u64 = 0;
        while self.fact_cost[self.goal as usize] != 0 {
            self.mark_goal_zone();
            self.find_cut(init);
            let m = self
                .cut
                .iter()
                .map(|&o| self.op_cost(o as usize))
                .min()
                .unwrap_or(0);
            if m == 0 {
                // Cannot happen while h_max is positive (cut operators are never free);
                // stop rather than loop.
                self.reset_zones();
                break;
            }
            total += m;
            for i in 0..self.cut.len() {
                let g = self.op_group[self.cut[i] as usize];
                if !self.in_cut[g as usize] {
                    self.in_cut[g as usize] = true;
                    self.cut_groups.push(g);
                }
            }
            for &g in &self.cut_groups {
                self.group_cost[g as usize] -= m;
            }
            self.explore_incrementally();
            for &g in &self.cut_groups {
                self.in_cut[g as usize] = false;
            }
            self.cut_groups.clear();
            self.reset_zones();
        }
        Some(total.max(hmax))
    }

    fn reset_zones(&mut self) {
        for &f in &self.zoned {
            self.status[f as usize] = PLAIN;
        }
        self.zoned.clear();
        self.cut.clear();
    }

    /// Full h_max exploration under the current costs, recording each operator's supporter
    /// (the precondition reached last, hence the costliest).
    fn explore(&mut self, init: &[u32], stop_at_goal: bool) {
        self.fact_cost.fill(INFINITE);
        self.unsatisfied.copy_from_slice(&self.op_pre_count);
        self.supporter.fill(NONE);
        self.queue.clear();
        for &f in init {
            let c = &mut self.fact_cost[f as usize];
            if *c != 0 {
                *c = 0;
                self.queue.push(0, f);
            }
        }
        while let Some((cost, fact)) = self.queue.pop() {
            if cost > self.fact_cost[fact as usize] {
                continue;
            }
            if stop_at_goal && fact == self.goal {
                break;
            }
            self.work += 1 + self.pre_of.row(fact as usize).len() as u64;
            for &op in self.pre_of.row(fact as usize) {
                let o = op as usize;
                self.unsatisfied[o] -= 1;
                if self.unsatisfied[o] != 0 {
                    continue;
                }
                self.supporter[o] = fact;
                self.supporter_cost[o] = cost;
                let reached = cost + self.group_cost[self.op_group[o] as usize];
                for &a in self.op_add.row(o) {
                    if reached < self.fact_cost[a as usize] {
                        self.fact_cost[a as usize] = reached;
                        self.queue.push(reached, a);
                    }
                }
            }
        }
    }

    /// The goal zone: facts from which the goal is reached by free operators of the
    /// justification graph.
    fn mark_goal_zone(&mut self) {
        self.stack.clear();
        self.status[self.goal as usize] = GOAL_ZONE;
        self.zoned.push(self.goal);
        self.stack.push(self.goal);
        while let Some(f) = self.stack.pop() {
            self.work += 1 + self.achievers.row(f as usize).len() as u64;
            for &op in self.achievers.row(f as usize) {
                let o = op as usize;
                let s = self.supporter[o];
                if s != NONE
                    && self.group_cost[self.op_group[o] as usize] == 0
                    && self.status[s as usize] != GOAL_ZONE
                {
                    self.status[s as usize] = GOAL_ZONE;
                    self.zoned.push(s);
                    self.stack.push(s);
                }
            }
        }
    }

    /// Facts reached from `init` without entering the goal zone; the operators that would
    /// enter it form the cut.
    fn find_cut(&mut self, init: &[u32]) {
        self.stack.clear();
        for &f in init {
            if self.status[f as usize] == PLAIN {
                self.status[f as usize] = BEFORE_GOAL_ZONE;
                self.zoned.push(f);
                self.stack.push(f);
            }
        }
        while let Some(f) = self.stack.pop() {
            self.work += 1 + self.pre_of.row(f as usize).len() as u64;
            for &op in self.pre_of.row(f as usize) {
                let o = op as usize;
                if self.supporter[o] != f {
                    continue;
                }
                let adds = self.op_add.row(o);
                if adds.iter().any(|&a| self.status[a as usize] == GOAL_ZONE) {
                    self.cut.push(op);
                    continue;
                }
                for &a in adds {
                    if self.status[a as usize] == PLAIN {
                        self.status[a as usize] = BEFORE_GOAL_ZONE;
                        self.zoned.push(a);
                        self.stack.push(a);
                    }
                }
            }
        }
    }

    /// Repairs h_max after the cut's actions became cheaper: costs only decrease, so a
    /// Dijkstra from the discounted operators' effects suffices.
    fn explore_incrementally(&mut self) {
        self.queue.clear();
        for &g in &self.cut_groups {
            let cost = self.group_cost[g as usize];
            for &op in self.group_ops.row(g as usize) {
                let o = op as usize;
                if self.supporter[o] == NONE {
                    continue;
                }
                let reached = self.supporter_cost[o] + cost;
                for &a in self.op_add.row(o) {
                    if reached < self.fact_cost[a as usize] {
                        self.fact_cost[a as usize] = reached;
                        self.queue.push(reached, a);
                    }
                }
            }
        }
        while let Some((cost, fact)) = self.queue.pop() {
            if cost > self.fact_cost[fact as usize] {
                continue;
            }
            self.work += 1 + self.pre_of.row(fact as usize).len() as u64;
            for &op in self.pre_of.row(fact as usize) {
                let o = op as usize;
                if self.supporter[o] != fact || self.supporter_cost[o] <= cost {
                    continue;
                }
                // The supporter got cheaper: the costliest precondition may now be another.
                let mut best = fact;
                let mut best_cost = cost;
                for &p in self.op_pre.row(o) {
                    let c = self.fact_cost[p as usize];
                    if c > best_cost {
                        best = p;
                        best_cost = c;
                    }
                }
                self.supporter[o] = best;
                let old = self.supporter_cost[o];
                self.supporter_cost[o] = best_cost;
                if best_cost < old {
                    let reached = best_cost + self.op_cost(o);
                    for &a in self.op_add.row(o) {
                        if reached < self.fact_cost[a as usize] {
                            self.fact_cost[a as usize] = reached;
                            self.queue.push(reached, a);
                        }
                    }
                }
            }
        }
    }
}
