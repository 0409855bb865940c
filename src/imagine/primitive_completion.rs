//! Primitive completion: a box or a cylinder fitted to each segment of the depth image, its
//! hidden back completed, standing on the support below it. No object models are used.
//!
//! Per segment (at least [`PrimitiveCompletionConfig::min_segment_points`] pixels):
//! - back-project the pixels to world points;
//! - box: the minimum-area rectangle of the points' horizontal footprint; cylinder: a circle
//!   fitted to the points on the side wall and the rim of the top; both rise from the support
//!   surface below to the highest point. The one whose surface lies closer to the points (RMS
//!   signed distance) is kept;
//! - completion: a cylinder is a full circle; a box whose back was not seen (its top is not
//!   visible, or the image edge above it is an occlusion rather than a silhouette) is extended
//!   away from the camera to at least its visible width, but not past the support's edge;
//! - nothing shrinks below the visible points.
//!
//! Objects keep their segmentation label as id, and the prior scene's name, label and colour
//! where it knows the id.

use std::collections::BTreeSet;

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::exec::Observation;
use crate::geometry::{Colour, ObjectId, Pose, Scene, SceneObject, Shape, SupportSurface};
use crate::render::Segmentation;

use super::error::ImagineError;
use super::imagination::{Imagination, ImaginationInput, ImaginedScene, Provenance};
use super::memory::SceneMemory;
use super::planar_fit::{Rectangle, convex_hull, fit_circle, hull_edge_rectangles};
use super::registration::surface_rms;
use super::segment_points::{SegmentPoints, check_sizes, segment_points};
use super::support_lookup::{support_below, surface_height};
use super::unknown_space::UnknownSpaceConfig;

/// Points within this of the highest one belong to the top face, metres.
const TOP_BAND: f64 = 0.003;
/// Points this far below the highest one lie on the side wall, metres.
const SIDE_BAND: f64 = 0.005;
/// A depth step larger than this across a segment's edge is a silhouette, metres.
const SILHOUETTE_STEP: f64 = 0.01;
/// Share of the far end's edge pixels that must be outline for the back to count as seen.
const SILHOUETTE_SHARE: f64 = 0.6;
/// Visible points must recede this far from the camera for a box's back to count as seen.
const MIN_VISIBLE_DEPTH: f64 = 0.01;
/// Points this close to the farthest visible one form the far end, metres.
const FAR_END_BAND: f64 = 0.005;
/// Points used to choose a box's orientation at most.
const SELECTION_POINTS: usize = 500;
/// Plausible cylinder radii, metres.
const RADIUS_RANGE: (f64, f64) = (0.003, 0.5);

/// Settings of [`PrimitiveCompletion`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimitiveCompletionConfig {
    /// Segments with fewer pixels are skipped (default 10).
    pub min_segment_points: usize,
    /// The unknown-space grids.
    pub unknown_space: UnknownSpaceConfig,
}

impl Default for PrimitiveCompletionConfig {
    fn default() -> Self {
        Self {
            min_segment_points: 10,
            unknown_space: UnknownSpaceConfig::default(),
        }
    }
}

/// Which primitive a segment was completed into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PrimitiveKind {
    /// An upright box.
    Box,
    /// An upright cylinder.
    Cylinder,
}

/// One segment's completed primitive.
#[derive(Clone, Debug, PartialEq)]
pub struct CompletedPrimitive {
    /// Box or cylinder.
    pub kind: PrimitiveKind,
    /// The shape (local frame centred, standing along local z).
    pub shape: Shape,
    /// World pose of its centre.
    pub pose: Pose,
    /// RMS distance of the segment's points to the fitted (uncompleted) primitive, metres.
    pub residual: f64,
    /// Whether the box's back was extended beyond what was seen (always false for cylinders,
    /// whose back is the circle's).
    pub back_completed: bool,
    /// The support surface it stands on, if one lies below it.
    pub support: Option<String>,
}

/// Fits and completes the primitive of one segment: `segment` holds its pixels and points,
/// `id` its label in `segmentation`, `surfaces` the supports it may stand on.
pub fn complete_segment(
    observation: &Observation,
    segmentation: &Segmentation,
    id: ObjectId,
    segment: &SegmentPoints,
    surfaces: &[SupportSurface],
) -> Option<CompletedPrimitive> {
    let points = &segment.points;
    let first = points.first()?;
    let top = points.iter().map(|p| p.z).fold(first.z, f64::max);
    let lowest = points.iter().map(|p| p.z).fold(first.z, f64::min);
    let support = support_below(surfaces, points);
    let base = support.map_or(lowest, |s| surface_height(s).min(lowest));
    let height = top - base;
    if !(height.is_finite() && height > 1e-4) {
        return None;
    }
    let footprint: Vec<Vector2<f64>> = points.iter().map(|p| p.xy().coords).collect();
    let eye = observation.camera.eye();
    let boxed = fit_box(points, &footprint, base, height);
    let cylinder = fit_cylinder(points, top, base, height, &eye);
    let chosen = match (boxed, cylinder) {
        (Some(b), Some(c)) => {
            if c.residual < b.residual {
                Choice::Cylinder(c)
            } else {
                Choice::Box(b)
            }
        }
        (Some(b), None) => Choice::Box(b),
        (None, Some(c)) => Choice::Cylinder(c),
        (None, None) => return None,
    };
    let support_name = support.map(|s| s.name.clone());
    Some(match chosen {
        Choice::Cylinder(c) => CompletedPrimitive {
            kind: PrimitiveKind::Cylinder,
            shape: c.shape,
            pose: c.pose,
            residual: c.residual,
            back_completed: false,
            support: support_name,
        },
        Choice::Box(b) => {
            let back_seen = back_is_seen(&b.rect, &eye, observation, segmentation, id, segment);
            let (rect, back_completed) = if back_seen {
                (b.rect, false)
            } else {
                complete_box_back(&b.rect, &eye, support)
            };
            let (shape, pose) = upright_box(&rect, base, height);
            CompletedPrimitive {
                kind: PrimitiveKind::Box,
                shape,
                pose,
                residual: b.residual,
                back_completed,
                support: support_name,
            }
        }
    })
}

enum Choice {
    Box(BoxFit),
    Cylinder(CylinderFit),
}

struct BoxFit {
    rect: Rectangle,
    residual: f64,
}

struct CylinderFit {
    shape: Shape,
    pose: Pose,
    residual: f64,
}

/// The box over the footprint whose faces the points lie on best. Each hull edge gives a
/// candidate orientation; the minimum-area one alone is ambiguous for partial views (a seen
/// corner's triangle has the same area along all three edges).
fn fit_box(
    points: &[Point3<f64>],
    footprint: &[Vector2<f64>],
    base: f64,
    height: f64,
) -> Option<BoxFit> {
    let stride = points.len().div_ceil(SELECTION_POINTS).max(1);
    let sample: Vec<Point3<f64>> = points.iter().step_by(stride).copied().collect();
    let best = hull_edge_rectangles(footprint)
        .into_iter()
        .map(|rect| {
            let (shape, pose) = upright_box(&rect, base, height);
            let area = 4.0 * rect.half_extents.x * rect.half_extents.y;
            (surface_rms(&shape, &pose, &sample), area, rect)
        })
        .min_by(|a, b| {
            // Residuals within a millimetre are a tie, settled by the smaller area.
            let (ra, rb) = ((a.0 * 1e3).round(), (b.0 * 1e3).round());
            ra.total_cmp(&rb).then(a.1.total_cmp(&b.1))
        })?;
    let rect = best.2;
    let (shape, pose) = upright_box(&rect, base, height);
    Some(BoxFit {
        rect,
        residual: surface_rms(&shape, &pose, points),
    })
}

/// The box standing on `base` over `rect`, `height` tall.
fn upright_box(rect: &Rectangle, base: f64, height: f64) -> (Shape, Pose) {
    let shape = Shape::Box {
        half_extents: Vector3::new(rect.half_extents.x, rect.half_extents.y, height * 0.5),
    };
    let pose = Pose::from_parts(
        Translation3::new(rect.center.x, rect.center.y, base + height * 0.5),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rect.angle),
    );
    (shape, pose)
}

fn fit_cylinder(
    points: &[Point3<f64>],
    top: f64,
    base: f64,
    height: f64,
    eye: &Point3<f64>,
) -> Option<CylinderFit> {
    // The side wall lies on the circle; of the top face only its rim does.
    let mut on_circle: Vec<Vector2<f64>> = points
        .iter()
        .filter(|p| p.z < top - SIDE_BAND)
        .map(|p| p.xy().coords)
        .collect();
    let top_face: Vec<Vector2<f64>> = points
        .iter()
        .filter(|p| p.z >= top - TOP_BAND)
        .map(|p| p.xy().coords)
        .collect();
    if top_face.len() >= 3 {
        on_circle.extend(convex_hull(&top_face));
    }
    let circle = fit_circle(&on_circle)?;
    if !(RADIUS_RANGE.0..=RADIUS_RANGE.1).contains(&circle.radius) {
        return None;
    }
    // The axis lies behind the visible wall, never between it and the camera.
    let eye_xy = eye.xy().coords;
    let nearest = points
        .iter()
        .map(|p| (p.xy().coords - eye_xy).norm())
        .fold(f64::INFINITY, f64::min);
    if (circle.center - eye_xy).norm() < nearest {
        return None;
    }
    let radius = points
        .iter()
        .map(|p| (p.xy().coords - circle.center).norm())
        .fold(circle.radius, f64::max);
    let shape = Shape::Cylinder {
        radius: circle.radius,
        half_height: height * 0.5,
    };
    let pose = Pose::from_parts(
        Translation3::new(circle.center.x, circle.center.y, base + height * 0.5),
        UnitQuaternion::identity(),
    );
    let residual = surface_rms(&shape, &pose, points);
    Some(CylinderFit {
        shape: Shape::Cylinder {
            radius,
            half_height: height * 0.5,
        },
        pose,
        residual,
    })
}

/// Whether the box's far side was seen: the visible points recede at least
/// [`MIN_VISIBLE_DEPTH`] from the camera (a top or side face is in view, not only the front),
/// and where they end farthest from the camera the image shows something farther beyond them,
/// so the end is the object's outline rather than where a nearer object hides it.
fn back_is_seen(
    rect: &Rectangle,
    eye: &Point3<f64>,
    observation: &Observation,
    segmentation: &Segmentation,
    id: ObjectId,
    segment: &SegmentPoints,
) -> bool {
    let Some(view) = (rect.center - eye.xy().coords).try_normalize(1e-9) else {
        return false;
    };
    let along: Vec<f64> = segment
        .points
        .iter()
        .map(|p| p.xy().coords.dot(&view))
        .collect();
    let (near, far) = along
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            (lo.min(*a), hi.max(*a))
        });
    if far - near < MIN_VISIBLE_DEPTH {
        return false;
    }
    let width = observation.depth.width();
    let height = observation.depth.height();
    let depth_at = |u: u32, v: u32| {
        observation
            .depth
            .as_slice()
            .get(v as usize * width as usize + u as usize)
            .copied()
    };
    let (mut edge, mut outline) = (0usize, 0usize);
    for (&(u, v), a) in segment.pixels.iter().zip(&along) {
        if *a < far - FAR_END_BAND {
            continue;
        }
        let Some(own) = depth_at(u, v) else {
            continue;
        };
        let neighbours = [
            (u.wrapping_sub(1), v),
            (u + 1, v),
            (u, v.wrapping_sub(1)),
            (u, v + 1),
        ];
        let outside: Vec<f32> = neighbours
            .iter()
            .filter(|(x, y)| *x < width && *y < height && segmentation.label(*x, *y) != Some(id))
            .filter_map(|(x, y)| depth_at(*x, *y))
            .collect();
        if outside.is_empty() {
            continue;
        }
        edge += 1;
        if outside
            .iter()
            .any(|d| d.is_infinite() || f64::from(*d) > f64::from(own) + SILHOUETTE_STEP)
        {
            outline += 1;
        }
    }
    edge > 0 && outline as f64 >= SILHOUETTE_SHARE * edge as f64
}

/// The rectangle grown away from the camera along its axis nearer the viewing direction until
/// that side is at least as long as the other, but not past the support's rectangle. Returns
/// the rectangle and whether it grew.
fn complete_box_back(
    rect: &Rectangle,
    eye: &Point3<f64>,
    support: Option<&SupportSurface>,
) -> (Rectangle, bool) {
    let Some(view) = (rect.center - eye.xy().coords).try_normalize(1e-9) else {
        return (*rect, false);
    };
    let (a, b) = rect.axes();
    let (depth_axis, depth_index) = if a.dot(&view).abs() >= b.dot(&view).abs() {
        (a, 0)
    } else {
        (b, 1)
    };
    let depth = rect.half_extents[depth_index];
    let width = rect.half_extents[1 - depth_index];
    if depth >= width {
        return (*rect, false);
    }
    let away = depth_axis * depth_axis.dot(&view).signum();
    let grown = |growth: f64| {
        let mut r = *rect;
        r.center += away * (growth * 0.5);
        r.half_extents[depth_index] = depth + growth * 0.5;
        r
    };
    let fits = |r: &Rectangle| {
        support.is_none_or(|s| {
            let (a, b) = r.axes();
            [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
                .iter()
                .all(|(sa, sb)| {
                    let corner =
                        r.center + a * (sa * r.half_extents.x) + b * (sb * r.half_extents.y);
                    let local = s.pose.inverse_transform_point(&Point3::new(
                        corner.x,
                        corner.y,
                        s.pose.translation.vector.z,
                    ));
                    local.x.abs() <= s.half_extents[0] + 1e-9
                        && local.y.abs() <= s.half_extents[1] + 1e-9
                })
        })
    };
    let wanted = 2.0 * (width - depth);
    if fits(&grown(wanted)) {
        return (grown(wanted), true);
    }
    // The largest growth that stays on the support (bisection; zero growth is the visible box).
    let (mut lo, mut hi) = (0.0, wanted);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if fits(&grown(mid)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (grown(lo), lo > 0.0)
}

/// The mean colour of a segment's pixels in the observation's image.
pub(crate) fn segment_colour(observation: &Observation, segment: &SegmentPoints) -> Colour {
    let mut sum = [0.0f64; 3];
    let mut n = 0.0;
    for &(u, v) in &segment.pixels {
        if let Some(rgb) = observation.rgb.pixel(u, v) {
            for (s, c) in sum.iter_mut().zip(rgb) {
                *s += f64::from(c) / 255.0;
            }
            n += 1.0;
        }
    }
    if n == 0.0 {
        return Colour::GREY;
    }
    Colour::new(
        (sum[0] / n) as f32,
        (sum[1] / n) as f32,
        (sum[2] / n) as f32,
    )
}

/// A scene object for a completed segment: the prior's name, label and colour when it knows
/// the id (`name_override` first), else a name from the id and the segment's mean colour.
pub(crate) fn completed_object(
    primitive: &CompletedPrimitive,
    id: ObjectId,
    prior: &Scene,
    name_override: Option<&str>,
    observation: &Observation,
    segment: &SegmentPoints,
) -> SceneObject {
    let known = prior.object(id).filter(|o| !o.is_fixture());
    let name = name_override
        .map(str::to_owned)
        .or_else(|| known.map(|o| o.name().to_owned()))
        .unwrap_or_else(|| unused_name(prior, id));
    let colour = known.map_or_else(|| segment_colour(observation, segment), SceneObject::colour);
    let mut object =
        SceneObject::new(name, primitive.shape.clone(), primitive.pose).with_colour(colour);
    if let Some(label) = known.and_then(SceneObject::label) {
        object = object.with_label(label);
    }
    object
}

/// `object_<index>`, suffixed until no object of the prior has the name.
fn unused_name(prior: &Scene, id: ObjectId) -> String {
    let base = format!("object_{}", id.index());
    let mut name = base.clone();
    let mut k = 1;
    while prior.find(&name).is_some() {
        name = format!("{base}_{k}");
        k += 1;
    }
    name
}

/// Boxes and cylinders completed from depth and segmentation, remembered across calls (see the
/// module documentation).
#[derive(Clone, Debug)]
pub struct PrimitiveCompletion {
    config: PrimitiveCompletionConfig,
    memory: SceneMemory,
}

impl PrimitiveCompletion {
    /// A completion with the given settings and an empty memory.
    pub fn new(config: PrimitiveCompletionConfig) -> Result<Self, ImagineError> {
        Ok(Self {
            memory: SceneMemory::new(config.unknown_space)?,
            config,
        })
    }

    /// The settings.
    pub fn config(&self) -> &PrimitiveCompletionConfig {
        &self.config
    }
}

impl Imagination for PrimitiveCompletion {
    fn name(&self) -> &str {
        "primitive-completion"
    }

    fn imagine(&mut self, input: &ImaginationInput<'_>) -> Result<ImaginedScene, ImagineError> {
        let observation = input.observation;
        check_sizes(observation)?;
        let segmentation =
            observation
                .segmentation
                .as_ref()
                .ok_or(ImagineError::NoSegmentation {
                    imagination: "primitive-completion",
                })?;
        let prior = input.prior;
        let detected = observation.detected.is_some();
        let target = input.target.resolve(observation, &[prior]);
        if target.is_none() && !detected {
            return Err(ImagineError::UnresolvedTarget {
                name: input.target.name.clone(),
            });
        }
        self.memory.integrate(prior, observation)?;
        let surfaces = prior.surfaces();
        let mut seen = BTreeSet::new();
        for (id, segment) in segment_points(observation, segmentation) {
            let is_target = Some(id) == target;
            if prior.object(id).is_some_and(SceneObject::is_fixture) || (is_target && !detected) {
                continue;
            }
            if segment.len() < self.config.min_segment_points {
                continue;
            }
            let Some(primitive) =
                complete_segment(observation, segmentation, id, &segment, &surfaces)
            else {
                continue;
            };
            let name = is_target.then_some(input.target.name.as_str());
            let object = completed_object(&primitive, id, prior, name, observation, &segment);
            self.memory
                .observe(id, object, Provenance::CompletedPrimitive, prior);
            seen.insert(id);
        }
        self.memory.update_unseen(&seen, prior, observation)?;
        let scene_target = target.filter(|id| self.memory.get(*id).is_some());
        self.memory.assemble(prior, &seen, scene_target)
    }
}
