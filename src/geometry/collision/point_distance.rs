//! Closed-form signed distance from a point to each shape, with its gradient.
//!
//! Signed distance is negative inside. The gradient with respect to the point is the unit
//! outward direction (away from the nearest surface point); where it is not unique (the
//! centre of a ball, a box's medial planes) a consistent choice is made.

use nalgebra::{Point3, Vector3};
use parry3d::query::PointQuery;

use super::super::convert;
use super::super::mesh::ConvexMesh;
use super::super::shape::Shape;

/// Signed distance and unit gradient from a point in the shape's local frame.
#[inline]
pub fn signed_distance_local(shape: &Shape, p: &Point3<f64>) -> (f64, Vector3<f64>) {
    match shape {
        Shape::Box { half_extents } => box_distance(half_extents, p),
        Shape::Sphere { radius } => sphere_distance(*radius, p),
        Shape::Capsule {
            radius,
            half_height,
        } => {
            let core = Point3::new(0.0, 0.0, p.z.clamp(-half_height, *half_height));
            let (d, g) = unit_or_z(p - core);
            (d - radius, g)
        }
        Shape::Cylinder {
            radius,
            half_height,
        } => cylinder_distance(*radius, *half_height, p),
        Shape::ConvexMesh(mesh) => convex_distance(mesh, p),
    }
}

/// Length and direction of `v` (direction +z for a zero vector).
#[inline]
fn unit_or_z(v: Vector3<f64>) -> (f64, Vector3<f64>) {
    let n = v.norm();
    if n > 1e-12 {
        (n, v / n)
    } else {
        (0.0, Vector3::z())
    }
}

#[inline]
fn sphere_distance(radius: f64, p: &Point3<f64>) -> (f64, Vector3<f64>) {
    let (d, g) = unit_or_z(p.coords);
    (d - radius, g)
}

#[inline]
fn box_distance(he: &Vector3<f64>, p: &Point3<f64>) -> (f64, Vector3<f64>) {
    let q = p.coords.abs() - he;
    let outside = q.sup(&Vector3::zeros());
    let out_norm = outside.norm();
    if out_norm > 0.0 {
        let g = Vector3::new(
            outside.x.copysign(p.x),
            outside.y.copysign(p.y),
            outside.z.copysign(p.z),
        ) / out_norm;
        return (out_norm, g);
    }
    // Inside: the nearest face is the one with the largest (least negative) q.
    let (axis, depth) = if q.x >= q.y && q.x >= q.z {
        (0, q.x)
    } else if q.y >= q.z {
        (1, q.y)
    } else {
        (2, q.z)
    };
    let mut g = Vector3::zeros();
    g[axis] = 1.0_f64.copysign(p[axis]);
    (depth, g)
}

#[inline]
fn cylinder_distance(radius: f64, half_height: f64, p: &Point3<f64>) -> (f64, Vector3<f64>) {
    let rho = p.x.hypot(p.y);
    let radial = if rho > 1e-12 {
        Vector3::new(p.x / rho, p.y / rho, 0.0)
    } else {
        Vector3::x()
    };
    let axial = Vector3::new(0.0, 0.0, 1.0_f64.copysign(p.z));
    let dr = rho - radius;
    let dz = p.z.abs() - half_height;
    if dr <= 0.0 && dz <= 0.0 {
        return if dr > dz { (dr, radial) } else { (dz, axial) };
    }
    let a = dr.max(0.0);
    let b = dz.max(0.0);
    let d = a.hypot(b);
    (d, (radial * a + axial * b) / d)
}

fn convex_distance(mesh: &ConvexMesh, p: &Point3<f64>) -> (f64, Vector3<f64>) {
    // Inside a convex polytope the distance to the boundary is exactly the smallest distance
    // to a face plane; outside, parry projects onto the hull.
    let mut best = f64::NEG_INFINITY;
    let mut normal = Vector3::z();
    for (n, offset) in mesh.planes() {
        let s = n.dot(&p.coords) - offset;
        if s > best {
            best = s;
            normal = *n;
        }
    }
    if best <= 0.0 {
        return (best, normal);
    }
    let projection = mesh
        .parry_polyhedron()
        .project_local_point(convert::point_to_parry(p), true);
    let closest = convert::point_from_parry(&projection.point);
    let (d, g) = unit_or_z(p - closest);
    if d > 0.0 { (d, g) } else { (best, normal) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_inside_and_outside() {
        let he = Vector3::new(1.0, 2.0, 3.0);
        let (d, g) = box_distance(&he, &Point3::new(0.5, 0.0, 0.0));
        assert_eq!((d, g), (-0.5, Vector3::x()));
        let (d, g) = box_distance(&he, &Point3::new(-4.0, 6.0, 0.0));
        assert!((d - 5.0).abs() < 1e-12);
        assert!((g - Vector3::new(-0.6, 0.8, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn cylinder_rim_and_axis() {
        let (d, _) = cylinder_distance(1.0, 1.0, &Point3::new(0.0, 0.0, 0.0));
        assert_eq!(d, -1.0);
        let (d, g) = cylinder_distance(1.0, 1.0, &Point3::new(4.0, 0.0, 5.0));
        assert!((d - 5.0).abs() < 1e-12);
        assert!((g - Vector3::new(0.6, 0.0, 0.8)).norm() < 1e-12);
    }
}
