//! How much of the target the initial view shows, by ray-cast target-pixel counting.

use super::initial_view::InitialView;
use crate::geometry::{Aabb, ObjectId, Scene, SceneObject};
use crate::render::viewpoints::{ViewpointOptions, scene_viewpoints};
use crate::render::{Camera, PreparedScene, RenderError, RenderFilter};

/// Supersampling factor of the hidden-target check. Odd, so the scene camera's pixel
/// centres are a subset of the checked ones: zero pixels here means zero at the scene's
/// resolution, with three times the margin against slivers between pixel centres.
pub const HIDDEN_CHECK_SCALE: u32 = 3;

/// Target pixels of the scene's camera at `view`, rendered at `scale` times its resolution.
pub fn target_pixels(scene: &Scene, view: &InitialView, scale: u32) -> Result<usize, RenderError> {
    let camera = view.camera(scene.camera(), scale)?;
    Ok(PreparedScene::new(scene)?.count_target_pixels(&camera))
}

/// Whether the target shows fewer than `min_pixels` pixels from the initial view and from
/// every candidate viewpoint `options` lays out around it (64 × 64 renders, as the detector
/// sees them): no view finds it before an occluder is moved.
pub fn hidden_from_every_view(
    scene: &Scene,
    view: &InitialView,
    options: &ViewpointOptions,
    min_pixels: usize,
) -> Result<bool, RenderError> {
    let Some(target) = scene.target() else {
        return Ok(true);
    };
    let prepared = PreparedScene::new(scene)?;
    if prepared.count_target_pixels(&view.camera(scene.camera(), 1)?) >= min_pixels {
        return Ok(false);
    }
    let centre = target.aabb().center();
    let Ok((_, views)) = scene_viewpoints(scene, &centre, options) else {
        return Ok(true);
    };
    let size = scene.camera().width.max(1);
    for v in &views {
        let Ok(camera) = v.camera(size, size) else {
            continue;
        };
        if prepared.count_target_pixels(&camera) >= min_pixels {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Target pixels with every movable object but the target left out: what the view would
/// show if the clutter were gone (fixtures still occlude).
pub fn unoccluded_target_pixels(
    scene: &Scene,
    view: &InitialView,
    scale: u32,
) -> Result<usize, RenderError> {
    let target = scene.target().map(SceneObject::id);
    let filter = scene
        .movable_objects()
        .filter(|o| Some(o.id()) != target)
        .fold(RenderFilter::all(), |f, o| f.exclude(o.id()));
    let camera = view.camera(scene.camera(), scale)?;
    Ok(PreparedScene::with_filter(scene, &filter)?.count_target_pixels(&camera))
}

/// Whether the target's bounding box projects entirely into the image of the scene's camera
/// at `view` (in front of the camera and inside its field of view).
pub fn target_in_frame(scene: &Scene, view: &InitialView) -> Result<bool, RenderError> {
    let Some(target) = scene.target() else {
        return Ok(false);
    };
    let camera = view.camera(scene.camera(), 1)?;
    Ok(aabb_in_frame(&camera, &target.aabb()))
}

/// Whether every corner of `aabb` projects in front of `camera` and inside its image.
pub fn aabb_in_frame(camera: &Camera, aabb: &Aabb) -> bool {
    let (w, h) = (f64::from(camera.width()), f64::from(camera.height()));
    (0..8).all(|i| {
        let corner = nalgebra::Point3::new(
            if i & 1 == 0 { aabb.mins.x } else { aabb.maxs.x },
            if i & 2 == 0 { aabb.mins.y } else { aabb.maxs.y },
            if i & 4 == 0 { aabb.mins.z } else { aabb.maxs.z },
        );
        camera
            .project(&corner)
            .is_some_and(|(x, y, _)| (0.0..=w).contains(&x) && (0.0..=h).contains(&y))
    })
}

/// For each movable non-target object, how many target pixels (at `scale`) it hides on its
/// own: the unoccluded count minus the count with only that object (and the fixtures)
/// present. Objects in id order.
pub fn pixels_hidden_by_each(
    scene: &Scene,
    view: &InitialView,
    scale: u32,
) -> Result<Vec<(ObjectId, usize)>, RenderError> {
    let target = scene.target().map(SceneObject::id);
    let camera = view.camera(scene.camera(), scale)?;
    let others: Vec<ObjectId> = scene
        .movable_objects()
        .filter(|o| Some(o.id()) != target)
        .map(SceneObject::id)
        .collect();
    let alone = |keep: Option<ObjectId>| -> Result<usize, RenderError> {
        let filter = others
            .iter()
            .filter(|id| Some(**id) != keep)
            .fold(RenderFilter::all(), |f, id| f.exclude(*id));
        Ok(PreparedScene::with_filter(scene, &filter)?.count_target_pixels(&camera))
    };
    let free = alone(None)?;
    others
        .iter()
        .map(|id| Ok((*id, free.saturating_sub(alone(Some(*id))?))))
        .collect()
}
