//! The last check before a trajectory leaves the planner: joint position, velocity and
//! acceleration limits of the robot model, and a dense collision check against the scene the
//! executor knows (with the held object carried along). A violation is refused here, with the
//! waypoint and joint named, and nothing is sent.

use crate::exec::ExecError;
use crate::exec::sim::config::{GripperConfig, MotionCheckConfig};
use crate::exec::sim::gripper::GripperModel;
use crate::exec::sim::motion::{CheckedMotion, HeldObject, MotionScene, check_shape};
use crate::exec::sim::primitives::ScenePrimitives;
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{ObjectId, Pose, Scene};
use crate::robot::panda::panda_acceleration_limit;
use crate::robot::{JointTrajectory, RobotModel};

/// Acceleration limits per configuration value of `model` (rad/s² or m/s²): Franka's
/// datasheet values for `panda_joint1`…`panda_joint7`, `None` for joints without a known
/// limit (URDF cannot state one).
pub fn acceleration_limits(model: &RobotModel) -> Vec<Option<f64>> {
    model
        .active_joint_names()
        .iter()
        .map(|name| panda_acceleration_limit(name))
        .collect()
}

/// The state a trajectory is checked from.
pub(crate) struct CheckFrom<'a> {
    /// The robot's configuration now (full model layout).
    pub(crate) joints: &'a [f64],
    /// The gripper's opening now (every checked configuration gets it).
    pub(crate) opening: f64,
    /// The held object.
    pub(crate) held: Option<&'a HeldObject>,
    /// The object just released, which the fingers may touch while withdrawing.
    pub(crate) released: Option<ObjectId>,
}

/// The boundary check of one robot model.
#[derive(Clone, Debug)]
pub struct SafetyCheck {
    model: RobotModel,
    gripper: GripperModel,
    config: MotionCheckConfig,
    acceleration: Vec<Option<f64>>,
}

impl SafetyCheck {
    /// The check for `model` with the Panda gripper's layout and the simulator's tolerances
    /// (limits ± 1e-6, velocities and accelerations + 1 %, 1 cm collision resolution).
    pub fn new(model: RobotModel) -> Result<Self, ExecError> {
        let gripper = GripperModel::new(&model, &GripperConfig::default())?;
        Ok(Self {
            acceleration: acceleration_limits(&model),
            model,
            gripper,
            config: MotionCheckConfig::default(),
        })
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Checks `trajectory` from `from` against the limits, then against collisions with
    /// `scene` (`allowed` may be touched); the robot stands at `base`.
    pub(crate) fn check(
        &self,
        trajectory: &JointTrajectory,
        from: &CheckFrom<'_>,
        scene: &Scene,
        base: Pose,
        allowed: &[ObjectId],
    ) -> Result<CheckedMotion, ExecError> {
        self.check_limits(trajectory)?;
        let world = CollisionWorld::new(scene);
        let primitives = ScenePrimitives::new(scene);
        let motion = MotionScene {
            model: &self.model,
            world: &world,
            primitives: &primitives,
            base,
            gripper: &self.gripper,
            held: from.held,
            opening: from.opening,
            config: &self.config,
        };
        motion.check(trajectory, from.joints, allowed, from.released)
    }

    /// Position, velocity and acceleration limits of the arm's joints at every waypoint
    /// (velocities per segment; accelerations by central differences, at rest before the
    /// first and after the last waypoint, as the motion planner times them).
    pub fn check_limits(&self, trajectory: &JointTrajectory) -> Result<(), ExecError> {
        check_shape(trajectory, self.model.dof())?;
        let names = self.model.active_joint_names();
        let name = |i: usize| {
            names
                .get(i)
                .map_or_else(|| format!("#{i}"), |s| (*s).to_owned())
        };
        let points = &trajectory.waypoints;
        let times = &trajectory.times;
        let limits = self.model.joint_limits();
        let velocity_limits = self.model.velocity_limits();
        let tolerance = self.config.limit_tolerance;
        let slack = 1.0 + self.config.velocity_tolerance;
        for &j in &self.gripper.arm_joints {
            for (waypoint, q) in points.iter().enumerate() {
                let (Some(&value), Some(&(lower, upper))) = (q.get(j), limits.get(j)) else {
                    continue;
                };
                if value.is_nan() || value < lower - tolerance || value > upper + tolerance {
                    return Err(ExecError::JointLimit {
                        waypoint,
                        joint: name(j),
                        value,
                        lower,
                        upper,
                    });
                }
            }
        }
        // Segment velocities, per joint (0 before the first and after the last waypoint).
        let velocity = |segment: usize, j: usize| -> f64 {
            match (points.get(segment), points.get(segment + 1)) {
                (Some(a), Some(b)) => (b[j] - a[j]) / (times[segment + 1] - times[segment]),
                _ => 0.0,
            }
        };
        for segment in 0..points.len().saturating_sub(1) {
            for &j in &self.gripper.arm_joints {
                let Some(&limit) = velocity_limits.get(j).filter(|l| **l > 0.0) else {
                    continue;
                };
                let v = velocity(segment, j).abs();
                if v.is_nan() || v > limit * slack {
                    return Err(ExecError::VelocityLimit {
                        waypoint: segment + 1,
                        joint: name(j),
                        velocity: v,
                        limit,
                    });
                }
            }
        }
        if points.len() < 2 {
            return Ok(());
        }
        let duration = |segment: Option<usize>| {
            segment
                .filter(|&s| s + 1 < points.len())
                .map_or(0.0, |s| times[s + 1] - times[s])
        };
        for m in 0..points.len() {
            let before = m.checked_sub(1);
            let span = 0.5 * (duration(before) + duration(Some(m)));
            for &j in &self.gripper.arm_joints {
                let Some(limit) = self.acceleration.get(j).copied().flatten() else {
                    continue;
                };
                let v_before = before.map_or(0.0, |s| velocity(s, j));
                let v_after = velocity(m, j);
                let a = ((v_after - v_before) / span).abs();
                if a.is_nan() || a > limit * slack {
                    return Err(ExecError::AccelerationLimit {
                        waypoint: m,
                        joint: name(j),
                        acceleration: a,
                        limit,
                    });
                }
            }
        }
        Ok(())
    }
}
