//! Choosing the viewpoint layout from the scene: a frontal grid when the target sits on a
//! shelf tier, a hemisphere otherwise (tabletop or open space).

use nalgebra::Point3;

use super::frontal_grid::{FrontalGrid, frontal_grid};
use super::hemisphere::{Hemisphere, hemisphere};
use super::viewpoint::Viewpoint;
use crate::geometry::{FixtureKind, Scene, SupportSurface};
use crate::render::RenderError;

/// Parameters of both layouts; [`scene_viewpoints`] picks the one that fits the scene.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViewpointOptions {
    /// Used for targets on a shelf tier.
    pub frontal_grid: FrontalGrid,
    /// Used for everything else.
    pub hemisphere: Hemisphere,
}

/// Which layout was chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum ViewpointLayout {
    /// A frontal grid in front of the named shelf tier.
    FrontalGrid {
        /// Name of the tier surface, e.g. `shelf.tier1`.
        tier: String,
    },
    /// A hemisphere around the target.
    Hemisphere,
}

/// The shelf tier a point rests on or above: the highest tier surface under the point whose
/// footprint contains it and whose clearance reaches it.
pub fn shelf_tier_under(scene: &Scene, point: &Point3<f64>) -> Option<SupportSurface> {
    scene
        .fixtures()
        .iter()
        .filter(|f| matches!(f.kind, FixtureKind::Shelf(_)))
        .flat_map(|f| f.surfaces())
        .filter(|s| {
            let p = s.pose.inverse_transform_point(point);
            p.x.abs() <= s.half_extents[0]
                && p.y.abs() <= s.half_extents[1]
                && p.z >= -1e-6
                && p.z <= s.clearance
        })
        .max_by(|a, b| a.pose.translation.z.total_cmp(&b.pose.translation.z))
}

/// The point viewpoints aim at: the centre of the target's bounding box.
pub fn target_point(scene: &Scene) -> Option<Point3<f64>> {
    scene.target().map(|t| t.aabb().center())
}

/// Candidate viewpoints aimed at `target`: a frontal grid if the target is on a shelf tier,
/// else a hemisphere. Deterministic.
pub fn scene_viewpoints(
    scene: &Scene,
    target: &Point3<f64>,
    options: &ViewpointOptions,
) -> Result<(ViewpointLayout, Vec<Viewpoint>), RenderError> {
    match shelf_tier_under(scene, target) {
        Some(tier) => {
            let views = frontal_grid(&tier, target, &options.frontal_grid)?;
            Ok((ViewpointLayout::FrontalGrid { tier: tier.name }, views))
        }
        None => Ok((
            ViewpointLayout::Hemisphere,
            hemisphere(target, &options.hemisphere)?,
        )),
    }
}
