//! Ray versus axis-aligned box centred at the origin (slab method).

use super::{RayInterval, Vec3f};

/// Interval in which `o + t d` is inside the box `[-half, half]`.
///
/// A ray parallel to a slab gets infinite slab parameters, which the min/max chain handles;
/// a ray exactly on a slab face produces NaN, which `f32::min`/`max` drop, and is a miss.
#[inline]
pub fn ray_box(o: &Vec3f, d: &Vec3f, half: &Vec3f) -> RayInterval {
    let mut enter = f32::NEG_INFINITY;
    let mut exit = f32::INFINITY;
    for axis in 0..3 {
        let inv = 1.0 / d[axis];
        let t1 = (-half[axis] - o[axis]) * inv;
        let t2 = (half[axis] - o[axis]) * inv;
        enter = enter.max(t1.min(t2));
        exit = exit.min(t1.max(t2));
    }
    RayInterval { enter, exit }
}

/// Outward unit normal of the box face nearest to the surface point `p`.
pub fn box_normal(p: &Vec3f, half: &Vec3f) -> Vec3f {
    let mut best_axis = 0;
    let mut best = f32::NEG_INFINITY;
    for axis in 0..3 {
        // Compare how close each coordinate is to its face, scaled by the box size.
        let closeness = p[axis].abs() / half[axis].max(f32::MIN_POSITIVE);
        if closeness > best {
            best = closeness;
            best_axis = axis;
        }
    }
    let mut n = Vec3f::zeros();
    n[best_axis] = if p[best_axis] >= 0.0 { 1.0 } else { -1.0 };
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_front_and_back_faces() {
        let i = ray_box(
            &Vec3f::new(-5.0, 0.2, 0.1),
            &Vec3f::new(2.0, 0.0, 0.0),
            &Vec3f::new(1.0, 0.5, 0.5),
        );
        assert_eq!(i.enter, 2.0);
        assert_eq!(i.exit, 3.0);
    }

    #[test]
    fn misses_beside_and_inside_gives_exit() {
        let half = Vec3f::new(1.0, 1.0, 1.0);
        assert!(ray_box(&Vec3f::new(-5.0, 1.5, 0.0), &Vec3f::x(), &half).is_empty());
        let inside = ray_box(&Vec3f::zeros(), &Vec3f::new(0.0, 0.0, -1.0), &half);
        assert_eq!(inside.first_hit(0.0), 1.0);
    }

    #[test]
    fn normal_picks_hit_face() {
        let half = Vec3f::new(2.0, 0.1, 1.0);
        assert_eq!(box_normal(&Vec3f::new(1.0, -0.1, 0.2), &half), -Vec3f::y());
        assert_eq!(box_normal(&Vec3f::new(2.0, 0.05, 0.2), &half), Vec3f::x());
    }
}
