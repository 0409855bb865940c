//! Loop-free top-K enumeration on an explicit, cost-bounded part of the state graph.
//!
//! Every plan of cost ≤ `bound` only visits states with g* + h ≤ `bound`, all of which the
//! bounded exploration expanded, so its transitions are all recorded. Exact goal distances
//! on that graph (backward Dijkstra) are then a perfect-within-the-graph estimate, and a
//! best-first walk over a prefix tree pops complete plans in nondecreasing cost. A prefix is
//! extended only to states not already on it, so no plan repeats a state.

use std::collections::BinaryHeap;

use hashbrown::HashSet;

use super::limits::{Budget, LimitReached};
use super::plan_identity::{Observing, SegmentKey};
use super::queue::{NodeEntry, within};
use super::registry::StateId;
use super::state_space::StateSpace;
use crate::task::ActionId;

const ROOT: u32 = u32::MAX;

/// Goal distance of every known state over the recorded transitions
/// (`f64::INFINITY` where no recorded path reaches a goal).
pub(crate) fn goal_distances(space: &StateSpace<'_>) -> Vec<f64> {
    let n = space.num_states();
    // Reverse adjacency in compressed rows.
    let mut start = vec![0u32; n + 1];
    for s in 0..n {
        for tr in space.transitions(StateId(s as u32)) {
            start[tr.target.index() + 1] += 1;
        }
    }
    for s in 0..n {
        start[s + 1] += start[s];
    }
    let mut fill = start.clone();
    let mut rev: Vec<(u32, f64)> = vec![(0, 0.0); start[n] as usize];
    for s in 0..n {
        for tr in space.transitions(StateId(s as u32)) {
            let t = tr.target.index();
            rev[fill[t] as usize] = (s as u32, tr.cost);
            fill[t] += 1;
        }
    }
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    for (s, d) in dist.iter_mut().enumerate() {
        if space.is_goal(StateId(s as u32)) {
            *d = 0.0;
            heap.push(NodeEntry {
                f: 0.0,
                g: 0.0,
                id: s as u32,
            });
        }
    }
    while let Some(NodeEntry { f, id, .. }) = heap.pop() {
        let t = id as usize;
        if f > dist[t] {
            continue;
        }
        for &(s, c) in &rev[start[t] as usize..start[t + 1] as usize] {
            let d = f + c;
            if d < dist[s as usize] {
                dist[s as usize] = d;
                heap.push(NodeEntry {
                    f: d,
                    g: 0.0,
                    id: s,
                });
            }
        }
    }
    dist
}

/// A node of the prefix tree: the path from the root to it is a loop-free action sequence.
#[derive(Clone, Copy, Debug)]
struct Prefix {
    parent: u32,
    action: ActionId,
    state: StateId,
    g: f64,
    /// Its identity under `observing` (unused without).
    key: SegmentKey,
}

/// What one enumeration round produced.
#[derive(Debug)]
pub(crate) struct Enumeration {
    /// Plans of cost ≤ the bound, nondecreasing cost, at most `k`.
    pub plans: Vec<(Vec<ActionId>, f64)>,
    /// Smallest priority above the bound that was pruned (the next useful bound).
    pub next_bound: f64,
    /// Prefixes created.
    pub prefixes: usize,
    /// Set when a budget ran out; `plans` are still the cheapest ones, in order.
    pub cut: Option<LimitReached>,
}

/// Enumerates up to `k` loop-free plans of cost ≤ `bound` in nondecreasing cost.
/// `labels` (when given) identifies actions that print alike; plans equal under it are
/// reported once. With `observing` (a flag per action), plans that differ only in the order
/// of the actions between two observations (or, with `first_only`, that do the same before
/// the first one) are reported once, the first found
/// ([`super::plan_identity::PlanIdentity`]).
pub(crate) fn enumerate(
    space: &StateSpace<'_>,
    dist: &[f64],
    bound: f64,
    k: usize,
    labels: Option<&[u32]>,
    observing: Option<Observing<'_>>,
    budget: &Budget,
) -> Enumeration {
    let mut out = Enumeration {
        plans: Vec::new(),
        next_bound: f64::INFINITY,
        prefixes: 0,
        cut: None,
    };
    let init = space.initial();
    let d0 = dist[init.index()];
    if !d0.is_finite() {
        return out;
    }
    if !within(d0, bound) {
        out.next_bound = d0;
        return out;
    }
    let mut nodes = vec![Prefix {
        parent: ROOT,
        action: ActionId(0),
        state: init,
        g: 0.0,
        key: SegmentKey::default(),
    }];
    let mut heap = BinaryHeap::new();
    heap.push(NodeEntry {
        f: d0,
        g: 0.0,
        id: 0,
    });
    let mut seen_labels: HashSet<Vec<u32>> = HashSet::new();
    let label = |a: ActionId| labels.map_or(a.0, |l| l[a.index()]);
    // Under `observing`: (state, key) pairs some prefix already reached, and the keys of
    // the plans reported.
    let mut reached: HashSet<(StateId, SegmentKey)> = HashSet::new();
    let mut reported: HashSet<SegmentKey> = HashSet::new();
    let mut pops = 0usize;
    while let Some(NodeEntry { id, .. }) = heap.pop() {
        pops += 1;
        if pops % 4096 == 0 {
            if let Err(e) = budget
                .check_time()
                .and_then(|()| budget.check_prefixes(nodes.len()))
            {
                out.cut = Some(e);
                break;
            }
        }
        let node = nodes[id as usize];
        if space.is_goal(node.state) {
            let actions = actions_of(&nodes, id);
            let fresh = match (observing, labels) {
                (Some(_), _) => reported.insert(node.key),
                (None, Some(l)) => {
                    seen_labels.insert(actions.iter().map(|a| l[a.index()]).collect())
                }
                (None, None) => true,
            };
            if fresh {
                out.plans.push((actions, node.g));
                if out.plans.len() >= k {
                    break;
                }
            }
        }
        for tr in space.transitions(node.state) {
            let d = dist[tr.target.index()];
            if !d.is_finite() {
                continue;
            }
            let g = node.g + tr.cost;
            let f = g + d;
            if !within(f, bound) {
                out.next_bound = out.next_bound.min(f);
                continue;
            }
            if on_prefix(&nodes, id, tr.target) {
                continue;
            }
            let key = match observing {
                Some(o) => {
                    let observes = o.flags.get(tr.action.index()).copied().unwrap_or(false);
                    let key = node.key.then(label(tr.action), observes, o.first_only);
                    if !reached.insert((tr.target, key)) {
                        continue;
                    }
                    key
                }
                None => SegmentKey::default(),
            };
            let child = nodes.len() as u32;
            nodes.push(Prefix {
                parent: id,
                action: tr.action,
                state: tr.target,
                g,
                key,
            });
            heap.push(NodeEntry { f, g, id: child });
        }
    }
    out.prefixes = nodes.len();
    out
}

/// True when `state` occurs on the path from the root to prefix `id`.
fn on_prefix(nodes: &[Prefix], mut id: u32, state: StateId) -> bool {
    while id != ROOT {
        let n = &nodes[id as usize];
        if n.state == state {
            return true;
        }
        id = n.parent;
    }
    false
}

fn actions_of(nodes: &[Prefix], mut id: u32) -> Vec<ActionId> {
    let mut actions = Vec::new();
    while id != ROOT {
        let n = &nodes[id as usize];
        if n.parent == ROOT {
            break;
        }
        actions.push(n.action);
        id = n.parent;
    }
    actions.reverse();
    actions
}
