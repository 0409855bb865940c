//! The one place that converts between the project's `f64` nalgebra types and parry's
//! single-precision glam types (`parry3d::math::{Vector, Pose}`), and between [`Shape`] and
//! parry shapes.
//!
//! Parry's cylinder and the scene's cylinder differ in axis (parry: local y, scene: local z),
//! so a converted shape carries a fixed local offset; use [`ParryShape::world_pose`].

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use parry3d::bounding_volume::Aabb as ParryAabb;
use parry3d::math::{Pose as ParryPose, Rotation as ParryRotation, Vector as ParryVector};
use parry3d::shape::SharedShape;

use super::aabb::Aabb;
use super::pose::Pose;
use super::shape::Shape;

/// A point as parry's vector.
pub fn point_to_parry(p: &Point3<f64>) -> ParryVector {
    ParryVector::new(p.x as f32, p.y as f32, p.z as f32)
}

/// A vector as parry's vector.
pub fn vector_to_parry(v: &Vector3<f64>) -> ParryVector {
    ParryVector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Parry's vector as a point.
pub fn point_from_parry(v: &ParryVector) -> Point3<f64> {
    Point3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// Parry's vector as a vector.
pub fn vector_from_parry(v: &ParryVector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// A pose as parry's pose.
pub fn pose_to_parry(pose: &Pose) -> ParryPose {
    let q = pose.rotation.quaternion();
    let rotation = ParryRotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32);
    ParryPose::from_parts(vector_to_parry(&pose.translation.vector), rotation)
}

/// Parry's pose as a pose.
pub fn pose_from_parry(pose: &ParryPose) -> Pose {
    let r = pose.rotation;
    let rotation = UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
        r.w as f64, r.x as f64, r.y as f64, r.z as f64,
    ));
    let t = vector_from_parry(&pose.translation);
    Pose::from_parts(Translation3::from(t), rotation)
}

/// A box as parry's box.
pub fn aabb_to_parry(aabb: &Aabb) -> ParryAabb {
    ParryAabb::new(point_to_parry(&aabb.mins), point_to_parry(&aabb.maxs))
}

/// Parry's box as a box.
pub fn aabb_from_parry(aabb: &ParryAabb) -> Aabb {
    Aabb::new(point_from_parry(&aabb.mins), point_from_parry(&aabb.maxs))
}

/// A [`Shape`] as a parry shape plus the offset from the scene shape's frame to parry's.
#[derive(Clone)]
pub struct ParryShape {
    /// The parry shape.
    pub shape: SharedShape,
    /// Pose of the parry shape in the scene shape's local frame (identity except cylinders).
    pub offset: ParryPose,
}

impl std::fmt::Debug for ParryShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParryShape")
            .field("shape_type", &self.shape.shape_type())
            .field("offset", &self.offset)
            .finish()
    }
}

impl ParryShape {
    /// The parry pose to use for a scene object standing at `pose`.
    pub fn world_pose(&self, pose: &Pose) -> ParryPose {
        pose_to_parry(pose) * self.offset
    }
}

/// Converts a scene shape to parry (single precision).
pub fn shape_to_parry(shape: &Shape) -> ParryShape {
    let identity = ParryPose::IDENTITY;
    match shape {
        Shape::Box { half_extents } => ParryShape {
            shape: SharedShape::cuboid(
                half_extents.x as f32,
                half_extents.y as f32,
                half_extents.z as f32,
            ),
            offset: identity,
        },
        Shape::Sphere { radius } => ParryShape {
            shape: SharedShape::ball(*radius as f32),
            offset: identity,
        },
        Shape::Capsule {
            radius,
            half_height,
        } => ParryShape {
            shape: SharedShape::capsule_z(*half_height as f32, *radius as f32),
            offset: identity,
        },
        Shape::Cylinder {
            radius,
            half_height,
        } => ParryShape {
            shape: SharedShape::cylinder(*half_height as f32, *radius as f32),
            // parry's cylinder axis is y; a +90° turn about x carries y onto z.
            offset: ParryPose::from_rotation(ParryRotation::from_rotation_x(
                std::f32::consts::FRAC_PI_2,
            )),
        },
        Shape::ConvexMesh(mesh) => ParryShape {
            shape: SharedShape::new(mesh.parry_polyhedron().clone()),
            offset: identity,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_rpy;

    #[test]
    fn pose_round_trip() {
        let pose = pose_from_position_rpy([0.1, -0.2, 0.3], [0.3, 0.2, -1.0]);
        let back = pose_from_parry(&pose_to_parry(&pose));
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&pose.rotation) < 1e-6);
    }

    #[test]
    fn converted_cylinder_stands_along_z() {
        let shape = Shape::Cylinder {
            radius: 0.05,
            half_height: 0.2,
        };
        let parry = shape_to_parry(&shape);
        let pose = parry.world_pose(&Pose::identity());
        let up = point_to_parry(&Point3::new(0.0, 0.0, 0.19));
        let side = point_to_parry(&Point3::new(0.0, 0.19, 0.0));
        assert!(parry.shape.contains_point(&pose, up));
        assert!(!parry.shape.contains_point(&pose, side));
    }
}
