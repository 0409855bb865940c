//! Shelf and tabletop scenes: grocery clutter on one support with the soup can hidden behind
//! it from the initial view.
//!
//! One attempt: draw the occluders (distinct groceries, sizes within their ranges), stand
//! the soup can at a uniformly random spot whose whole box the initial view frames, which no
//! fixture hides and where the engine's grasp and IK streams pick it once the clutter is gone, then place occluders in its shadow (between it and the
//! camera) until the view shows none of it, and scatter the rest over the support. Every
//! placement keeps 1 cm from every other object and from the support's edges and is
//! reachable by the Panda. An attempt that cannot hide the can or find room for an occluder
//! is discarded and the next one starts from the same random stream, so a seed always gives
//! the same scene.
//!
//! The two kinds differ as the paper's two benchmarks do ([`ClutterStyle`]):
//! - **Shelf scenes are viewpoint-constrained.** The hiders stand in the can's shadow from
//!   the initial view and then, within the same budget of [`MAX_HIDERS`], from the frontal
//!   grid of sensing views the planner will use; the rest of the clutter crowds within
//!   [`SHELF_CLUTTER_HALF_WIDTH`] of the can across the shelf. Whether some view still shows
//!   the can is left to the draw: the share of scenes that no view shows before a removal
//!   grows with the clutter (measured in `docs/results.md`), as the paper's Unit-Cost
//!   success falls with it.
//! - **Tabletop scenes** hide the can from the initial view only and scatter the rest
//!   uniformly: the hemisphere of views around it usually finds a way past the clutter.

use std::collections::BTreeMap;

use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::GeneratedScenario;
use super::arrangement::{Arrangement, HideFrom, Item, PlacedItem};
use super::catalogue::{
    GROCERIES, SOUP_CAN_COLOUR, SOUP_CAN_DIAMETER, SOUP_CAN_HEIGHT, SOUP_CAN_LABEL, SOUP_CAN_NAME,
};
use super::error::ScenarioError;
use super::kind::ScenarioKind;
use super::layout::{Layout, PLACE_REGIONS};
use super::pick_check::PickCheck;
use super::reach::ReachChecker;
use super::spec::ScenarioSpec;
use super::truth::ScenarioTruth;
use super::visibility::{
    HIDDEN_CHECK_SCALE, pixels_hidden_by_each, target_in_frame, target_pixels,
    unoccluded_target_pixels,
};
use crate::geometry::{Colour, Scene, Shape};

/// Attempts before giving up.
pub const MAX_ATTEMPTS: usize = 200;
/// Most occluders used to hide the target.
const MAX_HIDERS: usize = 4;
/// Poses tried for the target per attempt.
const TARGET_TRIES: usize = 40;
/// Poses tried for each scattered occluder.
const SCATTER_TRIES: usize = 150;
/// How far across the shelf from the target the non-hiding clutter stands, metres.
pub const SHELF_CLUTTER_HALF_WIDTH: f64 = 0.25;

/// How one kind's clutter is arranged around its target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClutterStyle {
    /// The views the hiders hide the target from.
    pub hide_from: HideFrom,
    /// How far across the support from the target the other occluders stand (`None`: the
    /// whole support).
    pub crowd_half_width: Option<f64>,
}

impl ClutterStyle {
    /// The style of `kind`'s scenes.
    pub fn of(kind: ScenarioKind) -> Self {
        match kind {
            ScenarioKind::Shelf => Self {
                hide_from: HideFrom::SensingViews,
                crowd_half_width: Some(SHELF_CLUTTER_HALF_WIDTH),
            },
            ScenarioKind::Tabletop | ScenarioKind::Clusters => Self {
                hide_from: HideFrom::InitialView,
                crowd_half_width: None,
            },
        }
    }
}

/// Generates a shelf or tabletop scene.
pub fn generate(
    spec: &ScenarioSpec,
    rng: &mut ChaCha8Rng,
) -> Result<GeneratedScenario, ScenarioError> {
    let layout = Layout::of(spec.kind)?;
    let reach = ReachChecker::panda(&layout.scene)?;
    let picker = PickCheck::panda(&layout.scene)?;
    let mut failures: BTreeMap<&'static str, usize> = BTreeMap::new();
    for _ in 0..MAX_ATTEMPTS {
        match attempt(spec, &layout, &reach, &picker, rng)? {
            Ok(scene) => return finish(spec, &layout, scene),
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

/// The most frequent failure, for the error message.
pub fn most_common(failures: &BTreeMap<&'static str, usize>) -> String {
    failures.iter().max_by_key(|(_, n)| **n).map_or_else(
        || "no attempt ran".into(),
        |(r, n)| format!("{r} in {n} attempts"),
    )
}

fn soup_can() -> Item {
    let [r, g, b] = SOUP_CAN_COLOUR;
    Item {
        name: SOUP_CAN_NAME.into(),
        label: SOUP_CAN_LABEL.into(),
        shape: Shape::cylinder(SOUP_CAN_DIAMETER, SOUP_CAN_HEIGHT),
        colour: Colour::new(r, g, b),
    }
}

/// One attempt: `Ok(Ok(scene))` on success, `Ok(Err(reason))` when it must be retried.
fn attempt(
    spec: &ScenarioSpec,
    layout: &Layout,
    reach: &ReachChecker,
    picker: &PickCheck,
    rng: &mut ChaCha8Rng,
) -> Result<Result<Scene, &'static str>, ScenarioError> {
    let mut groceries = GROCERIES.to_vec();
    groceries.shuffle(rng);
    let mut pool: Vec<Item> = groceries
        .iter()
        .take(spec.occluders)
        .map(|g| Item {
            name: g.name.into(),
            label: g.label.into(),
            shape: g.sample_shape(rng),
            colour: g.colour(),
        })
        .collect();
    let mut arrangement = Arrangement::new(layout, reach);
    let Some(target) = place_target(&arrangement, &soup_can(), picker, spec.seed, rng)? else {
        return Ok(Err("no visible, reachable spot for the target"));
    };
    let style = ClutterStyle::of(spec.kind);
    let keep_all = |_: &PlacedItem| true;
    if !arrangement.hide(
        &target,
        &mut pool,
        MAX_HIDERS,
        style.hide_from,
        &keep_all,
        rng,
    )? {
        return Ok(Err("the target stayed visible"));
    }
    for item in pool {
        let placed = arrangement.place_somewhere(SCATTER_TRIES, &[&target], &mut |a| match style
            .crowd_half_width
        {
            Some(w) => a.random_pose_near(&item, &target, w, rng),
            None => a.random_pose(&item, rng),
        });
        if !placed {
            return Ok(Err("no room for an occluder"));
        }
    }
    let scene = arrangement.scene(Some(&target))?;
    if target_pixels(&scene, &layout.initial_view, HIDDEN_CHECK_SCALE)? != 0 {
        return Ok(Err("the target stayed visible"));
    }
    Ok(Ok(scene))
}

/// A reachable target pose whose box the initial view frames and no fixture hides, and where
/// the engine's own grasp and IK streams pick the target once the clutter is gone (`picker`,
/// deterministic for `seed`): a trial then fails for its method, never because the robot
/// could not have fetched the target from anywhere.
pub fn place_target(
    arrangement: &Arrangement<'_>,
    item: &Item,
    picker: &PickCheck,
    seed: u64,
    rng: &mut ChaCha8Rng,
) -> Result<Option<PlacedItem>, ScenarioError> {
    for _ in 0..TARGET_TRIES {
        let candidate = arrangement.random_pose(item, rng);
        if !arrangement.fits(&candidate, &[]) {
            continue;
        }
        let alone = arrangement.scene(Some(&candidate))?;
        let view = arrangement.initial_view();
        if target_in_frame(&alone, view)?
            && unoccluded_target_pixels(&alone, view, 1)? > 0
            && arrangement.reachable(&candidate)
            && picker.pickable(&alone, &item.name, seed)?
        {
            return Ok(Some(candidate));
        }
    }
    Ok(None)
}

/// The truth record and the finished scenario.
fn finish(
    spec: &ScenarioSpec,
    layout: &Layout,
    scene: Scene,
) -> Result<GeneratedScenario, ScenarioError> {
    let hiding_occluder = strongest_occluder(&scene, layout)?;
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
        true_cluster: None,
        initial_view: layout.initial_view,
        clusters: Vec::new(),
    };
    Ok(GeneratedScenario::new(spec.clone(), scene, truth))
}

/// The occluder hiding the most target pixels on its own (ties: the first by name).
pub fn strongest_occluder(scene: &Scene, layout: &Layout) -> Result<String, ScenarioError> {
    let hidden = pixels_hidden_by_each(scene, &layout.initial_view, HIDDEN_CHECK_SCALE)?;
    let mut best: Option<(&str, usize)> = None;
    for (id, pixels) in hidden {
        let Some(name) = scene.object(id).map(|o| o.name()) else {
            continue;
        };
        let better = match best {
            None => true,
            Some((best_name, best_pixels)) => {
                pixels > best_pixels || (pixels == best_pixels && name < best_name)
            }
        };
        if better {
            best = Some((name, pixels));
        }
    }
    Ok(best.map(|(n, _)| n.to_owned()).unwrap_or_default())
}
