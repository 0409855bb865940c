//! The recorder that records nothing: the default when no run log is asked for.

use nalgebra::Isometry3;

use super::error::RecordError;
use super::recorder::Recorder;
use super::summary::RecordSummary;
use crate::belief::{ParticleBelief, TargetModel};
use crate::exec::Observation;
use crate::geometry::{Pose, Scene};
use crate::render::Camera;
use crate::robot::{JointTrajectory, RobotModel};

/// Accepts every record and keeps none; [`Recorder::finish`] reports no file and no message.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NullRecorder;

impl Recorder for NullRecorder {
    fn scene(&mut self, _t: f64, _topic: &str, _scene: &Scene) -> Result<(), RecordError> {
        Ok(())
    }

    fn robot(
        &mut self,
        _t: f64,
        _model: &RobotModel,
        _world_from_base: &Isometry3<f64>,
        _conf: &[f64],
    ) -> Result<(), RecordError> {
        Ok(())
    }

    fn ghost(
        &mut self,
        _t: f64,
        _target: &TargetModel,
        _pose: Option<&Pose>,
    ) -> Result<(), RecordError> {
        Ok(())
    }

    fn particles(&mut self, _t: f64, _belief: &ParticleBelief) -> Result<(), RecordError> {
        Ok(())
    }

    fn camera(&mut self, _t: f64, _name: &str, _camera: &Camera) -> Result<(), RecordError> {
        Ok(())
    }

    fn observation(
        &mut self,
        _t: f64,
        _name: &str,
        _observation: &Observation,
    ) -> Result<(), RecordError> {
        Ok(())
    }

    fn trajectory(
        &mut self,
        _t: f64,
        _model: &RobotModel,
        _world_from_base: &Isometry3<f64>,
        _trajectory: &JointTrajectory,
    ) -> Result<(), RecordError> {
        Ok(())
    }

    fn event(
        &mut self,
        _t: f64,
        _topic: &str,
        _event: &serde_json::Value,
    ) -> Result<(), RecordError> {
        Ok(())
    }

    fn finish(&mut self) -> Result<RecordSummary, RecordError> {
        Ok(RecordSummary::default())
    }
}
