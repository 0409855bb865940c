//! One sensing viewpoint over the known scene, prepared for belief updates: the camera, the
//! known scene's depth image, its collision world and the occluders' cones.

use rayon::prelude::*;

use super::error::BeliefError;
use super::occlusion_cone::OcclusionCone;
use super::target_model::TargetModel;
use super::visibility::TargetPixels;
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{CameraSettings, ObjectId, Pose, Scene, SceneObject};
use crate::render::{Camera, PreparedScene, RenderFilter, Segmentation, Viewpoint};

/// The known scene seen from one camera. Built once per executed `Detect`; every particle's
/// visibility is then a render of the target alone compared against this view's depth.
///
/// The scene's own target object, if it names one, is left out of everything: it stands
/// where the simulator put the real target, which the belief must not know.
#[derive(Clone, Debug)]
pub struct SensingView {
    camera: Camera,
    known: Segmentation,
    world: CollisionWorld,
    ignored: Vec<ObjectId>,
    hypothesis_id: ObjectId,
    cones: Vec<OcclusionCone>,
}

/// A camera at `viewpoint` with the scene's intrinsics (field of view, resolution, clipping).
pub fn camera_at(viewpoint: &Viewpoint, settings: &CameraSettings) -> Result<Camera, BeliefError> {
    Ok(viewpoint
        .camera(settings.width, settings.height)?
        .with_vertical_fov_degrees(settings.fov_deg)?
        .with_near(settings.near)?
        .with_far(settings.far)?)
}

impl SensingView {
    /// The known objects of `scene` (all but its target) seen by `camera`.
    pub fn new(scene: &Scene, camera: Camera) -> Result<Self, BeliefError> {
        let target = scene.target().map(SceneObject::id);
        let prepared = PreparedScene::with_filter(scene, &RenderFilter::all().hide_target(true))?;
        let known = prepared.segment(&camera);
        let ignored: Vec<ObjectId> = target.into_iter().collect();
        let eye = camera.eye();
        let cones = scene
            .movable_objects()
            .filter(|o| Some(o.id()) != target)
            .filter_map(|o| OcclusionCone::of_object(&eye, o))
            .collect();
        // An id no object of the scene carries, unless the scene's own target (left out of
        // the render) lends its id.
        let hypothesis_id = target.unwrap_or(ObjectId(scene.object_set().id_bound() as u32));
        Ok(Self {
            camera,
            known,
            world: CollisionWorld::new(scene),
            ignored,
            hypothesis_id,
            cones,
        })
    }

    /// The known objects of `scene` seen from `viewpoint` with the scene's camera settings.
    pub fn from_viewpoint(scene: &Scene, viewpoint: &Viewpoint) -> Result<Self, BeliefError> {
        Self::new(scene, camera_at(viewpoint, scene.camera())?)
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Segmentation and depth of the known scene (the target left out).
    pub fn known_segmentation(&self) -> &Segmentation {
        &self.known
    }

    /// The known objects for free-space tests.
    pub fn collision_world(&self) -> &CollisionWorld {
        &self.world
    }

    /// Objects the free-space tests disregard (the scene's copy of the target).
    pub fn ignored(&self) -> &[ObjectId] {
        &self.ignored
    }

    /// The id a hypothetical target carries in renders of this view.
    pub fn hypothesis_id(&self) -> ObjectId {
        self.hypothesis_id
    }

    /// Occlusion cones of every movable known object from this camera.
    pub fn occlusion_cones(&self) -> &[OcclusionCone] {
        &self.cones
    }

    /// Pixel counts of the target placed at `pose`: `visible` pixels show it in the known
    /// scene, `silhouette` pixels would show it with nothing else rendered. `scratch` is a
    /// reusable buffer (any size).
    pub fn target_pixels_with(
        &self,
        target: &TargetModel,
        pose: &Pose,
        scratch: &mut Segmentation,
    ) -> Result<TargetPixels, BeliefError> {
        if outside_view(&self.camera, pose, target.shape().bounding_radius()) {
            return Ok(TargetPixels::default());
        }
        let id = self.hypothesis_id;
        let mut alone = PreparedScene::empty(Some(id));
        alone.push(
            id,
            target.name(),
            pose,
            target.shape(),
            target.colour().to_array(),
        )?;
        alone.segment_into(&self.camera, scratch);
        let mut pixels = TargetPixels::default();
        let (u_range, v_range) = pixel_bounds(&self.camera, &target.shape().aabb(pose));
        let width = self.camera.width() as usize;
        let (target_depths, known_depths) = (scratch.depths(), self.known.depths());
        let centre_pixel = self
            .camera
            .project(&target.center_at(pose))
            .filter(|(x, y, _)| {
                *x >= 0.0
                    && *y >= 0.0
                    && *x < f64::from(self.camera.width())
                    && *y < f64::from(self.camera.height())
            })
            .map(|(x, y, _)| y as usize * width + x as usize);
        if let Some(i) = centre_pixel
            && let (Some(t), Some(k)) = (target_depths.get(i), known_depths.get(i))
        {
            pixels.centre_visible = t.is_finite() && t < k;
        }
        for v in v_range {
            let row = v as usize * width;
            let span = row + u_range.start as usize..row + u_range.end as usize;
            let (Some(target_row), Some(known_row)) =
                (target_depths.get(span.clone()), known_depths.get(span))
            else {
                continue;
            };
            for (target_depth, known_depth) in target_row.iter().zip(known_row) {
                if target_depth.is_finite() {
                    pixels.silhouette += 1;
                    // Strictly closer: appended last, the target loses exact depth ties.
                    if target_depth < known_depth {
                        pixels.visible += 1;
                    }
                }
            }
        }
        Ok(pixels)
    }

    /// [`Self::target_pixels_with`] with a fresh buffer.
    pub fn target_pixels(
        &self,
        target: &TargetModel,
        pose: &Pose,
    ) -> Result<TargetPixels, BeliefError> {
        let mut scratch = Segmentation::background(1, 1);
        self.target_pixels_with(target, pose, &mut scratch)
    }

    /// Pixel counts of the target at each pose, in order, spread over rayon's threads (each
    /// count is a pure function of the view and the pose, so the result does not depend on
    /// the thread count).
    pub fn target_pixels_many<'p>(
        &self,
        target: &TargetModel,
        poses: impl IndexedParallelIterator<Item = &'p Pose>,
    ) -> Result<Vec<TargetPixels>, BeliefError> {
        poses
            .map_init(
                || Segmentation::background(1, 1),
                |scratch, pose| self.target_pixels_with(target, pose, scratch),
            )
            .collect()
    }
}

/// Whether a ball of `radius` around the origin of `pose` lies wholly outside the camera's
/// viewing frustum (behind the near plane, beyond the far plane or beside the image), so no
/// pixel can show what it holds. Slightly conservative against rounding.
fn outside_view(camera: &Camera, pose: &Pose, radius: f64) -> bool {
    let p = camera
        .pose()
        .inverse_transform_point(&nalgebra::Point3::from(pose.translation.vector));
    let r = radius * (1.0 + 1e-3) + 1e-4;
    if !(p.coords.iter().all(|c| c.is_finite()) && r.is_finite()) {
        return false;
    }
    if p.z + r < camera.near() || p.z - r > camera.far() {
        return true;
    }
    let f = camera.focal_length_pixels();
    // Half the image plus one pixel of slack, as a tangent of the half field of view.
    let half_x = (0.5 * f64::from(camera.width()) + 1.0) / f;
    let half_y = (0.5 * f64::from(camera.height()) + 1.0) / f;
    // Signed distance of the ball's centre to each side plane through the eye.
    let beyond = |lateral: f64, half: f64| (lateral.abs() - half * p.z) / half.hypot(1.0) > r;
    beyond(p.x, half_x) || beyond(p.y, half_y)
}

/// Columns and rows whose pixel-centre rays can hit something inside `aabb`: its projected
/// corners widened by two pixels, or the whole image when a corner is not in front of the
/// camera.
fn pixel_bounds(
    camera: &Camera,
    aabb: &crate::geometry::Aabb,
) -> (std::ops::Range<u32>, std::ops::Range<u32>) {
    let (width, height) = (camera.width(), camera.height());
    let whole = (0..width, 0..height);
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for corner in 0..8u8 {
        let pick = |bit: u8, lo: f64, hi: f64| if corner & bit == 0 { lo } else { hi };
        let p = nalgebra::Point3::new(
            pick(1, aabb.mins.x, aabb.maxs.x),
            pick(2, aabb.mins.y, aabb.maxs.y),
            pick(4, aabb.mins.z, aabb.maxs.z),
        );
        let Some((x, y, _)) = camera.project(&p) else {
            return whole;
        };
        x_min = x_min.min(x);
        x_max = x_max.max(x);
        y_min = y_min.min(y);
        y_max = y_max.max(y);
    }
    if !(x_min.is_finite() && x_max.is_finite() && y_min.is_finite() && y_max.is_finite()) {
        return whole;
    }
    // Pixel u's ray passes through x = u + 0.5.
    const SLACK: f64 = 2.0;
    let clamp = |value: f64, limit: u32| value.clamp(0.0, f64::from(limit)) as u32;
    (
        clamp((x_min - 0.5 - SLACK).floor(), width)
            ..clamp((x_max - 0.5 + SLACK).ceil() + 1.0, width),
        clamp((y_min - 0.5 - SLACK).floor(), height)
            ..clamp((y_max - 0.5 + SLACK).ceil() + 1.0, height),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_translation;

    #[test]
    fn frustum_culling_is_conservative() {
        // Identity optical frame: looking along +z, 60° field of view, 64 × 64 pixels.
        let camera = Camera::new(Pose::identity(), 64, 64).unwrap();
        let at = |x, y, z| pose_from_translation(x, y, z);
        assert!(!outside_view(&camera, &at(0.0, 0.0, 1.0), 0.05));
        assert!(outside_view(&camera, &at(0.0, 0.0, -1.0), 0.05), "behind");
        // The image edge at 1 m is tan(30°) = 0.577 m off axis.
        assert!(outside_view(&camera, &at(0.7, 0.0, 1.0), 0.05));
        assert!(
            !outside_view(&camera, &at(0.6, 0.0, 1.0), 0.05),
            "straddles the edge"
        );
        assert!(!outside_view(&camera, &at(0.0, -0.6, 1.0), 0.05));
        assert!(outside_view(&camera, &at(0.0, -0.7, 1.0), 0.05));
        let far = camera.clone().with_far(2.0).unwrap();
        assert!(outside_view(&far, &at(0.0, 0.0, 2.1), 0.05));
    }
}
