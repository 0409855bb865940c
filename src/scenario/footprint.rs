//! Footprints of upright objects on a horizontal surface, with exact overlap tests.
//!
//! Every generated object stands upright on a support, so two objects interpenetrate only if
//! their footprints (the projections onto the support plane) overlap, and an object stays on
//! its support if its footprint lies inside the support's rectangle. Circles (cylinders,
//! spheres, capsules) and oriented rectangles (boxes; a mesh's local box, e.g. a pyramid's
//! base) cover every shape; the rectangle of a mesh encloses its hull, so the tests stay
//! conservative.

use nalgebra::{Rotation2, Vector2};

use crate::geometry::{Pose, Shape};

/// An object's projection onto a horizontal plane (world x, y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Footprint {
    /// A disc.
    Circle {
        /// Centre.
        center: Vector2<f64>,
        /// Radius.
        radius: f64,
    },
    /// An oriented rectangle.
    Rect {
        /// Centre.
        center: Vector2<f64>,
        /// Half side lengths along its own axes.
        half: Vector2<f64>,
        /// Angle of its first axis from world x.
        yaw: f64,
    },
}

impl Footprint {
    /// The footprint of `shape` standing upright at `pose` (its local z along world z; any
    /// tilt is ignored, so use it for upright objects only).
    pub fn of(shape: &Shape, pose: &Pose) -> Footprint {
        let center = pose.translation.vector.xy();
        let (_, _, yaw) = pose.rotation.euler_angles();
        match shape {
            Shape::Cylinder { radius, .. }
            | Shape::Sphere { radius }
            | Shape::Capsule { radius, .. } => Footprint::Circle {
                center,
                radius: *radius,
            },
            Shape::Box { half_extents } => Footprint::Rect {
                center,
                half: half_extents.xy(),
                yaw,
            },
            Shape::ConvexMesh(mesh) => {
                let aabb = mesh.local_aabb();
                // The local box is centred on the mesh origin only for centred meshes: shift.
                let offset = Rotation2::new(yaw) * aabb.center().coords.xy();
                Footprint::Rect {
                    center: center + offset,
                    half: aabb.half_extents().xy(),
                    yaw,
                }
            }
        }
    }

    /// Centre of the footprint.
    pub fn center(&self) -> Vector2<f64> {
        match self {
            Footprint::Circle { center, .. } | Footprint::Rect { center, .. } => *center,
        }
    }

    /// Radius of the smallest disc about the centre holding the footprint.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Footprint::Circle { radius, .. } => *radius,
            Footprint::Rect { half, .. } => half.norm(),
        }
    }

    /// Radius of the largest disc about the centre inside the footprint.
    pub fn inner_radius(&self) -> f64 {
        match self {
            Footprint::Circle { radius, .. } => *radius,
            Footprint::Rect { half, .. } => half.x.min(half.y),
        }
    }

    /// A lower bound on the distance between the two footprints, exact for two circles and
    /// for a circle and a rectangle; zero or negative when they overlap. Two rectangles use
    /// the separating-axis gap, which never exceeds their true distance.
    pub fn clearance(&self, other: &Footprint) -> f64 {
        match (self, other) {
            (
                Footprint::Circle {
                    center: a,
                    radius: ra,
                },
                Footprint::Circle {
                    center: b,
                    radius: rb,
                },
            ) => (a - b).norm() - ra - rb,
            (
                Footprint::Circle { center, radius },
                Footprint::Rect {
                    center: rc,
                    half,
                    yaw,
                },
            )
            | (
                Footprint::Rect {
                    center: rc,
                    half,
                    yaw,
                },
                Footprint::Circle { center, radius },
            ) => {
                let local = Rotation2::new(-yaw) * (center - rc);
                let outside = Vector2::new(
                    (local.x.abs() - half.x).max(0.0),
                    (local.y.abs() - half.y).max(0.0),
                );
                if outside == Vector2::zeros() {
                    // The centre is inside the rectangle: overlapping by at least the radius.
                    let depth = (half.x - local.x.abs()).min(half.y - local.y.abs());
                    -depth - radius
                } else {
                    outside.norm() - radius
                }
            }
            (
                Footprint::Rect {
                    center: ca,
                    half: ha,
                    yaw: ya,
                },
                Footprint::Rect {
                    center: cb,
                    half: hb,
                    yaw: yb,
                },
            ) => {
                let axes_a = axes(*ya);
                let axes_b = axes(*yb);
                let d = cb - ca;
                axes_a
                    .iter()
                    .chain(axes_b.iter())
                    .map(|n| {
                        let ra = ha.x * axes_a[0].dot(n).abs() + ha.y * axes_a[1].dot(n).abs();
                        let rb = hb.x * axes_b[0].dot(n).abs() + hb.y * axes_b[1].dot(n).abs();
                        d.dot(n).abs() - ra - rb
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            }
        }
    }

    /// Whether the footprint lies inside the rectangle centred at `center` with half sizes
    /// `half` turned by `yaw`, keeping `margin` from its edges.
    pub fn inside_rect(
        &self,
        center: &Vector2<f64>,
        half: &Vector2<f64>,
        yaw: f64,
        margin: f64,
    ) -> bool {
        let to_local = Rotation2::new(-yaw);
        let limit = half - Vector2::repeat(margin);
        if limit.x < 0.0 || limit.y < 0.0 {
            return false;
        }
        let within = |p: Vector2<f64>, pad: f64| {
            let q = to_local * (p - center);
            q.x.abs() + pad <= limit.x && q.y.abs() + pad <= limit.y
        };
        match self {
            Footprint::Circle { center: c, radius } => within(*c, *radius),
            Footprint::Rect {
                center: c,
                half: h,
                yaw: y,
            } => {
                let [ax, ay] = axes(*y);
                [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
                    .into_iter()
                    .all(|(sx, sy)| within(c + ax * (sx * h.x) + ay * (sy * h.y), 0.0))
            }
        }
    }
}

fn axes(yaw: f64) -> [Vector2<f64>; 2] {
    let (s, c) = yaw.sin_cos();
    [Vector2::new(c, s), Vector2::new(-s, c)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_yaw;

    fn rect(x: f64, y: f64, hx: f64, hy: f64, yaw: f64) -> Footprint {
        Footprint::of(
            &Shape::cuboid(2.0 * hx, 2.0 * hy, 0.1),
            &pose_from_position_yaw([x, y, 0.5], yaw),
        )
    }

    fn circle(x: f64, y: f64, r: f64) -> Footprint {
        Footprint::of(
            &Shape::cylinder(2.0 * r, 0.1),
            &pose_from_position_yaw([x, y, 0.5], 0.0),
        )
    }

    #[test]
    fn circle_distances_are_exact() {
        assert!((circle(0.0, 0.0, 0.1).clearance(&circle(0.5, 0.0, 0.2)) - 0.2).abs() < 1e-12);
        // Corner region of a unit square at the origin: distance to (1.5, 1.5) is √0.5.
        let d = rect(0.0, 0.0, 1.0, 1.0, 0.0).clearance(&circle(1.5, 1.5, 0.1));
        assert!((d - (0.5f64.sqrt() - 0.1)).abs() < 1e-12);
        assert!(rect(0.0, 0.0, 1.0, 1.0, 0.0).clearance(&circle(0.9, 0.0, 0.05)) < 0.0);
    }

    #[test]
    fn rectangles_use_the_separating_axes() {
        let a = rect(0.0, 0.0, 0.05, 0.05, 0.0);
        assert!((a.clearance(&rect(0.2, 0.0, 0.05, 0.05, 0.0)) - 0.1).abs() < 1e-12);
        // A diamond whose tip points at the square: the gap is along x.
        let diamond = rect(0.2, 0.0, 0.05, 0.05, std::f64::consts::FRAC_PI_4);
        let expected = 0.2 - 0.05 - 0.05 * 2f64.sqrt();
        assert!((a.clearance(&diamond) - expected).abs() < 1e-12);
        assert!(a.clearance(&rect(0.05, 0.05, 0.05, 0.05, 0.3)) < 0.0);
    }

    #[test]
    fn containment_keeps_the_margin() {
        let c = Vector2::new(0.0, 0.0);
        let h = Vector2::new(0.2, 0.4);
        assert!(circle(0.1, 0.0, 0.05).inside_rect(&c, &h, 0.0, 0.04));
        assert!(!circle(0.1, 0.0, 0.05).inside_rect(&c, &h, 0.0, 0.06));
        assert!(!rect(0.15, 0.0, 0.05, 0.05, 0.7).inside_rect(&c, &h, 0.0, 0.0));
        assert!(rect(0.0, 0.3, 0.05, 0.05, 0.7).inside_rect(&c, &h, 0.0, 0.0));
        // A turned region: the long side now lies along x.
        assert!(circle(0.3, 0.0, 0.05).inside_rect(&c, &h, std::f64::consts::FRAC_PI_2, 0.0));
    }
}
