//! Search results: plans, why the search stopped, and statistics.

use std::fmt;
use std::time::Duration;

use super::heuristic::HeuristicKind;
use super::limits::LimitReached;
use crate::task::{ActionId, GroundTask};

/// A sequence of ground actions and its cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The actions, in order.
    pub actions: Vec<ActionId>,
    /// Total cost (the length in unit-cost tasks).
    pub cost: f64,
}

impl Plan {
    /// Number of actions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// True for the empty plan (the goal holds initially).
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// The actions in PDDL syntax, e.g. `(pick-up a)`.
    pub fn pddl(&self, task: &GroundTask) -> Vec<String> {
        self.actions
            .iter()
            .filter_map(|a| task.actions.get(a.index()).map(|x| x.pddl()))
            .collect()
    }
}

/// How a search ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SearchStatus {
    /// The requested number of plans was found.
    Found,
    /// Fewer plans than requested exist: every loop-free plan is in the result.
    AllPlansFound,
    /// The goal is unreachable.
    NoPlan,
    /// A budget ran out; the plans found so far are the cheapest ones, in order, but more
    /// (or any at all) may exist.
    Cut(LimitReached),
}

impl fmt::Display for SearchStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SearchStatus::Found => f.write_str("found"),
            SearchStatus::AllPlansFound => f.write_str("all plans found"),
            SearchStatus::NoPlan => f.write_str("no plan exists"),
            SearchStatus::Cut(why) => write!(f, "search cut: {why}"),
        }
    }
}

/// Counters of one search.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SearchStats {
    /// Ground actions of the task.
    pub ground_actions: usize,
    /// State expansions (re-expansions included).
    pub expanded: usize,
    /// Successor states generated.
    pub generated: usize,
    /// Re-expansions after a cheaper path was found.
    pub reopened: usize,
    /// Distinct states stored.
    pub states: usize,
    /// Heuristic value of the initial state.
    pub initial_h: f64,
    /// Plan prefixes created by the top-K enumeration (last round).
    pub prefixes: usize,
    /// Cost bound of the last top-K round (the optimal cost for k = 1).
    pub bound: f64,
    /// Top-K enumeration rounds.
    pub rounds: usize,
    /// The heuristic used.
    pub heuristic: Option<HeuristicKind>,
    /// Wall time of the search (grounding excluded).
    pub time: Duration,
}

/// Plans found, in nondecreasing cost, with status and statistics.
#[derive(Clone, Debug)]
pub struct SearchResult {
    /// The plans: distinct, loop-free, nondecreasing cost.
    pub plans: Vec<Plan>,
    /// How the search ended.
    pub status: SearchStatus,
    /// Counters.
    pub stats: SearchStats,
}
