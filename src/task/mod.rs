//! Grounding: from a lifted domain and problem to a [`GroundTask`] over numbered atoms.

mod axioms;
pub mod error;
pub mod explain;
pub mod ground;
pub mod ground_task;
mod instantiate;
mod normalize;
pub mod optimistic;
pub mod plan_file;
mod reachability;
pub mod state;
pub mod stream_plan;
pub mod validate;

pub use error::GroundError;
pub use explain::{Blocker, DeadAction, Explanation, explain_unsolvable};
pub use ground::{GroundLimits, ground, ground_within};
pub use ground_task::{
    ActionId, AtomId, Axiom, CondEffect, Conjunction, GroundAction, GroundAtom, GroundTask,
};
pub use plan_file::{Plan, PlanFileError, PlanStep, parse_plan};
pub use state::StateBits;
pub use stream_plan::{StreamPlanEntry, stream_plan};
pub use validate::{
    FailureReason, PlanFailure, ValidationReport, goal_conjuncts, simulate, supporting_facts,
    validate,
};
