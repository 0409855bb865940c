//! Whether the TAMP engine's own streams can pick an object where it stands: one of its
//! `sample-grasp` grasps has a collision-free `inverse-kinematics` solution (approach pose
//! included) in the whole scene, the other objects as obstacles, with the Panda at its ready
//! pose as the simulator starts it.
//!
//! [`ReachChecker`](super::ReachChecker) only asks whether the arm reaches an object past the
//! fixtures; a rearrangement packs objects close together, where a grasp the fixtures allow
//! can still be blocked by a neighbour, so the generator asks the engine's question instead.
//! An object keeps its grasp from pick to place, so where it is to be put down
//! ([`PickCheck::placeable_with`]) only the grasps that picked it count.

use crate::config::PlannerParams;
use crate::geometry::Scene;
use crate::geometry::collision::CollisionWorld;
use crate::robot::RobotModel;
use crate::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use crate::streams::builtin::{InverseKinematics, SampleGrasp};
use crate::streams::{
    Grasp, RobotContext, Stream, StreamContext, StreamError, StreamParams, Value,
};

use super::error::ScenarioError;

/// Grasps tried per object before it counts as not pickable.
const MAX_GRASPS: usize = 24;
/// Finger opening of the ready configuration, metres per finger.
const OPEN_FINGER: f64 = 0.04;

/// The engine's grasp and IK streams for the Panda at a scene's robot base.
pub struct PickCheck {
    robot: RobotContext,
    params: StreamParams,
    grasps: SampleGrasp,
    ik: InverseKinematics,
}

impl PickCheck {
    /// The shipped Panda at `scene`'s robot base, at its ready pose, with the stream
    /// parameters a run with the default planner parameters uses.
    pub fn panda(scene: &Scene) -> Result<PickCheck, ScenarioError> {
        let model = RobotModel::try_panda().map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let tcp = model
            .require_link(PANDA_TCP_LINK)
            .map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let mut conf = model.neutral_configuration();
        for (v, r) in conf.iter_mut().zip(PANDA_READY_ARM) {
            *v = r;
        }
        if let Some(finger) = conf.get_mut(PANDA_READY_ARM.len()) {
            *finger = OPEN_FINGER;
        }
        let robot = RobotContext::new(model, tcp, *scene.robot_base(), conf)
            .map_err(|e| ScenarioError::Robot(e.to_string()))?;
        Ok(PickCheck {
            robot,
            params: crate::tamp::stream_params(&PlannerParams::default()),
            grasps: SampleGrasp::default(),
            ik: InverseKinematics::default(),
        })
    }

    /// Whether one of the first grasps of `object`, standing where `scene` has it, has a
    /// collision-free IK solution in `scene`. Deterministic for `seed`.
    pub fn pickable(&self, scene: &Scene, object: &str, seed: u64) -> Result<bool, ScenarioError> {
        Ok(!self.pick_grasps(scene, object, seed, 1)?.is_empty())
    }

    /// Up to `limit` of the first grasps of `object`, standing where `scene` has it, that
    /// have a collision-free IK solution in `scene`, in the order `sample-grasp` gives them.
    /// Deterministic for `seed`.
    pub fn pick_grasps(
        &self,
        scene: &Scene,
        object: &str,
        seed: u64,
        limit: usize,
    ) -> Result<Vec<Grasp>, ScenarioError> {
        let world = CollisionWorld::new(scene);
        let ctx = StreamContext::symbolic(&self.params, seed)
            .with_scene(scene, &world)
            .with_robot(&self.robot);
        let name = Value::Symbol(object.to_string());
        let mut instance = self
            .grasps
            .instantiate(std::slice::from_ref(&name), &ctx)
            .map_err(stream_error)?;
        let mut found = Vec::new();
        let mut tried = 0;
        while tried < MAX_GRASPS && found.len() < limit {
            let output = match instance.next(&ctx) {
                Ok(Some(output)) => output,
                Ok(None) | Err(StreamError::Failed { .. }) => break,
                Err(e) => return Err(stream_error(e)),
            };
            for grasp in output.values.iter().filter_map(Value::as_grasp) {
                tried += 1;
                if self.solves(scene, &ctx, object, grasp)? {
                    found.push(grasp.clone());
                }
            }
        }
        Ok(found)
    }

    /// Whether `object`, standing where `scene` has it, has a collision-free IK solution in
    /// `scene` with one of `grasps` (those it was picked with). Deterministic for `seed`.
    pub fn placeable_with(
        &self,
        scene: &Scene,
        object: &str,
        grasps: &[Grasp],
        seed: u64,
    ) -> Result<bool, ScenarioError> {
        let world = CollisionWorld::new(scene);
        let ctx = StreamContext::symbolic(&self.params, seed)
            .with_scene(scene, &world)
            .with_robot(&self.robot);
        for grasp in grasps {
            if self.solves(scene, &ctx, object, grasp)? {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Whether IK holds `object` (where `scene` has it) with `grasp`.
    fn solves(
        &self,
        scene: &Scene,
        ctx: &StreamContext<'_>,
        object: &str,
        grasp: &Grasp,
    ) -> Result<bool, ScenarioError> {
        let Some(pose) = scene.find(object).map(|o| *o.pose()) else {
            return Err(ScenarioError::Layout(format!(
                "no object `{object}` to check for a grasp"
            )));
        };
        let inputs = [
            Value::Symbol(object.to_string()),
            Value::Pose(pose),
            Value::Grasp(grasp.clone()),
        ];
        match self.ik.solve(&inputs, ctx) {
            Ok(_) => Ok(true),
            Err(StreamError::Failed { .. }) => Ok(false),
            Err(e) => Err(stream_error(e)),
        }
    }
}

fn stream_error(e: StreamError) -> ScenarioError {
    ScenarioError::Robot(e.to_string())
}
