//! Target-pixel counting: `n_vis`, the number of pixels that show the target, without
//! rendering the rest of the image.
//!
//! Only pixels inside the target's projected rectangle are traced. Each one first intersects
//! the target; only if it is hit are the potential occluders tested (those whose rectangle
//! overlaps and whose depth range starts before the target's ends, front to back), and the
//! first one that is closer ends the pixel. The nearest-hit rule is the segmentation's, so
//! the count equals `segment(camera).count(target)` exactly.

use super::camera::Camera;
use super::tracer::{CameraView, ObjectView, PreparedScene, closer, intersect};
use crate::geometry::ObjectId;

impl PreparedScene {
    /// Number of pixels of `camera`'s image that show the scene's target; 0 when the scene
    /// has no target or the target is not rendered.
    pub fn count_target_pixels(&self, camera: &Camera) -> usize {
        match self.target {
            Some(target) => self.count_object_pixels(target, camera),
            None => 0,
        }
    }

    /// Number of pixels of `camera`'s image that show object `id` (0 when it is not rendered).
    pub fn count_object_pixels(&self, id: ObjectId, camera: &Camera) -> usize {
        let Some(slot) = self.slot_of(id) else {
            return 0;
        };
        let Some(view) = self.view_around(camera, slot) else {
            return 0;
        };
        match target_and_occluders(&view, slot) {
            Some((target, occluders)) => count_visible(&view, target, &occluders),
            None => 0,
        }
    }

    /// For each object that hides part of object `id` from `camera`, the number of pixels in
    /// which it is the one seen instead: the pixels where `id`'s surface lies within the
    /// image and the segmentation shows another object. Only `id`'s projected rectangle is
    /// traced; the attribution follows the segmentation's nearest-hit rule exactly.
    pub fn covering_pixels(&self, id: ObjectId, camera: &Camera) -> Vec<(ObjectId, usize)> {
        let Some(slot) = self.slot_of(id) else {
            return Vec::new();
        };
        let Some(view) = self.view_around(camera, slot) else {
            return Vec::new();
        };
        let Some((target, occluders)) = target_and_occluders(&view, slot) else {
            return Vec::new();
        };
        let mut counts: Vec<usize> = vec![0; occluders.len()];
        let rect = target.rect;
        for v in rect.v0..rect.v1 {
            for u in rect.u0..rect.u1 {
                let t = view.hit_depth(target, u, v);
                if !t.is_finite() {
                    continue;
                }
                let mut best = (t, target.slot, None);
                for (i, o) in occluders.iter().enumerate() {
                    // Front to back by z_min: nothing further on can be nearer.
                    if o.z_min > best.0 {
                        break;
                    }
                    if !o.rect.contains(u, v) {
                        continue;
                    }
                    let t_o = view.clip(intersect(
                        &o.primitive,
                        view.scene,
                        &o.origin,
                        &o.direction(u, v),
                    ));
                    if closer(t_o, o.slot, best.0, best.1) {
                        best = (t_o, o.slot, Some(i));
                    }
                }
                if let Some(i) = best.2 {
                    counts[i] += 1;
                }
            }
        }
        occluders
            .iter()
            .zip(counts)
            .filter(|(_, n)| *n > 0)
            .filter_map(|(o, n)| self.objects.get(o.slot as usize).map(|p| (p.id, n)))
            .collect()
    }
}

/// The object in `slot` as `view` sees it (none when it is culled), and the objects that may
/// hide part of it: those whose rectangle overlaps its own and whose depth range starts
/// before its own ends. They keep the view's front-to-back order, so a loop over them can
/// stop at the first whose depth range starts beyond a pixel's hit.
fn target_and_occluders<'v>(
    view: &'v CameraView<'_>,
    slot: usize,
) -> Option<(&'v ObjectView, Vec<&'v ObjectView>)> {
    let target = view.objects.iter().find(|o| o.slot as usize == slot)?;
    let occluders = view
        .objects
        .iter()
        .filter(|o| {
            o.slot != target.slot && o.rect.overlaps(&target.rect) && o.z_min <= target.z_max
        })
        .collect();
    Some((target, occluders))
}

fn count_visible(view: &CameraView<'_>, target: &ObjectView, occluders: &[&ObjectView]) -> usize {
    let rect = target.rect;
    let hides = |o: &ObjectView, u: u32, v: u32, t: f32| {
        o.z_min <= t && o.rect.contains(u, v) && {
            let d = o.direction(u, v);
            let t_o = view.clip(intersect(&o.primitive, view.scene, &o.origin, &d));
            closer(t_o, o.slot, t, target.slot)
        }
    };
    // Neighbouring pixels are mostly hidden by the same object, so the one that hid the
    // last hidden pixel is asked first; whether any occluder hides a pixel does not depend
    // on the order they are asked in.
    let mut last: Option<usize> = None;
    let mut count = 0;
    for v in rect.v0..rect.v1 {
        for u in rect.u0..rect.u1 {
            let t = view.hit_depth(target, u, v);
            if !t.is_finite() {
                continue;
            }
            if last.is_some_and(|i| hides(occluders[i], u, v, t)) {
                continue;
            }
            let hider = occluders
                .iter()
                .enumerate()
                .take_while(|(_, o)| o.z_min <= t)
                .filter(|(i, _)| Some(*i) != last)
                .find(|(_, o)| hides(o, u, v, t))
                .map(|(i, _)| i);
            match hider {
                Some(i) => last = Some(i),
                None => count += 1,
            }
        }
    }
    count
}
