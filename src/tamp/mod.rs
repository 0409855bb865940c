//! The TAMP engine: any PDDL domain, problem file and stream file, solved and executed on an
//! executor (the simulator or a robot), with the goal judged on the world.
//!
//! A run config names the user's problem (`task.problem`) beside the domain, stream files
//! and scene; its objects name scene things or value objects bound in `[values]`
//! ([`world_binding`]). [`solver::solve`] runs PDDLStream's focused algorithm in its
//! adaptive form with non-unit skeleton costs, binds the cheapest skeleton with backtracking,
//! executes it, and replans from the observed state ([`world_state`]). `docs/tamp.md` is the
//! user's guide.

pub mod answers;
pub mod error;
pub mod execution;
pub mod focused;
pub mod interrupt;
pub mod narrator;
pub mod record;
pub mod replanning;
pub mod setup;
pub mod solver;
pub mod symbolic_memo;
pub mod world_binding;
pub mod world_state;

pub use error::TampError;
pub use execution::{Done, Execution, ExecutionWatch, LINK_LOST, Proceed, execute};
pub use focused::{Bound, PlanOutcome, PlanningInput, PricedRound, plan, price_round};
pub use narrator::{Narrator, Silent};
pub use record::{GoalAtomRecord, PhaseTimes, StreamPlanStep, TampIteration, TampRecord};
pub use replanning::{Application, Engine, Posed, PosedProblem, on_pool, run};
pub use setup::{TampSetup, merge_stream_files, panda_context, stream_params};
pub use solver::{UNMOVED_TOLERANCE, solve, solve_recorded};
pub use symbolic_memo::{EagerAnswer, MemoKey, SYMBOLIC_MEMO_CAPACITY, SymbolicMemo, SymbolicPlan};
pub use world_binding::{WorldBinding, bind_world};
pub use world_state::WorldState;
