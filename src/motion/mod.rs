//! Motion planning: batched trajectory optimisation on the CPU with a sampling fallback.
//!
//! - [`MotionPlanner`]: the front. One call from a start to a goal configuration in a
//!   [`MotionScene`], optionally carrying a [`HeldObject`], gives a timed
//!   [`JointTrajectory`](crate::robot::JointTrajectory) that the exact checker has validated
//!   every [`MotionConfig::dense_resolution`] (5 mrad by default) along the path.
//! - [`TrajectoryCost`]: smoothness + swept sphere-vs-scene collision + self-collision +
//!   joint limits over `T` waypoints, with analytic gradients through the sphere kinematics
//!   ([`SphereRobot`]), generic over `f32`/`f64` ([`Real`]); [`TrajectoryCost::evaluate_batch`]
//!   evaluates many trajectories in parallel.
//! - [`TrajectoryOptimizer`]: N seeds minimised by [`Lbfgs`] on rayon tasks in lock-step
//!   rounds; stops at the first feasible converged seed that passes dense checking.
//! - [`RrtConnect`]: the sampling fallback, with shortcutting.
//! - [`time_parameterize`]: time stamps within velocity and acceleration limits.
//! - [`bench`]: the seeded reach-problem study behind `imagine-tamp bench motion`.
//!
//! Every random choice flows from a seed; seeds are optimised independently and picked in a
//! fixed order, so results do not depend on the number of threads.

pub mod bench;
pub mod cost;
pub mod error;
pub mod held_object;
pub mod lbfgs;
pub mod motion_scene;
pub mod obstacle;
pub mod optimizer;
pub mod planned_joints;
pub mod planner;
pub mod real;
pub mod rrt_connect;
pub mod sphere_robot;
pub mod time_parameterization;
pub mod validation;
pub mod vector;

pub use cost::{ContactAllowance, CostValue, CostWeights, CostWorkspace, TrajectoryCost};
pub use error::{Endpoint, MotionError};
pub use held_object::{HeldObject, cover_with_spheres};
pub use lbfgs::{Lbfgs, LbfgsConfig, Objective, StepOutcome};
pub use motion_scene::MotionScene;
pub use obstacle::{Obstacle, ObstacleSet, ObstacleShape};
pub use optimizer::{OptimizedTrajectory, OptimizerConfig, OptimizerReport, TrajectoryOptimizer};
pub use planned_joints::PlannedJoints;
pub use planner::{MotionConfig, MotionPlan, MotionPlanner, MotionRequest, PlanMethod};
pub use real::Real;
pub use rrt_connect::{RrtConfig, RrtConnect, RrtOutcome};
pub use sphere_robot::SphereRobot;
pub use time_parameterization::{TimingLimits, limit_ratios, time_parameterize};
pub use validation::{MotionValidity, PathValidator};
