//! Top-K skeleton search over a [`crate::task::GroundTask`].
//!
//! `k = 1`: A* with reopening under an admissible heuristic (by default LM-cut raced
//! against blind search) returns an optimal plan. `k > 1`: the state graph is explored
//! up to a cost bound, exact goal distances are computed on it, and loop-free plans are
//! enumerated best-first over a prefix tree in nondecreasing cost; the bound grows until K
//! plans are found or none remain.

pub mod axioms;
mod cost_queue;
pub mod error;
pub mod heuristic;
pub mod limits;
mod lmcut;
mod open_list;
pub mod plan;
pub mod plan_identity;
pub mod planner;
mod prune;
mod queue;
mod race;
pub mod registry;
pub mod relaxed;
mod simplify;
mod state_space;
pub mod successors;
#[cfg(test)]
mod test_tasks;
mod top_k;

pub use axioms::AxiomEvaluator;
pub use error::SearchError;
pub use heuristic::{Heuristic, HeuristicKind};
pub use limits::{LimitReached, SearchLimits};
pub use plan::{Plan, SearchResult, SearchStats, SearchStatus};
pub use plan_identity::PlanIdentity;
pub use planner::{HeuristicChoice, SearchConfig, plan_cost, search};
pub use registry::{StateId, StateRegistry};
pub use successors::{SuccessorGenerator, action_cost};
