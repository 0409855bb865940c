//! The parallel-jaw gripper: which configuration values are fingers, how wide an object is
//! across them, and whether the tool centre point is at an object.

use nalgebra::{Point3, Vector3};

use super::config::GripperConfig;
use crate::exec::ExecError;
use crate::geometry::collision::signed_distance_local;
use crate::geometry::{Pose, Shape};
use crate::robot::{LinkId, RobotModel};

/// The gripper of one robot model.
#[derive(Clone, Debug)]
pub(crate) struct GripperModel {
    pub(crate) tcp: LinkId,
    /// Configuration indices of the finger joints (outside the chain to the TCP).
    pub(crate) finger_joints: Vec<usize>,
    /// Configuration indices of the arm (the chain to the TCP).
    pub(crate) arm_joints: Vec<usize>,
    pub(crate) hand_links: Vec<LinkId>,
    config: GripperConfig,
}

impl GripperModel {
    pub(crate) fn new(model: &RobotModel, config: &GripperConfig) -> Result<Self, ExecError> {
        let unknown_link = |name: &str| ExecError::InvalidConfig {
            key: "gripper",
            reason: format!("the robot has no link `{name}`"),
        };
        let tcp = model
            .link_id(&config.tcp_link)
            .ok_or_else(|| unknown_link(&config.tcp_link))?;
        let chain = model.chain_to(tcp)?;
        let arm_joints: Vec<usize> = chain.variables().to_vec();
        let finger_joints = (0..model.dof())
            .filter(|i| !arm_joints.contains(i))
            .collect();
        let hand_links = config
            .hand_links
            .iter()
            .map(|name| model.link_id(name).ok_or_else(|| unknown_link(name)))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            tcp,
            finger_joints,
            arm_joints,
            hand_links,
            config: config.clone(),
        })
    }

    pub(crate) fn max_opening(&self) -> f64 {
        self.config.max_opening
    }

    pub(crate) fn grasp_tolerance(&self) -> f64 {
        self.config.grasp_tolerance
    }

    /// Writes the finger joint values for `opening` into `q`, within the joints' limits.
    pub(crate) fn set_opening(&self, model: &RobotModel, q: &mut [f64], opening: f64) {
        let value = opening / self.config.opening_per_joint_unit;
        for &i in &self.finger_joints {
            let (lo, hi) = model
                .joint_limits()
                .get(i)
                .copied()
                .unwrap_or((value, value));
            if let Some(v) = q.get_mut(i) {
                *v = value.clamp(lo, hi);
            }
        }
    }

    /// The finger-closing direction in the world, given the TCP's world pose.
    pub(crate) fn finger_axis(&self, tcp: &Pose) -> Vector3<f64> {
        tcp.rotation * self.config.finger_axis.normalize()
    }

    /// Signed distance from the TCP to the surface of `shape` at `pose` (negative inside).
    pub(crate) fn tcp_distance(tcp: &Pose, shape: &Shape, pose: &Pose) -> f64 {
        let local = pose.inverse_transform_point(&Point3::from(tcp.translation.vector));
        signed_distance_local(shape, &local).0
    }
}

/// Extent of `shape` at `pose` along the world direction `axis` (a unit vector): the distance
/// between its two supporting planes normal to `axis`.
pub(crate) fn width_along(shape: &Shape, pose: &Pose, axis: &Vector3<f64>) -> f64 {
    let d = pose.rotation.inverse() * axis;
    match shape {
        Shape::Box { half_extents } => 2.0 * half_extents.component_mul(&d).abs().sum(),
        Shape::Sphere { radius } => 2.0 * radius,
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            let dz = d.z.abs().min(1.0);
            2.0 * (radius * (1.0 - dz * dz).sqrt() + half_height * dz)
        }
        Shape::Capsule {
            radius,
            half_height,
        } => 2.0 * (radius + half_height * d.z.abs()),
        Shape::ConvexMesh(mesh) => mesh.extent_along(&d),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_rpy;

    #[test]
    fn widths_of_primitives() {
        let cylinder = Shape::cylinder(0.066, 0.1);
        let upright = Pose::identity();
        assert!((width_along(&cylinder, &upright, &Vector3::y()) - 0.066).abs() < 1e-12);
        assert!((width_along(&cylinder, &upright, &Vector3::z()) - 0.1).abs() < 1e-12);
        let cube = Shape::cuboid(0.04, 0.06, 0.1);
        let turned = pose_from_position_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_4]);
        let diagonal = 0.1 * std::f64::consts::FRAC_1_SQRT_2;
        assert!((width_along(&cube, &turned, &Vector3::x()) - diagonal).abs() < 1e-12);
    }

    #[test]
    fn panda_has_one_finger_value() {
        let model = RobotModel::panda();
        let gripper = GripperModel::new(&model, &GripperConfig::default()).unwrap();
        assert_eq!(gripper.arm_joints, (0..7).collect::<Vec<_>>());
        assert_eq!(gripper.finger_joints, vec![7]);
        let mut q = vec![0.0; 8];
        gripper.set_opening(&model, &mut q, 0.05);
        assert!((q[7] - 0.025).abs() < 1e-12);
        gripper.set_opening(&model, &mut q, 1.0);
        assert!((q[7] - 0.04).abs() < 1e-12, "clamped to the finger limit");
    }
}
