//! What an executor reports after a command succeeded.

use crate::geometry::{ObjectId, Pose};

use super::robot_state::RobotState;

/// A trajectory that was followed to its end.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionReport {
    /// Waypoints followed.
    pub waypoints: usize,
    /// Configurations collision-checked along the way (waypoints plus interpolated ones).
    pub checked_states: usize,
    /// Duration of the trajectory in seconds.
    pub duration: f64,
    /// Joint-space path length (Euclidean, over the arm's joints).
    pub joint_path_length: f64,
    /// Distance travelled by the tool centre point in metres.
    pub tcp_path_length: f64,
    /// The robot at the end.
    pub final_state: RobotState,
}

/// An object that is now held.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspReport {
    /// The held object.
    pub object: ObjectId,
    /// Its pose in the tool-centre-point frame (constant while it is held).
    pub object_in_tcp: Pose,
    /// Distance between the closed fingers in metres.
    pub opening: f64,
}

/// How a released object came to rest.
#[derive(Clone, Debug, PartialEq)]
pub struct Settled {
    /// Its world pose at rest.
    pub pose: Pose,
    /// Physics steps simulated.
    pub steps: usize,
    /// Simulated time in seconds.
    pub simulated_time: f64,
    /// Whether every moving body came to rest within the step budget (`false`: the pose is
    /// the one reached when the budget ran out).
    pub at_rest: bool,
    /// Scene bodies it touches at rest (its support first when there is one).
    pub touching: Vec<ObjectId>,
    /// Whether it lies on the floor.
    pub on_floor: bool,
    /// Other objects it pushed, with their new poses.
    pub disturbed: Vec<(ObjectId, Pose)>,
}

/// An object let go of.
#[derive(Clone, Debug, PartialEq)]
pub struct ReleaseReport {
    /// The object.
    pub object: ObjectId,
    /// Its pose when the fingers opened.
    pub released_pose: Pose,
    /// How it settled, where the executor can know (a simulator); a real robot reports
    /// `None` and the next observation tells.
    pub settled: Option<Settled>,
    /// The gripper's opening afterwards in metres.
    pub opening: f64,
}
