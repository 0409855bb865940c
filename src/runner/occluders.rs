//! Which known objects could be hiding the ghost target: those in front of it, pixel by
//! pixel, from the cameras the robot could look through. Only these are offered to the
//! skeleton search as objects to move, which keeps the search to the choices that matter.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::geometry::{ObjectId, Scene};
use crate::render::{Camera, PreparedScene};

/// The movable objects of `scene` that cover part of its target from any of `cameras`,
/// most covering first (ties by name), at most `max`.
pub fn occluders_of_target(scene: &Scene, cameras: &[Camera], max: usize) -> Vec<String> {
    let Some(target) = scene.target() else {
        return Vec::new();
    };
    let Ok(prepared) = PreparedScene::new(scene) else {
        return Vec::new();
    };
    // The views are independent; their counts are summed, so the order they come in
    // does not matter.
    let views: Vec<_> = cameras
        .par_iter()
        .map(|camera| prepared.covering_pixels(target.id(), camera))
        .collect();
    let mut covered: HashMap<ObjectId, usize> = HashMap::new();
    for (id, n) in views.into_iter().flatten() {
        *covered.entry(id).or_default() += n;
    }
    let mut ranked: Vec<(usize, String)> = covered
        .into_iter()
        .filter_map(|(id, n)| {
            scene
                .object(id)
                .filter(|o| o.is_movable())
                .map(|o| (n, o.name().to_string()))
        })
        .collect();
    ranked.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    ranked.into_iter().take(max).map(|(_, n)| n).collect()
}
