//! Approximate geometric evaluation of skeletons (the paper's Sec. IV-F–IV-H).
//!
//! [`cost_terms`] holds the paper's formulas as pure functions — the normalised joint
//! displacement d̄_opt, the visibility cost c_vis, the viewpoint reach effort c̄_effort and
//! the viewpoint score c_view — so the cost streams, the skeleton evaluators and the tests
//! all compute exactly the same numbers.

pub mod cost_terms;
pub mod estimate;
pub mod evaluator;
pub mod problem;
pub(crate) mod propagation;
pub mod skeleton;

pub use cost_terms::{
    CostTermError, ViewCostParams, ViewCostTerms, normalized_joint_distance, view_cost,
    viewpoint_reach_effort, visibility_cost,
};
pub use estimate::{ActionEstimate, CostTerm, SkeletonEstimate};
pub use evaluator::{
    EVALUATION_IK_ATTEMPTS, EVALUATION_IK_ITERATIONS, EVALUATION_IK_STALL, GeometricEvaluator,
    SkeletonEvaluator, UnitCostEvaluator, cheapest, evaluator, feasible_first,
};
pub use problem::{EvaluationProblem, infer_pose_fluent, observing_schemas};
pub use propagation::parked;
pub use skeleton::{Skeleton, SkeletonAction};
