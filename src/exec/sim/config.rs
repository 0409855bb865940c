//! Settings of the simulator executor, with Panda defaults.

use nalgebra::Vector3;

use crate::exec::ExecError;
use crate::geometry::CameraSettings;
use crate::render::viewpoints::{CameraMount, PANDA_CAMERA_LINK};
use crate::robot::panda::PANDA_TCP_LINK;

/// How a capture at a requested viewpoint is realised.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraPlacement {
    /// The camera rides on the arm: a viewpoint capture is refused unless the executed motion
    /// has put the camera within these tolerances of it, and the image is rendered from where
    /// the camera actually is.
    Mounted {
        /// Largest accepted distance in metres.
        position_tolerance: f64,
        /// Largest accepted orientation difference in degrees.
        angle_tolerance_deg: f64,
    },
    /// A free-flying simulated camera: a viewpoint capture renders from the viewpoint itself,
    /// wherever the arm is (for evaluation and tests; a real robot has no such camera).
    Free,
}

/// The camera.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraConfig {
    /// Field of view, image size and clipping distances; `None` takes the scene's.
    pub intrinsics: Option<CameraSettings>,
    /// The link carrying the camera (default: the Panda's hand, as the viewpoint reach filter
    /// assumes).
    pub link: String,
    /// Where the optical frame sits on that link.
    pub mount: CameraMount,
    /// How viewpoint captures are realised.
    pub placement: CameraPlacement,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            intrinsics: None,
            link: PANDA_CAMERA_LINK.to_owned(),
            mount: CameraMount::default(),
            placement: CameraPlacement::Mounted {
                position_tolerance: 0.01,
                angle_tolerance_deg: 3.0,
            },
        }
    }
}

/// The gripper: a parallel-jaw hand whose fingers are the model's joints outside the chain to
/// the tool centre point.
#[derive(Clone, Debug, PartialEq)]
pub struct GripperConfig {
    /// The tool-centre-point link (between the fingertips); grasped objects are attached to it.
    pub tcp_link: String,
    /// Largest distance between the fingers in metres (Panda: 0.08).
    pub max_opening: f64,
    /// Finger distance per unit of a gripper joint value (Panda: 2, each finger moves by the
    /// joint value).
    pub opening_per_joint_unit: f64,
    /// Direction the fingers close along, in the tool-centre-point frame (Panda: y).
    pub finger_axis: Vector3<f64>,
    /// Links that touch a held object by design (hand, fingers, tool centre point).
    pub hand_links: Vec<String>,
    /// Largest distance from the tool centre point to an object's surface at which a grasp
    /// closes on it, in metres (the point may also lie inside the object).
    pub grasp_tolerance: f64,
}

impl Default for GripperConfig {
    fn default() -> Self {
        Self {
            tcp_link: PANDA_TCP_LINK.to_owned(),
            max_opening: 0.08,
            opening_per_joint_unit: 2.0,
            finger_axis: Vector3::y(),
            hand_links: [
                "panda_hand",
                "panda_hand_tcp",
                "panda_leftfinger",
                "panda_rightfinger",
            ]
            .map(str::to_owned)
            .to_vec(),
            grasp_tolerance: 0.01,
        }
    }
}

/// Checks applied to a trajectory before it is followed.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionCheckConfig {
    /// Largest joint change (rad, or m for prismatic joints) between two collision-checked
    /// configurations along a segment.
    pub resolution: f64,
    /// Largest difference between the first waypoint and the current configuration.
    pub start_tolerance: f64,
    /// Slack on joint position limits.
    pub limit_tolerance: f64,
    /// Whether segments must respect the model's velocity limits.
    pub check_velocity_limits: bool,
    /// Relative slack on velocity limits (0.01 = 1 %).
    pub velocity_tolerance: f64,
    /// Penetration of the held object into a body that still counts as touching, in metres
    /// (a resting or just-placed object touches its support).
    pub held_penetration_tolerance: f64,
}

impl Default for MotionCheckConfig {
    fn default() -> Self {
        Self {
            resolution: 0.01,
            start_tolerance: 1e-3,
            limit_tolerance: 1e-6,
            check_velocity_limits: true,
            velocity_tolerance: 0.01,
            held_penetration_tolerance: 2e-3,
        }
    }
}

/// When a capture counts as a detection of the target, and how noisy the reported pose is.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectionConfig {
    /// Pixels of the target the image must show.
    pub min_target_pixels: usize,
    /// Whether the ray from the camera to the target's centre must meet nothing else first
    /// (the paper's "unoccluded along the line of sight").
    pub require_line_of_sight: bool,
    /// Standard deviation of the reported position, per axis, in metres.
    pub position_noise: f64,
    /// Standard deviation of the reported rotation about the world z axis, in radians.
    pub yaw_noise: f64,
}

impl Default for DetectionConfig {
    fn default() -> Self {
        Self {
            min_target_pixels: 5,
            require_line_of_sight: true,
            position_noise: 0.0,
            yaw_noise: 0.0,
        }
    }
}

/// How released objects settle (rapier, single-threaded and therefore deterministic).
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicsConfig {
    /// Physics time step in seconds.
    pub timestep: f64,
    /// Step budget of one settling.
    pub max_steps: usize,
    /// Gravitational acceleration in m/s² (along −z).
    pub gravity: f64,
    /// Bodies slower than this (m/s) count as still.
    pub rest_linear_speed: f64,
    /// Bodies turning slower than this (rad/s) count as still.
    pub rest_angular_speed: f64,
    /// Consecutive still steps after which the scene is at rest.
    pub rest_steps: usize,
    /// Contact skin of every collider in metres: resting bodies keep about this gap, so
    /// settled poses do not interpenetrate.
    pub contact_skin: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Restitution (0: no bounce).
    pub restitution: f64,
    /// Density of movable objects in kg/m³.
    pub density: f64,
    /// Height of the floor (an infinite fixed slab below it); `None` for no floor.
    pub floor_height: Option<f64>,
    /// Velocity-solver iterations per step.
    pub solver_iterations: usize,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            timestep: 1.0 / 240.0,
            max_steps: 2400,
            gravity: 9.81,
            rest_linear_speed: 2e-3,
            rest_angular_speed: 2e-2,
            rest_steps: 24,
            contact_skin: 1e-3,
            friction: 0.7,
            restitution: 0.0,
            density: 500.0,
            floor_height: Some(0.0),
            solver_iterations: 8,
        }
    }
}

/// Everything the simulator executor can be told.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SimConfig {
    /// The camera.
    pub camera: CameraConfig,
    /// The gripper.
    pub gripper: GripperConfig,
    /// Trajectory checks.
    pub motion: MotionCheckConfig,
    /// Detection of the target.
    pub detection: DetectionConfig,
    /// Settling of released objects.
    pub physics: PhysicsConfig,
    /// The robot's configuration at the start (full model layout); `None`: the Panda's ready
    /// pose when the model has its layout, else the model's neutral configuration. Gripper
    /// joints are set from the gripper, which starts open.
    pub initial_configuration: Option<Vec<f64>>,
    /// Seed of the detection noise.
    pub seed: u64,
}

impl SimConfig {
    /// Checks every value; the error names the offending setting.
    pub fn validate(&self) -> Result<(), ExecError> {
        let positive = |key: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ExecError::InvalidConfig {
                    key,
                    reason: format!("must be positive and finite, got {v}"),
                })
            }
        };
        let non_negative = |key: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(ExecError::InvalidConfig {
                    key,
                    reason: format!("must be finite and not negative, got {v}"),
                })
            }
        };
        let at_least_one = |key: &'static str, v: usize| {
            if v >= 1 {
                Ok(())
            } else {
                Err(ExecError::InvalidConfig {
                    key,
                    reason: "must be at least 1".into(),
                })
            }
        };
        if let Some(intrinsics) = &self.camera.intrinsics {
            positive("camera.intrinsics.fov_deg", intrinsics.fov_deg)?;
            if intrinsics.fov_deg >= 180.0 {
                return Err(ExecError::InvalidConfig {
                    key: "camera.intrinsics.fov_deg",
                    reason: format!("must be below 180, got {}", intrinsics.fov_deg),
                });
            }
            non_negative("camera.intrinsics.near", intrinsics.near)?;
            if intrinsics.far.is_nan() || intrinsics.far <= intrinsics.near {
                return Err(ExecError::InvalidConfig {
                    key: "camera.intrinsics.far",
                    reason: format!(
                        "must exceed the near distance {}, got {}",
                        intrinsics.near, intrinsics.far
                    ),
                });
            }
        }
        if let CameraPlacement::Mounted {
            position_tolerance,
            angle_tolerance_deg,
        } = &self.camera.placement
        {
            non_negative("camera.placement.position_tolerance", *position_tolerance)?;
            non_negative("camera.placement.angle_tolerance_deg", *angle_tolerance_deg)?;
        }
        positive("gripper.max_opening", self.gripper.max_opening)?;
        positive(
            "gripper.opening_per_joint_unit",
            self.gripper.opening_per_joint_unit,
        )?;
        non_negative("gripper.grasp_tolerance", self.gripper.grasp_tolerance)?;
        let axis = self.gripper.finger_axis.norm();
        if !(axis.is_finite() && axis > 1e-9) {
            return Err(ExecError::InvalidConfig {
                key: "gripper.finger_axis",
                reason: "must be a non-zero finite vector".into(),
            });
        }
        positive("motion.resolution", self.motion.resolution)?;
        non_negative("motion.start_tolerance", self.motion.start_tolerance)?;
        non_negative("motion.limit_tolerance", self.motion.limit_tolerance)?;
        non_negative("motion.velocity_tolerance", self.motion.velocity_tolerance)?;
        non_negative(
            "motion.held_penetration_tolerance",
            self.motion.held_penetration_tolerance,
        )?;
        non_negative("detection.position_noise", self.detection.position_noise)?;
        non_negative("detection.yaw_noise", self.detection.yaw_noise)?;
        let p = &self.physics;
        positive("physics.timestep", p.timestep)?;
        at_least_one("physics.max_steps", p.max_steps)?;
        non_negative("physics.gravity", p.gravity)?;
        positive("physics.rest_linear_speed", p.rest_linear_speed)?;
        positive("physics.rest_angular_speed", p.rest_angular_speed)?;
        at_least_one("physics.rest_steps", p.rest_steps)?;
        non_negative("physics.contact_skin", p.contact_skin)?;
        non_negative("physics.friction", p.friction)?;
        non_negative("physics.restitution", p.restitution)?;
        positive("physics.density", p.density)?;
        at_least_one("physics.solver_iterations", p.solver_iterations)?;
        if let Some(floor) = p.floor_height
            && !floor.is_finite()
        {
            return Err(ExecError::InvalidConfig {
                key: "physics.floor_height",
                reason: format!("must be finite, got {floor}"),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        SimConfig::default().validate().unwrap();
    }

    #[test]
    fn errors_name_the_setting() {
        let mut config = SimConfig::default();
        config.physics.timestep = 0.0;
        let err = config.validate().unwrap_err();
        assert!(
            matches!(
                err,
                ExecError::InvalidConfig {
                    key: "physics.timestep",
                    ..
                }
            ),
            "{err}"
        );
        let mut config = SimConfig::default();
        config.gripper.finger_axis = Vector3::zeros();
        assert!(
            config
                .validate()
                .unwrap_err()
                .to_string()
                .contains("gripper.finger_axis")
        );
        let mut config = SimConfig::default();
        config.motion.resolution = f64::NAN;
        assert!(config.validate().is_err());
    }
}
