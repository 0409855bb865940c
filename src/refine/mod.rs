//! Refinement (the paper's Sec. IV-I): turning the cheapest skeleton into concrete grasps,
//! placements, viewpoints, arm configurations and collision-free motions, walking the
//! skeleton through the same hypothetical states its evaluation priced, backtracking over
//! each action's candidates and falling back to the next skeleton when one cannot be
//! refined.

pub mod primitive;
pub mod refined_plan;
pub mod refiner;

pub use primitive::{ActionPrimitives, ExecutionPrimitive};
pub use refined_plan::{RefinedAction, RefinedPlan};
pub use refiner::{
    AcceptBinding, MOTION_HOLDING_FLUENT, RefineError, RefineHorizon, RefinementReport, Refiner,
    RefinerConfig,
};
