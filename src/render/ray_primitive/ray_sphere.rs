//! Ray versus sphere centred at the origin.

use super::{RayInterval, Vec3f};

/// Interval in which `o + t d` is inside the sphere of `radius` centred at the origin.
///
/// The discriminant is formed as `|d|² r² − |o × d|²` rather than `b² − a c`: both are equal,
/// but the cross-product form does not cancel catastrophically in `f32` when the camera is
/// far from a small sphere, which keeps silhouettes exact.
#[inline]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x >= 0)` also rejects NaN, on purpose
pub fn ray_sphere(o: &Vec3f, d: &Vec3f, radius: f32) -> RayInterval {
    let a = d.dot(d);
    let b = o.dot(d);
    let disc = a * radius * radius - o.cross(d).norm_squared();
    if !(disc >= 0.0) {
        return RayInterval::EMPTY;
    }
    let s = disc.sqrt();
    RayInterval {
        enter: (-b - s) / a,
        exit: (-b + s) / a,
    }
}

/// Outward unit normal of the sphere at surface point `p`.
pub fn sphere_normal(p: &Vec3f) -> Vec3f {
    p.try_normalize(f32::MIN_POSITIVE).unwrap_or_else(Vec3f::z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_hit_and_tangent_miss() {
        let i = ray_sphere(&Vec3f::new(0.0, 0.0, -3.0), &Vec3f::z(), 1.0);
        assert!((i.enter - 2.0).abs() < 1e-6 && (i.exit - 4.0).abs() < 1e-6);
        assert!(ray_sphere(&Vec3f::new(1.01, 0.0, -3.0), &Vec3f::z(), 1.0).is_empty());
    }

    #[test]
    fn unnormalised_direction_scales_parameter() {
        let i = ray_sphere(&Vec3f::new(0.0, 0.0, -3.0), &Vec3f::new(0.0, 0.0, 2.0), 1.0);
        assert!((i.enter - 1.0).abs() < 1e-6);
    }
}
