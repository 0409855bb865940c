//! Why an executor refused or failed a command.

use crate::geometry::{ObjectId, SceneError};
use crate::render::RenderError;
use crate::robot::{KinematicsError, RobotError};

use super::contact::{Contact, describe_contacts};

/// Everything an [`crate::exec::Executor`] command can fail with. A refused command leaves the
/// robot and the world as they were.
#[derive(Debug, thiserror::Error)]
pub enum ExecError {
    /// A configuration value is out of range; `key` names it as a config file would.
    #[error("invalid executor setting `{key}`: {reason}")]
    InvalidConfig {
        /// The setting, e.g. `physics.timestep`.
        key: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// The trajectory breaks its own invariants (lengths, finiteness, time stamps).
    #[error("invalid trajectory: {reason}")]
    InvalidTrajectory {
        /// What is wrong.
        reason: String,
    },
    /// The trajectory does not start where the robot is.
    #[error(
        "trajectory starts {difference:.4} away from the robot's configuration at joint \
         `{joint}` (tolerance {tolerance})"
    )]
    StartMismatch {
        /// The joint with the largest difference.
        joint: String,
        /// Absolute difference in rad (or m for prismatic joints).
        difference: f64,
        /// The accepted difference.
        tolerance: f64,
    },
    /// A waypoint lies outside a joint's position limits.
    #[error(
        "waypoint {waypoint}: joint `{joint}` = {value:.4} is outside [{lower:.4}, {upper:.4}]"
    )]
    JointLimit {
        /// Index of the waypoint.
        waypoint: usize,
        /// The joint.
        joint: String,
        /// Its value there.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A segment needs a joint to move faster than its velocity limit.
    #[error(
        "segment into waypoint {waypoint}: joint `{joint}` needs {velocity:.3}/s, its limit is {limit:.3}/s"
    )]
    VelocityLimit {
        /// Index of the waypoint the segment ends at.
        waypoint: usize,
        /// The joint.
        joint: String,
        /// Required speed (rad/s or m/s).
        velocity: f64,
        /// The joint's limit.
        limit: f64,
    },
    /// A waypoint needs a joint to accelerate harder than its limit.
    #[error(
        "waypoint {waypoint}: joint `{joint}` needs {acceleration:.3}/s², its limit is {limit:.3}/s²"
    )]
    AccelerationLimit {
        /// Index of the waypoint.
        waypoint: usize,
        /// The joint.
        joint: String,
        /// Required acceleration (rad/s² or m/s², central difference).
        acceleration: f64,
        /// The joint's limit.
        limit: f64,
    },
    /// The robot side checked the command and refused it; nothing moved.
    #[error("the robot refused `{command}`: {message}")]
    RobotRefused {
        /// The command.
        command: &'static str,
        /// The robot side's explanation.
        message: String,
    },
    /// The link to the robot failed (lost, timed out, malformed, or the robot side
    /// aborted); execution has stopped and no further command is sent.
    #[error(transparent)]
    Link(#[from] crate::exec::hardware::ClientError),
    /// Following the trajectory would collide; nothing was moved.
    ///
    /// The first colliding configuration lies on the segment that ends at `waypoint`,
    /// `fraction` of the way from the previous waypoint (1 = at the waypoint itself; a
    /// collision at waypoint 0 is reported with fraction 1).
    #[error(
        "collision on the way to waypoint {waypoint} (at {:.0} % of the segment): {}",
        fraction * 100.0,
        describe_contacts(contacts)
    )]
    Collision {
        /// The first waypoint that cannot be reached without collision.
        waypoint: usize,
        /// Where on the segment into it the collision starts, in (0, 1].
        fraction: f64,
        /// What collides there.
        contacts: Vec<Contact>,
    },
    /// The executor's initial configuration is already in collision.
    #[error("the robot starts in collision: {}", describe_contacts(contacts))]
    StartsInCollision {
        /// What collides.
        contacts: Vec<Contact>,
    },
    /// No object has this id.
    #[error("unknown object {0}")]
    UnknownObject(ObjectId),
    /// The object is a fixture or marked immovable.
    #[error("object `{name}` cannot be grasped: it is not movable")]
    NotMovable {
        /// The object's name.
        name: String,
    },
    /// A grasp was asked for while an object is held.
    #[error("already holding `{name}`; release it first")]
    AlreadyHolding {
        /// The held object's name.
        name: String,
    },
    /// A release was asked for with an empty hand.
    #[error("nothing is held")]
    NotHolding,
    /// The object is not between the fingers.
    #[error(
        "object `{name}` is {distance:.3} m from the tool centre point (grasp tolerance {tolerance} m)"
    )]
    OutOfReach {
        /// The object's name.
        name: String,
        /// Signed distance from the tool centre point to the object's surface (negative inside).
        distance: f64,
        /// The accepted distance.
        tolerance: f64,
    },
    /// The object is wider across the fingers than the gripper opens.
    #[error(
        "object `{name}` is {width:.3} m wide across the fingers; the gripper opens {max_opening} m"
    )]
    TooWide {
        /// The object's name.
        name: String,
        /// Its width along the finger axis.
        width: f64,
        /// The gripper's largest opening.
        max_opening: f64,
    },
    /// A capture was asked for at a viewpoint the camera is not at.
    #[error(
        "the camera is {position_error:.3} m and {angle_error_deg:.1}° from the requested viewpoint \
         (tolerance {position_tolerance} m, {angle_tolerance_deg}°); move there first"
    )]
    CameraNotAtViewpoint {
        /// Distance between the camera and the viewpoint.
        position_error: f64,
        /// Angle between their orientations in degrees.
        angle_error_deg: f64,
        /// Accepted distance.
        position_tolerance: f64,
        /// Accepted angle in degrees.
        angle_tolerance_deg: f64,
    },
    /// The physics simulation produced a non-finite state.
    #[error("physics simulation of `{name}` diverged: {reason}")]
    Physics {
        /// The object being simulated.
        name: String,
        /// What happened.
        reason: String,
    },
    /// The executor cannot do this (e.g. ground truth from a real robot).
    #[error("the {executor} executor does not support {command}")]
    Unsupported {
        /// The executor's name.
        executor: &'static str,
        /// The command.
        command: &'static str,
    },
    /// A kinematic query failed (wrong configuration size, unknown link).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The robot model could not be built.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// Rendering the camera image failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The scene could not be updated.
    #[error(transparent)]
    Scene(#[from] SceneError),
}
