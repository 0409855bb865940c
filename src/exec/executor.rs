//! The `Executor` trait: the commands the planner sends to a robot, simulated or real.

use crate::geometry::{ObjectId, Scene};
use crate::robot::JointTrajectory;

use super::error::ExecError;
use super::observation::{CaptureSource, Observation};
use super::outcome::{GraspReport, MotionReport, ReleaseReport};
use super::robot_state::RobotState;

/// A robot the planner can command: the simulator ([`crate::exec::SimExecutor`]) or a real
/// arm behind a robot-side protocol.
///
/// Every command either completes or is refused with an [`ExecError`] that says why; a refused
/// command leaves robot and world unchanged, so the caller can replan from
/// [`Executor::robot_state`]. Commands take `&mut self` because a hardware executor talks
/// over a connection. The trait is object safe (`Box<dyn Executor>`).
pub trait Executor {
    /// A short name for logs (`simulator`, `hardware`).
    fn name(&self) -> &'static str;

    /// The robot's current configuration, gripper and tool pose.
    fn robot_state(&mut self) -> Result<RobotState, ExecError>;

    /// Follows `trajectory` (full model configurations, see
    /// [`crate::robot::JointTrajectory`]) from the robot's current configuration to its end.
    ///
    /// The trajectory is checked before anything moves: it must start at the current
    /// configuration, stay within joint position and velocity limits, and be free of
    /// collisions along every segment, with the held object carried along. `allowed_contacts`
    /// names scene objects the arm may touch on this motion (the object about to be grasped,
    /// on the approach). Gripper joint values in the waypoints are ignored: the gripper is
    /// commanded only by [`Executor::grasp`] and [`Executor::release`].
    fn execute_trajectory(
        &mut self,
        trajectory: &JointTrajectory,
        allowed_contacts: &[ObjectId],
    ) -> Result<MotionReport, ExecError>;

    /// Closes the gripper on `object`, which must lie between the fingers; from then on it
    /// moves rigidly with the hand.
    fn grasp(&mut self, object: ObjectId) -> Result<GraspReport, ExecError>;

    /// Opens the gripper and lets the held object go where it is (a place, when the motion
    /// before it has lowered the object onto a surface).
    fn release(&mut self) -> Result<ReleaseReport, ExecError>;

    /// Captures an image from the mounted camera or a viewpoint, and reports whether the
    /// scene's target was detected in it.
    fn capture(&mut self, source: &CaptureSource) -> Result<Observation, ExecError>;

    /// The true scene (every object's actual pose), for evaluation and logging. Only an
    /// executor that knows the ground truth (a simulator) has it; the planner must not use
    /// it to decide anything.
    fn scene_snapshot(&self) -> Result<Scene, ExecError>;

    /// The scene as the executor's own perception knows it: the models and poses of what its
    /// captures have shown and where released objects came to rest. `known-geometry`
    /// imagination reads it. A simulator perceives perfectly, so by default this is
    /// [`Executor::scene_snapshot`]; a hardware executor reports the fixtures of its world
    /// file and the objects its robot side recognised, at the reported poses.
    fn perceived_scene(&self) -> Result<Scene, ExecError> {
        self.scene_snapshot()
    }
}
