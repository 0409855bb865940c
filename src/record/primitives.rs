//! Shapes as Foxglove scene primitives: boxes as cubes, cylinders, spheres, capsules as a
//! cylinder between two spheres, convex meshes as triangle lists.

use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, SceneEntity, SpherePrimitive, TriangleListPrimitive,
    Vector3,
};
use nalgebra::{Isometry3, Translation3};

use super::convert;
use crate::geometry::{ConvexMesh, Shape};
use crate::robot::Shape as LinkShape;

/// Adds the primitives drawing `shape` at `pose` (in the entity's frame) to `entity`.
pub(crate) fn add_shape(
    entity: &mut SceneEntity,
    shape: &Shape,
    pose: &Isometry3<f64>,
    color: Color,
) {
    match shape {
        Shape::Box { half_extents } => add_cube(entity, pose, &(half_extents * 2.0), color),
        Shape::Cylinder {
            radius,
            half_height,
        } => add_cylinder(entity, pose, *radius, 2.0 * half_height, color),
        Shape::Sphere { radius } => add_sphere(entity, pose, *radius, color),
        Shape::Capsule {
            radius,
            half_height,
        } => add_capsule(entity, pose, *radius, 2.0 * half_height, color),
        Shape::ConvexMesh(mesh) => add_mesh(entity, pose, mesh, color),
    }
}

/// Adds the primitives drawing a robot link's `shape` at `pose` (in the link frame).
///
/// A convex hull whose points span no volume cannot be triangulated and is left out.
pub(crate) fn add_link_shape(
    entity: &mut SceneEntity,
    shape: &LinkShape,
    pose: &Isometry3<f64>,
    color: Color,
) {
    match shape {
        LinkShape::Sphere { radius } => add_sphere(entity, pose, *radius, color),
        LinkShape::Cuboid { half_extents } => add_cube(entity, pose, &(half_extents * 2.0), color),
        LinkShape::Cylinder { radius, length } => {
            add_cylinder(entity, pose, *radius, *length, color);
        }
        LinkShape::Capsule { radius, length } => {
            add_capsule(entity, pose, *radius, *length, color);
        }
        LinkShape::ConvexHull { points } => {
            if let Ok(mesh) = ConvexMesh::from_points(points) {
                add_mesh(entity, pose, &mesh, color);
            }
        }
    }
}

fn add_cube(
    entity: &mut SceneEntity,
    pose: &Isometry3<f64>,
    size: &nalgebra::Vector3<f64>,
    color: Color,
) {
    entity.cubes.push(CubePrimitive {
        pose: Some(convert::pose(pose)),
        size: Some(convert::vector(size)),
        color: Some(color),
    });
}

fn add_cylinder(
    entity: &mut SceneEntity,
    pose: &Isometry3<f64>,
    radius: f64,
    length: f64,
    color: Color,
) {
    entity.cylinders.push(CylinderPrimitive {
        pose: Some(convert::pose(pose)),
        size: Some(Vector3 {
            x: 2.0 * radius,
            y: 2.0 * radius,
            z: length,
        }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(color),
    });
}

fn add_sphere(entity: &mut SceneEntity, pose: &Isometry3<f64>, radius: f64, color: Color) {
    let diameter = 2.0 * radius;
    entity.spheres.push(SpherePrimitive {
        pose: Some(convert::pose(pose)),
        size: Some(Vector3 {
            x: diameter,
            y: diameter,
            z: diameter,
        }),
        color: Some(color),
    });
}

/// Foxglove has no capsule: a cylinder along local z capped by two spheres.
fn add_capsule(
    entity: &mut SceneEntity,
    pose: &Isometry3<f64>,
    radius: f64,
    length: f64,
    color: Color,
) {
    add_cylinder(entity, pose, radius, length, color);
    for end in [-0.5 * length, 0.5 * length] {
        let cap = pose * Translation3::new(0.0, 0.0, end);
        add_sphere(entity, &cap, radius, color);
    }
}

fn add_mesh(entity: &mut SceneEntity, pose: &Isometry3<f64>, mesh: &ConvexMesh, color: Color) {
    entity.triangles.push(TriangleListPrimitive {
        pose: Some(convert::pose(pose)),
        points: mesh.vertices().iter().map(convert::point).collect(),
        color: Some(color),
        colors: Vec::new(),
        indices: mesh.triangles().iter().flatten().copied().collect(),
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn grey() -> Color {
        convert::rgb8([128, 128, 128], 1.0)
    }

    #[test]
    fn each_shape_maps_to_its_primitive_with_full_sizes() {
        let mut entity = SceneEntity::default();
        let pose = Isometry3::translation(1.0, 2.0, 3.0);
        add_shape(&mut entity, &Shape::cuboid(0.1, 0.2, 0.3), &pose, grey());
        add_shape(&mut entity, &Shape::cylinder(0.066, 0.1), &pose, grey());
        add_shape(&mut entity, &Shape::Sphere { radius: 0.5 }, &pose, grey());
        let size = entity.cubes[0].size.unwrap();
        assert!((size.x - 0.1).abs() < 1e-12 && (size.z - 0.3).abs() < 1e-12);
        let size = entity.cylinders[0].size.unwrap();
        assert!((size.x - 0.066).abs() < 1e-12 && (size.z - 0.1).abs() < 1e-12);
        assert!((entity.spheres[0].size.unwrap().y - 1.0).abs() < 1e-12);
        let position = entity.cubes[0].pose.unwrap().position.unwrap();
        assert_eq!((position.x, position.y, position.z), (1.0, 2.0, 3.0));
    }

    #[test]
    fn capsule_is_a_cylinder_between_two_end_spheres() {
        let mut entity = SceneEntity::default();
        let capsule = Shape::Capsule {
            radius: 0.05,
            half_height: 0.2,
        };
        add_shape(&mut entity, &capsule, &Isometry3::identity(), grey());
        assert_eq!(entity.cylinders.len(), 1);
        let ends: Vec<f64> = entity
            .spheres
            .iter()
            .map(|s| s.pose.unwrap().position.unwrap().z)
            .collect();
        assert_eq!(ends, [-0.2, 0.2]);
    }

    #[test]
    fn hulls_become_indexed_triangle_lists() {
        let corners: Vec<Point3<f64>> = (0..8)
            .map(|i| {
                Point3::new(
                    f64::from(i & 1),
                    f64::from((i >> 1) & 1),
                    f64::from((i >> 2) & 1),
                )
            })
            .collect();
        let mut entity = SceneEntity::default();
        let hull = LinkShape::ConvexHull {
            points: corners.clone(),
        };
        add_link_shape(&mut entity, &hull, &Isometry3::identity(), grey());
        let triangles = &entity.triangles[0];
        assert_eq!(triangles.points.len(), 8);
        assert_eq!(
            triangles.indices.len(),
            12 * 3,
            "a cube hull has 12 triangles"
        );
        assert!(triangles.indices.iter().all(|&i| i < 8));
        // Coplanar points span no volume: nothing is drawn rather than garbage.
        let flat = LinkShape::ConvexHull {
            points: corners.into_iter().filter(|p| p.z == 0.0).collect(),
        };
        let mut entity = SceneEntity::default();
        add_link_shape(&mut entity, &flat, &Isometry3::identity(), grey());
        assert!(entity.triangles.is_empty());
    }
}
