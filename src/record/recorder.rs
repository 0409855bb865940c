//! The `Recorder` trait: what a run can log, step by step.

use nalgebra::Isometry3;

use super::error::RecordError;
use super::summary::RecordSummary;
use crate::belief::{ParticleBelief, TargetModel};
use crate::exec::Observation;
use crate::geometry::{Pose, Scene};
use crate::render::Camera;
use crate::robot::{JointTrajectory, RobotModel};

/// A sink for a run's scenes, robot states, beliefs, captures, trajectories and planner
/// events, each stamped with `t`, seconds of run time (finite, non-negative).
///
/// Object safe (`Box<dyn Recorder>`); [`super::NullRecorder`] keeps nothing,
/// [`super::McapRecorder`] writes an MCAP file for the Foxglove app. After
/// [`Recorder::finish`] every call fails.
pub trait Recorder: Send {
    /// A ground-truth or planning scene on `topic` (e.g. `/scene/truth`, `/scene/imagined`):
    /// every object and placement region, replacing what the topic showed before.
    fn scene(&mut self, t: f64, topic: &str, scene: &Scene) -> Result<(), RecordError>;

    /// The robot at `conf` (full model layout): frame transforms of the tree
    /// `world → root link → … → links` and the link geometry attached to those frames.
    fn robot(
        &mut self,
        t: f64,
        model: &RobotModel,
        world_from_base: &Isometry3<f64>,
        conf: &[f64],
    ) -> Result<(), RecordError>;

    /// The ghost target at `pose`; `None` removes it (no hypothesis, e.g. once detected).
    fn ghost(
        &mut self,
        t: f64,
        target: &TargetModel,
        pose: Option<&Pose>,
    ) -> Result<(), RecordError>;

    /// The particles as a point cloud with fields `x, y, z, weight`.
    fn particles(&mut self, t: f64, belief: &ParticleBelief) -> Result<(), RecordError>;

    /// Camera `name`: its optical frame, its calibration and its frustum.
    fn camera(&mut self, t: f64, name: &str, camera: &Camera) -> Result<(), RecordError>;

    /// A capture of camera `name`: colour, depth and (when labelled) segmentation images and
    /// the detection result. Record [`Recorder::camera`] with the observation's camera at
    /// the same `t` so the images have a frame to be shown in.
    fn observation(
        &mut self,
        t: f64,
        name: &str,
        observation: &Observation,
    ) -> Result<(), RecordError>;

    /// A planned or executed joint trajectory: the tool point's path as a line strip and the
    /// joint values per waypoint.
    fn trajectory(
        &mut self,
        t: f64,
        model: &RobotModel,
        world_from_base: &Isometry3<f64>,
        trajectory: &JointTrajectory,
    ) -> Result<(), RecordError>;

    /// A planner event as JSON on `/planner/<topic>` (e.g. `iteration`, `skeletons`, `outcome`).
    fn event(&mut self, t: f64, topic: &str, event: &serde_json::Value) -> Result<(), RecordError>;

    /// Flushes and closes the log; returns what it holds.
    fn finish(&mut self) -> Result<RecordSummary, RecordError>;
}
