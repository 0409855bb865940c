//! The loop: observe → update belief → imagine → determinize → decide → refine → execute →
//! replan, with the per-trial record the experiments aggregate.

pub mod blockers;
pub mod decision;
pub mod error;
pub mod huge_pages;
pub mod imagination;
pub mod occluders;
pub mod planning_problem;
pub mod setup;
pub mod trial;
pub mod trial_record;

pub use crate::tamp::{SYMBOLIC_MEMO_CAPACITY, SymbolicMemo, SymbolicPlan};
pub use decision::{Decision, DecisionInput, decide, evaluator, iteration_problem, on_pool};
pub use error::RunError;
pub use huge_pages::avoid_transparent_huge_pages;
pub use planning_problem::{PlanningProblem, ProblemState};
pub use trial::{Narrator, Silent, TrialSetup, panda_context, run_trial, stream_params};
pub use trial_record::{IterationRecord, TrialRecord};
