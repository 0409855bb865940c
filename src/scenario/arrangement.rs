//! Objects being arranged on the support: validity of a placement (on the support, clear of
//! every other object, reachable) and the scene they make.

use nalgebra::{Point3, Vector2};
use rand::Rng;

use super::footprint::Footprint;
use super::initial_view::InitialView;
use super::layout::{EDGE_MARGIN, Layout};
use super::quantize::{quantize_angle, quantize_length};
use super::reach::ReachChecker;
use super::visibility::{HIDDEN_CHECK_SCALE, target_pixels};
use crate::geometry::pose::pose_from_position_yaw;
use crate::geometry::{Colour, Pose, Scene, SceneObject, Shape};
use crate::render::PreparedScene;
use crate::render::viewpoints::{Viewpoint, scene_viewpoints};

/// Which views [`Arrangement::hide`] hides the target from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HideFrom {
    /// The initial view only.
    InitialView,
    /// The initial view, then as far as the hider budget allows the candidate sensing views
    /// the planner lays out around the target: a viewpoint-constrained scene.
    SensingViews,
}

/// Free space kept between any two objects' footprints, metres.
pub const MIN_GAP: f64 = 0.01;

/// An object to be placed.
#[derive(Clone, Debug)]
pub struct Item {
    /// Scene name.
    pub name: String,
    /// Semantic label.
    pub label: String,
    /// Shape (upright).
    pub shape: Shape,
    /// Colour.
    pub colour: Colour,
}

/// An item at its pose.
#[derive(Clone, Debug)]
pub struct PlacedItem {
    /// The item.
    pub item: Item,
    /// World pose.
    pub pose: Pose,
    /// Its footprint.
    pub footprint: Footprint,
}

impl PlacedItem {
    fn object(&self) -> SceneObject {
        SceneObject::new(self.item.name.clone(), self.item.shape.clone(), self.pose)
            .with_label(self.item.label.clone())
            .with_colour(self.item.colour)
    }
}

/// The objects placed so far on one layout.
pub struct Arrangement<'a> {
    layout: &'a Layout,
    reach: &'a ReachChecker,
    /// Placed occluders, in placement order.
    pub placed: Vec<PlacedItem>,
}

impl<'a> Arrangement<'a> {
    /// Nothing placed yet.
    pub fn new(layout: &'a Layout, reach: &'a ReachChecker) -> Self {
        Self {
            layout,
            reach,
            placed: Vec::new(),
        }
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        self.layout
    }

    /// The eye of the initial view in the support's frame.
    pub fn eye_on_support(&self) -> Vector2<f64> {
        let eye = self.layout.support.pose.inverse() * Point3::from(self.layout.initial_view.eye);
        Vector2::new(eye.x, eye.y)
    }

    /// `item` standing on the support at support-local `(x, y)` turned by local `yaw`, with
    /// the world position and yaw rounded as written to the scene file.
    pub fn standing(&self, item: &Item, xy: Vector2<f64>, yaw: f64) -> PlacedItem {
        let support = &self.layout.support;
        let lift = item.shape.half_height_z();
        let world = support.pose * Point3::new(xy.x, xy.y, 0.0);
        let (_, _, support_yaw) = support.pose.rotation.euler_angles();
        let world_yaw = match item.shape {
            // A round footprint does not turn; keep the identity in the file.
            Shape::Cylinder { .. } | Shape::Sphere { .. } | Shape::Capsule { .. } => 0.0,
            _ => quantize_angle(support_yaw + yaw),
        };
        let pose = pose_from_position_yaw(
            [
                quantize_length(world.x),
                quantize_length(world.y),
                quantize_length(world.z + lift),
            ],
            world_yaw,
        );
        PlacedItem {
            footprint: Footprint::of(&item.shape, &pose),
            item: item.clone(),
            pose,
        }
    }

    /// Whether `candidate` lies on the support (with [`EDGE_MARGIN`]) and keeps [`MIN_GAP`]
    /// from every placed item and from `others`.
    pub fn fits(&self, candidate: &PlacedItem, others: &[&PlacedItem]) -> bool {
        let support = &self.layout.support;
        let (_, _, yaw) = support.pose.rotation.euler_angles();
        let on_support = candidate.footprint.inside_rect(
            &support.pose.translation.vector.xy(),
            &self.layout.usable_half_extents(),
            yaw,
            EDGE_MARGIN,
        );
        on_support
            && self
                .placed
                .iter()
                .chain(others.iter().copied())
                .all(|p| candidate.footprint.clearance(&p.footprint) >= MIN_GAP)
    }

    /// Whether the robot can grasp `candidate` where it stands.
    pub fn reachable(&self, candidate: &PlacedItem) -> bool {
        self.reach.grasp(&candidate.object()).is_some()
    }

    /// The layout with every placed item and `target` (named the scene's target), objects
    /// in name order and the target last.
    pub fn scene(&self, target: Option<&PlacedItem>) -> Result<Scene, super::ScenarioError> {
        let mut scene = self.layout.scene.clone();
        let mut order: Vec<&PlacedItem> = self.placed.iter().collect();
        order.sort_by(|a, b| a.item.name.cmp(&b.item.name));
        for p in order {
            scene.insert(p.object())?;
        }
        if let Some(t) = target {
            let id = scene.insert(t.object())?;
            scene.set_target(Some(id))?;
        }
        Ok(scene)
    }

    /// Target pixels of the supersampled initial view with `target` as the target and the
    /// placed items plus `extra` around it.
    pub fn visible_pixels(
        &self,
        target: &PlacedItem,
        extra: Option<&PlacedItem>,
    ) -> Result<usize, super::ScenarioError> {
        let mut scene = self.scene(Some(target))?;
        if let Some(e) = extra {
            scene.insert(e.object())?;
        }
        Ok(target_pixels(
            &scene,
            &self.layout.initial_view,
            HIDDEN_CHECK_SCALE,
        )?)
    }

    /// Target pixels of the sensing views (64 × 64, summed) with the placed items plus
    /// `extra` around `target`; zero when `views` is empty.
    fn sensing_pixels(
        &self,
        target: &PlacedItem,
        extra: Option<&PlacedItem>,
        views: &[Viewpoint],
    ) -> Result<usize, super::ScenarioError> {
        if views.is_empty() {
            return Ok(0);
        }
        let mut scene = self.scene(Some(target))?;
        if let Some(e) = extra {
            scene.insert(e.object())?;
        }
        let prepared = PreparedScene::new(&scene)?;
        let size = scene.camera().width.max(1);
        let mut pixels = 0;
        for view in views {
            pixels += prepared.count_target_pixels(&view.camera(size, size)?);
        }
        Ok(pixels)
    }

    /// The candidate sensing views the planner lays out around `target` (default stream
    /// parameters): a frontal grid on a shelf tier, a hemisphere elsewhere.
    pub fn sensing_views(
        &self,
        target: &PlacedItem,
    ) -> Result<Vec<Viewpoint>, super::ScenarioError> {
        let scene = self.scene(Some(target))?;
        let centre = target.object().aabb().center();
        let options = crate::streams::StreamParams::default().viewpoints;
        Ok(scene_viewpoints(&scene, &centre, &options)
            .map(|(_, views)| views)
            .unwrap_or_default())
    }

    /// Places occluders from `pool` in front of `target` until the initial view shows none
    /// of it, using at most `max_hiders` of them; with [`HideFrom::SensingViews`] it goes on,
    /// within the same budget, to hide the target from the candidate sensing views too.
    ///
    /// Each accepted occluder is the best of up to `proposals` random poses in the target's
    /// shadow (from the initial view's eye or a sensing view's) and must hide at least a
    /// quarter of what the view set being worked on still showed: first the initial view,
    /// then the sensing views. `keep` restricts where an occluder may stand (e.g. inside a
    /// cluster). Returns whether the initial view ended with none of the target; used items
    /// leave `pool`.
    pub fn hide(
        &mut self,
        target: &PlacedItem,
        pool: &mut Vec<Item>,
        max_hiders: usize,
        from: HideFrom,
        keep: &dyn Fn(&PlacedItem) -> bool,
        rng: &mut impl Rng,
    ) -> Result<bool, super::ScenarioError> {
        const PROPOSALS: usize = 16;
        let views = match from {
            HideFrom::InitialView => Vec::new(),
            HideFrom::SensingViews => self.sensing_views(target)?,
        };
        let mut eyes = vec![self.eye_on_support()];
        let from_support = self.layout.support.pose.inverse();
        eyes.extend(views.iter().map(|v| {
            let e = from_support * Point3::from(v.pose.translation.vector);
            Vector2::new(e.x, e.y)
        }));
        let mut visible = (
            self.visible_pixels(target, None)?,
            self.sensing_pixels(target, None, &views)?,
        );
        let mut used = 0;
        let mut index = 0;
        let mut stale = 0;
        while visible != (0, 0) && used < max_hiders && !pool.is_empty() && stale < pool.len() {
            index %= pool.len();
            let Some(item) = pool.get(index).cloned() else {
                break;
            };
            let mut best: Vec<((usize, usize), PlacedItem)> = Vec::new();
            for _ in 0..PROPOSALS {
                let eye = eyes[rng.random_range(0..eyes.len())];
                let candidate = self.shadow_proposal(&item, target, eye, rng);
                if keep(&candidate) && self.fits(&candidate, &[target]) {
                    let left = (
                        self.visible_pixels(target, Some(&candidate))?,
                        self.sensing_pixels(target, Some(&candidate), &views)?,
                    );
                    best.push((left, candidate));
                }
            }
            best.sort_by_key(|(left, _)| *left);
            // Work on the initial view until it shows nothing, then on the sensing views.
            let enough = |left: &(usize, usize)| {
                if visible.0 > 0 {
                    4 * left.0 <= 3 * visible.0
                } else {
                    4 * left.1 <= 3 * visible.1
                }
            };
            let chosen = best
                .into_iter()
                .take_while(|(left, _)| enough(left))
                .find(|(_, c)| self.reachable(c));
            match chosen {
                Some((left, candidate)) => {
                    self.placed.push(candidate);
                    pool.remove(index);
                    visible = left;
                    used += 1;
                    stale = 0;
                }
                None => {
                    index += 1;
                    stale += 1;
                }
            }
        }
        Ok(visible.0 == 0)
    }

    /// A pose for `item` in front of `target` as seen from `eye` (support-local x, y),
    /// turned roughly to face it.
    fn shadow_proposal(
        &self,
        item: &Item,
        target: &PlacedItem,
        eye: Vector2<f64>,
        rng: &mut impl Rng,
    ) -> PlacedItem {
        let support = &self.layout.support;
        let t = support.pose.inverse() * Point3::from(target.pose.translation.vector);
        let t = Vector2::new(t.x, t.y);
        let toward_eye = (eye - t)
            .try_normalize(1e-9)
            .unwrap_or_else(|| Vector2::new(1.0, 0.0));
        let across = Vector2::new(-toward_eye.y, toward_eye.x);
        let probe = self.standing(item, Vector2::zeros(), 0.0);
        let distance = target.footprint.inner_radius()
            + probe.footprint.inner_radius()
            + MIN_GAP
            + rng.random_range(0.0..0.05);
        let lateral = rng.random_range(-0.045..0.045);
        let yaw = toward_eye.y.atan2(toward_eye.x) + rng.random_range(-0.35..0.35);
        self.standing(item, t + toward_eye * distance + across * lateral, yaw)
    }

    /// A uniformly random pose for `item` on the support (yaw uniform).
    pub fn random_pose(&self, item: &Item, rng: &mut impl Rng) -> PlacedItem {
        let h = self.layout.usable_half_extents();
        self.random_pose_across(item, -h.y, h.y, rng)
    }

    /// A uniformly random pose for `item` on the support within `half_width` across the
    /// support (local y) of `near`'s position (yaw uniform).
    pub fn random_pose_near(
        &self,
        item: &Item,
        near: &PlacedItem,
        half_width: f64,
        rng: &mut impl Rng,
    ) -> PlacedItem {
        let h = self.layout.usable_half_extents();
        let centre =
            (self.layout.support.pose.inverse() * Point3::from(near.pose.translation.vector)).y;
        let low = (centre - half_width).max(-h.y);
        let high = (centre + half_width).min(h.y);
        if low >= high {
            return self.random_pose(item, rng);
        }
        self.random_pose_across(item, low, high, rng)
    }

    fn random_pose_across(
        &self,
        item: &Item,
        low_y: f64,
        high_y: f64,
        rng: &mut impl Rng,
    ) -> PlacedItem {
        let h = self.layout.usable_half_extents();
        let x = rng.random_range(-h.x..=h.x);
        let y = rng.random_range(low_y..=high_y);
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        self.standing(item, Vector2::new(x, y), yaw)
    }

    /// Places the first of up to `tries` candidates drawn by `propose` that fits and is
    /// reachable; whether one was placed.
    pub fn place_somewhere(
        &mut self,
        tries: usize,
        others: &[&PlacedItem],
        propose: &mut dyn FnMut(&Self) -> PlacedItem,
    ) -> bool {
        for _ in 0..tries {
            let candidate = propose(self);
            if self.fits(&candidate, others) && self.reachable(&candidate) {
                self.placed.push(candidate);
                return true;
            }
        }
        false
    }

    /// The initial view.
    pub fn initial_view(&self) -> &InitialView {
        &self.layout.initial_view
    }
}
