//! Reachability of generated objects: a top or side grasp of the Panda hand that inverse
//! kinematics solves, within joint limits and free of collisions with the fixtures.
//!
//! Grasps follow the conventions of the `sample-grasp` built-in: the TCP's `+z` is the
//! approach axis, `+y` the axis the fingers close along; an object fits when its section
//! across the fingers is at most [`MAX_GRASP_WIDTH`] wide. Side grasps come from the robot's
//! side of the object (a box or mesh along its face normals, a cylinder within ±46° of the
//! base-to-object direction), taken high on the object and at its centre, horizontally or
//! tilted down by 20° or 40° (which lifts the wrist over a low support); top grasps come from
//! straight above, inserting the object at most 18 mm into the hand (a pyramid is pinched
//! below its apex). Other movable objects are ignored — removing them is the
//! planner's job — but the arm must clear shelf boards, walls and tables, since those stay.

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::catalogue::MAX_GRASP_WIDTH;
use super::error::ScenarioError;
use crate::geometry::collision::{CollisionWorld, RobotCollisionChecker};
use crate::geometry::{Pose, Scene, SceneObject, Shape};
use crate::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use crate::robot::{IkConfig, IkSolver, RobotModel, derive_seed};

/// How deep an object may enter the hand past the TCP before touching the palm, metres
/// (the Panda hand's palm front is 23 mm behind the TCP, less 5 mm clearance).
const MAX_INSERTION: f64 = 0.018;
/// A high side grasp keeps the finger pads this far below the object's top, metres.
const SIDE_TOP_MARGIN: f64 = 0.025;
/// Side grasps of meshes (e.g. pyramids) are also tried this far above their base, metres.
const MESH_GRASP_HEIGHT: f64 = 0.05;
/// How far the fingertips reach beyond the TCP along the approach, metres.
const FINGERTIP_REACH: f64 = 0.011;
/// Downward tilts of side grasps, radians (0°, 20°, 40°).
const TILTS: [f64; 3] = [0.0, 0.35, 0.7];
/// Finger opening of the rest configuration (fully open), metres per finger.
const OPEN_FINGER: f64 = 0.04;
/// Azimuth offsets tried for side grasps of round objects, radians.
const ROUND_AZIMUTHS: [f64; 5] = [0.0, 0.4, -0.4, 0.8, -0.8];
/// A box face is approached only when its approach direction is within ~72° of the
/// base-to-object direction.
const MIN_FACE_ALIGNMENT: f64 = 0.3;

/// Whether a grasp comes from the side or from above.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GraspKind {
    /// Horizontal approach.
    Side,
    /// Approach straight down.
    Top,
}

/// A grasp the robot can reach.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspReach {
    /// Side or top.
    pub kind: GraspKind,
    /// World pose of the TCP at the grasp.
    pub tcp_pose: Pose,
    /// The IK solution (full model configuration, fingers open).
    pub configuration: Vec<f64>,
}

/// Checks that objects of one scene can be grasped by the Panda standing at its base.
#[derive(Debug, Clone)]
pub struct ReachChecker {
    model: RobotModel,
    solver: IkSolver,
    fixtures: CollisionWorld,
    base: Pose,
    ready: Vec<f64>,
}

impl ReachChecker {
    /// The shipped Panda at `scene`'s robot base, checked against `scene`'s fixtures.
    pub fn panda(scene: &Scene) -> Result<ReachChecker, ScenarioError> {
        let model = RobotModel::try_panda().map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let tcp = model
            .require_link(PANDA_TCP_LINK)
            .map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let mut ready = model.neutral_configuration();
        for (v, r) in ready.iter_mut().zip(PANDA_READY_ARM) {
            *v = r;
        }
        if let Some(finger) = ready.get_mut(PANDA_READY_ARM.len()) {
            *finger = OPEN_FINGER;
        }
        let solver = IkSolver::new(&model, tcp)
            .and_then(|s| s.with_rest_configuration(&ready))
            .map_err(|e| ScenarioError::Robot(e.to_string()))?
            .with_config(IkConfig {
                max_attempts: 12,
                // Uniform restarts only: this test's verdicts decide which scenes a seed
                // generates, and those stay what they were before the seed library.
                library_restarts: 0,
                ..IkConfig::default()
            });
        let mut furniture = Scene::new("fixtures");
        for fixture in scene.fixtures() {
            furniture.insert_fixture(fixture.clone())?;
        }
        Ok(ReachChecker {
            fixtures: CollisionWorld::new(&furniture),
            base: *scene.robot_base(),
            model,
            solver,
            ready,
        })
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The link whose pose the grasps prescribe.
    pub fn tcp_link(&self) -> &str {
        PANDA_TCP_LINK
    }

    /// The robot's base pose in the world.
    pub fn base(&self) -> &Pose {
        &self.base
    }

    /// The first reachable grasp of `object`, if any. Deterministic: the IK restarts are
    /// seeded from the object's name and position.
    pub fn grasp(&self, object: &SceneObject) -> Option<GraspReach> {
        self.grasp_shape(
            object.shape(),
            object.pose(),
            object_seed(object.name(), object.pose()),
        )
    }

    /// Up to `max` reachable grasps of `shape` standing upright at `pose`, in the order of
    /// [`candidate_grasps`], with the same seeding as [`Self::grasp_shape`].
    pub fn reachable_grasps(
        &self,
        shape: &Shape,
        pose: &Pose,
        seed: u64,
        max: usize,
    ) -> Vec<GraspReach> {
        let checker = RobotCollisionChecker::new(&self.model, &self.fixtures, self.base);
        let free = |q: &[f64]| checker.is_free(q);
        let world_to_base = self.base.inverse();
        candidate_grasps(shape, pose, &self.base)
            .into_iter()
            .enumerate()
            .filter_map(|(k, (kind, tcp_pose))| {
                let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, k as u64));
                let target = world_to_base * tcp_pose;
                self.solver
                    .solve_with(&target, Some(&self.ready), &free, &mut rng)
                    .ok()
                    .map(|solution| GraspReach {
                        kind,
                        tcp_pose,
                        configuration: solution.q,
                    })
            })
            .take(max)
            .collect()
    }

    /// The first reachable grasp of `shape` standing upright at `pose`.
    pub fn grasp_shape(&self, shape: &Shape, pose: &Pose, seed: u64) -> Option<GraspReach> {
        self.reachable_grasps(shape, pose, seed, 1)
            .into_iter()
            .next()
    }
}

/// Mixes an object's name and position bits into an IK seed.
pub fn object_seed(name: &str, pose: &Pose) -> u64 {
    let from_name = name
        .bytes()
        .fold(0x5CE7_A210_u64, |acc, b| derive_seed(acc, u64::from(b)));
    pose.translation
        .vector
        .iter()
        .fold(from_name, |acc, c| derive_seed(acc, c.to_bits()))
}

/// Grasp TCP poses (world frame) of `shape` upright at `pose`, most promising first: side
/// grasps (horizontal, then tilted down by 20° and 40° so the wrist clears a low support),
/// then top grasps.
pub fn candidate_grasps(shape: &Shape, pose: &Pose, base: &Pose) -> Vec<(GraspKind, Pose)> {
    let center = pose.translation.vector;
    let toward = (center - base.translation.vector).xy();
    let toward = toward
        .try_normalize(1e-9)
        .unwrap_or_else(|| Vector2::new(1.0, 0.0));
    let toward3 = Vector3::new(toward.x, toward.y, 0.0);
    let local = shape.local_aabb();
    let top = local.maxs.z;
    // Side-grasp heights in the object's frame: high on the object, then its centre.
    let high = top - SIDE_TOP_MARGIN;
    let heights: Vec<f64> = match shape {
        Shape::ConvexMesh(_) => vec![0.0, local.mins.z + MESH_GRASP_HEIGHT],
        _ if high >= 0.005 => vec![high, 0.0],
        _ => vec![0.0],
    };
    // Horizontal approach directions (into the object), object frame and world frame.
    let approaches: Vec<Vector3<f64>> = match shape {
        Shape::Cylinder { .. } | Shape::Capsule { .. } | Shape::Sphere { .. } => ROUND_AZIMUTHS
            .iter()
            .map(|a| {
                pose.rotation.inverse()
                    * (Rotation3::from_axis_angle(&Vector3::z_axis(), *a) * toward3)
            })
            .collect(),
        _ => vec![Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y()],
    };
    let mut side: Vec<(f64, Pose)> = Vec::new();
    for local_approach in &approaches {
        let world_approach = pose.rotation * local_approach;
        let alignment = world_approach.dot(&toward3);
        if alignment < MIN_FACE_ALIGNMENT {
            continue;
        }
        let closing_local = Vector3::z().cross(local_approach);
        for (hi, z) in heights.iter().enumerate() {
            let Some((width, depth)) = section(shape, *z, &closing_local, local_approach) else {
                continue;
            };
            if width > MAX_GRASP_WIDTH {
                continue;
            }
            let back = depth - depth.min(MAX_INSERTION);
            for (ti, tilt) in TILTS.iter().enumerate() {
                let approach =
                    (world_approach * tilt.cos() - Vector3::z() * tilt.sin()).normalize();
                let at = Vector3::new(center.x, center.y, center.z + z);
                let position = at - world_approach * back;
                for (si, sign) in [1.0, -1.0].into_iter().enumerate() {
                    let closing = pose.rotation * closing_local * sign;
                    // Horizontal before tilted, high before central, the first palm side first.
                    let rank = alignment - 0.1 * ti as f64 - 0.01 * hi as f64 - 0.005 * si as f64;
                    side.push((rank, tcp_pose(position, approach, closing)));
                }
            }
        }
    }
    // Top grasps close across a horizontal axis that fits the hand at the fingertips.
    let mut above: Vec<(f64, Pose)> = Vec::new();
    let down = -Vector3::z();
    let tcp_z = top - top.clamp(0.0, MAX_INSERTION);
    let sideways = Vector3::new(-toward.y, toward.x, 0.0);
    let closings: Vec<Vector3<f64>> = match shape {
        Shape::Cylinder { .. } | Shape::Capsule { .. } | Shape::Sphere { .. } => {
            vec![pose.rotation.inverse() * sideways]
        }
        _ => vec![Vector3::x(), Vector3::y()],
    };
    for closing_local in closings {
        let approach_local = closing_local.cross(&Vector3::z());
        let Some((width, _)) = section(
            shape,
            tcp_z - FINGERTIP_REACH,
            &closing_local,
            &approach_local,
        ) else {
            continue;
        };
        if width > MAX_GRASP_WIDTH {
            continue;
        }
        let closing = pose.rotation * closing_local;
        let rank = closing.dot(&sideways).abs();
        let position = Vector3::new(center.x, center.y, center.z + tcp_z);
        for sign in [1.0, -1.0] {
            above.push((rank, tcp_pose(position, down, closing * sign)));
        }
    }
    side.sort_by(|a, b| b.0.total_cmp(&a.0));
    above.sort_by(|a, b| b.0.total_cmp(&a.0));
    side.into_iter()
        .map(|(_, p)| (GraspKind::Side, p))
        .chain(above.into_iter().map(|(_, p)| (GraspKind::Top, p)))
        .collect()
}

/// The object's horizontal section at local height `z`: its width along `closing` and the
/// distance from the axis to its near surface against `approach` (both local, horizontal,
/// unit). `None` when the height misses the object.
fn section(
    shape: &Shape,
    z: f64,
    closing: &Vector3<f64>,
    approach: &Vector3<f64>,
) -> Option<(f64, f64)> {
    let local = shape.local_aabb();
    if z < local.mins.z || z > local.maxs.z {
        return None;
    }
    match shape {
        Shape::Cylinder { radius, .. } | Shape::Capsule { radius, .. } => {
            Some((2.0 * radius, *radius))
        }
        Shape::Sphere { radius } => {
            let r = (radius * radius - z * z).max(0.0).sqrt();
            Some((2.0 * r, r))
        }
        Shape::Box { half_extents } => {
            let extent = |d: &Vector3<f64>| half_extents.x * d.x.abs() + half_extents.y * d.y.abs();
            Some((2.0 * extent(closing), extent(approach)))
        }
        Shape::ConvexMesh(mesh) => {
            // Points where hull edges cross the plane; their spread is the section's.
            let v = mesh.vertices();
            let mut points = Vec::new();
            for tri in mesh.triangles() {
                for (i, j) in [(0, 1), (1, 2), (2, 0)] {
                    let (Some(a), Some(b)) = (v.get(tri[i] as usize), v.get(tri[j] as usize))
                    else {
                        continue;
                    };
                    let (da, db) = (a.z - z, b.z - z);
                    if da * db <= 0.0 && (da - db).abs() > 1e-12 {
                        let t = da / (da - db);
                        points.push(a.coords + (b.coords - a.coords) * t);
                    } else if da == 0.0 {
                        points.push(a.coords);
                    }
                }
            }
            if points.is_empty() {
                return None;
            }
            let spread = |d: &Vector3<f64>| {
                let (lo, hi) =
                    points
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                            let s = p.xy().dot(&d.xy());
                            (lo.min(s), hi.max(s))
                        });
                (lo, hi)
            };
            let (lo, hi) = spread(closing);
            let (near, _) = spread(approach);
            Some((hi - lo, -near))
        }
    }
}

fn tcp_pose(position: Vector3<f64>, approach: Vector3<f64>, closing: Vector3<f64>) -> Pose {
    let x = closing.cross(&approach);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, closing, approach]));
    Pose::from_parts(
        Translation3::from(position),
        UnitQuaternion::from_rotation_matrix(&rotation),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::{pose_from_position_yaw, pose_from_translation};

    #[test]
    fn grasp_frames_are_right_handed_and_approach_into_the_object() {
        let base = Pose::identity();
        let pose = pose_from_position_yaw([0.6, 0.2, 0.55], 0.3);
        for shape in [Shape::cuboid(0.05, 0.07, 0.1), Shape::cylinder(0.06, 0.1)] {
            let grasps = candidate_grasps(&shape, &pose, &base);
            assert!(!grasps.is_empty());
            assert_eq!(grasps[0].0, GraspKind::Side, "side grasps come first");
            for (_, tcp) in grasps {
                let r = tcp.rotation.to_rotation_matrix();
                assert!((r.matrix().determinant() - 1.0).abs() < 1e-9);
                let approach = tcp.rotation * Vector3::z();
                let to_center = pose.translation.vector - tcp.translation.vector;
                assert!(approach.dot(&to_center.xy().push(0.0)) >= -1e-9);
            }
        }
    }

    #[test]
    fn too_wide_objects_have_no_grasp() {
        let pose = pose_from_translation(0.6, 0.0, 0.55);
        let grasps = candidate_grasps(&Shape::cuboid(0.09, 0.09, 0.1), &pose, &Pose::identity());
        assert!(grasps.is_empty());
    }
}
