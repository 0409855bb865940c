//! Robot models (URDF), forward and inverse kinematics.
//!
//! - [`urdf`]: loading URDF files (primitives, meshes as convex hulls, `package://` paths).
//! - [`model`]: [`RobotModel`] with typed [`LinkId`]/[`JointId`] handles, limits and
//!   the configuration layout (active joints in chain order, mimic joints excluded).
//! - [`fk`], [`chain`], [`jacobian`]: forward kinematics of all links, serial chains and
//!   geometric Jacobians.
//! - [`ik`], [`ik_batch`]: damped-least-squares inverse kinematics with limits, seeded
//!   restarts and a parallel, thread-count-independent batch API; [`reach_bound`] refuses
//!   poses no configuration reaches before any restart is spent; [`ik_seeds`] holds the
//!   restart seeds nearest a target's pose.
//! - [`collision_model`]: the sphere model and self-collision ignore list;
//!   [`self_collision_table`]: the sphere pairs a self-collision check tests, by link pair.
//! - [`panda`]: the shipped Franka Emika Panda.
//!
//! Poses are `nalgebra::Isometry3<f64>`, the project's pose type.

pub mod chain;
pub mod collision_model;
pub mod error;
pub mod fk;
pub mod ik;
pub mod ik_batch;
pub mod ik_seeds;
pub mod jacobian;
pub mod link_geometry;
pub mod mesh;
pub mod model;
pub mod panda;
pub mod reach_bound;
pub mod self_collision_table;
pub mod trajectory;
pub mod urdf;

pub use chain::{ChainJoint, ChainJointKind, KinematicChain};
pub use collision_model::LinkSphere;
pub use error::{KinematicsError, RobotError};
pub use ik::{AcceptAll, IkConfig, IkError, IkFilter, IkMode, IkSolution, IkSolver};
pub use ik_batch::{IkBatchStats, derive_seed};
pub use ik_seeds::IkSeedLibrary;
pub use link_geometry::{GeometrySource, LinkGeometry, Shape};
pub use model::{Joint, JointId, JointKind, JointLimits, Link, LinkId, RobotModel};
pub use reach_bound::{ReachBound, ReachCheck};
pub use self_collision_table::{SelfCollisionTable, sphere_pairs};
pub use trajectory::{JointTrajectory, joint_distance};
pub use urdf::{LoadedRobot, MeshPolicy, UrdfLoader};
