//! The project's one pose type and helpers to build and read it.
//!
//! Every pose in the project's own API is a [`Pose`] (`nalgebra::Isometry3<f64>`): the
//! transform from a body's local frame to the world (or parent) frame. Parry's glam types
//! appear only behind [`crate::geometry::convert`].

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// A rigid transform (rotation + translation), local frame → parent frame.
pub type Pose = Isometry3<f64>;

/// Quaternions whose norm is below this cannot be normalised meaningfully.
pub const MIN_QUATERNION_NORM: f64 = 1e-6;

/// A pure translation.
pub fn pose_from_translation(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
}

/// Position plus a quaternion given as `[x, y, z, w]` (ROS / URDF order).
///
/// The quaternion is normalised; `None` when it is (nearly) zero or not finite.
pub fn pose_from_position_quaternion(position: [f64; 3], xyzw: [f64; 4]) -> Option<Pose> {
    let rotation = unit_quaternion_from_xyzw(xyzw)?;
    let [x, y, z] = position;
    Some(Pose::from_parts(Translation3::new(x, y, z), rotation))
}

/// Normalises a quaternion given as `[x, y, z, w]`; `None` when it cannot be normalised.
pub fn unit_quaternion_from_xyzw(xyzw: [f64; 4]) -> Option<UnitQuaternion<f64>> {
    let [x, y, z, w] = xyzw;
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !norm.is_finite() || norm < MIN_QUATERNION_NORM {
        return None;
    }
    Some(UnitQuaternion::new_normalize(q))
}

/// Position plus roll, pitch, yaw in radians (extrinsic X, then Y, then Z, as in URDF).
pub fn pose_from_position_rpy(position: [f64; 3], rpy: [f64; 3]) -> Pose {
    let [x, y, z] = position;
    let [roll, pitch, yaw] = rpy;
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

/// Position plus a rotation about the world z axis (how furniture and robots usually stand).
pub fn pose_from_position_yaw(position: [f64; 3], yaw: f64) -> Pose {
    pose_from_position_rpy(position, [0.0, 0.0, yaw])
}

/// The translation part as `[x, y, z]`.
pub fn position_of(pose: &Pose) -> [f64; 3] {
    let t = pose.translation.vector;
    [t.x, t.y, t.z]
}

/// The rotation part as a quaternion `[x, y, z, w]` with `w ≥ 0` (a canonical sign).
pub fn quaternion_xyzw_of(pose: &Pose) -> [f64; 4] {
    let q = pose.rotation.quaternion();
    let sign = if q.w < 0.0 { -1.0 } else { 1.0 };
    [sign * q.i, sign * q.j, sign * q.k, sign * q.w]
}

/// The rotation part as roll, pitch, yaw in radians (inverse of [`pose_from_position_rpy`]).
pub fn rpy_of(pose: &Pose) -> [f64; 3] {
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    [roll, pitch, yaw]
}

/// The world direction of the pose's local z axis.
pub fn z_axis_of(pose: &Pose) -> Vector3<f64> {
    pose.rotation * Vector3::z()
}

/// Angle in radians between two poses' rotations and distance between their origins.
pub fn pose_difference(a: &Pose, b: &Pose) -> (f64, f64) {
    let distance = (a.translation.vector - b.translation.vector).norm();
    (a.rotation.angle_to(&b.rotation), distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_is_normalised_and_round_trips() {
        let pose = pose_from_position_quaternion([1.0, 2.0, 3.0], [0.0, 0.0, 2.0, 2.0]).unwrap();
        let q = quaternion_xyzw_of(&pose);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        for (got, want) in q.iter().zip([0.0, 0.0, s, s]) {
            assert!((got - want).abs() < 1e-12, "{q:?}");
        }
        assert_eq!(position_of(&pose), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn zero_and_nan_quaternions_are_rejected() {
        assert!(pose_from_position_quaternion([0.0; 3], [0.0; 4]).is_none());
        assert!(pose_from_position_quaternion([0.0; 3], [f64::NAN, 0.0, 0.0, 1.0]).is_none());
    }

    #[test]
    fn rpy_round_trips() {
        let pose = pose_from_position_rpy([0.0; 3], [0.1, -0.4, 2.0]);
        let rpy = rpy_of(&pose);
        for (got, want) in rpy.iter().zip([0.1, -0.4, 2.0]) {
            assert!((got - want).abs() < 1e-12, "{rpy:?}");
        }
        let yaw = pose_from_position_yaw([0.0; 3], std::f64::consts::FRAC_PI_2);
        let x = yaw.rotation * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-12);
    }
}
