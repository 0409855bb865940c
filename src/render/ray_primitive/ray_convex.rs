//! Ray versus a convex polytope given as an intersection of half-spaces.

use super::{RayInterval, Vec3f};

/// Half-space `normal · x ≤ offset` (outward unit `normal`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Outward unit normal.
    pub normal: Vec3f,
    /// Signed distance of the plane from the origin along `normal`.
    pub offset: f32,
}

/// The bounding planes of a convex polytope, in its local frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConvexPlanes {
    planes: Vec<Plane>,
}

impl ConvexPlanes {
    /// A polytope from its half-spaces; (nearly) coincident planes are merged, since convex
    /// hulls often describe one face by several triangles.
    pub fn new(planes: impl IntoIterator<Item = Plane>) -> Self {
        let mut merged: Vec<Plane> = Vec::new();
        for plane in planes {
            let duplicate = merged.iter().any(|p| {
                p.normal.dot(&plane.normal) > 1.0 - 1e-6 && (p.offset - plane.offset).abs() < 1e-6
            });
            if !duplicate {
                merged.push(plane);
            }
        }
        Self { planes: merged }
    }

    /// The half-spaces.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }
}

/// Interval in which `o + t d` satisfies every half-space of `planes`.
#[inline]
pub fn ray_convex(o: &Vec3f, d: &Vec3f, planes: &[Plane]) -> RayInterval {
    if planes.is_empty() {
        return RayInterval::EMPTY;
    }
    let mut enter = f32::NEG_INFINITY;
    let mut exit = f32::INFINITY;
    for plane in planes {
        let denom = plane.normal.dot(d);
        let gap = plane.offset - plane.normal.dot(o);
        if denom == 0.0 {
            if gap < 0.0 {
                return RayInterval::EMPTY;
            }
            continue;
        }
        let t = gap / denom;
        if denom < 0.0 {
            enter = enter.max(t);
        } else {
            exit = exit.min(t);
        }
    }
    RayInterval { enter, exit }
}

/// Outward normal of the face of `planes` nearest to surface point `p`.
pub fn convex_normal(p: &Vec3f, planes: &[Plane]) -> Vec3f {
    planes
        .iter()
        .max_by(|a, b| {
            let da = a.normal.dot(p) - a.offset;
            let db = b.normal.dot(p) - b.offset;
            da.total_cmp(&db)
        })
        .map_or_else(Vec3f::z, |p| p.normal)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(n: [f32; 3], offset: f32) -> Plane {
        Plane {
            normal: Vec3f::from(n).normalize(),
            offset,
        }
    }

    /// The tetrahedron with corners at the origin and the three unit points.
    fn tetrahedron() -> ConvexPlanes {
        ConvexPlanes::new([
            plane([-1.0, 0.0, 0.0], 0.0),
            plane([0.0, -1.0, 0.0], 0.0),
            plane([0.0, 0.0, -1.0], 0.0),
            plane([1.0, 1.0, 1.0], 1.0 / 3f32.sqrt()),
        ])
    }

    #[test]
    fn tetrahedron_hit_and_miss() {
        let t = tetrahedron();
        let i = ray_convex(&Vec3f::new(0.2, 0.2, 5.0), &-Vec3f::z(), t.planes());
        assert!((i.enter - 4.4).abs() < 1e-5 && (i.exit - 5.0).abs() < 1e-5);
        assert!(ray_convex(&Vec3f::new(0.6, 0.6, 5.0), &-Vec3f::z(), t.planes()).is_empty());
        let n = convex_normal(&Vec3f::new(0.2, 0.2, 0.6), t.planes());
        assert!((n - Vec3f::repeat(1.0).normalize()).norm() < 1e-6);
    }

    #[test]
    fn coincident_planes_merge_and_parallel_rays_outside_miss() {
        let p = ConvexPlanes::new([plane([0.0, 0.0, 1.0], 1.0), plane([0.0, 0.0, 1.0], 1.0)]);
        assert_eq!(p.planes().len(), 1);
        let t = tetrahedron();
        assert!(ray_convex(&Vec3f::new(0.2, -0.1, 5.0), &-Vec3f::z(), t.planes()).is_empty());
        assert!(ray_convex(&Vec3f::new(-1.0, 0.2, 0.2), &Vec3f::zeros(), t.planes()).is_empty());
    }
}
