//! The robot's state as an executor reports it.

use crate::geometry::{ObjectId, Pose};

/// The gripper: how far the fingers are apart and what they hold.
#[derive(Clone, Debug, PartialEq)]
pub struct GripperState {
    /// Distance between the fingers in metres.
    pub opening: f64,
    /// The object between the closed fingers, if any.
    pub holding: Option<ObjectId>,
}

/// Where the robot is.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotState {
    /// The full model configuration ([`crate::robot::RobotModel::dof`] values, gripper
    /// joints included), in the model's configuration order.
    pub joints: Vec<f64>,
    /// The gripper.
    pub gripper: GripperState,
    /// World pose of the robot's root frame.
    pub base: Pose,
    /// World pose of the tool centre point (between the fingertips).
    pub tcp: Pose,
}
