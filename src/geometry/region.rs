//! Placement regions: named rectangles on a support surface with a height range.

use nalgebra::{Point3, Translation3, UnitQuaternion};
use rand::Rng;

use super::pose::Pose;

/// Where objects may be placed: an oriented rectangle on a surface plus the height band
/// above it that a placed object may occupy.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacementRegion {
    /// Unique region name (what `Place(o, r)` refers to).
    pub name: String,
    /// The support surface it lies on, e.g. `shelf.tier0`.
    pub surface: String,
    /// Centre of the rectangle at the surface height; local z is the surface normal.
    pub pose: Pose,
    /// Half sizes of the rectangle along its local x and y.
    pub half_extents: [f64; 2],
    /// Allowed heights above the surface, `[min, max]`.
    pub height_range: [f64; 2],
}

impl PlacementRegion {
    /// Whether `point` lies above the rectangle within the height range.
    pub fn contains(&self, point: &Point3<f64>) -> bool {
        let local = self.pose.inverse_transform_point(point);
        local.x.abs() <= self.half_extents[0]
            && local.y.abs() <= self.half_extents[1]
            && local.z >= self.height_range[0]
            && local.z <= self.height_range[1]
    }

    /// Whether `point` projects into the rectangle (ignoring height).
    pub fn contains_footprint(&self, point: &Point3<f64>) -> bool {
        let local = self.pose.inverse_transform_point(point);
        local.x.abs() <= self.half_extents[0] && local.y.abs() <= self.half_extents[1]
    }

    /// World height of the surface under the region's centre.
    pub fn surface_height(&self) -> f64 {
        self.pose.translation.vector.z
    }

    /// Area of the rectangle in m².
    pub fn area(&self) -> f64 {
        4.0 * self.half_extents[0] * self.half_extents[1]
    }

    /// A uniformly random point on the rectangle (at the surface), keeping `margin` from its
    /// edges (clamped to the centre line when the margin exceeds the rectangle).
    pub fn sample_point(&self, rng: &mut impl Rng, margin: f64) -> Point3<f64> {
        let hx = (self.half_extents[0] - margin).max(0.0);
        let hy = (self.half_extents[1] - margin).max(0.0);
        let x = if hx > 0.0 {
            rng.random_range(-hx..=hx)
        } else {
            0.0
        };
        let y = if hy > 0.0 {
            rng.random_range(-hy..=hy)
        } else {
            0.0
        };
        self.pose * Point3::new(x, y, 0.0)
    }

    /// Pose on the region at local `(x, y)` turned by `yaw` about the surface normal, with the
    /// object's origin `lift` above the surface.
    pub fn placement_pose(&self, x: f64, y: f64, yaw: f64, lift: f64) -> Pose {
        self.pose
            * Pose::from_parts(
                Translation3::new(x, y, lift),
                UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_yaw;
    use rand::SeedableRng;

    #[test]
    fn samples_lie_in_the_region_and_repeat_with_the_seed() {
        let region = PlacementRegion {
            name: "r".into(),
            surface: "table.top".into(),
            pose: pose_from_position_yaw([1.0, 0.5, 0.7], 0.3),
            half_extents: [0.2, 0.1],
            height_range: [0.0, 0.3],
        };
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..100 {
            let p = region.sample_point(&mut a, 0.02);
            assert!(region.contains(&p));
            assert_eq!(p, region.sample_point(&mut b, 0.02));
        }
        assert!(!region.contains(&Point3::new(1.0, 0.5, 1.2)));
    }
}
