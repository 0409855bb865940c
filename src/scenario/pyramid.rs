//! Square pyramids as convex meshes: one unit mesh file, scaled per object.
//!
//! The scene format has no pyramid primitive, but convex meshes are first-class shapes
//! (collision, rendering and the scene file's `mesh` objects), so a pyramid is the unit
//! pyramid of [`PYRAMID_MESH_FILE`] with `scale = [base, base, height]`. Its origin is at
//! half height, like every other shape's centre, so it rests on a surface `height / 2` below.

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};

use crate::geometry::{ConvexMesh, MeshError, Shape};

/// File name of the unit pyramid, written next to `scene.toml`.
pub const PYRAMID_MESH_FILE: &str = "pyramid.obj";

/// Vertices of the unit pyramid: a 1 × 1 base at z = −0.5 and the apex at z = +0.5.
const UNIT_PYRAMID: [[f64; 3]; 5] = [
    [-0.5, -0.5, -0.5],
    [0.5, -0.5, -0.5],
    [0.5, 0.5, -0.5],
    [-0.5, 0.5, -0.5],
    [0.0, 0.0, 0.5],
];

/// The unit pyramid as Wavefront OBJ text.
pub fn pyramid_obj() -> String {
    let mut text = String::from(
        "# Unit square pyramid (base 1 x 1 at z = -0.5, apex at z = 0.5), scaled per object\n\
         # by the scene's `scale = [base, base, height]`.\n",
    );
    for [x, y, z] in UNIT_PYRAMID {
        text.push_str(&format!("v {x} {y} {z}\n"));
    }
    text.push_str("f 1 3 2\nf 1 4 3\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n");
    text
}

/// A pyramid with a square base of side `base` and height `height`, its source recorded as
/// [`PYRAMID_MESH_FILE`] so the scene file refers to the mesh written beside it.
pub fn pyramid_shape(base: f64, height: f64) -> Result<Shape, MeshError> {
    let scale = Vector3::new(base, base, height);
    let points: Vec<Point3<f64>> = UNIT_PYRAMID
        .iter()
        .map(|p| Point3::from(Vector3::from(*p).component_mul(&scale)))
        .collect();
    let mesh =
        ConvexMesh::from_points(&points)?.with_source(PathBuf::from(PYRAMID_MESH_FILE), scale);
    Ok(Shape::ConvexMesh(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::parse_obj;

    #[test]
    fn the_file_and_the_shape_agree() {
        let points = parse_obj(pyramid_obj().as_bytes()).unwrap();
        assert_eq!(points.len(), 5);
        let shape = pyramid_shape(0.06, 0.1).unwrap();
        let aabb = shape.local_aabb();
        assert!((aabb.mins.z + 0.05).abs() < 1e-6 && (aabb.maxs.z - 0.05).abs() < 1e-6);
        assert!((aabb.half_extents().x - 0.03).abs() < 1e-6);
        // A pyramid holds a third of its bounding prism.
        assert!((shape.volume() - 0.06 * 0.06 * 0.1 / 3.0).abs() < 1e-8);
        assert!((shape.half_height_z() - 0.05).abs() < 1e-6);
    }
}
