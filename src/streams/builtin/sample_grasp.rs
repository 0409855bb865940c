//! `sample-grasp`: top and side grasps of a box, an upright cylinder or a convex mesh, best
//! first.
//!
//! Grasps are TCP poses in the object's frame (`+z` of the TCP is the approach axis, `+y` the
//! finger axis). A box gets top grasps closing across each of its horizontal sides and side
//! grasps approaching each of its four faces, closing across the other pair; a cylinder gets
//! top grasps at evenly spaced yaws and side grasps from evenly spaced azimuths, the whole fan
//! turned by a seeded offset. A convex mesh (a pyramid, a prism, a box given as a mesh) gets
//! side grasps approaching each distinct horizontal direction of its side faces and top
//! grasps closing along each of them; since its faces need not be vertical, a mesh grasp is
//! kept only where both finger pads, closing along the finger axis through the TCP, meet a
//! face whose normal lies within the friction cone (`atan(friction)`) of the closing axis. Side grasps come horizontal at two heights (high on the object,
//! for room between hand and support, and at its centre) and tilted down by 25°, 45° and 65°
//! (reaching over what stands in front), each with the palm on either side of the finger axis.
//! Every grasp inserts the object between the fingers until it is
//! [`ParallelGripper::palm_clearance`] from the palm box, and is kept only if the TCP then
//! lies inside the object (the fingers straddle it) and the width across the fingers fits the
//! gripper's opening with clearance.
//!
//! Ranking, best first, uses the object's pose in the context's scene: side grasps score the
//! cosine between their horizontal approach direction and the direction from the robot's
//! base to the object, top grasps a fixed 0.5 (better than a side grasp more than 60° off);
//! small bonuses order a side family (horizontal high, tilted 25°, 45°, 65°, horizontal
//! centre), and a grasp whose palm hits another body at the grasp or at its approach pose
//! drops to the end. Ties keep the generation order.

use std::collections::HashMap;
use std::f64::consts::TAU;
use std::sync::{Arc, Mutex};

use nalgebra::{Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::gripper::ParallelGripper;
use super::inputs;
use super::seeding::call_seed;
#[cfg(test)]
use super::test_cfree::shapes_intersect;
use crate::geometry::collision::{CollisionWorld, signed_distance_local};
use crate::geometry::convert::{shape_to_parry, vector_to_parry};
use crate::geometry::{ConvexMesh, ObjectId, Pose, Shape};
use crate::streams::context::StreamContext;
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{Stream, StreamInstance};
use crate::streams::value::{Grasp, GraspKind, Value};

/// The built-in's name.
pub const NAME: &str = "sample-grasp";

/// Score of a top grasp (side grasps score the cosine of their approach's angle off the
/// base-to-object direction).
const TOP_GRASP_SCORE: f64 = 0.5;
/// Bonus of a horizontal side grasp taken high on the object (room between hand and support).
const HIGH_SIDE_BONUS: f64 = 0.05;
/// Downward tilts of the tilted side grasps, degrees, with their bonuses.
const TILTS: [(f64, f64); 3] = [(25.0, 0.04), (45.0, 0.03), (65.0, 0.02)];
/// Most bisection steps placing the TCP.
const PLACEMENT_STEPS: usize = 30;
/// Bisection stops once the bracket is this narrow, metres (parry tests in `f32`, whose
/// resolution at these distances is about 0.1 µm).
const PLACEMENT_BRACKET: f64 = 1e-6;
/// Half-width of the bracket around the swept palm's first contact that the bisection
/// refines, metres (the `f32` cast is off by up to about 30 µm at these distances).
const CAST_BRACKET: f64 = 5e-5;
/// Side grasps taken high only when that is at least this far above the centre, metres.
const MIN_HEIGHT_DIFFERENCE: f64 = 0.005;
/// Side-face azimuths of a mesh closer than this are one direction, radians (a quad face is
/// two hull triangles; a finely tessellated round side gives many nearly equal azimuths).
const AZIMUTH_TOLERANCE: f64 = 1e-3;
/// Exit points of the closing line closer than this are one contact (an edge), metres.
const CONTACT_TIE: f64 = 1e-7;

/// Top and side grasps of boxes, cylinders and convex meshes for a parallel-jaw gripper.
#[derive(Debug, Clone)]
pub struct SampleGrasp {
    gripper: ParallelGripper,
    directions: usize,
    cache: CanonicalCache,
}

/// A shape's grasps in its canonical orientation, in generation order.
#[derive(Debug, Clone, Default)]
struct CanonicalGrasps {
    top: Vec<Candidate>,
    side: Vec<Candidate>,
}

impl CanonicalGrasps {
    /// The box's whole list (its grasps are never turned).
    fn all(&self) -> Vec<Candidate> {
        self.top.iter().chain(&self.side).cloned().collect()
    }
}

/// A shape's kind and exact dimensions (a mesh's hull vertices, bit for bit).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum ShapeKey {
    Box([u64; 3]),
    Cylinder([u64; 2]),
    Mesh(Vec<u64>),
    Other,
}

impl ShapeKey {
    fn of(shape: &Shape) -> ShapeKey {
        match shape {
            Shape::Box { half_extents: he } => {
                ShapeKey::Box([he.x.to_bits(), he.y.to_bits(), he.z.to_bits()])
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => ShapeKey::Cylinder([radius.to_bits(), half_height.to_bits()]),
            Shape::ConvexMesh(mesh) => ShapeKey::Mesh(
                mesh.vertices()
                    .iter()
                    .flat_map(|v| v.coords.iter().map(|c| c.to_bits()))
                    .collect(),
            ),
            _ => ShapeKey::Other,
        }
    }
}

/// Most shapes remembered; a scene has a few dozen, so the bound only guards a long-lived
/// process fed ever new shapes.
const CACHED_SHAPES: usize = 1024;

/// Canonical grasps per shape, shared by clones of the stream and by rayon workers.
#[derive(Debug, Clone, Default)]
struct CanonicalCache(Arc<Mutex<HashMap<ShapeKey, Arc<CanonicalGrasps>>>>);

impl CanonicalCache {
    fn get(&self, key: &ShapeKey) -> Option<Arc<CanonicalGrasps>> {
        // A poisoned lock only means another thread panicked mid-insert of a complete value.
        let map = self.0.lock().unwrap_or_else(|e| e.into_inner());
        map.get(key).cloned()
    }

    fn insert(&self, key: ShapeKey, grasps: CanonicalGrasps) -> Arc<CanonicalGrasps> {
        let grasps = Arc::new(grasps);
        let mut map = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if map.len() >= CACHED_SHAPES {
            map.clear();
        }
        map.insert(key, grasps.clone());
        grasps
    }
}

impl SampleGrasp {
    /// Grasps for `gripper`; cylinders get `directions` top yaws and side azimuths (at least 1).
    pub fn new(gripper: ParallelGripper, directions: usize) -> Self {
        SampleGrasp {
            gripper,
            directions: directions.max(1),
            cache: CanonicalCache::default(),
        }
    }

    /// The gripper grasps are planned for.
    pub fn gripper(&self) -> &ParallelGripper {
        &self.gripper
    }

    /// Every grasp of `shape`, unranked, in generation order; `rng` turns the cylinder fan.
    pub fn candidates(&self, shape: &Shape, rng: &mut ChaCha8Rng) -> Vec<Candidate> {
        match shape {
            Shape::Box { .. } | Shape::ConvexMesh(_) => self.canonical(shape).all(),
            Shape::Cylinder { .. } => {
                let n = self.directions;
                let offset = rng.random_range(0.0..TAU / n as f64);
                let fan = self.canonical(shape);
                // An upright cylinder is symmetric about its axis: the grasps from azimuth θ
                // are those from azimuth 0 turned by θ, placement depth and all.
                let turned = |k: usize, family: &[Candidate]| {
                    let yaw = UnitQuaternion::from_axis_angle(
                        &Vector3::z_axis(),
                        offset + TAU * k as f64 / n as f64,
                    );
                    family
                        .iter()
                        .map(|c| {
                            let mut c = c.clone();
                            c.grasp.object_from_tcp = Pose::from_parts(
                                Translation3::from(
                                    yaw * c.grasp.object_from_tcp.translation.vector,
                                ),
                                yaw * c.grasp.object_from_tcp.rotation,
                            );
                            c
                        })
                        .collect::<Vec<_>>()
                };
                let mut out = Vec::with_capacity(n * (fan.top.len() + fan.side.len()));
                for k in 0..n {
                    out.extend(turned(k, &fan.top));
                }
                for k in 0..n {
                    out.extend(turned(k, &fan.side));
                }
                out
            }
            _ => Vec::new(),
        }
    }

    /// The grasps of `shape` in its canonical orientation (a cylinder's fan at azimuth 0),
    /// computed once per shape: placing each takes a dozen exact intersection tests, and the
    /// same objects are grasped in every hypothetical state of every decision.
    fn canonical(&self, shape: &Shape) -> Arc<CanonicalGrasps> {
        let key = ShapeKey::of(shape);
        if let Some(hit) = self.cache.get(&key) {
            return hit;
        }
        let mut fan = CanonicalGrasps::default();
        let centre = Vector3::zeros();
        match shape {
            Shape::Box { half_extents: he } => {
                for (closing, half_width) in [(Vector3::x(), he.x), (Vector3::y(), he.y)] {
                    for sign in [1.0, -1.0] {
                        let closing = closing * sign;
                        self.top(shape, centre, closing, 2.0 * half_width, &mut fan.top);
                    }
                }
                for (face, half_width) in [
                    (Vector3::x(), he.y),
                    (-Vector3::x(), he.y),
                    (Vector3::y(), he.x),
                    (-Vector3::y(), he.x),
                ] {
                    self.side_family(shape, centre, face, 2.0 * half_width, he.z, &mut fan.side);
                }
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                self.top(shape, centre, Vector3::x(), 2.0 * radius, &mut fan.top);
                self.side_family(
                    shape,
                    centre,
                    Vector3::x(),
                    2.0 * radius,
                    *half_height,
                    &mut fan.side,
                );
            }
            Shape::ConvexMesh(mesh) => {
                let bounds = mesh.local_aabb();
                let centre = bounds.center().coords;
                let half_height = 0.5 * (bounds.maxs.z - bounds.mins.z);
                let faces = self.side_face_directions(mesh);
                // Top grasps close along each face direction's line, once per line.
                let mut lines: Vec<Vector3<f64>> = Vec::with_capacity(faces.len());
                for face in &faces {
                    if !lines
                        .iter()
                        .any(|l| l.cross(face).norm() < AZIMUTH_TOLERANCE)
                    {
                        lines.push(*face);
                    }
                }
                for line in lines {
                    for sign in [1.0, -1.0] {
                        let closing = line * sign;
                        let width = mesh.extent_along(&closing);
                        self.top(shape, centre, closing, width, &mut fan.top);
                    }
                }
                for face in faces {
                    let width = mesh.extent_along(&Vector3::z().cross(&face));
                    self.side_family(shape, centre, face, width, half_height, &mut fan.side);
                }
            }
            _ => {}
        }
        self.cache.insert(key, fan)
    }

    /// Horizontal approach directions into a mesh's side faces: the reversed horizontal part
    /// of each outward face normal steep enough for the pads to hold on it when closing
    /// horizontally along it, one per distinct azimuth, at most twice the cylinder fan's
    /// count (evenly picked from a finely tessellated side).
    fn side_face_directions(&self, mesh: &ConvexMesh) -> Vec<Vector3<f64>> {
        let cone = self.friction_cone_cosine();
        let mut azimuths: Vec<f64> = mesh
            .planes()
            .iter()
            .filter(|(n, _)| n.x.hypot(n.y) >= cone)
            .map(|(n, _)| (-n.y).atan2(-n.x))
            .collect();
        azimuths.sort_by(f64::total_cmp);
        azimuths.dedup_by(|a, b| (*a - *b).abs() < AZIMUTH_TOLERANCE);
        if let (Some(&first), Some(&last)) = (azimuths.first(), azimuths.last())
            && azimuths.len() > 1
            && first + TAU - last < AZIMUTH_TOLERANCE
        {
            azimuths.pop();
        }
        let most = 2 * self.directions;
        if azimuths.len() > most {
            let n = azimuths.len();
            azimuths = (0..most).map(|k| azimuths[k * n / most]).collect();
        }
        azimuths
            .into_iter()
            .map(|a| Vector3::new(a.cos(), a.sin(), 0.0))
            .collect()
    }

    /// Cosine of the friction cone's half-angle, `cos(atan(μ))`.
    fn friction_cone_cosine(&self) -> f64 {
        let mu = self.gripper.friction.max(0.0);
        1.0 / (1.0 + mu * mu).sqrt()
    }

    /// Whether pads closing along `closing` through `tcp` both meet the surface within the
    /// friction cone. Box and cylinder grasps close across parallel faces or through the axis
    /// by construction; a mesh's contacts are the faces where the closing line leaves it.
    fn holds_by_friction(&self, shape: &Shape, tcp: &Point3<f64>, closing: &Vector3<f64>) -> bool {
        let Shape::ConvexMesh(mesh) = shape else {
            return true;
        };
        let cone = self.friction_cone_cosine();
        [*closing, -*closing]
            .iter()
            .all(|dir| contact_alignment(mesh, tcp, dir).is_some_and(|cos| cos >= cone - 1e-9))
    }

    /// A grasp from above closing along `closing`, on the vertical line through `centre`.
    fn top(
        &self,
        shape: &Shape,
        centre: Vector3<f64>,
        closing: Vector3<f64>,
        width: f64,
        out: &mut Vec<Candidate>,
    ) {
        if !self.gripper.fits(width) {
            return;
        }
        out.extend(self.placed(
            shape,
            centre,
            -Vector3::z(),
            closing,
            width,
            GraspKind::Top,
            0.0,
        ));
    }

    /// Side grasps approaching along the horizontal `face` direction (pointing into the
    /// object), closing across it: horizontal at both heights (about `centre`), then tilted,
    /// each with both palm sides.
    #[allow(clippy::too_many_arguments)]
    fn side_family(
        &self,
        shape: &Shape,
        centre: Vector3<f64>,
        face: Vector3<f64>,
        width: f64,
        half_height: f64,
        out: &mut Vec<Candidate>,
    ) {
        if !self.gripper.fits(width) {
            return;
        }
        let closing = Vector3::z().cross(&face);
        let high = half_height - self.gripper.side_grasp_top_margin;
        let mut levels = Vec::with_capacity(2);
        if high >= MIN_HEIGHT_DIFFERENCE {
            levels.push((high, HIGH_SIDE_BONUS));
        }
        levels.push((0.0, 0.0));
        let mut family = |reference: Vector3<f64>, approach: Vector3<f64>, bonus: f64| {
            for sign in [1.0, -1.0] {
                out.extend(self.placed(
                    shape,
                    reference,
                    approach,
                    closing * sign,
                    width,
                    GraspKind::Side,
                    bonus,
                ));
            }
        };
        for &(height, bonus) in &levels {
            family(centre + Vector3::z() * height, face, bonus);
        }
        let tilt_height = high.max(0.0);
        for (degrees, bonus) in TILTS {
            let tilt = degrees.to_radians();
            let approach = face * tilt.cos() - Vector3::z() * tilt.sin();
            family(centre + Vector3::z() * tilt_height, approach, bonus);
        }
    }

    /// The grasp with approach `approach` and finger axis `closing` whose TCP lies on the
    /// line through `reference` along the approach, as deep in the object as the palm allows;
    /// `None` when the TCP would then lie outside the object.
    #[allow(clippy::too_many_arguments)]
    fn placed(
        &self,
        shape: &Shape,
        reference: Vector3<f64>,
        approach: Vector3<f64>,
        closing: Vector3<f64>,
        width: f64,
        kind: GraspKind,
        bonus: f64,
    ) -> Option<Candidate> {
        let x = closing.cross(&approach);
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::from_columns(&[x, closing, approach]),
        ));
        let tcp_at =
            |back: f64| Pose::from_parts(Translation3::from(reference - approach * back), rotation);
        // The grown palm and the object converted for parry once, not once per test: the
        // same test as `shapes_intersect` (an AABB rejection, then parry's intersection).
        let (palm, _) = self
            .gripper
            .palm_grown_at(&Pose::identity(), self.gripper.palm_clearance);
        let (palm_parry, shape_parry) = (shape_to_parry(&palm), shape_to_parry(shape));
        let shape_aabb = shape.aabb(&Pose::identity());
        let shape_pose = shape_parry.world_pose(&Pose::identity());
        let clear = |back: f64| {
            let (_, palm_pose) = self
                .gripper
                .palm_grown_at(&tcp_at(back), self.gripper.palm_clearance);
            if !palm.aabb(&palm_pose).loosened(1e-6).intersects(&shape_aabb) {
                return true;
            }
            parry3d::query::intersection_test(
                &palm_parry.world_pose(&palm_pose),
                &*palm_parry.shape,
                &shape_pose,
                &*shape_parry.shape,
            )
            .is_ok_and(|i| !i.intersecting)
        };
        // The palm overlaps the object over one interval of back-off distances (both are
        // convex), so the smallest clear distance is where the palm, swept from a clear
        // back-off towards the object, first touches it. parry's cast finds it roughly; a
        // bisection with the exact test then brackets it below a micrometre, as one over the
        // whole range would, in a third of the steps.
        let back = if clear(0.0) {
            0.0
        } else {
            let far = shape.bounding_radius()
                + self.gripper.palm_center.norm()
                + self.gripper.palm_half_extents.norm()
                + self.gripper.palm_clearance;
            if !clear(far) {
                return None;
            }
            let (_, far_palm) = self
                .gripper
                .palm_grown_at(&tcp_at(far), self.gripper.palm_clearance);
            let swept = parry3d::query::cast_shapes(
                &palm_parry.world_pose(&far_palm),
                vector_to_parry(&approach),
                &*palm_parry.shape,
                &shape_pose,
                vector_to_parry(&Vector3::zeros()),
                &*shape_parry.shape,
                parry3d::query::ShapeCastOptions::with_max_time_of_impact(far as f32),
            );
            // Clear distances form one interval ending at `far`, so the exact test at either
            // side of the cast's contact says which part of the range holds the boundary:
            // usually the tenth of a millimetre around it.
            let (mut lo, mut hi) = match swept {
                Ok(Some(hit)) => {
                    let touch = far - f64::from(hit.time_of_impact);
                    let lo = (touch - CAST_BRACKET).max(0.0);
                    let hi = (touch + CAST_BRACKET).min(far);
                    if clear(lo) {
                        (0.0, lo)
                    } else if clear(hi) {
                        (lo, hi)
                    } else {
                        (hi, far)
                    }
                }
                _ => (0.0, far),
            };
            for _ in 0..PLACEMENT_STEPS {
                if hi - lo <= PLACEMENT_BRACKET {
                    break;
                }
                let mid = 0.5 * (lo + hi);
                if clear(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        };
        let object_from_tcp = tcp_at(back);
        let tcp = Point3::from(object_from_tcp.translation.vector);
        if signed_distance_local(shape, &tcp).0 > 0.0
            || !self.holds_by_friction(shape, &tcp, &closing)
        {
            return None;
        }
        Some(Candidate {
            grasp: Grasp {
                object_from_tcp,
                approach_distance: self.gripper.approach_distance,
                width,
                kind,
            },
            bonus,
        })
    }

    /// The candidates of the object at `object_pose` sorted best first (see the module docs);
    /// `world` (when given) demotes grasps whose palm collides with bodies other than
    /// `object` to the end, in their order.
    pub fn ranked(
        &self,
        candidates: Vec<Candidate>,
        object_pose: &Pose,
        robot_base: &Point3<f64>,
        world: Option<(&CollisionWorld, ObjectId)>,
    ) -> Vec<Grasp> {
        let order = self.by_score(candidates, object_pose, robot_base);
        match world {
            Some((world, object)) => {
                self.palm_free_first(order, world, object, object_pose, usize::MAX)
            }
            None => order,
        }
    }

    /// The candidates sorted by score alone, best first (ties keep the generation order).
    fn by_score(
        &self,
        candidates: Vec<Candidate>,
        object_pose: &Pose,
        robot_base: &Point3<f64>,
    ) -> Vec<Grasp> {
        let to_object = object_pose.translation.vector - robot_base.coords;
        let facing = Vector3::new(to_object.x, to_object.y, 0.0).try_normalize(1e-9);
        let mut scored: Vec<(f64, usize, Grasp)> = candidates
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                let score = match c.grasp.kind {
                    GraspKind::Top => TOP_GRASP_SCORE,
                    GraspKind::Side => {
                        let approach =
                            object_pose.rotation * c.grasp.object_from_tcp.rotation * Vector3::z();
                        let horizontal = Vector3::new(approach.x, approach.y, 0.0);
                        match (facing, horizontal.try_normalize(1e-9)) {
                            (Some(f), Some(h)) => f.dot(&h),
                            _ => 0.0,
                        }
                    }
                };
                (score + c.bonus, i, c.grasp)
            })
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        scored.into_iter().map(|(_, _, g)| g).collect()
    }

    /// The first `wanted` grasps of `order` once those whose palm collides are moved to the
    /// end: palms are tested only until `wanted` free grasps are found, since the colliding
    /// ones can then no longer make the cut.
    fn palm_free_first(
        &self,
        order: Vec<Grasp>,
        world: &CollisionWorld,
        object: ObjectId,
        object_pose: &Pose,
        wanted: usize,
    ) -> Vec<Grasp> {
        let mut free = Vec::with_capacity(wanted.min(order.len()));
        let mut blocked = Vec::new();
        for grasp in order {
            if free.len() == wanted {
                break;
            }
            if self.palm_collides(world, object, object_pose, &grasp) {
                blocked.push(grasp);
            } else {
                free.push(grasp);
            }
        }
        let room = wanted - free.len();
        free.extend(blocked.into_iter().take(room));
        free
    }

    fn palm_collides(
        &self,
        world: &CollisionWorld,
        object: ObjectId,
        object_pose: &Pose,
        grasp: &Grasp,
    ) -> bool {
        let tcp = object_pose * grasp.object_from_tcp;
        let backed_off = tcp * Translation3::new(0.0, 0.0, -grasp.approach_distance);
        [tcp, backed_off].iter().any(|pose| {
            let (palm, palm_pose) = self.gripper.palm_at(pose);
            world.shape_collides(&palm, &palm_pose, &[object])
        })
    }
}

impl Default for SampleGrasp {
    /// The Panda hand, eight directions per cylinder fan (45° apart).
    fn default() -> Self {
        SampleGrasp::new(ParallelGripper::panda(), 8)
    }
}

/// A generated grasp before ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The grasp.
    pub grasp: Grasp,
    /// Its ranking bonus within its family (see the module docs).
    pub bonus: f64,
}

struct GraspInstance {
    grasps: std::vec::IntoIter<Grasp>,
}

impl StreamInstance for GraspInstance {
    fn next(&mut self, _ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        Ok(self
            .grasps
            .next()
            .map(|g| StreamOutput::one(Value::Grasp(g))))
    }
}

impl Stream for SampleGrasp {
    fn name(&self) -> &str {
        NAME
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Sampler
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(1, 1)
    }

    fn description(&self) -> &str {
        "top and side grasps of a box, cylinder or convex mesh for a parallel gripper, best first"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        let grasps = self.best(inputs, ctx, usize::MAX)?;
        Ok(Box::new(GraspInstance {
            grasps: grasps.into_iter(),
        }))
    }

    /// The first `max_outputs` grasps, as an instance would give them, with only as many
    /// palms tested as it takes to find them.
    fn call(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        Ok(self
            .best(inputs, ctx, max_outputs)?
            .into_iter()
            .map(|g| StreamOutput::one(Value::Grasp(g)))
            .collect())
    }
}

impl SampleGrasp {
    /// The first `wanted` grasps of the object named by `inputs`, ranked in the context's
    /// scene (see the module docs).
    fn best(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        wanted: usize,
    ) -> Result<Vec<Grasp>, StreamError> {
        let scene = inputs::scene(NAME, ctx)?;
        let object = inputs::scene_object(NAME, scene, inputs, 0)?;
        let shape = object.shape();
        if !matches!(
            shape,
            Shape::Box { .. } | Shape::Cylinder { .. } | Shape::ConvexMesh(_)
        ) {
            return Err(StreamError::failed(
                NAME,
                format!(
                    "object `{}` is a {}; grasps are modelled for boxes, cylinders and meshes",
                    object.name(),
                    shape.kind_name()
                ),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(call_seed(ctx.seed, NAME, inputs));
        let candidates = self.candidates(shape, &mut rng);
        if candidates.is_empty() {
            return Err(StreamError::failed(
                NAME,
                format!(
                    "object `{}` is wider than the gripper opens on every side (at most {:.3} m)",
                    object.name(),
                    self.gripper.max_width()
                ),
            ));
        }
        // Grasps live in the object's frame and hold wherever it goes; only their order
        // depends on where it stands now.
        let base = ctx
            .robot
            .map_or(*scene.robot_base(), |r| r.world_from_base)
            .translation
            .vector;
        let world = inputs::collision_world(NAME, ctx)?;
        let order = self.by_score(candidates, object.pose(), &Point3::from(base));
        Ok(self.palm_free_first(order, &world, object.id(), object.pose(), wanted))
    }
}

/// Where the ray from `inside` along the unit `dir` leaves the mesh, the cosine between the
/// face's outward normal and `dir` (the best of the faces meeting there, at an edge); `None`
/// when the point is not inside.
fn contact_alignment(mesh: &ConvexMesh, inside: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
    let exits: Vec<(f64, f64)> = mesh
        .planes()
        .iter()
        .filter_map(|(n, d)| {
            let along = n.dot(dir);
            (along > 1e-12).then(|| ((d - n.dot(&inside.coords)) / along, along))
        })
        .collect();
    let first = exits.iter().map(|&(t, _)| t).fold(f64::INFINITY, f64::min);
    if !first.is_finite() || first < -CONTACT_TIE {
        return None;
    }
    exits
        .iter()
        .filter(|&&(t, _)| t <= first + CONTACT_TIE)
        .map(|&(_, along)| along)
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rng() -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(3)
    }

    #[test]
    fn tcp_frames_are_right_handed_and_approach_into_the_object() {
        let sampler = SampleGrasp::default();
        let shape = Shape::cuboid(0.05, 0.06, 0.12);
        for c in sampler.candidates(&shape, &mut rng()) {
            let pose = c.grasp.object_from_tcp;
            let rotation = pose.rotation.to_rotation_matrix();
            assert!((rotation.matrix().determinant() - 1.0).abs() < 1e-9);
            // The approach axis points from the TCP towards the object's centre or along it.
            let approach = pose.rotation * Vector3::z();
            let to_centre = -pose.translation.vector;
            assert!(approach.dot(&to_centre) >= -1e-12, "{c:?}");
            // The TCP lies inside the object's box (the fingers straddle it).
            let t = pose.translation.vector;
            assert!(t.x.abs() <= 0.025 + 1e-12 && t.y.abs() <= 0.03 + 1e-12);
            assert!(t.z.abs() <= 0.06 + 1e-12);
        }
    }

    fn mesh(points: &[[f64; 3]]) -> Shape {
        let points: Vec<Point3<f64>> = points.iter().map(|&p| Point3::from(p)).collect();
        Shape::ConvexMesh(ConvexMesh::from_points(&points).unwrap())
    }

    /// A square pyramid, base `base` wide at z = −height/2, apex at +height/2.
    fn pyramid(base: f64, height: f64) -> Shape {
        let (b, h) = (base / 2.0, height / 2.0);
        mesh(&[
            [b, b, -h],
            [-b, b, -h],
            [-b, -b, -h],
            [b, -b, -h],
            [0.0, 0.0, h],
        ])
    }

    #[test]
    fn regression_pyramids_had_no_grasp() {
        let sampler = SampleGrasp::default();
        // The semantic study's target: a 5 cm base, 6.5 cm tall.
        let shape = pyramid(0.05, 0.065);
        let candidates = sampler.candidates(&shape, &mut rng());
        let top = candidates.iter().filter(|c| c.grasp.kind == GraspKind::Top);
        assert_eq!(top.count(), 4, "two lines, both finger orders");
        // And four faces × (2 horizontal heights + 3 tilts) × both palm sides.
        assert_eq!(candidates.len(), 4 + 40);
        assert!(
            candidates
                .iter()
                .any(|c| c.grasp.kind == GraspKind::Side && is_horizontal(&c.grasp))
        );
        let Shape::ConvexMesh(m) = &shape else {
            unreachable!()
        };
        let cone = sampler.friction_cone_cosine();
        for c in &candidates {
            let tcp = Point3::from(c.grasp.object_from_tcp.translation.vector);
            assert!(signed_distance_local(&shape, &tcp).0 <= 0.0, "{c:?}");
            let closing = c.grasp.object_from_tcp.rotation * Vector3::y();
            for dir in [closing, -closing] {
                assert!(contact_alignment(m, &tcp, &dir).unwrap() >= cone - 1e-9);
            }
            assert!(
                (c.grasp.width - 0.05).abs() < 1e-6,
                "across the base: {c:?}"
            );
        }
        // The same pyramid, 10 % larger, is a different shape with its own grasps.
        let bigger = sampler.candidates(&pyramid(0.055, 0.0715), &mut rng());
        assert_eq!(bigger.len(), candidates.len());
        assert_ne!(bigger[0], candidates[0]);
    }

    #[test]
    fn squat_pyramids_slip_out_of_the_fingers() {
        let sampler = SampleGrasp::default();
        // Faces 63° off vertical: far outside the pads' friction cone (26.6° at μ = 0.5).
        assert!(
            sampler
                .candidates(&pyramid(0.05, 0.025), &mut rng())
                .is_empty()
        );
        let grippy = SampleGrasp::new(
            ParallelGripper {
                friction: 2.5,
                ..ParallelGripper::panda()
            },
            8,
        );
        assert!(
            !grippy
                .candidates(&pyramid(0.05, 0.025), &mut rng())
                .is_empty()
        );
    }

    #[test]
    fn a_box_given_as_a_mesh_is_grasped_as_the_box() {
        let sampler = SampleGrasp::default();
        let (x, y, z) = (0.025, 0.03, 0.06);
        let corners: Vec<[f64; 3]> = (0..8)
            .map(|i| {
                let s = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
                [s(1) * x, s(2) * y, s(4) * z]
            })
            .collect();
        let as_mesh = sampler.candidates(&mesh(&corners), &mut rng());
        let as_box = sampler.candidates(&Shape::cuboid(0.05, 0.06, 0.12), &mut rng());
        assert_eq!(as_mesh.len(), as_box.len());
        // Hull vertices and the palm test pass through parry's single precision: equal to
        // within a tenth of a millimetre.
        for b in &as_box {
            assert!(
                as_mesh.iter().any(|m| m.grasp.kind == b.grasp.kind
                    && (m.grasp.width - b.grasp.width).abs() < 1e-6
                    && (m.grasp.object_from_tcp.translation.vector
                        - b.grasp.object_from_tcp.translation.vector)
                        .norm()
                        < 1e-4
                    && m.grasp
                        .object_from_tcp
                        .rotation
                        .angle_to(&b.grasp.object_from_tcp.rotation)
                        < 1e-6),
                "{b:?}"
            );
        }
    }

    fn is_horizontal(g: &Grasp) -> bool {
        (g.object_from_tcp.rotation * Vector3::z()).z.abs() < 1e-9
    }

    #[test]
    fn box_widths_follow_the_closing_axis() {
        let sampler = SampleGrasp::default();
        // 0.05 across x fits, 0.09 across y does not: only grasps closing along x remain.
        let shape = Shape::cuboid(0.05, 0.09, 0.12);
        let candidates = sampler.candidates(&shape, &mut rng());
        for c in &candidates {
            assert!((c.grasp.width - 0.05).abs() < 1e-12, "{c:?}");
            let closing = c.grasp.object_from_tcp.rotation * Vector3::y();
            assert!(closing.x.abs() > 1.0 - 1e-9, "{closing:?}");
        }
        // 2 top grasps (both finger orders); horizontal side grasps on the two ±y faces at
        // 2 heights × 2 palm sides; tilted ones where the TCP still ends inside the box.
        let top = candidates
            .iter()
            .filter(|c| c.grasp.kind == GraspKind::Top)
            .count();
        let level = candidates
            .iter()
            .filter(|c| c.grasp.kind == GraspKind::Side && is_horizontal(&c.grasp))
            .count();
        assert_eq!((top, level), (2, 8));
        assert!(candidates.len() > 10 && candidates.len() <= 10 + 2 * 3 * 2);
    }

    #[test]
    fn grasps_stop_short_of_the_palm() {
        let sampler = SampleGrasp::default();
        let gripper = sampler.gripper().clone();
        for shape in [Shape::cuboid(0.05, 0.06, 0.12), Shape::cylinder(0.066, 0.1)] {
            for c in sampler.candidates(&shape, &mut rng()) {
                let (palm, pose) = gripper.palm_at(&c.grasp.object_from_tcp);
                assert_eq!(
                    shapes_intersect(&palm, &pose, &shape, &Pose::identity()),
                    Some(false),
                    "{c:?}"
                );
                // No deeper than needed: 1 mm further in, the clearance is violated.
                let deeper = c.grasp.object_from_tcp * Translation3::new(0.0, 0.0, 0.001);
                let (grown, pose) = gripper.palm_grown_at(&deeper, gripper.palm_clearance);
                let flush = shapes_intersect(&grown, &pose, &shape, &Pose::identity());
                // (Unless the TCP could stay on the reference point, on the object's axis.)
                let t = c.grasp.object_from_tcp.translation.vector;
                let on_reference = t.x.abs() < 1e-12
                    && t.y.abs() < 1e-12
                    && (c.grasp.kind == GraspKind::Side || t.z.abs() < 1e-12);
                assert!(flush == Some(true) || on_reference, "{c:?}");
            }
        }
    }

    #[test]
    fn too_wide_objects_have_no_grasp() {
        let sampler = SampleGrasp::default();
        assert!(
            sampler
                .candidates(&Shape::cylinder(0.08, 0.1), &mut rng())
                .is_empty()
        );
        assert!(
            sampler
                .candidates(&Shape::Sphere { radius: 0.02 }, &mut rng())
                .is_empty()
        );
    }

    #[test]
    fn cylinder_fan_turns_with_the_seed() {
        let sampler = SampleGrasp::default();
        let shape = Shape::cylinder(0.066, 0.1);
        let a = sampler.candidates(&shape, &mut ChaCha8Rng::seed_from_u64(1));
        let b = sampler.candidates(&shape, &mut ChaCha8Rng::seed_from_u64(1));
        let c = sampler.candidates(&shape, &mut ChaCha8Rng::seed_from_u64(2));
        assert_eq!(a, b);
        assert_ne!(a, c);
        // 8 top; 8 azimuths × 2 heights × 2 palm sides horizontally, and tilted ones.
        assert_eq!(
            a.iter().filter(|c| c.grasp.kind == GraspKind::Top).count(),
            8
        );
        assert_eq!(a.iter().filter(|c| is_horizontal(&c.grasp)).count(), 32);
        assert!(a.len() > 40, "{}", a.len());
        // Neighbouring top grasps are 45° apart about the axis.
        let closing = |g: &Grasp| g.object_from_tcp.rotation * Vector3::y();
        let angle = closing(&a[0].grasp).angle(&closing(&a[1].grasp));
        assert!((angle - PI / 4.0).abs() < 1e-9, "{angle}");
    }

    #[test]
    fn turned_cylinder_grasps_match_grasps_placed_at_their_azimuth() {
        let sampler = SampleGrasp::default();
        let shape = Shape::cylinder(0.03, 0.06);
        let fan = sampler.candidates(&shape, &mut ChaCha8Rng::seed_from_u64(7));
        // The same draw of the fan's offset, then every side grasp placed directly.
        let offset = ChaCha8Rng::seed_from_u64(7).random_range(0.0..TAU / 8.0);
        let mut direct = Vec::new();
        for k in 0..8 {
            let angle = offset + TAU * k as f64 / 8.0;
            let face = Vector3::new(angle.cos(), angle.sin(), 0.0);
            sampler.side_family(&shape, Vector3::zeros(), face, 0.03, 0.03, &mut direct);
        }
        let turned: Vec<&Candidate> = fan
            .iter()
            .filter(|c| c.grasp.kind == GraspKind::Side)
            .collect();
        assert_eq!(turned.len(), direct.len());
        for (t, d) in turned.iter().zip(&direct) {
            let (a, b) = (&t.grasp.object_from_tcp, &d.grasp.object_from_tcp);
            // parry tests the palm in f32 and GJK stops within its own tolerance: depths
            // found at different azimuths agree to a few hundredths of a millimetre.
            assert!(
                (a.translation.vector - b.translation.vector).norm() < 1e-4,
                "{:e}",
                (a.translation.vector - b.translation.vector).norm()
            );
            assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
            assert_eq!(t.bonus, d.bonus);
        }
    }

    #[test]
    fn remembered_grasps_equal_a_fresh_samplers() {
        let warm = SampleGrasp::default();
        for shape in [
            Shape::cylinder(0.033, 0.05),
            Shape::cuboid(0.02, 0.03, 0.06),
        ] {
            let first = warm.candidates(&shape, &mut rng());
            let again = warm.candidates(&shape, &mut rng());
            let fresh = SampleGrasp::default().candidates(&shape, &mut rng());
            assert!(!first.is_empty());
            assert_eq!(first, again);
            assert_eq!(first, fresh);
        }
    }

    #[test]
    fn ranking_prefers_approaches_facing_away_from_the_base() {
        let sampler = SampleGrasp::default();
        let shape = Shape::cuboid(0.05, 0.05, 0.12);
        let candidates = sampler.candidates(&shape, &mut rng());
        // Object 0.6 m in front of the base along +x.
        let pose = Pose::translation(0.6, 0.0, 0.5);
        let ranked = sampler.ranked(candidates, &pose, &Point3::origin(), None);
        let first = &ranked[0];
        assert_eq!(first.kind, GraspKind::Side);
        let approach = first.object_from_tcp.rotation * Vector3::z();
        assert!((approach - Vector3::x()).norm() < 1e-9, "{approach:?}");
        // The grasp from behind (approach −x) is ranked last among side grasps.
        let last = ranked.last().unwrap();
        let approach = last.object_from_tcp.rotation * Vector3::z();
        assert!((approach + Vector3::x()).norm() < 1e-9, "{approach:?}");
    }
}
