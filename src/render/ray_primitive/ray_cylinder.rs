//! Ray versus a solid cylinder along the local `z` axis, centred at the origin.

use super::{RayInterval, Vec3f};

/// Interval in which `o + t d` is inside the cylinder `x² + y² ≤ r²`, `|z| ≤ half_height`:
/// the intersection of an infinite cylinder's interval with the cap slab's interval.
#[inline]
pub fn ray_cylinder(o: &Vec3f, d: &Vec3f, radius: f32, half_height: f32) -> RayInterval {
    let side = infinite_cylinder(o, d, radius);
    let inv = 1.0 / d.z;
    let t1 = (-half_height - o.z) * inv;
    let t2 = (half_height - o.z) * inv;
    side.intersect(RayInterval {
        enter: t1.min(t2),
        exit: t1.max(t2),
    })
}

/// Interval inside the infinite cylinder of `radius` around the `z` axis.
#[inline]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x >= 0)` also rejects NaN, on purpose
pub(crate) fn infinite_cylinder(o: &Vec3f, d: &Vec3f, radius: f32) -> RayInterval {
    let a = d.x * d.x + d.y * d.y;
    let b = o.x * d.x + o.y * d.y;
    // 2D cross-product form of the discriminant (see `ray_sphere`).
    let cross = o.x * d.y - o.y * d.x;
    let disc = a * radius * radius - cross * cross;
    if a <= 0.0 {
        // Parallel to the axis: inside for all t or never.
        return if o.x * o.x + o.y * o.y <= radius * radius {
            RayInterval {
                enter: f32::NEG_INFINITY,
                exit: f32::INFINITY,
            }
        } else {
            RayInterval::EMPTY
        };
    }
    if !(disc >= 0.0) {
        return RayInterval::EMPTY;
    }
    let s = disc.sqrt();
    RayInterval {
        enter: (-b - s) / a,
        exit: (-b + s) / a,
    }
}

/// Outward unit normal of the cylinder at surface point `p`: a cap normal when `p` is
/// relatively closer to a cap than to the side.
pub fn cylinder_normal(p: &Vec3f, radius: f32, half_height: f32) -> Vec3f {
    let radial = (p.x * p.x + p.y * p.y).sqrt();
    let side_gap = (radius - radial).abs();
    let cap_gap = (half_height - p.z.abs()).abs();
    if cap_gap < side_gap || radial <= f32::MIN_POSITIVE {
        Vec3f::new(0.0, 0.0, if p.z >= 0.0 { 1.0 } else { -1.0 })
    } else {
        Vec3f::new(p.x / radial, p.y / radial, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_hit_cap_hit_and_miss_past_cap() {
        let (r, h) = (0.5, 1.0);
        let side = ray_cylinder(&Vec3f::new(-3.0, 0.0, 0.3), &Vec3f::x(), r, h);
        assert!((side.enter - 2.5).abs() < 1e-6 && (side.exit - 3.5).abs() < 1e-6);
        let cap = ray_cylinder(&Vec3f::new(0.1, 0.1, 4.0), &-Vec3f::z(), r, h);
        assert!((cap.enter - 3.0).abs() < 1e-6 && (cap.exit - 5.0).abs() < 1e-6);
        assert!(ray_cylinder(&Vec3f::new(-3.0, 0.0, 1.2), &Vec3f::x(), r, h).is_empty());
        assert!(ray_cylinder(&Vec3f::new(0.6, 0.0, 4.0), &-Vec3f::z(), r, h).is_empty());
    }

    #[test]
    fn normals_distinguish_side_and_cap() {
        assert_eq!(
            cylinder_normal(&Vec3f::new(0.1, 0.0, 1.0), 0.5, 1.0),
            Vec3f::z()
        );
        let n = cylinder_normal(&Vec3f::new(0.0, -0.5, 0.2), 0.5, 1.0);
        assert!((n - -Vec3f::y()).norm() < 1e-6);
    }
}
