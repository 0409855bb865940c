//! Mesh vertices for URDF links (read by the scene's OBJ/STL readers) and their reduction to
//! a convex hull for collision geometry.

use std::path::Path;

use nalgebra::{Point3, Vector3};

/// Reads the vertices of a mesh file (OBJ or STL, via [`crate::geometry::mesh`]), scaled
/// component-wise by `scale`.
pub fn read_mesh_vertices(path: &Path, scale: Vector3<f64>) -> Result<Vec<Point3<f64>>, String> {
    let mut vertices =
        crate::geometry::mesh::read_mesh_vertices(path).map_err(|e| e.to_string())?;
    if vertices.is_empty() {
        return Err("the mesh has no vertices".into());
    }
    for v in &mut vertices {
        *v = Point3::from(v.coords.component_mul(&scale));
    }
    Ok(vertices)
}

/// Reduces a point set to its convex hull's vertices. Degenerate sets (flat or fewer
/// than four distinct points) are returned deduplicated, since their hull is the set itself.
pub fn convex_hull_points(points: &[Point3<f64>]) -> Vec<Point3<f64>> {
    use parry3d::math::Vector3 as V;
    let input: Vec<V> = points
        .iter()
        .map(|p| V::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    match parry3d::transformation::try_convex_hull(&input) {
        Ok((hull, _faces)) if hull.len() >= 4 => hull
            .iter()
            .map(|v| Point3::new(v.x as f64, v.y as f64, v.z as f64))
            .collect(),
        _ => {
            let mut unique: Vec<Point3<f64>> = Vec::new();
            for p in points {
                if !unique.iter().any(|u| (u - p).norm() < 1e-9) {
                    unique.push(*p);
                }
            }
            unique
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_drops_interior_points() {
        let mut points: Vec<Point3<f64>> = [-1.0, 1.0]
            .iter()
            .flat_map(|&x| [-1.0, 1.0].map(move |y| (x, y)))
            .flat_map(|(x, y)| [-1.0, 1.0].map(move |z| Point3::new(x, y, z)))
            .collect();
        points.push(Point3::origin());
        points.push(Point3::new(0.2, 0.1, -0.3));
        assert_eq!(convex_hull_points(&points).len(), 8);
    }
}
