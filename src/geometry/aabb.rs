//! Axis-aligned bounding boxes in `f64`.

use nalgebra::{Point3, Vector3};

use super::pose::Pose;

/// An axis-aligned box `mins..=maxs` in some frame (world unless stated otherwise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub mins: Point3<f64>,
    /// Largest corner.
    pub maxs: Point3<f64>,
}

impl Aabb {
    /// A box from its two corners (the caller keeps `mins ≤ maxs`).
    pub fn new(mins: Point3<f64>, maxs: Point3<f64>) -> Self {
        Self { mins, maxs }
    }

    /// A box from its centre and (non-negative) half extents.
    pub fn from_center_half_extents(center: Point3<f64>, half_extents: Vector3<f64>) -> Self {
        Self::new(center - half_extents, center + half_extents)
    }

    /// The smallest box holding every point; `None` for an empty iterator.
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a Point3<f64>>) -> Option<Self> {
        let mut points = points.into_iter();
        let first = *points.next()?;
        Some(points.fold(Self::new(first, first), |acc, p| acc.including(p)))
    }

    /// This box grown to include `p`.
    pub fn including(&self, p: &Point3<f64>) -> Self {
        Self::new(self.mins.inf(p), self.maxs.sup(p))
    }

    /// The smallest box holding both.
    pub fn merged(&self, other: &Aabb) -> Self {
        Self::new(self.mins.inf(&other.mins), self.maxs.sup(&other.maxs))
    }

    /// This box grown by `margin` on every side.
    pub fn loosened(&self, margin: f64) -> Self {
        let m = Vector3::repeat(margin);
        Self::new(self.mins - m, self.maxs + m)
    }

    /// Centre point.
    pub fn center(&self) -> Point3<f64> {
        nalgebra::center(&self.mins, &self.maxs)
    }

    /// Half of the side lengths.
    pub fn half_extents(&self) -> Vector3<f64> {
        (self.maxs - self.mins) * 0.5
    }

    /// Whether the boxes overlap (touching counts).
    pub fn intersects(&self, other: &Aabb) -> bool {
        self.mins.x <= other.maxs.x
            && other.mins.x <= self.maxs.x
            && self.mins.y <= other.maxs.y
            && other.mins.y <= self.maxs.y
            && self.mins.z <= other.maxs.z
            && other.mins.z <= self.maxs.z
    }

    /// Whether `p` lies inside or on the box.
    pub fn contains_point(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|i| self.mins[i] <= p[i] && p[i] <= self.maxs[i])
    }

    /// Squared distance from `p` to the box (0 inside).
    pub fn distance_squared_to_point(&self, p: &Point3<f64>) -> f64 {
        let mut d2 = 0.0;
        for i in 0..3 {
            let excess = (self.mins[i] - p[i]).max(p[i] - self.maxs[i]).max(0.0);
            d2 += excess * excess;
        }
        d2
    }

    /// The axis-aligned box around this box after moving it by `pose`.
    pub fn transformed(&self, pose: &Pose) -> Self {
        let center = pose * self.center();
        let rotation = pose.rotation.to_rotation_matrix();
        let half = rotation.matrix().abs() * self.half_extents();
        Self::from_center_half_extents(center, half)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_yaw;

    #[test]
    fn rotated_box_grows() {
        let b = Aabb::from_center_half_extents(Point3::origin(), Vector3::new(1.0, 0.5, 0.25));
        let t = b.transformed(&pose_from_position_yaw(
            [1.0, 0.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        ));
        assert!((t.mins - Point3::new(0.5, -1.0, -0.25)).norm() < 1e-12);
        assert!((t.maxs - Point3::new(1.5, 1.0, 0.25)).norm() < 1e-12);
        assert_eq!(
            b.distance_squared_to_point(&Point3::new(2.0, 0.0, 0.0)),
            1.0
        );
        assert!(b.intersects(&t));
    }
}
