//! Best-first exploration of the state space: A* with reopening (optimal under an
//! admissible, possibly inconsistent heuristic), optionally recording every transition of
//! the states it expands so that top-K enumeration can run on the explicit graph.

use super::axioms::AxiomEvaluator;
use super::heuristic::{Heuristic, HeuristicKind};
use super::limits::{Budget, LimitReached};
use super::open_list::OpenList;
use super::queue::{NodeEntry, within};
use super::registry::{StateId, StateRegistry};
use super::successors::{SuccessorGenerator, action_cost, apply_into};
use crate::task::{ActionId, GroundTask, StateBits};

const NONE: u32 = u32::MAX;

/// Cost of generating one successor in [`StateSpace::work`] units (measured: about 240 ns
/// per generated state in blind search, about 2 ns per LM-cut index entry).
pub(crate) const GENERATION_WORK: u64 = 120;

/// Why [`StateSpace::explore`] returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum ExploreStop {
    /// A goal state was popped (only when asked to stop at goals); its `g` is optimal.
    Goal(StateId),
    /// Every open node has `f` above the bound; the smallest such `f` is given.
    Bounded(f64),
    /// The open list ran empty: every reachable non-dead-end state was expanded.
    Exhausted,
}

/// One recorded transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Transition {
    pub action: ActionId,
    pub target: StateId,
    pub cost: f64,
}

/// The explored part of the state space.
pub(crate) struct StateSpace<'t> {
    task: &'t GroundTask,
    successors: SuccessorGenerator,
    axioms: AxiomEvaluator,
    heuristic: Heuristic,
    registry: StateRegistry,
    record_transitions: bool,
    /// Deduplicate transitions whose actions print alike (grounding duplicates).
    action_label: Option<Vec<u32>>,
    g: Vec<f64>,
    /// The heuristic value, or (while `evaluated` is false) a lower bound on it.
    h: Vec<f64>,
    /// Whether `h` holds the heuristic's own value. Successors are not evaluated when
    /// generated but when first popped (deferred evaluation): most generated states are
    /// never expanded, and A* stays optimal on lower-bound keys (see `explore_for`).
    evaluated: Vec<bool>,
    goal: Vec<bool>,
    parent: Vec<u32>,
    parent_action: Vec<u32>,
    expanded_g: Vec<f64>,
    first_transition: Vec<u32>,
    transition_count: Vec<u32>,
    transitions: Vec<Transition>,
    open: OpenList,
    current: StateBits,
    next: StateBits,
    applicable: Vec<ActionId>,
    /// Expansions, counting re-expansions.
    pub expanded: usize,
    /// Successors generated.
    pub generated: usize,
    /// Expansions of already expanded states whose `g` improved.
    pub reopened: usize,
    /// Heuristic value of the initial state.
    pub initial_h: f64,
}

impl<'t> StateSpace<'t> {
    /// Registers the initial state. `action_label[a]` (when given) names equal-printing
    /// actions alike so that only the first of them becomes a transition.
    pub(crate) fn new(
        task: &'t GroundTask,
        heuristic: Heuristic,
        record_transitions: bool,
        action_label: Option<Vec<u32>>,
    ) -> Self {
        let width = task.atoms.len();
        let mut space = StateSpace {
            task,
            successors: SuccessorGenerator::new(task),
            axioms: AxiomEvaluator::new(task),
            heuristic,
            registry: StateRegistry::new(width.div_ceil(64)),
            record_transitions,
            action_label,
            g: Vec::new(),
            h: Vec::new(),
            evaluated: Vec::new(),
            goal: Vec::new(),
            parent: Vec::new(),
            parent_action: Vec::new(),
            expanded_g: Vec::new(),
            first_transition: Vec::new(),
            transition_count: Vec::new(),
            transitions: Vec::new(),
            open: OpenList::new(
                task.actions
                    .iter()
                    .all(|a| action_cost(task, a) == 0.0 || action_cost(task, a) == 1.0),
            ),
            current: StateBits::new(width),
            next: StateBits::new(width),
            applicable: Vec::new(),
            expanded: 0,
            generated: 0,
            reopened: 0,
            initial_h: 0.0,
        };
        let init = task.initial_state();
        space.next.words_mut().copy_from_slice(init.words());
        let id = space.register_next(None);
        space.g[id.index()] = 0.0;
        let h = space.h[id.index()];
        space.initial_h = h;
        if h.is_finite() {
            space.open.push(NodeEntry {
                f: h,
                g: 0.0,
                id: id.0,
            });
        }
        space
    }

    /// Number of distinct states seen.
    pub(crate) fn num_states(&self) -> usize {
        self.registry.len()
    }

    /// The initial state.
    pub(crate) fn initial(&self) -> StateId {
        StateId(0)
    }

    /// True when `s` satisfies the goal.
    pub(crate) fn is_goal(&self, s: StateId) -> bool {
        self.goal[s.index()]
    }

    /// Best known cost from the initial state.
    pub(crate) fn g(&self, s: StateId) -> f64 {
        self.g[s.index()]
    }

    /// The recorded transitions out of `s` (empty unless `s` was expanded).
    pub(crate) fn transitions(&self, s: StateId) -> &[Transition] {
        let i = s.index();
        let start = self.first_transition[i];
        if start == NONE {
            return &[];
        }
        &self.transitions[start as usize..(start + self.transition_count[i]) as usize]
    }

    /// The smallest `f` on the open list (stale entries dropped), if any.
    pub(crate) fn open_min_f(&mut self) -> Option<f64> {
        while let Some(top) = self.open.peek() {
            if self.is_stale(&top) {
                self.open.pop();
            } else {
                return Some(top.f);
            }
        }
        None
    }

    fn is_stale(&self, e: &NodeEntry) -> bool {
        let i = e.id as usize;
        e.g > self.g[i] || self.expanded_g[i] <= e.g
    }

    /// Interns `self.next` with its goal flag. A new state's heuristic value is computed
    /// now without `bound`, else deferred with `bound` as its lower bound; a known
    /// unevaluated state's bound rises to `bound` when that is higher.
    fn register_next(&mut self, bound: Option<f64>) -> StateId {
        let (id, new) = self.registry.insert(self.next.words());
        if new {
            let goal = self.task.is_goal(&self.next);
            // A goal's admissible estimate is 0; blind search estimates nothing.
            let exact = goal || self.heuristic.kind() == HeuristicKind::Blind;
            let (h, evaluated) = match bound {
                _ if exact => (0.0, true),
                Some(bound) => (bound, false),
                None => (self.heuristic.evaluate(&self.next), true),
            };
            self.g.push(f64::INFINITY);
            self.h.push(h);
            self.evaluated.push(evaluated);
            self.goal.push(goal);
            self.parent.push(NONE);
            self.parent_action.push(NONE);
            self.expanded_g.push(f64::INFINITY);
            self.first_transition.push(NONE);
            self.transition_count.push(0);
        }
        if !new
            && let Some(bound) = bound
            && !self.evaluated[id.index()]
            && bound > self.h[id.index()]
        {
            self.h[id.index()] = bound;
        }
        id
    }

    /// Expands open states in order of `f` (ties: deeper first) while `f ≤ bound`. With
    /// `stop_at_goal`, returns at the first goal popped, leaving it open.
    pub(crate) fn explore(
        &mut self,
        bound: f64,
        stop_at_goal: bool,
        budget: &Budget,
    ) -> Result<ExploreStop, LimitReached> {
        loop {
            if let Some(stop) = self.explore_for(bound, stop_at_goal, budget, usize::MAX)? {
                return Ok(stop);
            }
        }
    }

    /// Like [`Self::explore`], but returns `Ok(None)` after `expansions` expansions when it
    /// has not stopped by then, so that several searches can take turns.
    pub(crate) fn explore_for(
        &mut self,
        bound: f64,
        stop_at_goal: bool,
        budget: &Budget,
        expansions: usize,
    ) -> Result<Option<ExploreStop>, LimitReached> {
        for _ in 0..expansions {
            let Some(f) = self.open_min_f() else {
                return Ok(Some(ExploreStop::Exhausted));
            };
            if !within(f, bound) {
                return Ok(Some(ExploreStop::Bounded(f)));
            }
            let Some(entry) = self.open.pop() else {
                return Ok(Some(ExploreStop::Exhausted));
            };
            let s = StateId(entry.id);
            if stop_at_goal && self.goal[s.index()] {
                self.open.push(entry);
                return Ok(Some(ExploreStop::Goal(s)));
            }
            // An entry's key may be a lower bound: the parent's value less the action's cost,
            // which no admissible estimate can beat (h*(s) ≥ h*(parent) − cost). The state is
            // evaluated when first popped; an entry whose key is below the state's value
            // (this one, or another pushed before the evaluation) goes back to wait its turn.
            let i = s.index();
            if !self.evaluated[i] {
                self.current
                    .words_mut()
                    .copy_from_slice(self.registry.words(s));
                self.h[i] = self.heuristic.evaluate(&self.current).max(self.h[i]);
                self.evaluated[i] = true;
            }
            let h = self.h[i];
            if !h.is_finite() {
                continue;
            }
            let f = entry.g + h;
            if f > entry.f + 1e-9 * entry.f.abs().max(1.0) {
                self.open.push(NodeEntry {
                    f,
                    g: entry.g,
                    id: entry.id,
                });
                continue;
            }
            // Every expansion: one expansion under LM-cut can take milliseconds, and a
            // clock read costs nanoseconds.
            budget.check_time()?;
            self.expand(s, entry.g);
            budget.check_states(self.registry.len())?;
            if self.expanded % 64 == 0 {
                budget.check_memory(self.memory_bytes())?;
            }
        }
        Ok(None)
    }

    /// A deterministic measure of the time spent so far, in units of about one scanned
    /// heuristic index entry: generating a successor (applicability, effects, hashing) costs
    /// about as much as [`GENERATION_WORK`] of them.
    pub(crate) fn work(&self) -> u64 {
        self.heuristic.work() + self.generated as u64 * GENERATION_WORK
    }

    /// Bytes allocated for the stored states, their bookkeeping, recorded transitions and
    /// the open list (capacities, so growth slack counts).
    pub(crate) fn memory_bytes(&self) -> usize {
        let per_state = self.g.capacity() * 8
            + self.h.capacity() * 8
            + self.evaluated.capacity()
            + self.goal.capacity()
            + self.parent.capacity() * 4
            + self.parent_action.capacity() * 4
            + self.expanded_g.capacity() * 8
            + self.first_transition.capacity() * 4
            + self.transition_count.capacity() * 4;
        let transitions = self.transitions.capacity() * std::mem::size_of::<Transition>();
        self.registry.memory_bytes() + per_state + transitions + self.open.memory_bytes()
    }

    /// The heuristic guiding this exploration.
    pub(crate) fn heuristic_kind(&self) -> HeuristicKind {
        self.heuristic.kind()
    }

    fn expand(&mut self, s: StateId, g: f64) {
        let i = s.index();
        if self.expanded_g[i].is_finite() {
            self.reopened += 1;
        }
        self.expanded_g[i] = g;
        self.expanded += 1;
        let first_time = self.first_transition[i] == NONE;
        let record = self.record_transitions && first_time;
        if record {
            self.first_transition[i] = self.transitions.len() as u32;
        }
        self.current
            .words_mut()
            .copy_from_slice(self.registry.words(s));
        self.applicable.clear();
        let mut applicable = std::mem::take(&mut self.applicable);
        self.successors
            .applicable(self.task, &self.current, &mut applicable);
        let task = self.task;
        for &a in &applicable {
            let action = &task.actions[a.index()];
            apply_into(&mut self.axioms, action, &self.current, &mut self.next);
            self.generated += 1;
            let cost = action_cost(task, action);
            let t = self.register_next(Some((self.h[i] - cost).max(0.0)));
            if record && !self.duplicate_transition(i, a, t) {
                self.transitions.push(Transition {
                    action: a,
                    target: t,
                    cost,
                });
                self.transition_count[i] += 1;
            }
            let g2 = g + cost;
            let ti = t.index();
            if g2 < self.g[ti] {
                self.g[ti] = g2;
                self.parent[ti] = s.0;
                self.parent_action[ti] = a.0;
                let h = self.h[ti];
                if h.is_finite() {
                    self.open.push(NodeEntry {
                        f: g2 + h,
                        g: g2,
                        id: t.0,
                    });
                }
            }
        }
        self.applicable = applicable;
    }

    /// True when `s` already has a transition to `t` by an action printing like `a`.
    fn duplicate_transition(&self, s: usize, a: ActionId, t: StateId) -> bool {
        let Some(labels) = &self.action_label else {
            return false;
        };
        let start = self.first_transition[s] as usize;
        let label = labels[a.index()];
        self.transitions[start..]
            .iter()
            .any(|tr| labels[tr.action.index()] == label && tr.target == t)
    }

    /// The actions from the initial state to `s` along best-`g` parents.
    pub(crate) fn path_to(&self, s: StateId) -> Vec<ActionId> {
        let mut actions = Vec::new();
        let mut cur = s.index();
        // Parent links follow strictly improving g-values, so they cannot cycle; the cap
        // only guards against a broken invariant.
        while self.parent[cur] != NONE && actions.len() <= self.registry.len() {
            actions.push(ActionId(self.parent_action[cur]));
            cur = self.parent[cur] as usize;
        }
        actions.reverse();
        actions
    }
}
