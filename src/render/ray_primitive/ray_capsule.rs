//! Ray versus a capsule along the local `z` axis, centred at the origin.

use super::ray_cylinder::infinite_cylinder;
use super::{RayInterval, Vec3f, ray_sphere};

/// Interval in which `o + t d` is inside the capsule whose core segment runs from
/// `(0, 0, -half_height)` to `(0, 0, half_height)`.
///
/// The capsule is the union of its cylindrical middle and two end spheres; since that union is
/// convex, the ray's interval is the hull of the three pieces' intervals.
#[inline]
pub fn ray_capsule(o: &Vec3f, d: &Vec3f, radius: f32, half_height: f32) -> RayInterval {
    let inv = 1.0 / d.z;
    let t1 = (-half_height - o.z) * inv;
    let t2 = (half_height - o.z) * inv;
    let middle = infinite_cylinder(o, d, radius).intersect(RayInterval {
        enter: t1.min(t2),
        exit: t1.max(t2),
    });
    let top = ray_sphere(&Vec3f::new(o.x, o.y, o.z - half_height), d, radius);
    let bottom = ray_sphere(&Vec3f::new(o.x, o.y, o.z + half_height), d, radius);
    middle.hull(top).hull(bottom)
}

/// Outward unit normal of the capsule at surface point `p`.
pub fn capsule_normal(p: &Vec3f, half_height: f32) -> Vec3f {
    let core = Vec3f::new(0.0, 0.0, p.z.clamp(-half_height, half_height));
    (p - core)
        .try_normalize(f32::MIN_POSITIVE)
        .unwrap_or_else(Vec3f::z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn end_cap_is_round() {
        let (r, h) = (0.5, 1.0);
        let axial = ray_capsule(&Vec3f::new(0.0, 0.0, 5.0), &-Vec3f::z(), r, h);
        assert!((axial.enter - 3.5).abs() < 1e-6 && (axial.exit - 6.5).abs() < 1e-6);
        // At x = 0.4 the hemisphere surface is lower than the flat cap of a cylinder would be.
        let off = ray_capsule(&Vec3f::new(0.4, 0.0, 5.0), &-Vec3f::z(), r, h);
        let expected = 5.0 - (1.0 + (0.25f32 - 0.16).sqrt());
        assert!(
            (off.enter - expected).abs() < 1e-5,
            "{} vs {expected}",
            off.enter
        );
        assert!(ray_capsule(&Vec3f::new(0.51, 0.0, 5.0), &-Vec3f::z(), r, h).is_empty());
    }

    #[test]
    fn side_hit_matches_cylinder_radius() {
        let i = ray_capsule(&Vec3f::new(-2.0, 0.0, 0.9), &Vec3f::x(), 0.5, 1.0);
        assert!((i.enter - 1.5).abs() < 1e-6);
        let n = capsule_normal(&Vec3f::new(0.0, 0.0, 1.5), 1.0);
        assert!((n - Vec3f::z()).norm() < 1e-6);
    }
}
