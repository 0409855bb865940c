//! [`HardwareExecutor`]: the [`Executor`] trait over the robot protocol.

use std::time::Duration;

use crate::exec::sim::motion::HeldObject;
use crate::exec::{
    CaptureSource, DepthImage, DetectionVerdict, ExecError, Executor, GraspReport, GripperState,
    MotionReport, Observation, ReleaseReport, RobotState, Settled,
};
use crate::geometry::{ObjectId, Pose, Scene, convert};
use crate::render::{RgbImage, Segmentation};
use crate::robot::{JointTrajectory, RobotModel};

use super::client::{ClientError, ClientOptions, RobotClient};
use super::messages::{
    BACKGROUND_LABEL, ErrorCode, Reply, Request, WireCaptureSource, WireObservation, WirePose,
    WireReleaseReport, WireRobotState, WireTrajectory, decode_bytes, decode_words,
};
use super::safety::{CheckFrom, SafetyCheck};
use super::world::KnownWorld;

/// How far outside its joint limits a reported configuration may be, radians.
const REPORTED_JOINT_TOLERANCE: f64 = 0.05;
/// The widest gripper opening a robot may report, metres.
const MAX_REPORTED_OPENING: f64 = 0.5;
/// How far from the world origin a reported pose may be, metres.
const MAX_REPORTED_DISTANCE: f64 = 1000.0;
/// Largest distance between the robot base the server reports and the world file's, metres.
const BASE_TOLERANCE: f64 = 1e-3;

/// A robot behind the protocol (`docs/protocol.md`).
///
/// - Every trajectory is checked here before it is sent ([`SafetyCheck`]): joint position,
///   velocity and acceleration limits, and collisions with the scene this executor knows
///   (the world file's fixtures, and the objects perception has reported, at their reported
///   poses), the held object carried along. A violation is refused locally.
/// - A refusal by the robot side (`refused`) leaves everything as it was, like a simulator's.
/// - A lost connection, a timeout (a stop is sent), a malformed reply or any other error
///   reply closes the link: every later command fails with [`ClientError::LinkDown`], so the
///   run stops instead of retrying.
/// - There is no ground truth: [`Executor::scene_snapshot`] is unsupported, and
///   [`Executor::perceived_scene`] is the known scene.
#[derive(Debug)]
pub struct HardwareExecutor {
    client: RobotClient,
    safety: SafetyCheck,
    world: KnownWorld,
    command_timeout: Duration,
    held: Option<HeldObject>,
    /// The object just released, which the fingers may still touch while withdrawing.
    released: Option<ObjectId>,
}

impl HardwareExecutor {
    /// Connects to the server at `address` with `options`; `world` is the planner's world
    /// file (fixtures and object models; its movable objects count as unseen until
    /// reported) and `model` the robot's. Fails when the server's joints are not the model's
    /// or its robot base is not where the world file puts it.
    pub fn connect(
        address: &str,
        options: ClientOptions,
        world: Scene,
        model: RobotModel,
    ) -> Result<Self, ExecError> {
        let command_timeout = options.command_timeout;
        let client = RobotClient::connect(address, options)?;
        let expected: Vec<&str> = model.active_joint_names();
        if client.server().joint_names != expected {
            return Err(ExecError::Link(ClientError::Handshake {
                address: address.into(),
                reason: format!(
                    "the robot's joints are [{}]; the planner's model has [{}]",
                    client.server().joint_names.join(", "),
                    expected.join(", ")
                ),
            }));
        }
        let mut executor = Self {
            client,
            safety: SafetyCheck::new(model)?,
            world: KnownWorld::new(world),
            command_timeout,
            held: None,
            released: None,
        };
        let state = executor.robot_state()?;
        let offset =
            (state.base.translation.vector - executor.world.robot_base().translation.vector).norm();
        if offset > BASE_TOLERANCE {
            return Err(ExecError::Link(ClientError::Handshake {
                address: address.into(),
                reason: format!(
                    "the robot's base is {offset:.3} m from where the world file puts it"
                ),
            }));
        }
        Ok(executor)
    }

    /// The connection.
    pub fn client(&self) -> &RobotClient {
        &self.client
    }

    /// Sends `request` and waits `timeout` plus `extra`; a `refused` reply becomes
    /// [`ExecError::RobotRefused`].
    fn call(&mut self, request: Request, extra: Duration) -> Result<Reply, ExecError> {
        let command = request.kind();
        match self
            .client
            .call(request, self.command_timeout.saturating_add(extra))
        {
            Ok(reply) => Ok(reply),
            Err(ClientError::Remote {
                code: ErrorCode::Refused,
                message,
                ..
            }) => Err(ExecError::RobotRefused { command, message }),
            Err(ClientError::Remote {
                code: ErrorCode::Unsupported,
                ..
            }) => Err(ExecError::Unsupported {
                executor: "hardware",
                command,
            }),
            Err(e) => Err(ExecError::Link(e)),
        }
    }

    fn malformed(command: &'static str, reason: impl Into<String>) -> ExecError {
        ExecError::Link(ClientError::Malformed {
            command,
            reason: reason.into(),
        })
    }

    fn unexpected(command: &'static str, reply: &Reply) -> ExecError {
        Self::malformed(command, format!("unexpected `{}` reply", reply.kind()))
    }

    fn pose(command: &'static str, what: &str, pose: &WirePose) -> Result<Pose, ExecError> {
        pose.to_pose()
            .filter(|p| p.translation.vector.amax() <= MAX_REPORTED_DISTANCE)
            .ok_or_else(|| {
                Self::malformed(
                    command,
                    format!(
                        "{what} is not a valid pose within {MAX_REPORTED_DISTANCE} m of the origin"
                    ),
                )
            })
    }

    fn state_from_wire(
        &mut self,
        command: &'static str,
        wire: &WireRobotState,
    ) -> Result<RobotState, ExecError> {
        let dof = self.safety.model().dof();
        if wire.joints.len() != dof || !wire.joints.iter().all(|v| v.is_finite()) {
            return Err(Self::malformed(
                command,
                format!(
                    "robot state needs {dof} finite joint values, got {}",
                    wire.joints.len()
                ),
            ));
        }
        // A robot reports joints inside its limits (to encoder noise); 1e308 is a broken
        // server, not a configuration.
        if !self
            .safety
            .model()
            .within_limits(&wire.joints, REPORTED_JOINT_TOLERANCE)
        {
            return Err(Self::malformed(
                command,
                format!(
                    "robot state reports joints [{}] outside the robot's limits",
                    wire.joints
                        .iter()
                        .map(|v| format!("{v:.4}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
        if !(wire.gripper_opening.is_finite()
            && (0.0..=MAX_REPORTED_OPENING).contains(&wire.gripper_opening))
        {
            return Err(Self::malformed(
                command,
                format!(
                    "gripper opening {} is not in [0, {MAX_REPORTED_OPENING}] m",
                    wire.gripper_opening
                ),
            ));
        }
        Ok(RobotState {
            joints: wire.joints.clone(),
            gripper: GripperState {
                opening: wire.gripper_opening,
                holding: wire.holding.as_deref().map(|n| self.world.id_of(n)),
            },
            base: Self::pose(command, "base", &wire.base)?,
            tcp: Self::pose(command, "tcp", &wire.tcp)?,
        })
    }

    fn name_of(&self, id: ObjectId) -> Result<String, ExecError> {
        self.world.name_of(id).ok_or(ExecError::UnknownObject(id))
    }

    fn observation_from_wire(&mut self, wire: WireObservation) -> Result<Observation, ExecError> {
        const C: &str = "observe";
        let camera = wire
            .camera
            .to_camera()
            .map_err(|reason| Self::malformed(C, reason))?;
        let (width, height) = (camera.width(), camera.height());
        let pixels = width as usize * height as usize;
        let rgb = decode_bytes(&wire.rgb, 3 * pixels)
            .and_then(|b| RgbImage::from_raw(width, height, b).ok())
            .ok_or_else(|| Self::malformed(C, format!("rgb is not {width}×{height}×3 bytes")))?;
        let depths: Vec<f32> = decode_words(&wire.depth, pixels)
            .ok_or_else(|| Self::malformed(C, format!("depth is not {width}×{height} f32")))?
            .into_iter()
            .map(f32::from_le_bytes)
            .collect();
        let segmentation = match &wire.segmentation {
            None => None,
            Some(s) => {
                let ids: Vec<ObjectId> = s.labels.iter().map(|l| self.world.id_of(l)).collect();
                let labels = decode_words(&s.mask, pixels)
                    .ok_or_else(|| Self::malformed(C, format!("mask is not {width}×{height} u32")))?
                    .into_iter()
                    .map(|w| match u32::from_le_bytes(w) {
                        BACKGROUND_LABEL => Ok(None),
                        i => ids.get(i as usize).copied().map(Some).ok_or_else(|| {
                            Self::malformed(C, format!("mask index {i} names no label"))
                        }),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Segmentation::from_parts(width, height, &labels, depths.clone())
            }
        };
        for object in &wire.objects {
            let pose = Self::pose(C, &object.label, &object.pose)?;
            self.world.report(&object.label, pose);
        }
        let detected = match &wire.detected {
            Some(p) => Some(Self::pose(C, "detected", p)?),
            None => None,
        };
        let verdict = wire.verdict.as_ref().map(|v| DetectionVerdict {
            target: self.world.id_of(&v.target),
            in_field_of_view: v.in_field_of_view,
            line_of_sight_clear: v.line_of_sight_clear,
            blocked_by: v.blocked_by.as_deref().map(|n| self.world.id_of(n)),
            target_pixels: v.target_pixels,
            min_target_pixels: v.min_target_pixels,
        });
        let depth = DepthImage::from_raw(width, height, depths)
            .ok_or_else(|| Self::malformed(C, "depth size"))?;
        Ok(Observation {
            camera,
            rgb,
            depth,
            segmentation,
            detected,
            verdict,
            sequence: wire.sequence,
        })
    }

    fn release_from_wire(&mut self, wire: WireReleaseReport) -> Result<ReleaseReport, ExecError> {
        const C: &str = "release";
        let object = self.world.id_of(&wire.object);
        let released_pose = Self::pose(C, "released_pose", &wire.released_pose)?;
        let settled = match wire.settled {
            None => None,
            Some(s) => {
                let mut disturbed = Vec::new();
                for d in &s.disturbed {
                    let pose = Self::pose(C, &d.label, &d.pose)?;
                    disturbed.push((self.world.report(&d.label, pose), pose));
                }
                Some(Settled {
                    pose: Self::pose(C, "settled pose", &s.pose)?,
                    steps: s.steps,
                    simulated_time: s.simulated_time,
                    at_rest: s.at_rest,
                    touching: s.touching.iter().map(|n| self.world.id_of(n)).collect(),
                    on_floor: s.on_floor,
                    disturbed,
                })
            }
        };
        // Where it is now: where it settled, or where the fingers opened.
        let rest = settled.as_ref().map_or(released_pose, |s| s.pose);
        self.world.report(&wire.object, rest);
        Ok(ReleaseReport {
            object,
            released_pose,
            settled,
            opening: wire.opening,
        })
    }
}

impl Executor for HardwareExecutor {
    fn name(&self) -> &'static str {
        "hardware"
    }

    fn robot_state(&mut self) -> Result<RobotState, ExecError> {
        match self.call(Request::RobotState, Duration::ZERO)? {
            Reply::RobotState(s) => self.state_from_wire("robot_state", &s),
            other => Err(Self::unexpected("robot_state", &other)),
        }
    }

    fn execute_trajectory(
        &mut self,
        trajectory: &JointTrajectory,
        allowed_contacts: &[ObjectId],
    ) -> Result<MotionReport, ExecError> {
        const C: &str = "execute_trajectory";
        // Checks that need no round trip first, so an unsafe trajectory costs none.
        self.safety.check_limits(trajectory)?;
        let allowed: Vec<String> = allowed_contacts
            .iter()
            .map(|id| self.name_of(*id))
            .collect::<Result<_, _>>()?;
        let state = self.robot_state()?;
        let scene = self.world.scene();
        let checked = self.safety.check(
            trajectory,
            &CheckFrom {
                joints: &state.joints,
                opening: state.gripper.opening,
                held: self.held.as_ref(),
                released: self.released,
            },
            &scene,
            *self.world.robot_base(),
            allowed_contacts,
        )?;
        let request = Request::ExecuteTrajectory(WireTrajectory {
            joint_names: self.client.server().joint_names.clone(),
            waypoints: trajectory.waypoints.clone(),
            times: trajectory.times.clone(),
            allowed_contacts: allowed,
        });
        let duration = Duration::try_from_secs_f64(trajectory.duration()).unwrap_or(Duration::MAX);
        let report = match self.call(request, duration)? {
            Reply::MotionDone(m) => m,
            other => return Err(Self::unexpected(C, &other)),
        };
        let final_state = self.state_from_wire(C, &report.final_state)?;
        self.released = self.released.filter(|_| checked.still_touching_released);
        if let Some(held) = &self.held {
            self.world
                .set_pose(held.id, final_state.tcp * held.object_in_tcp);
        }
        Ok(MotionReport {
            waypoints: report.waypoints,
            // The robot side's count when it checks, else what was checked here.
            checked_states: if report.checked_states > 0 {
                report.checked_states
            } else {
                checked.checked_states
            },
            duration: report.duration,
            joint_path_length: report.joint_path_length,
            tcp_path_length: report.tcp_path_length,
            final_state,
        })
    }

    fn grasp(&mut self, object: ObjectId) -> Result<GraspReport, ExecError> {
        const C: &str = "grasp";
        let name = self.name_of(object)?;
        if let Some(held) = &self.held {
            return Err(ExecError::AlreadyHolding {
                name: self.name_of(held.id)?,
            });
        }
        let (grasped, object_in_tcp, opening) =
            match self.call(Request::Grasp { object: name }, Duration::ZERO)? {
                Reply::Grasped {
                    object,
                    object_in_tcp,
                    opening,
                } => (object, object_in_tcp, opening),
                other => return Err(Self::unexpected(C, &other)),
            };
        let id = self.world.id_of(&grasped);
        if id != object {
            return Err(Self::malformed(
                C,
                format!("grasped `{grasped}`, not the object asked for"),
            ));
        }
        let object_in_tcp = Self::pose(C, "object_in_tcp", &object_in_tcp)?;
        // Carried along in collision checks when its model is known.
        self.held = self.world.model(id).map(|o| HeldObject {
            id,
            parry: convert::shape_to_parry(o.shape()),
            shape: o.shape().clone(),
            object_in_tcp,
        });
        self.released = None;
        Ok(GraspReport {
            object: id,
            object_in_tcp,
            opening,
        })
    }

    fn release(&mut self) -> Result<ReleaseReport, ExecError> {
        let report = match self.call(Request::Release, Duration::ZERO)? {
            Reply::Released(r) => r,
            other => return Err(Self::unexpected("release", &other)),
        };
        let report = self.release_from_wire(report)?;
        self.held = None;
        self.released = Some(report.object);
        Ok(report)
    }

    fn capture(&mut self, source: &CaptureSource) -> Result<Observation, ExecError> {
        let source = match source {
            CaptureSource::Mounted => WireCaptureSource::Mounted,
            CaptureSource::Viewpoint(v) => WireCaptureSource::Viewpoint {
                eye: [v.eye.x, v.eye.y, v.eye.z],
                look_at: [v.look_at.x, v.look_at.y, v.look_at.z],
                pose: WirePose::from_pose(&v.pose),
            },
        };
        match self.call(Request::Observe { source }, Duration::ZERO)? {
            Reply::Observation(o) => self.observation_from_wire(*o),
            other => Err(Self::unexpected("observe", &other)),
        }
    }

    fn scene_snapshot(&self) -> Result<Scene, ExecError> {
        Err(ExecError::Unsupported {
            executor: "hardware",
            command: "ground truth (scene_snapshot)",
        })
    }

    fn perceived_scene(&self) -> Result<Scene, ExecError> {
        Ok(self.world.scene())
    }
}
