//! Occlusion cones (Sec. IV-B): the approximate region an occluder hides from the camera.
//!
//! From camera position `c`, occluder `o_j` with centre `o_j` and bounding radius `r_j`
//! hides the cone of half-angle `α_j = asin(r_j / ‖o_j − c‖)` around the ray from `c`
//! through `o_j`, behind the occluder's front surface. The front surface is taken exactly:
//! the depth along the cone's axis of the occluder's point nearest to the camera (the
//! shape's support distance towards `c`).

use nalgebra::{Point3, Unit, Vector3};

use crate::geometry::{ObjectId, Pose, SceneObject, Shape};

/// The occlusion region of one occluder seen from one camera position.
#[derive(Clone, Debug, PartialEq)]
pub struct OcclusionCone {
    /// The occluder.
    pub occluder: ObjectId,
    /// Its name (what semantic scorers answer with).
    pub name: String,
    /// The camera position `c` (apex).
    pub apex: Point3<f64>,
    /// Unit direction from `c` towards `o_j`.
    pub axis: Unit<Vector3<f64>>,
    /// `‖o_j − c‖`.
    pub center_distance: f64,
    /// `r_j`.
    pub bounding_radius: f64,
    /// `α_j = asin(r_j / ‖o_j − c‖)`, radians; `π/2` when the camera is inside the bounding
    /// ball (the occluder then hides the whole half-space in front of the camera).
    pub half_angle: f64,
    /// Depth along the axis of the occluder's front surface: points at smaller depth are in
    /// front of it and not hidden by it.
    pub front_depth: f64,
}

impl OcclusionCone {
    /// The cone of an occluder with centre `center`, bounding radius `bounding_radius` and
    /// front surface at `front_depth` along the axis from `apex`. `None` when the centre
    /// coincides with the camera or a value is not finite.
    pub fn new(
        occluder: ObjectId,
        name: impl Into<String>,
        apex: Point3<f64>,
        center: Point3<f64>,
        bounding_radius: f64,
        front_depth: f64,
    ) -> Option<Self> {
        let offset = center - apex;
        let center_distance = offset.norm();
        if !(center_distance.is_finite()
            && center_distance > 0.0
            && bounding_radius.is_finite()
            && bounding_radius >= 0.0
            && front_depth.is_finite())
        {
            return None;
        }
        let axis = Unit::try_new(offset, 1e-12)?;
        Some(Self {
            occluder,
            name: name.into(),
            apex,
            axis,
            center_distance,
            bounding_radius,
            half_angle: half_angle(bounding_radius, center_distance),
            front_depth,
        })
    }

    /// The cone of a scene object seen from `camera`: centre at its pose's origin (shapes are
    /// centred on their local origin), `r_j` its bounding radius, front surface from its
    /// shape.
    pub fn of_object(camera: &Point3<f64>, object: &SceneObject) -> Option<Self> {
        let center = Point3::from(object.pose().translation.vector);
        let axis = Unit::try_new(center - camera, 1e-12)?;
        let towards_camera = -axis.into_inner();
        let front = (center - camera).dot(&axis)
            - support_distance(object.shape(), object.pose(), &towards_camera);
        Self::new(
            object.id(),
            object.name(),
            *camera,
            center,
            object.shape().bounding_radius(),
            front,
        )
    }

    /// Whether `x` lies in the occlusion region: within the cone and behind the front surface.
    pub fn contains(&self, x: &Point3<f64>) -> bool {
        let offset = x - self.apex;
        let depth = offset.dot(&self.axis);
        if depth < self.front_depth {
            return false;
        }
        let distance = offset.norm();
        if distance == 0.0 {
            return false;
        }
        // angle(x − c, axis) ≤ α_j ⇔ cos(angle) ≥ cos(α_j); the depth test above already
        // rejected points beside or behind the camera when the front lies ahead.
        depth / distance >= self.half_angle.cos()
    }
}

/// `α = asin(r / d)`, saturating at `π/2` when `r ≥ d`.
pub fn half_angle(bounding_radius: f64, center_distance: f64) -> f64 {
    (bounding_radius / center_distance).clamp(0.0, 1.0).asin()
}

/// Largest extent of `shape` placed at `pose` from its origin along the unit `direction`:
/// `max_{p ∈ shape} (p − origin) · direction`.
pub fn support_distance(shape: &Shape, pose: &Pose, direction: &Vector3<f64>) -> f64 {
    let local = pose.rotation.inverse() * direction;
    match shape {
        Shape::Box { half_extents } => {
            half_extents.x * local.x.abs()
                + half_extents.y * local.y.abs()
                + half_extents.z * local.z.abs()
        }
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            let along = local.z.abs();
            radius * (1.0 - along * along).max(0.0).sqrt() + half_height * along
        }
        Shape::Sphere { radius } => *radius,
        Shape::Capsule {
            radius,
            half_height,
        } => radius + half_height * local.z.abs(),
        Shape::ConvexMesh(mesh) => mesh
            .vertices()
            .iter()
            .map(|v| v.coords.dot(&local))
            .fold(f64::NEG_INFINITY, f64::max)
            .max(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::{pose_from_position_yaw, pose_from_translation};

    #[test]
    fn half_angle_matches_hand_values() {
        // r = 0.05, d = 0.5: asin(0.1) = 0.100167421 rad.
        assert!((half_angle(0.05, 0.5) - 0.100_167_421_161_559_8).abs() < 1e-15);
        assert_eq!(half_angle(1.0, 0.5), std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn support_distance_of_primitives() {
        let x = Vector3::x();
        let cube = Shape::cuboid(0.1, 0.2, 0.3);
        assert!((support_distance(&cube, &Pose::identity(), &x) - 0.05).abs() < 1e-15);
        // Turned by 90° about z the box shows its 0.2 m side along x.
        let turned = pose_from_position_yaw([0.0; 3], std::f64::consts::FRAC_PI_2);
        assert!((support_distance(&cube, &turned, &x) - 0.1).abs() < 1e-12);
        let can = Shape::cylinder(0.06, 0.1);
        assert!((support_distance(&can, &Pose::identity(), &x) - 0.03).abs() < 1e-15);
        let d = Vector3::new(1.0, 0.0, 1.0).normalize();
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (support_distance(&can, &Pose::identity(), &d) - (0.03 * s + 0.05 * s)).abs() < 1e-15
        );
    }

    #[test]
    fn cone_membership_by_hand() {
        // Camera at the origin, box 0.1 × 0.1 × 0.1 centred 0.5 m ahead on +x:
        // r = sqrt(3)·0.05 = 0.0866, α = asin(0.1732) = 0.1741 rad, front at x = 0.45.
        let object = SceneObject::new(
            "box",
            Shape::cuboid(0.1, 0.1, 0.1),
            pose_from_translation(0.5, 0.0, 0.0),
        );
        let cone = OcclusionCone::of_object(&Point3::origin(), &object).unwrap();
        assert!((cone.half_angle - (0.05 * 3f64.sqrt() / 0.5).asin()).abs() < 1e-15);
        assert!((cone.front_depth - 0.45).abs() < 1e-15);
        assert!(
            cone.contains(&Point3::new(0.7, 0.0, 0.0)),
            "straight behind"
        );
        assert!(
            !cone.contains(&Point3::new(0.4, 0.0, 0.0)),
            "in front of the box"
        );
        // At 0.7 m the cone's radius is 0.7·tan(0.1741) = 0.1231 m.
        assert!(cone.contains(&Point3::new(0.7, 0.12, 0.0)));
        assert!(!cone.contains(&Point3::new(0.7, 0.125, 0.0)));
        assert!(
            !cone.contains(&Point3::new(-0.7, 0.0, 0.0)),
            "behind the camera"
        );
    }
}
