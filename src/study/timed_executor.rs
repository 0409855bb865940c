//! An [`Executor`] wrapper that times what the simulator does, so a study can say where a
//! trial's time goes without touching the loop.

use std::cell::Cell;
use std::time::Instant;

use crate::exec::{
    CaptureSource, ExecError, Executor, GraspReport, MotionReport, Observation, ReleaseReport,
    RobotState,
};
use crate::geometry::{ObjectId, Scene};
use crate::robot::JointTrajectory;

/// Time spent in the wrapped executor, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExecutorTimes {
    /// Trajectories, grasps and releases (physics stepping and settling).
    pub execution_s: f64,
    /// Captures (rendering and detection).
    pub capture_s: f64,
    /// Scene snapshots and robot-state queries.
    pub queries_s: f64,
}

/// Times every call to `inner`.
pub struct TimedExecutor<'e> {
    inner: &'e mut dyn Executor,
    execution: f64,
    capture: f64,
    queries: Cell<f64>,
}

impl<'e> TimedExecutor<'e> {
    /// Wraps `inner`.
    pub fn new(inner: &'e mut dyn Executor) -> Self {
        TimedExecutor {
            inner,
            execution: 0.0,
            capture: 0.0,
            queries: Cell::new(0.0),
        }
    }

    /// The times so far.
    pub fn times(&self) -> ExecutorTimes {
        ExecutorTimes {
            execution_s: self.execution,
            capture_s: self.capture,
            queries_s: self.queries.get(),
        }
    }
}

impl Executor for TimedExecutor<'_> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn robot_state(&mut self) -> Result<RobotState, ExecError> {
        let t = Instant::now();
        let r = self.inner.robot_state();
        self.queries
            .set(self.queries.get() + t.elapsed().as_secs_f64());
        r
    }

    fn execute_trajectory(
        &mut self,
        trajectory: &JointTrajectory,
        allowed_contacts: &[ObjectId],
    ) -> Result<MotionReport, ExecError> {
        let t = Instant::now();
        let r = self.inner.execute_trajectory(trajectory, allowed_contacts);
        self.execution += t.elapsed().as_secs_f64();
        r
    }

    fn grasp(&mut self, object: ObjectId) -> Result<GraspReport, ExecError> {
        let t = Instant::now();
        let r = self.inner.grasp(object);
        self.execution += t.elapsed().as_secs_f64();
        r
    }

    fn release(&mut self) -> Result<ReleaseReport, ExecError> {
        let t = Instant::now();
        let r = self.inner.release();
        self.execution += t.elapsed().as_secs_f64();
        r
    }

    fn capture(&mut self, source: &CaptureSource) -> Result<Observation, ExecError> {
        let t = Instant::now();
        let r = self.inner.capture(source);
        self.capture += t.elapsed().as_secs_f64();
        r
    }

    fn scene_snapshot(&self) -> Result<Scene, ExecError> {
        let t = Instant::now();
        let r = self.inner.scene_snapshot();
        self.queries
            .set(self.queries.get() + t.elapsed().as_secs_f64());
        r
    }
}
