//! The parallel-jaw gripper the grasp and IK built-ins plan for (the Panda hand by default).
//!
//! All lengths are in the tool-centre-point (TCP) frame: `+z` is the approach axis (out of
//! the palm, between the fingers), `+y` the axis the fingers close along, `+x = y × z`.

use nalgebra::Vector3;

use crate::geometry::{Pose, Shape};
use crate::robot::{LinkId, RobotModel};

/// Geometry of a parallel-jaw gripper as seen from its TCP.
#[derive(Debug, Clone, PartialEq)]
pub struct ParallelGripper {
    /// Largest distance between the fingers, metres (Panda: 0.08).
    pub max_opening: f64,
    /// Free space kept between each finger and the object when the hand closes in, metres;
    /// an object fits when `width + 2·clearance ≤ max_opening`.
    pub clearance: f64,
    /// Free space kept between the palm and the grasped object, metres: a grasp inserts the
    /// object between the fingers until it comes this close to the palm box.
    pub palm_clearance: f64,
    /// Distance between the TCP and the upper edge of the finger pads when a side grasp is
    /// taken high on an object, metres.
    pub side_grasp_top_margin: f64,
    /// Distance to back off along the approach axis before closing, metres.
    pub approach_distance: f64,
    /// Coulomb friction coefficient between finger pads and objects: a grasp holds only
    /// where each contact face's normal lies within `atan(friction)` of the closing axis.
    pub friction: f64,
    /// Centre of a box enclosing the palm (hand without fingers), TCP frame.
    pub palm_center: Vector3<f64>,
    /// Half extents of that box.
    pub palm_half_extents: Vector3<f64>,
    /// The finger joint whose value sets the opening (`None`: the model's fingers are left
    /// as they are).
    pub finger_joint: Option<String>,
    /// Opening in metres per unit of the finger joint value (Panda: 2, both fingers move).
    pub opening_per_joint_unit: f64,
    /// Links that touch a grasped object by design (palm, TCP frame, fingers).
    pub hand_links: Vec<String>,
    /// The fingers: the only links that may touch an object about to be grasped.
    pub finger_links: Vec<String>,
}

impl ParallelGripper {
    /// The Franka Emika Panda hand of `assets/robots/panda/panda.urdf`: fingers 0–0.04 m each
    /// (opening 0.08 m), TCP 0.1034 m in front of the hand frame, finger pads from 0.048 m
    /// behind the TCP to 0.011 m beyond it, palm collision spheres reaching 0.023 m behind
    /// the TCP and ±0.11 m along the finger axis.
    pub fn panda() -> Self {
        ParallelGripper {
            max_opening: 0.08,
            clearance: 0.004,
            // The palm's front is 0.0234 m behind the TCP: objects go 18 mm deep at most.
            palm_clearance: 0.005,
            // Finger pads are 0.011 m in radius: 0.025 m keeps 14 mm of object above them.
            side_grasp_top_margin: 0.025,
            approach_distance: 0.05,
            // Rubber pads on card or plastic: 0.5 is the low end (the simulator uses 0.7).
            friction: 0.5,
            // Hand spheres span hand-frame z −0.015 … 0.08, i.e. TCP z −0.1184 … −0.0234.
            palm_center: Vector3::new(0.0, 0.0, -0.0709),
            palm_half_extents: Vector3::new(0.035, 0.11, 0.0475),
            finger_joint: Some("panda_finger_joint1".into()),
            opening_per_joint_unit: 2.0,
            hand_links: [
                "panda_hand",
                "panda_hand_tcp",
                "panda_leftfinger",
                "panda_rightfinger",
            ]
            .map(str::to_owned)
            .to_vec(),
            finger_links: ["panda_leftfinger", "panda_rightfinger"]
                .map(str::to_owned)
                .to_vec(),
        }
    }

    /// Widest object the gripper can close on with its clearance.
    pub fn max_width(&self) -> f64 {
        self.max_opening - 2.0 * self.clearance
    }

    /// Whether an object `width` wide across the fingers fits.
    pub fn fits(&self, width: f64) -> bool {
        width.is_finite() && width >= 0.0 && width <= self.max_width()
    }

    /// The palm as a box and its pose, given the TCP's world pose.
    pub fn palm_at(&self, tcp: &Pose) -> (Shape, Pose) {
        self.palm_grown_at(tcp, 0.0)
    }

    /// The palm box grown by `margin` on every side, and its pose.
    pub fn palm_grown_at(&self, tcp: &Pose, margin: f64) -> (Shape, Pose) {
        let shape = Shape::Box {
            half_extents: self.palm_half_extents.add_scalar(margin.max(0.0)),
        };
        (shape, tcp * nalgebra::Translation3::from(self.palm_center))
    }

    /// The configuration index of the finger joint in `model`, if the model has it.
    pub fn finger_variable(&self, model: &RobotModel) -> Option<usize> {
        let name = self.finger_joint.as_deref()?;
        let joint = model.joint_id(name)?;
        model.joint(joint)?.variable
    }

    /// `q` with the fingers opened to `opening` metres (clamped to the joint's limits);
    /// unchanged when the model has no such finger joint.
    pub fn with_opening(&self, model: &RobotModel, q: &[f64], opening: f64) -> Vec<f64> {
        let mut out = q.to_vec();
        if let Some(v) = self.finger_variable(model)
            && let (Some(slot), Some(&(lo, hi))) = (out.get_mut(v), model.joint_limits().get(v))
            && self.opening_per_joint_unit > 0.0
        {
            *slot = (opening / self.opening_per_joint_unit).clamp(lo, hi);
        }
        out
    }

    /// The hand links of `model` (those of [`ParallelGripper::hand_links`] it has).
    pub fn hand_link_ids(&self, model: &RobotModel) -> Vec<LinkId> {
        link_ids(model, &self.hand_links)
    }

    /// The finger links of `model` (those of [`ParallelGripper::finger_links`] it has).
    pub fn finger_link_ids(&self, model: &RobotModel) -> Vec<LinkId> {
        link_ids(model, &self.finger_links)
    }
}

fn link_ids(model: &RobotModel, names: &[String]) -> Vec<LinkId> {
    names
        .iter()
        .filter_map(|name| model.link_id(name))
        .collect()
}

impl Default for ParallelGripper {
    fn default() -> Self {
        Self::panda()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panda_gripper_matches_the_model() {
        let model = RobotModel::panda();
        let gripper = ParallelGripper::panda();
        let v = gripper.finger_variable(&model).unwrap();
        assert_eq!(v, 7);
        // The joint's upper limit times two is the maximum opening.
        let (_, hi) = model.joint_limits()[v];
        assert!((hi * gripper.opening_per_joint_unit - gripper.max_opening).abs() < 1e-12);
        let q = gripper.with_opening(&model, &[0.0; 8], 0.05);
        assert!((q[7] - 0.025).abs() < 1e-12);
        let q = gripper.with_opening(&model, &[0.0; 8], 1.0);
        assert!((q[7] - 0.04).abs() < 1e-12);
        assert_eq!(gripper.hand_link_ids(&model).len(), 4);
        assert_eq!(gripper.finger_link_ids(&model).len(), 2);
        assert!(gripper.fits(0.066) && !gripper.fits(0.08));
    }
}
