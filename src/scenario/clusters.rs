//! Cluster scenes (the paper's H3): three spatially separated clusters on a table, one of
//! cylinders, one of cubes and one of pyramids, the target matching one cluster's shape and
//! hidden inside it.
//!
//! The clusters stand 0.3 m apart across the table; a cluster's object centres lie in an
//! ellipse 0.26 m deep and 0.16 m wide, so neighbouring clusters keep at least 3.8 cm of
//! free table between them (usually much more). The shape of each slot and the target's shape are drawn independently, so neither
//! a position nor a shape prior finds the target. The occluders are split as evenly as
//! possible between the clusters (the remainder goes to random clusters). Every cluster is
//! built the same way — a target-sized space at its back, occluders in that space's shadow
//! as seen from the overview camera, the rest scattered in the cluster — and only the true
//! cluster keeps the target in that space, so the clusters look alike. The target is red;
//! occluders take other colours. Pyramids are convex meshes (see [`super::pyramid`]).

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector2};
use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::GeneratedScenario;
use super::arrangement::{Arrangement, HideFrom, Item, PlacedItem};
use super::clutter::{most_common, strongest_occluder};
use super::error::ScenarioError;
use super::layout::{Layout, PLACE_REGIONS};
use super::pyramid::pyramid_shape;
use super::quantize::quantize_size;
use super::reach::ReachChecker;
use super::spec::ScenarioSpec;
use super::truth::{ClusterTruth, ScenarioTruth};
use super::visibility::{
    HIDDEN_CHECK_SCALE, aabb_in_frame, target_in_frame, target_pixels, unoccluded_target_pixels,
};
use crate::geometry::{Colour, Scene, Shape};

/// Attempts before giving up.
pub const MAX_ATTEMPTS: usize = 200;
/// Tries to build one cluster within an attempt.
const CLUSTER_TRIES: usize = 20;
/// Poses tried for a cluster's hidden space.
const SPACE_TRIES: usize = 30;
/// Poses tried for each scattered member.
const SCATTER_TRIES: usize = 100;
/// World y of the cluster centres, left to right as the overview camera (looking along +x)
/// sees them, and their names.
pub const SLOTS: [(&str, f64); 3] = [("left", 0.3), ("middle", 0.0), ("right", -0.3)];
/// World x of the cluster centres (the table's centre line).
pub const SLOT_X: f64 = 0.6;
/// Semi-axis of the ellipse holding a cluster's member centres along the table's depth (the
/// viewing direction), metres.
pub const CLUSTER_DEPTH: f64 = 0.13;
/// Semi-axis of that ellipse across the table, metres.
pub const CLUSTER_WIDTH: f64 = 0.08;
/// The target's colour.
pub const TARGET_COLOUR: (&str, [f32; 3]) = ("red", [0.85, 0.15, 0.15]);
/// Occluder colours (none red).
pub const OCCLUDER_COLOURS: [(&str, [f32; 3]); 10] = [
    ("blue", [0.2, 0.35, 0.8]),
    ("green", [0.3, 0.6, 0.3]),
    ("yellow", [0.95, 0.85, 0.2]),
    ("orange", [0.95, 0.55, 0.1]),
    ("purple", [0.5, 0.3, 0.6]),
    ("white", [0.93, 0.93, 0.9]),
    ("grey", [0.5, 0.5, 0.52]),
    ("teal", [0.1, 0.55, 0.6]),
    ("pink", [0.95, 0.65, 0.8]),
    ("brown", [0.55, 0.35, 0.2]),
];

/// The shape family of one cluster.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClusterShape {
    /// Upright cylinders.
    Cylinder,
    /// Cubes.
    Cube,
    /// Square pyramids (convex meshes).
    Pyramid,
}

impl ClusterShape {
    /// All three.
    pub const ALL: [ClusterShape; 3] = [
        ClusterShape::Cylinder,
        ClusterShape::Cube,
        ClusterShape::Pyramid,
    ];

    /// `cylinder`, `cube` or `pyramid`.
    pub fn name(self) -> &'static str {
        match self {
            ClusterShape::Cylinder => "cylinder",
            ClusterShape::Cube => "cube",
            ClusterShape::Pyramid => "pyramid",
        }
    }

    /// An occluder of this family: cylinders 6–7.2 cm wide and 9–13 cm tall, cubes of
    /// 6–7.2 cm, pyramids on a 6.5–7.2 cm base and 10–13 cm tall (all graspable).
    pub fn occluder(self, rng: &mut impl Rng) -> Result<Shape, ScenarioError> {
        let mut draw = |lo: f64, hi: f64| quantize_size(rng.random_range(lo..=hi));
        Ok(match self {
            ClusterShape::Cylinder => {
                let d = draw(0.06, 0.072);
                Shape::cylinder(d, draw(0.09, 0.13))
            }
            ClusterShape::Cube => {
                let s = draw(0.06, 0.072);
                Shape::cuboid(s, s, s)
            }
            ClusterShape::Pyramid => {
                let b = draw(0.065, 0.072);
                pyramid_shape(b, draw(0.1, 0.13)).map_err(mesh_error)?
            }
        })
    }

    /// The target of this family: a 5 cm wide, 7 cm tall cylinder, a 5 cm cube or a pyramid
    /// on a 5 cm base, 6.5 cm tall — smaller than every occluder of its cluster.
    pub fn target(self) -> Result<Shape, ScenarioError> {
        Ok(match self {
            ClusterShape::Cylinder => Shape::cylinder(0.05, 0.07),
            ClusterShape::Cube => Shape::cuboid(0.05, 0.05, 0.05),
            ClusterShape::Pyramid => pyramid_shape(0.05, 0.065).map_err(mesh_error)?,
        })
    }
}

fn mesh_error(e: crate::geometry::MeshError) -> ScenarioError {
    ScenarioError::Layout(format!("pyramid mesh: {e}"))
}

/// One cluster being built.
struct Slot {
    name: &'static str,
    center: Vector2<f64>,
    shape: ClusterShape,
    members: Vec<Item>,
}

/// Generates a cluster scene.
pub(crate) fn generate(
    spec: &ScenarioSpec,
    rng: &mut ChaCha8Rng,
) -> Result<GeneratedScenario, ScenarioError> {
    let layout = Layout::of(spec.kind)?;
    let reach = ReachChecker::panda(&layout.scene)?;
    let mut failures: BTreeMap<&'static str, usize> = BTreeMap::new();
    for _ in 0..MAX_ATTEMPTS {
        match attempt(spec, &layout, &reach, rng)? {
            Ok((scene, clusters, true_cluster)) => {
                let hiding_occluder = strongest_occluder(&scene, &layout)?;
                let truth = ScenarioTruth {
                    kind: spec.kind.name().into(),
                    seed: spec.seed,
                    occluders: spec.occluders,
                    target: scene
                        .target()
                        .map(|t| t.name().to_owned())
                        .unwrap_or_default(),
                    support: layout.support.name.clone(),
                    place_regions: PLACE_REGIONS.map(String::from).to_vec(),
                    hiding_occluder,
                    true_cluster: Some(true_cluster),
                    initial_view: layout.initial_view,
                    clusters,
                };
                return Ok(GeneratedScenario::new(spec.clone(), scene, truth));
            }
            Err(reason) => *failures.entry(reason).or_default() += 1,
        }
    }
    Err(ScenarioError::Exhausted {
        kind: spec.kind,
        occluders: spec.occluders,
        seed: spec.seed,
        attempts: MAX_ATTEMPTS,
        reason: most_common(&failures),
    })
}

type Attempt = Result<(Scene, Vec<ClusterTruth>, String), &'static str>;

fn attempt(
    spec: &ScenarioSpec,
    layout: &Layout,
    reach: &ReachChecker,
    rng: &mut ChaCha8Rng,
) -> Result<Attempt, ScenarioError> {
    let mut shapes = ClusterShape::ALL;
    shapes.shuffle(rng);
    let target_shape = ClusterShape::ALL[rng.random_range(0..ClusterShape::ALL.len())];
    let mut counts = [spec.occluders / 3; 3];
    let mut extra = [0usize, 1, 2];
    extra.shuffle(rng);
    for &slot in extra.iter().take(spec.occluders % 3) {
        if let Some(c) = counts.get_mut(slot) {
            *c += 1;
        }
    }
    let support_from_world = layout.support.pose.inverse();
    let mut slots = Vec::new();
    for (((name, y), shape), count) in SLOTS.into_iter().zip(shapes).zip(counts) {
        let local = support_from_world * Point3::new(SLOT_X, y, layout.support.pose.translation.z);
        let members = (1..=count)
            .map(|k| {
                let (colour_name, [r, g, b]) =
                    OCCLUDER_COLOURS[rng.random_range(0..OCCLUDER_COLOURS.len())];
                Ok(Item {
                    name: format!("{}_{k}", shape.name()),
                    label: format!("{colour_name} {}", shape.name()),
                    shape: shape.occluder(rng)?,
                    colour: Colour::new(r, g, b),
                })
            })
            .collect::<Result<Vec<_>, ScenarioError>>()?;
        slots.push(Slot {
            name,
            center: Vector2::new(local.x, local.y),
            shape,
            members,
        });
    }
    // The true cluster first, so the target's spot is chosen before the others crowd in.
    slots.sort_by_key(|s| s.shape != target_shape);
    let mut arrangement = Arrangement::new(layout, reach);
    let mut target: Option<PlacedItem> = None;
    for slot in &slots {
        let space = Item {
            name: format!("{}_{}", TARGET_COLOUR.0, slot.shape.name()),
            label: format!("{} {}", TARGET_COLOUR.0, slot.shape.name()),
            shape: slot.shape.target()?,
            colour: {
                let [r, g, b] = TARGET_COLOUR.1;
                Colour::new(r, g, b)
            },
        };
        let others: Vec<&PlacedItem> = target.iter().collect();
        let Some(hidden) = build_cluster(&mut arrangement, slot, &space, &others, rng)? else {
            return Ok(Err("a cluster could not hide its space"));
        };
        if slot.shape == target_shape {
            target = Some(hidden);
        }
    }
    let Some(target) = target else {
        return Ok(Err("no target placed"));
    };
    let scene = arrangement.scene(Some(&target))?;
    let view = &layout.initial_view;
    if target_pixels(&scene, view, HIDDEN_CHECK_SCALE)? != 0 {
        return Ok(Err("the target stayed visible"));
    }
    let camera = view.camera(scene.camera(), 1)?;
    if !scene
        .movable_objects()
        .all(|o| aabb_in_frame(&camera, &o.aabb()))
    {
        return Ok(Err("a cluster leaves the overview image"));
    }
    let mut clusters: Vec<ClusterTruth> = slots
        .iter()
        .map(|s| ClusterTruth {
            name: s.name.into(),
            shape: s.shape.name().into(),
            members: s.members.iter().map(|m| m.name.clone()).collect(),
        })
        .collect();
    let order = |name: &str| SLOTS.iter().position(|(n, _)| *n == name);
    clusters.sort_by_key(|c| order(&c.name));
    let true_cluster = slots
        .iter()
        .find(|s| s.shape == target_shape)
        .map(|s| s.name.to_owned())
        .unwrap_or_default();
    Ok(Ok((scene, clusters, true_cluster)))
}

/// Builds one cluster around a hidden `space` (returned where it stands); `None` when no
/// try succeeded. Members of failed tries are removed again.
fn build_cluster(
    arrangement: &mut Arrangement<'_>,
    slot: &Slot,
    space: &Item,
    others: &[&PlacedItem],
    rng: &mut ChaCha8Rng,
) -> Result<Option<PlacedItem>, ScenarioError> {
    let center = slot.center;
    let world_center = {
        let p = arrangement.layout().support.pose * Point3::new(center.x, center.y, 0.0);
        Vector2::new(p.x, p.y)
    };
    // Member centres in the ellipse (world x is the table's depth, y its width).
    let keep = |p: &PlacedItem| {
        let d = p.footprint.center() - world_center;
        (d.x / CLUSTER_DEPTH).powi(2) + (d.y / CLUSTER_WIDTH).powi(2) <= 1.0
    };
    let start = arrangement.placed.len();
    for _ in 0..CLUSTER_TRIES {
        arrangement.placed.truncate(start);
        let Some(hidden) = place_space(arrangement, center, space, others, &keep, rng)? else {
            continue;
        };
        // Shuffled, so the hiding occluders' numbers say nothing.
        let mut pool = slot.members.clone();
        pool.shuffle(rng);
        let max_hiders = pool.len();
        if !arrangement.hide(
            &hidden,
            &mut pool,
            max_hiders,
            HideFrom::InitialView,
            &keep,
            rng,
        )? {
            continue;
        }
        let mut reserved: Vec<&PlacedItem> = others.to_vec();
        reserved.push(&hidden);
        let mut all_placed = true;
        for item in pool {
            let placed = arrangement.place_somewhere(SCATTER_TRIES, &reserved, &mut |a| {
                let r = rng.random::<f64>().sqrt();
                let angle = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                // The support's local axes are the world's turned by π: the ellipse is the same.
                let offset = Vector2::new(CLUSTER_DEPTH * angle.cos(), CLUSTER_WIDTH * angle.sin());
                a.standing(&item, center + offset * r, yaw)
            });
            if !placed {
                all_placed = false;
                break;
            }
        }
        if all_placed {
            return Ok(Some(hidden));
        }
    }
    arrangement.placed.truncate(start);
    Ok(None)
}

/// A spot for `space` at the back of the cluster centred at support-local `center` (away
/// from the camera), framed by the overview camera, not hidden by fixtures, reachable.
fn place_space(
    arrangement: &Arrangement<'_>,
    center: Vector2<f64>,
    space: &Item,
    others: &[&PlacedItem],
    keep: &dyn Fn(&PlacedItem) -> bool,
    rng: &mut ChaCha8Rng,
) -> Result<Option<PlacedItem>, ScenarioError> {
    let toward_eye = (arrangement.eye_on_support() - center)
        .try_normalize(1e-9)
        .unwrap_or_else(|| Vector2::new(1.0, 0.0));
    let across = Vector2::new(-toward_eye.y, toward_eye.x);
    let facing = toward_eye.y.atan2(toward_eye.x);
    for _ in 0..SPACE_TRIES {
        let back = rng.random_range(0.03..0.08);
        let side = rng.random_range(-0.03..0.03);
        let yaw = facing + rng.random_range(-0.35..0.35);
        let candidate =
            arrangement.standing(space, center - toward_eye * back + across * side, yaw);
        if !keep(&candidate) || !arrangement.fits(&candidate, others) {
            continue;
        }
        let alone = arrangement.scene(Some(&candidate))?;
        let view = arrangement.initial_view();
        if target_in_frame(&alone, view)?
            && unoccluded_target_pixels(&alone, view, 1)? > 0
            && arrangement.reachable(&candidate)
        {
            return Ok(Some(candidate));
        }
    }
    Ok(None)
}
