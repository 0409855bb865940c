//! Antipodal grasp candidates for a parallel-jaw gripper on boxes, cylinders, spheres,
//! capsules and (by their bounds) meshes.
//!
//! A candidate picks a *closing axis* `c` along which two contacts face each other (opposite
//! box faces, a diameter of a cylinder or ball, a cylinder's two caps), an *approach* `a`
//! anywhere in the plane perpendicular to `c`, an insertion depth, and a lateral offset of
//! the fingers across the contact region. Contacts on curved surfaces stay inside the
//! friction cone: the fingers' line may pass at most `r·sin(atan μ)` from the centre line.
//! Frames follow imagine-tamp's TCP convention: `+z` approach, `+y` closing, `x = y × z`.

use imagine_tamp_plugin_sdk::{Grasp, GraspKind, Pose, Shape};

use crate::rng::SplitMix64;

/// The gripper grasps are sampled for.
#[derive(Debug, Clone, PartialEq)]
pub struct Gripper {
    /// Widest finger opening, metres.
    pub max_opening: f64,
    /// Free space kept on each side of the object when the hand closes in, metres.
    pub clearance: f64,
    /// Shallowest and deepest the TCP goes past the surface it enters through, metres.
    pub insertion: [f64; 2],
    /// Half the width of a finger pad across the closing axis, metres: pads keep this far
    /// inside a face's edges and above the object's support.
    pub pad_half_width: f64,
    /// How far the finger pads reach behind (towards the palm) and beyond the TCP along the
    /// approach, metres: a curved object is touched where the pads come closest to its axis.
    pub pad_span: [f64; 2],
    /// Coefficient of friction assumed at the contacts.
    pub friction: f64,
    /// Distance to back off along the approach before closing, metres.
    pub approach_distance: f64,
    /// An approach is a top grasp when it points down more steeply than this, radians.
    pub top_angle: f64,
}

impl Gripper {
    /// The Franka Emika Panda hand (0.08 m opening, 0.018 m insertion before the palm).
    pub fn panda() -> Gripper {
        Gripper {
            max_opening: 0.08,
            clearance: 0.004,
            insertion: [0.008, 0.018],
            pad_half_width: 0.009,
            pad_span: [0.048, 0.011],
            friction: 0.5,
            approach_distance: 0.08,
            top_angle: std::f64::consts::FRAC_PI_4,
        }
    }

    fn fits(&self, width: f64) -> bool {
        width > 0.0 && width + 2.0 * self.clearance <= self.max_opening
    }

    /// The widest offset of the finger line from a curved surface's centre line that keeps
    /// the contact normal inside the friction cone, as a fraction of the radius.
    fn cone_fraction(&self) -> f64 {
        self.friction.atan().sin()
    }
}

/// Where the TCP may sit in the plane through the object's centre perpendicular to the
/// closing axis (coordinates along that plane's axes `u`, `v`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Region {
    Rect { u: f64, v: f64 },
    Disc { r: f64 },
}

/// How the object extends in that plane, for the insertion depth.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Section {
    Rect {
        u: f64,
        v: f64,
    },
    Disc {
        r: f64,
    },
    /// A capsule's section: a `u`-radius `r` band of half length `hv` along `v`, round ends.
    Stadium {
        r: f64,
        hv: f64,
    },
}

impl Section {
    /// How far the section reaches in the in-plane unit direction `(du, dv)`.
    fn support(&self, du: f64, dv: f64) -> f64 {
        match *self {
            Section::Rect { u, v } => du.abs() * u + dv.abs() * v,
            Section::Disc { r } => r,
            Section::Stadium { r, hv } => r + dv.abs() * hv,
        }
    }
}

/// The finger width at the TCP's in-plane position.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Width {
    Fixed(f64),
    /// A chord of a circle of this radius, offset along `u` (cylinder sides) or radially
    /// (balls).
    ChordU(f64),
    ChordRadial(f64),
}

/// One way to close on the object: axes, section, contact region and width.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Mode {
    closing: [f64; 3],
    u: [f64; 3],
    v: [f64; 3],
    section: Section,
    region: Region,
    width: Width,
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn add(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalized(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    scale(a, 1.0 / n)
}

/// Two unit vectors completing `n` to an orthonormal basis.
fn perpendiculars(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let helper = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = normalized(cross(n, helper));
    (u, cross(n, u))
}

const AXES: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Why an object cannot be grasped at all, for the stream's error.
pub fn ungraspable_reason(shape: &Shape, gripper: &Gripper) -> Option<String> {
    // Which closing modes exist does not depend on the random axis directions.
    let feasible = !modes(shape, gripper, &mut SplitMix64::for_input(0, "")).is_empty();
    (!feasible).then(|| {
        let e = shape.half_extents();
        format!(
            "the object is {:.3} × {:.3} × {:.3} m; no pair of opposite contacts is closer than \
             the gripper's usable opening of {:.3} m",
            2.0 * e[0],
            2.0 * e[1],
            2.0 * e[2],
            gripper.max_opening - 2.0 * gripper.clearance
        )
    })
}

/// The closing modes of a shape: one per closing axis family.
fn modes(shape: &Shape, gripper: &Gripper, rng: &mut SplitMix64) -> Vec<Mode> {
    let m = gripper.pad_half_width;
    let cone = gripper.cone_fraction();
    let mut out = Vec::new();
    match *shape {
        Shape::Box { half_extents: e } | Shape::Mesh { half_extents: e } => {
            for k in 0..3 {
                let (iu, iv) = ((k + 1) % 3, (k + 2) % 3);
                out.push(Mode {
                    closing: AXES[k],
                    u: AXES[iu],
                    v: AXES[iv],
                    section: Section::Rect { u: e[iu], v: e[iv] },
                    region: Region::Rect {
                        u: e[iu] - m,
                        v: e[iv] - m,
                    },
                    width: Width::Fixed(2.0 * e[k]),
                });
            }
        }
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            let phi = rng.range(0.0, std::f64::consts::TAU);
            let closing = [phi.cos(), phi.sin(), 0.0];
            out.push(Mode {
                closing,
                u: [-phi.sin(), phi.cos(), 0.0],
                v: AXES[2],
                section: Section::Rect {
                    u: radius,
                    v: half_height,
                },
                region: Region::Rect {
                    u: radius,
                    v: half_height - m,
                },
                width: Width::ChordU(radius),
            });
            out.push(Mode {
                closing: AXES[2],
                u: AXES[0],
                v: AXES[1],
                section: Section::Disc { r: radius },
                region: Region::Disc { r: radius - m },
                width: Width::Fixed(2.0 * half_height),
            });
        }
        Shape::Sphere { radius } => {
            let closing = rng.direction();
            let (u, v) = perpendiculars(closing);
            out.push(Mode {
                closing,
                u,
                v,
                section: Section::Disc { r: radius },
                region: Region::Disc { r: radius },
                width: Width::ChordRadial(radius),
            });
        }
        Shape::Capsule {
            radius,
            half_height,
        } => {
            let phi = rng.range(0.0, std::f64::consts::TAU);
            out.push(Mode {
                closing: [phi.cos(), phi.sin(), 0.0],
                u: [-phi.sin(), phi.cos(), 0.0],
                v: AXES[2],
                section: Section::Stadium {
                    r: radius,
                    hv: half_height,
                },
                region: Region::Rect {
                    u: radius,
                    v: half_height,
                },
                width: Width::ChordU(radius),
            });
        }
    }
    out.retain(|mode| match mode.width {
        Width::Fixed(w) => gripper.fits(w),
        // The narrowest chord the friction cone allows.
        Width::ChordU(r) | Width::ChordRadial(r) => {
            gripper.fits(2.0 * r * (1.0 - cone * cone).max(0.0).sqrt())
        }
    });
    out
}

/// The interval of `β` for which `α·a + β·w` lies in `region`, if any.
fn lateral_range(region: Region, a: (f64, f64), w: (f64, f64), alpha: f64) -> Option<(f64, f64)> {
    match region {
        Region::Rect { u, v } => {
            if u < 0.0 || v < 0.0 {
                return None;
            }
            let mut lo = f64::NEG_INFINITY;
            let mut hi = f64::INFINITY;
            for (base, slope, limit) in [(alpha * a.0, w.0, u), (alpha * a.1, w.1, v)] {
                if slope.abs() < 1e-12 {
                    if base.abs() > limit {
                        return None;
                    }
                    continue;
                }
                let (b0, b1) = ((-limit - base) / slope, (limit - base) / slope);
                lo = lo.max(b0.min(b1));
                hi = hi.min(b0.max(b1));
            }
            (lo <= hi).then_some((lo, hi))
        }
        Region::Disc { r } => {
            let left = r * r - alpha * alpha;
            (r >= 0.0 && left >= 0.0).then(|| (-left.sqrt(), left.sqrt()))
        }
    }
}

/// How far the whole shape reaches below its centre in the world, given its rotation.
fn depth_below_centre(shape: &Shape, pose: &Pose) -> f64 {
    let z = |axis: [f64; 3]| pose.rotate(axis)[2];
    match *shape {
        Shape::Box { half_extents: e } | Shape::Mesh { half_extents: e } => {
            (0..3).map(|k| z(AXES[k]).abs() * e[k]).sum()
        }
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            let c = z(AXES[2]).abs();
            c * half_height + radius * (1.0 - c * c).max(0.0).sqrt()
        }
        Shape::Sphere { radius } => radius,
        Shape::Capsule {
            radius,
            half_height,
        } => z(AXES[2]).abs() * half_height + radius,
    }
}

/// One attempt at a grasp of `shape` lying at world pose `pose`; `None` when the attempt
/// lands somewhere the gripper cannot go (from below, off a face, too wide).
pub fn sample(
    shape: &Shape,
    pose: &Pose,
    gripper: &Gripper,
    rng: &mut SplitMix64,
) -> Option<Candidate> {
    let modes = modes(shape, gripper, rng);
    if modes.is_empty() {
        return None;
    }
    let mode = modes[rng.index(modes.len())];
    let closing = if rng.unit() < 0.5 {
        mode.closing
    } else {
        scale(mode.closing, -1.0)
    };
    let theta = rng.range(0.0, std::f64::consts::TAU);
    let a2 = (theta.cos(), theta.sin());
    let approach = add(scale(mode.u, a2.0), mode.v, a2.1);
    // The in-plane direction across the approach, and its (u, v) coordinates.
    let w2 = (-a2.1, a2.0);
    let across = add(scale(mode.u, w2.0), mode.v, w2.1);

    // Reject approaches from below before anything else: the hand cannot come up through
    // the support.
    let approach_world = pose.rotate(approach);
    if approach_world[2] > 0.05 {
        return None;
    }

    // The TCP goes `depth` past the surface it enters through (at `-support` along the
    // approach), but never beyond the centre of a thin object.
    let depth = rng.range(gripper.insertion[0], gripper.insertion[1]);
    let support = mode.section.support(a2.0, a2.1);
    let alpha = (depth - support).min(0.0);
    let (lo, hi) = lateral_range(mode.region, a2, w2, alpha)?;
    let beta = rng.range(lo, hi);
    let (pu, pv) = (alpha * a2.0 + beta * w2.0, alpha * a2.1 + beta * w2.1);
    // Flat faces are touched along the whole pad; a curved surface where the pad segment
    // `p + t·a`, `t` in `[-span[0], span[1]]`, comes closest to the centre line.
    let clamp_t = |t: f64| t.clamp(-gripper.pad_span[0], gripper.pad_span[1]);
    let cone = gripper.cone_fraction();
    let (t, width) = match mode.width {
        Width::Fixed(w) => (0.0, w),
        Width::ChordU(r) => {
            let t = if a2.0.abs() < 1e-12 {
                0.0
            } else {
                clamp_t(-pu / a2.0)
            };
            let (qu, qv) = (pu + t * a2.0, pv + t * a2.1);
            let side = match mode.region {
                Region::Rect { v, .. } => v,
                Region::Disc { r } => r,
            };
            if qu.abs() > r * cone || qv.abs() > side {
                return None;
            }
            (t, 2.0 * (r * r - qu * qu).max(0.0).sqrt())
        }
        Width::ChordRadial(r) => {
            let t = clamp_t(-(pu * a2.0 + pv * a2.1));
            let (qu, qv) = (pu + t * a2.0, pv + t * a2.1);
            let off = qu * qu + qv * qv;
            if off.sqrt() > r * cone {
                return None;
            }
            (t, 2.0 * (r * r - off).max(0.0).sqrt())
        }
    };
    if !gripper.fits(width) {
        return None;
    }
    let position = add(scale(approach, alpha), across, beta);

    // The pads, from the TCP to their tips, must stay above whatever the object stands on.
    let tcp_z = pose.transform_point(position)[2];
    let tip_z = pose.transform_point(add(position, approach, gripper.pad_span[1]))[2];
    let bottom = pose.position[2] - depth_below_centre(shape, pose);
    if tcp_z.min(tip_z) - bottom < gripper.pad_half_width + 0.005 {
        return None;
    }

    let x = cross(closing, approach);
    let kind = if -approach_world[2] >= gripper.top_angle.cos() {
        GraspKind::Top
    } else {
        GraspKind::Side
    };
    Some(Candidate {
        grasp: Grasp {
            object_from_tcp: Pose::from_axes(position, x, closing, approach),
            approach_distance: gripper.approach_distance,
            width,
            kind,
        },
        contact: add(position, approach, t),
    })
}

/// Score of a top grasp in [`reach_score`]: better than a side grasp more than 60° off the
/// direction from the robot to the object (as the built-in `sample-grasp` ranks them).
pub const TOP_GRASP_SCORE: f64 = 0.5;

/// How well `grasp` of an object at world pose `pose` suits an arm whose base stands at
/// `base` (world frame), higher first: a top grasp scores [`TOP_GRASP_SCORE`], a side grasp
/// the cosine between its horizontal approach and the horizontal direction from the base to
/// the object (1 straight from the robot, −1 from behind the object).
pub fn reach_score(grasp: &Grasp, pose: &Pose, base: [f64; 3]) -> f64 {
    if grasp.kind == GraspKind::Top {
        return TOP_GRASP_SCORE;
    }
    let approach = pose.rotate(grasp.object_from_tcp.rotate([0.0, 0.0, 1.0]));
    let facing = [pose.position[0] - base[0], pose.position[1] - base[1], 0.0];
    let horizontal = [approach[0], approach[1], 0.0];
    let norms = (dot(facing, facing) * dot(horizontal, horizontal)).sqrt();
    if norms < 1e-18 {
        return 0.0;
    }
    dot(facing, horizontal) / norms
}

/// A sampled grasp and where its contacts are centred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The grasp.
    pub grasp: Grasp,
    /// Midpoint of the two contacts in the object's frame: on the TCP's approach line,
    /// within the pad span; the contacts are `width / 2` either side along the closing axis.
    pub contact: [f64; 3],
}

#[cfg(test)]
mod tests {
    use super::*;

    fn draw(shape: Shape, pose: Pose, n: usize) -> Vec<Candidate> {
        let gripper = Gripper::panda();
        let mut rng = SplitMix64::for_input(3, "object");
        (0..n * 20)
            .filter_map(|_| sample(&shape, &pose, &gripper, &mut rng))
            .take(n)
            .collect()
    }

    /// Every grasp's contacts lie on the surface, the opening fits, the approach is not from
    /// below, and the TCP frame is orthonormal.
    fn check(shape: Shape, pose: Pose, candidates: &[Candidate]) {
        let gripper = Gripper::panda();
        assert!(!candidates.is_empty());
        for c in candidates {
            let g = &c.grasp;
            let t = g.object_from_tcp;
            let approach = t.rotate([0.0, 0.0, 1.0]);
            let closing = t.rotate([0.0, 1.0, 0.0]);
            assert!(dot(approach, closing).abs() < 1e-9);
            assert!(pose.rotate(approach)[2] <= 0.05 + 1e-9);
            assert!(g.width + 2.0 * gripper.clearance <= gripper.max_opening + 1e-12);
            let along = dot(add(c.contact, t.position, -1.0), approach);
            let off_line = add(add(c.contact, t.position, -1.0), approach, -along);
            assert!(dot(off_line, off_line) < 1e-18, "{c:?}");
            assert!(along >= -gripper.pad_span[0] - 1e-12 && along <= gripper.pad_span[1] + 1e-12);
            for side in [-0.5, 0.5] {
                let contact = add(c.contact, closing, side * g.width);
                let on_surface = match shape {
                    Shape::Box { half_extents: e } => {
                        let outside = (0..3)
                            .map(|i| contact[i].abs() - e[i])
                            .fold(f64::MIN, f64::max);
                        outside.abs() < 1e-9
                    }
                    Shape::Cylinder {
                        radius,
                        half_height,
                    } => {
                        let radial = (contact[0].powi(2) + contact[1].powi(2)).sqrt();
                        (radial - radius).abs() < 1e-9
                            || (contact[2].abs() - half_height).abs() < 1e-9
                    }
                    Shape::Sphere { radius } => {
                        (dot(contact, contact).sqrt() - radius).abs() < 1e-9
                    }
                    _ => true,
                };
                assert!(on_surface, "{shape:?}: contact {contact:?} of {g:?}");
            }
        }
    }

    #[test]
    fn box_grasps_close_on_opposite_faces_that_fit() {
        let shape = Shape::Box {
            half_extents: [0.025, 0.03, 0.06],
        };
        let pose = Pose::from_translation([0.5, 0.0, 0.56]);
        let candidates = draw(shape, pose, 64);
        check(shape, pose, &candidates);
        let grasps: Vec<Grasp> = candidates.iter().map(|c| c.grasp).collect();
        // Only the 5 cm and 6 cm sides fit a 7.2 cm usable opening.
        assert!(
            grasps
                .iter()
                .all(|g| (g.width - 0.05).abs() < 1e-9 || (g.width - 0.06).abs() < 1e-9)
        );
        assert!(grasps.iter().any(|g| g.kind == GraspKind::Top));
        assert!(grasps.iter().any(|g| g.kind == GraspKind::Side));
    }

    #[test]
    fn cylinder_and_sphere_grasps_stay_antipodal() {
        let can = Shape::Cylinder {
            radius: 0.033,
            half_height: 0.05,
        };
        let pose = Pose::from_translation([0.6, 0.1, 0.55]);
        check(can, pose, &draw(can, pose, 64));
        let ball = Shape::Sphere { radius: 0.03 };
        check(ball, pose, &draw(ball, pose, 64));
    }

    #[test]
    fn a_tipped_over_box_is_still_grasped_from_above_or_the_side_only() {
        let shape = Shape::Box {
            half_extents: [0.02, 0.03, 0.06],
        };
        let pose = Pose::from_axis_angle(
            [0.5, 0.0, 0.52],
            [1.0, 0.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        );
        check(shape, pose, &draw(shape, pose, 32));
    }

    #[test]
    fn objects_wider_than_the_hand_are_refused_with_a_reason() {
        let gripper = Gripper::panda();
        let crate_ = Shape::Box {
            half_extents: [0.1, 0.1, 0.1],
        };
        let reason = ungraspable_reason(&crate_, &gripper).unwrap();
        assert!(reason.contains("0.200 × 0.200 × 0.200 m"), "{reason}");
        assert!(draw(crate_, Pose::IDENTITY, 1).is_empty());
        assert_eq!(
            ungraspable_reason(&Shape::Sphere { radius: 0.03 }, &gripper),
            None
        );
    }
}
