//! Collision and rendering shapes of scene objects, in the object's local frame.

use nalgebra::{Point3, Vector3};

use super::aabb::Aabb;
use super::mesh::ConvexMesh;
use super::pose::Pose;

/// A convex shape centred on its local origin. Cylinders and capsules stand along local z.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A box with the given half side lengths.
    Box {
        /// Half of the side lengths along local x, y, z.
        half_extents: Vector3<f64>,
    },
    /// A solid cylinder with its axis along local z.
    Cylinder {
        /// Radius of the circular section.
        radius: f64,
        /// Half of the length along z.
        half_height: f64,
    },
    /// A ball.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A capsule: the points within `radius` of the segment `z ∈ [-half_height, half_height]`.
    Capsule {
        /// Radius of the swept ball.
        radius: f64,
        /// Half length of the core segment (the end caps add `radius` beyond it).
        half_height: f64,
    },
    /// The convex hull of a mesh (OBJ/STL).
    ConvexMesh(ConvexMesh),
}

impl Shape {
    /// A box from its full side lengths.
    pub fn cuboid(x: f64, y: f64, z: f64) -> Self {
        Shape::Box {
            half_extents: Vector3::new(x, y, z) * 0.5,
        }
    }

    /// A cylinder from its diameter and full height.
    pub fn cylinder(diameter: f64, height: f64) -> Self {
        Shape::Cylinder {
            radius: diameter * 0.5,
            half_height: height * 0.5,
        }
    }

    /// The kind as the scene file spells it (`box`, `cylinder`, `sphere`, `capsule`, `mesh`).
    pub fn kind_name(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Sphere { .. } => "sphere",
            Shape::Capsule { .. } => "capsule",
            Shape::ConvexMesh(_) => "mesh",
        }
    }

    /// Box around the shape in its local frame.
    pub fn local_aabb(&self) -> Aabb {
        let he = match self {
            Shape::Box { half_extents } => *half_extents,
            Shape::Cylinder {
                radius,
                half_height,
            } => Vector3::new(*radius, *radius, *half_height),
            Shape::Sphere { radius } => Vector3::repeat(*radius),
            Shape::Capsule {
                radius,
                half_height,
            } => Vector3::new(*radius, *radius, half_height + radius),
            Shape::ConvexMesh(mesh) => return mesh.local_aabb(),
        };
        Aabb::from_center_half_extents(Point3::origin(), he)
    }

    /// Tight world box around the shape placed at `pose` (exact for the primitives).
    pub fn aabb(&self, pose: &Pose) -> Aabb {
        let center = Point3::from(pose.translation.vector);
        let axis = pose.rotation * Vector3::z();
        match self {
            Shape::Box { .. } => self.local_aabb().transformed(pose),
            Shape::Sphere { radius } => {
                Aabb::from_center_half_extents(center, Vector3::repeat(*radius))
            }
            Shape::Capsule {
                radius,
                half_height,
            } => Aabb::from_center_half_extents(
                center,
                axis.abs() * *half_height + Vector3::repeat(*radius),
            ),
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                // A disc of radius r with normal a spans r·sqrt(1 − a_i²) along axis i.
                let disc = axis.map(|a| radius * (1.0 - a * a).max(0.0).sqrt());
                Aabb::from_center_half_extents(center, axis.abs() * *half_height + disc)
            }
            Shape::ConvexMesh(mesh) => Aabb::from_points(
                mesh.vertices()
                    .iter()
                    .map(|v| pose * v)
                    .collect::<Vec<_>>()
                    .iter(),
            )
            .unwrap_or_else(|| Aabb::from_center_half_extents(center, Vector3::zeros())),
        }
    }

    /// Radius of the smallest origin-centred ball holding the shape.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Box { half_extents } => half_extents.norm(),
            Shape::Cylinder {
                radius,
                half_height,
            } => radius.hypot(*half_height),
            Shape::Sphere { radius } => *radius,
            Shape::Capsule {
                radius,
                half_height,
            } => radius + half_height,
            Shape::ConvexMesh(mesh) => mesh
                .vertices()
                .iter()
                .map(|v| v.coords.norm())
                .fold(0.0, f64::max),
        }
    }

    /// Enclosed volume in m³ (mesh: volume of its hull).
    pub fn volume(&self) -> f64 {
        use std::f64::consts::PI;
        match self {
            Shape::Box { half_extents } => 8.0 * half_extents.x * half_extents.y * half_extents.z,
            Shape::Cylinder {
                radius,
                half_height,
            } => PI * radius * radius * 2.0 * half_height,
            Shape::Sphere { radius } => 4.0 / 3.0 * PI * radius.powi(3),
            Shape::Capsule {
                radius,
                half_height,
            } => PI * radius * radius * (2.0 * half_height + 4.0 / 3.0 * radius),
            Shape::ConvexMesh(mesh) => {
                let v = mesh.vertices();
                let get = |i: u32| v.get(i as usize).map(|p| p.coords).unwrap_or_default();
                mesh.triangles()
                    .iter()
                    .map(|[a, b, c]| get(*a).dot(&get(*b).cross(&get(*c))) / 6.0)
                    .sum::<f64>()
                    .abs()
            }
        }
    }

    /// Height of the shape's local z extent below its origin (how far the origin sits above
    /// a surface the shape stands on upright).
    pub fn half_height_z(&self) -> f64 {
        -self.local_aabb().mins.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_rpy;

    #[test]
    fn lying_cylinder_aabb_is_exact() {
        let shape = Shape::Cylinder {
            radius: 0.1,
            half_height: 0.5,
        };
        let pose = pose_from_position_rpy([1.0, 0.0, 0.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]);
        let aabb = shape.aabb(&pose);
        assert!((aabb.half_extents() - Vector3::new(0.5, 0.1, 0.1)).norm() < 1e-9);
        assert!((aabb.center() - Point3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn volumes() {
        assert!((Shape::cuboid(1.0, 2.0, 3.0).volume() - 6.0).abs() < 1e-12);
        let s = Shape::Sphere { radius: 1.0 };
        assert!((s.volume() - 4.18879).abs() < 1e-4);
    }
}
