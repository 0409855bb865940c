//! The simulator executor: a kinematic arm, a rigidly carried grasp, rapier settling of
//! released objects and a ray-cast camera, all on one [`Scene`].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::camera::{camera_at, capture};
use super::config::{CameraPlacement, SimConfig};
use super::gripper::{GripperModel, width_along};
use super::motion::{HeldObject, MotionScene};
use super::primitives::ScenePrimitives;
use super::settle::settle;
use crate::exec::{
    CaptureSource, Contact, ExecError, Executor, GraspReport, GripperState, MotionReport,
    Observation, ReleaseReport, RobotState,
};
use crate::geometry::collision::CollisionWorld;
use crate::geometry::convert;
use crate::geometry::pose::pose_difference;
use crate::geometry::{CameraSettings, ObjectId, Pose, Scene};
use crate::robot::panda::PANDA_READY_ARM;
use crate::robot::{JointTrajectory, LinkId, RobotModel};

/// The simulated robot and world.
///
/// - The arm follows trajectories kinematically, after the whole trajectory has been checked
///   (start, limits, velocities, dense collision checks of arm, self and held object); a
///   refused trajectory moves nothing.
/// - A grasped object moves rigidly with the tool centre point.
/// - A released object settles under rapier physics; its settled pose (and the pose of
///   anything it pushed) is written back into the scene.
/// - Captures are ray-cast renders (segmentation, z-depth, shaded RGB) from the camera on the
///   arm or, when configured, a free camera; detection follows [`crate::exec::DetectionVerdict`].
///
/// The robot itself is not rendered and takes no part in the physics: after a release the
/// fingers are assumed to open without pushing the object. Everything is deterministic: the
/// same scene, configuration and command sequence give identical results.
#[derive(Clone, Debug)]
pub struct SimExecutor {
    scene: Scene,
    model: RobotModel,
    config: SimConfig,
    world: CollisionWorld,
    primitives: ScenePrimitives,
    gripper: GripperModel,
    camera_link: LinkId,
    intrinsics: CameraSettings,
    q: Vec<f64>,
    opening: f64,
    held: Option<HeldObject>,
    /// The object just released, which the arm may still touch while withdrawing.
    released: Option<ObjectId>,
    rng: ChaCha8Rng,
    captures: u64,
}

impl SimExecutor {
    /// A simulator of `model` standing at the scene's robot base. Fails on an invalid
    /// configuration, a link the model lacks, or a start configuration in collision.
    pub fn new(scene: Scene, model: RobotModel, config: SimConfig) -> Result<Self, ExecError> {
        config.validate()?;
        let gripper = GripperModel::new(&model, &config.gripper)?;
        let camera_link =
            model
                .link_id(&config.camera.link)
                .ok_or_else(|| ExecError::InvalidConfig {
                    key: "camera.link",
                    reason: format!("the robot has no link `{}`", config.camera.link),
                })?;
        let mut q = match &config.initial_configuration {
            Some(q) => q.clone(),
            None => default_configuration(&model),
        };
        model
            .check_configuration(&q)
            .map_err(|e| ExecError::InvalidConfig {
                key: "initial_configuration",
                reason: e.to_string(),
            })?;
        if !model.within_limits(&q, config.motion.limit_tolerance) {
            return Err(ExecError::InvalidConfig {
                key: "initial_configuration",
                reason: "a value lies outside its joint limits".into(),
            });
        }
        let opening = config.gripper.max_opening;
        gripper.set_opening(&model, &mut q, opening);
        let intrinsics = config.camera.intrinsics.unwrap_or(*scene.camera());
        let executor = Self {
            world: CollisionWorld::new(&scene),
            primitives: ScenePrimitives::new(&scene),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            scene,
            model,
            config,
            gripper,
            camera_link,
            intrinsics,
            q,
            opening,
            held: None,
            released: None,
            captures: 0,
        };
        // A camera that cannot be built is a configuration error; find it now.
        camera_at(Pose::identity(), &executor.intrinsics)?;
        let contacts = executor.motion_scene().contacts(&executor.q)?;
        if !contacts.is_empty() {
            return Err(ExecError::StartsInCollision { contacts });
        }
        Ok(executor)
    }

    /// A simulator of the shipped Panda.
    pub fn panda(scene: Scene, config: SimConfig) -> Result<Self, ExecError> {
        Self::new(scene, RobotModel::try_panda()?, config)
    }

    /// The simulated world (true object poses).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The robot's configuration (full model layout).
    pub fn configuration(&self) -> &[f64] {
        &self.q
    }

    /// The held object.
    pub fn held(&self) -> Option<ObjectId> {
        self.held.as_ref().map(|h| h.id)
    }

    /// The camera intrinsics in use.
    pub fn intrinsics(&self) -> &CameraSettings {
        &self.intrinsics
    }

    /// World pose of the mounted camera's optical frame.
    pub fn camera_pose(&self) -> Result<Pose, ExecError> {
        let link = self.model.link_pose(&self.q, self.camera_link)?;
        Ok(self.scene.robot_base() * link * self.config.camera.mount.link_from_camera)
    }

    /// World pose of the tool centre point.
    pub fn tcp_pose(&self) -> Result<Pose, ExecError> {
        Ok(self.scene.robot_base() * self.model.link_pose(&self.q, self.gripper.tcp)?)
    }

    /// Everything the robot touches where it stands (arm against the scene, itself, and
    /// the held object against the scene); empty after any accepted motion except where
    /// opening the fingers at a release pressed them against a neighbour.
    pub fn contacts(&self) -> Result<Vec<Contact>, ExecError> {
        self.motion_scene().contacts(&self.q)
    }

    fn motion_scene(&self) -> MotionScene<'_> {
        MotionScene {
            model: &self.model,
            world: &self.world,
            primitives: &self.primitives,
            base: *self.scene.robot_base(),
            gripper: &self.gripper,
            held: self.held.as_ref(),
            opening: self.opening,
            config: &self.config.motion,
        }
    }

    fn state(&self) -> Result<RobotState, ExecError> {
        Ok(RobotState {
            joints: self.q.clone(),
            gripper: GripperState {
                opening: self.opening,
                holding: self.held(),
            },
            base: *self.scene.robot_base(),
            tcp: self.tcp_pose()?,
        })
    }

    fn set_object_pose(&mut self, id: ObjectId, pose: Pose) -> Result<(), ExecError> {
        self.scene.set_pose(id, pose)?;
        self.world.set_pose(id, pose)?;
        self.primitives.set_pose(id, pose);
        Ok(())
    }

    fn object_name(&self, id: ObjectId) -> String {
        self.scene
            .object(id)
            .map_or_else(|| id.to_string(), |o| o.name().to_owned())
    }
}

/// The Panda's ready pose when the model has the Panda's layout (7 arm values and a finger),
/// else the neutral configuration.
fn default_configuration(model: &RobotModel) -> Vec<f64> {
    let mut q = model.neutral_configuration();
    let panda_layout = model.dof() == PANDA_READY_ARM.len() + 1
        && model.within_limits(
            &PANDA_READY_ARM
                .iter()
                .copied()
                .chain(q.last().copied())
                .collect::<Vec<_>>(),
            0.0,
        );
    if panda_layout {
        for (v, ready) in q.iter_mut().zip(PANDA_READY_ARM) {
            *v = ready;
        }
    }
    q
}

impl Executor for SimExecutor {
    fn name(&self) -> &'static str {
        "simulator"
    }

    fn robot_state(&mut self) -> Result<RobotState, ExecError> {
        self.state()
    }

    fn execute_trajectory(
        &mut self,
        trajectory: &JointTrajectory,
        allowed_contacts: &[ObjectId],
    ) -> Result<MotionReport, ExecError> {
        if let Some(unknown) = allowed_contacts
            .iter()
            .find(|id| self.scene.object(**id).is_none())
        {
            return Err(ExecError::UnknownObject(*unknown));
        }
        let checked =
            self.motion_scene()
                .check(trajectory, &self.q, allowed_contacts, self.released)?;
        self.q = checked.final_q;
        self.released = self.released.filter(|_| checked.still_touching_released);
        if let Some((id, object_in_tcp)) = self.held.as_ref().map(|h| (h.id, h.object_in_tcp)) {
            let pose = self.tcp_pose()? * object_in_tcp;
            self.set_object_pose(id, pose)?;
        }
        Ok(MotionReport {
            waypoints: trajectory.len(),
            checked_states: checked.checked_states,
            duration: trajectory.duration(),
            joint_path_length: checked.joint_path_length,
            tcp_path_length: checked.tcp_path_length,
            final_state: self.state()?,
        })
    }

    fn grasp(&mut self, object: ObjectId) -> Result<GraspReport, ExecError> {
        if let Some(held) = &self.held {
            return Err(ExecError::AlreadyHolding {
                name: self.object_name(held.id),
            });
        }
        let target = self
            .scene
            .object(object)
            .ok_or(ExecError::UnknownObject(object))?;
        let name = target.name().to_owned();
        if !target.is_movable() || target.is_fixture() {
            return Err(ExecError::NotMovable { name });
        }
        let (shape, pose) = (target.shape().clone(), *target.pose());
        let tcp = self.tcp_pose()?;
        let distance = GripperModel::tcp_distance(&tcp, &shape, &pose);
        let tolerance = self.gripper.grasp_tolerance();
        if distance > tolerance {
            return Err(ExecError::OutOfReach {
                name,
                distance,
                tolerance,
            });
        }
        let width = width_along(&shape, &pose, &self.gripper.finger_axis(&tcp));
        let max_opening = self.gripper.max_opening();
        if width > max_opening {
            return Err(ExecError::TooWide {
                name,
                width,
                max_opening,
            });
        }
        self.opening = width;
        self.gripper.set_opening(&self.model, &mut self.q, width);
        let object_in_tcp = tcp.inverse() * pose;
        self.held = Some(HeldObject {
            id: object,
            parry: convert::shape_to_parry(&shape),
            shape,
            object_in_tcp,
        });
        self.released = None;
        Ok(GraspReport {
            object,
            object_in_tcp,
            opening: width,
        })
    }

    fn release(&mut self) -> Result<ReleaseReport, ExecError> {
        let held = self.held.as_ref().ok_or(ExecError::NotHolding)?;
        let (id, released_pose) = (held.id, self.tcp_pose()? * held.object_in_tcp);
        let outcome = settle(&self.scene, id, &self.config.physics)?;
        for (object, pose) in &outcome.moved {
            self.set_object_pose(*object, *pose)?;
        }
        self.held = None;
        self.released = Some(id);
        self.opening = self.gripper.max_opening();
        self.gripper
            .set_opening(&self.model, &mut self.q, self.opening);
        Ok(ReleaseReport {
            object: id,
            released_pose,
            settled: Some(outcome.settled),
            opening: self.opening,
        })
    }

    fn capture(&mut self, source: &CaptureSource) -> Result<Observation, ExecError> {
        let mounted = self.camera_pose()?;
        let pose = match (source, &self.config.camera.placement) {
            (CaptureSource::Mounted, _) => mounted,
            (CaptureSource::Viewpoint(viewpoint), CameraPlacement::Free) => viewpoint.pose,
            (
                CaptureSource::Viewpoint(viewpoint),
                CameraPlacement::Mounted {
                    position_tolerance,
                    angle_tolerance_deg,
                },
            ) => {
                let (angle, distance) = pose_difference(&mounted, &viewpoint.pose);
                if distance > *position_tolerance || angle.to_degrees() > *angle_tolerance_deg {
                    return Err(ExecError::CameraNotAtViewpoint {
                        position_error: distance,
                        angle_error_deg: angle.to_degrees(),
                        position_tolerance: *position_tolerance,
                        angle_tolerance_deg: *angle_tolerance_deg,
                    });
                }
                // Rendered from where the camera really is, not from where it was asked to be.
                mounted
            }
        };
        let camera = camera_at(pose, &self.intrinsics)?;
        let sequence = self.captures;
        let observation = capture(
            &self.scene,
            &self.primitives,
            camera,
            &self.config.detection,
            &mut self.rng,
            sequence,
        )?;
        self.captures += 1;
        Ok(observation)
    }

    fn scene_snapshot(&self) -> Result<Scene, ExecError> {
        Ok(self.scene.clone())
    }
}
