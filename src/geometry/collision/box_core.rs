//! Quick verdicts for a box tested against a body, before the general shape-vs-shape test.
//!
//! A box with smallest half extent ρ contains the ball of radius ρ around every point of its
//! *core*, the inner box whose half extents are the box's less ρ. So when a body's exact
//! signed distance at a core point is below ρ (plus the world's margin), the box certainly
//! comes within the margin of the body. And the whole box lies within its circumradius R of
//! its centre, so when the body's distance at the centre exceeds R (plus the margin), it
//! certainly does not. Either verdict holds with [`TOLERANCE`] to spare; in between, the
//! caller asks parry.
//!
//! Gripper palms are the boxes this is for: in the first `mc` decision on the generated
//! 15-occluder shelf, 83 % of the palm tests that reached parry found a collision, most of
//! them deep in the clutter, and a few signed distances settle them for a fraction of
//! parry's cost.

use nalgebra::{Matrix3, Point3, Vector3};

use crate::geometry::pose::Pose;
use crate::geometry::shape::Shape;

/// Metres a quick verdict must clear the decision boundary by: far above the rounding of
/// the `f32` test it stands in for, far below any clearance that matters.
pub const TOLERANCE: f64 = 1e-6;

/// The core of one placed box: its sample points are the centre, then the corners and edge
/// midpoints of the core (a 3 × 3 × 3 grid, repeats dropped where the core is flat), placed
/// one by one as a verdict needs them.
#[derive(Debug, Clone)]
pub struct BoxCore {
    rotation: Matrix3<f64>,
    centre: Vector3<f64>,
    core: Vector3<f64>,
    inner_radius: f64,
    outer_radius: f64,
}

/// The grid's offsets along one axis: the centre alone where the core is flat there.
fn steps(half: f64) -> &'static [f64] {
    if half > 0.0 {
        &[0.0, -1.0, 1.0]
    } else {
        &[0.0]
    }
}

impl BoxCore {
    /// The core of `shape` at `pose`, or `None` when `shape` is not a box.
    pub fn of(shape: &Shape, pose: &Pose) -> Option<BoxCore> {
        let Shape::Box { half_extents } = shape else {
            return None;
        };
        let inner_radius = half_extents.min();
        if !(inner_radius.is_finite() && inner_radius > 0.0) {
            return None;
        }
        Some(BoxCore {
            rotation: pose.rotation.to_rotation_matrix().into_inner(),
            centre: pose.translation.vector,
            core: half_extents.add_scalar(-inner_radius),
            inner_radius,
            outer_radius: half_extents.norm(),
        })
    }

    /// The sample points, centre first.
    fn points(&self) -> impl Iterator<Item = Point3<f64>> + '_ {
        let c = self.core;
        steps(c.x).iter().flat_map(move |&sx| {
            steps(c.y).iter().flat_map(move |&sy| {
                steps(c.z).iter().map(move |&sz| {
                    let local = Vector3::new(sx * c.x, sy * c.y, sz * c.z);
                    Point3::from(self.rotation * local + self.centre)
                })
            })
        })
    }

    /// `Some(true)` when the box certainly comes within `margin` of the body whose signed
    /// distance is `distance`, `Some(false)` when it certainly does not, `None` when only
    /// the exact test can tell.
    pub fn verdict(&self, margin: f64, distance: impl Fn(&Point3<f64>) -> f64) -> Option<bool> {
        let margin = margin.max(0.0);
        let at_centre = distance(&Point3::from(self.centre));
        if at_centre > self.outer_radius + margin + TOLERANCE {
            return Some(false);
        }
        let touching = |d: f64| d < self.inner_radius + margin - TOLERANCE;
        if touching(at_centre) || self.points().skip(1).any(|p| touching(distance(&p))) {
            return Some(true);
        }
        None
    }
}

/// Whether `shape` has exact signed distances (the shapes [`BoxCore::verdict`] may judge).
pub fn has_exact_distance(shape: &Shape) -> bool {
    !matches!(shape, Shape::ConvexMesh(_))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::collision::signed_distance_local;
    use nalgebra::{Translation3, UnitQuaternion};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn distance_to<'a>(shape: &'a Shape, pose: &Pose) -> impl Fn(&Point3<f64>) -> f64 + 'a {
        let pose = *pose;
        move |p| signed_distance_local(shape, &pose.inverse_transform_point(p)).0
    }

    #[test]
    fn a_flat_box_has_a_flat_core_and_a_cube_a_single_point() {
        let flat = Shape::Box {
            half_extents: Vector3::new(0.1, 0.03, 0.02),
        };
        let pose = Pose::from_parts(
            Translation3::new(0.3, -0.1, 0.5),
            UnitQuaternion::from_euler_angles(0.3, -1.2, 2.0),
        );
        let core = BoxCore::of(&flat, &pose).unwrap();
        let points: Vec<Point3<f64>> = core.points().collect();
        assert_eq!(points.len(), 9);
        assert_eq!(core.inner_radius, 0.02);
        assert!((points[0].coords - pose.translation.vector).norm() < 1e-12);
        // Every sample's ball of the inner radius lies in the box.
        for p in &points {
            let local = pose.inverse_transform_point(p);
            assert!(local.x.abs() <= 0.08 + 1e-12 && local.y.abs() <= 0.01 + 1e-12);
            assert!(local.z.abs() <= 1e-12);
        }
        let corners = points
            .iter()
            .filter(|p| {
                let l = pose.inverse_transform_point(p);
                (l.x.abs() - 0.08).abs() < 1e-9 && (l.y.abs() - 0.01).abs() < 1e-9
            })
            .count();
        assert_eq!(corners, 4);
        let cube = Shape::cuboid(0.2, 0.2, 0.2);
        assert_eq!(BoxCore::of(&cube, &pose).unwrap().points().count(), 1);
        let ball = Shape::Sphere { radius: 0.1 };
        assert!(BoxCore::of(&ball, &Pose::identity()).is_none());
    }

    #[test]
    fn every_quick_verdict_agrees_with_parry_on_random_placements() {
        let palm = Shape::Box {
            half_extents: Vector3::new(0.1, 0.025, 0.03),
        };
        let bodies = [
            Shape::Cylinder {
                radius: 0.033,
                half_height: 0.05,
            },
            Shape::cuboid(0.06, 0.05, 0.12),
            Shape::cuboid(0.8, 0.35, 0.02),
            Shape::Sphere { radius: 0.04 },
            Shape::Capsule {
                radius: 0.03,
                half_height: 0.06,
            },
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut decided = [0usize; 2];
        let mut undecided = 0;
        for _ in 0..4000 {
            let random_pose = |rng: &mut ChaCha8Rng, spread: f64| {
                Pose::from_parts(
                    Translation3::new(
                        rng.random_range(-spread..spread),
                        rng.random_range(-spread..spread),
                        rng.random_range(-spread..spread),
                    ),
                    UnitQuaternion::from_euler_angles(
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                    ),
                )
            };
            let palm_pose = random_pose(&mut rng, 0.2);
            let body_pose = random_pose(&mut rng, 0.05);
            let body = &bodies[rng.random_range(0..bodies.len())];
            let margin = if rng.random_bool(0.5) { 0.0 } else { 0.01 };
            let core = BoxCore::of(&palm, &palm_pose).unwrap();
            let Some(quick) = core.verdict(margin, distance_to(body, &body_pose)) else {
                undecided += 1;
                continue;
            };
            let a = crate::geometry::convert::shape_to_parry(&palm);
            let b = crate::geometry::convert::shape_to_parry(body);
            let exact = parry3d::query::distance(
                &a.world_pose(&palm_pose),
                &*a.shape,
                &b.world_pose(&body_pose),
                &*b.shape,
            )
            .unwrap()
            .distance;
            let within = if margin > 0.0 {
                f64::from(exact) < margin
            } else {
                exact <= 0.0
            };
            assert_eq!(
                quick, within,
                "palm at {palm_pose:?}, {body:?} at {body_pose:?}, margin {margin}: parry says {exact}"
            );
            decided[usize::from(quick)] += 1;
        }
        // Both verdicts were exercised, and most placements were decided.
        assert!(decided[0] > 200 && decided[1] > 200, "{decided:?}");
        assert!(undecided < 4000 / 2, "{undecided} undecided");
    }
}
