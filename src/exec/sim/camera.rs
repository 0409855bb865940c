//! Rendering a capture of the simulated scene and deciding whether it detects the target.

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::DetectionConfig;
use super::primitives::ScenePrimitives;
use crate::exec::{DepthImage, DetectionVerdict, ExecError, Observation};
use crate::geometry::{CameraSettings, Pose, Scene};
use crate::render::{Camera, PreparedScene, shaded_image};

/// A camera with the given intrinsics at `pose` (optical frame to world).
pub(crate) fn camera_at(pose: Pose, intrinsics: &CameraSettings) -> Result<Camera, ExecError> {
    Ok(Camera::new(pose, intrinsics.width, intrinsics.height)?
        .with_vertical_fov_degrees(intrinsics.fov_deg)?
        .with_far(intrinsics.far)?
        .with_near(intrinsics.near)?)
}

/// Renders `scene` from `camera` and runs the detection test on its target.
pub(crate) fn capture(
    scene: &Scene,
    primitives: &ScenePrimitives,
    camera: Camera,
    detection: &DetectionConfig,
    rng: &mut ChaCha8Rng,
    sequence: u64,
) -> Result<Observation, ExecError> {
    let prepared = PreparedScene::new(scene)?;
    let segmentation = prepared.segment(&camera);
    let rgb = shaded_image(&prepared, &camera, &segmentation);
    let verdict = scene.target().map(|target| {
        let center = Point3::from(target.pose().translation.vector);
        let in_field_of_view = in_view(&camera, &center);
        let blocked_by = if detection.require_line_of_sight {
            line_of_sight_blocker(primitives, &camera, target.id(), &center)
        } else {
            None
        };
        DetectionVerdict {
            target: target.id(),
            in_field_of_view,
            line_of_sight_clear: blocked_by.is_none(),
            blocked_by,
            target_pixels: segmentation.count(target.id()),
            min_target_pixels: detection.min_target_pixels,
        }
    });
    let detected = match (&verdict, scene.target()) {
        (Some(v), Some(target)) if v.detected() => Some(noisy(target.pose(), detection, rng)),
        _ => None,
    };
    Ok(Observation {
        depth: DepthImage::from_segmentation(&segmentation),
        segmentation: Some(segmentation),
        camera,
        rgb,
        detected,
        verdict,
        sequence,
    })
}

/// Whether `point` projects inside the image between the clipping distances.
fn in_view(camera: &Camera, point: &Point3<f64>) -> bool {
    camera.project(point).is_some_and(|(x, y, depth)| {
        (0.0..=f64::from(camera.width())).contains(&x)
            && (0.0..=f64::from(camera.height())).contains(&y)
            && depth >= camera.near()
            && depth <= camera.far()
    })
}

/// The body the ray from the camera to the target's centre meets before the target, if any.
fn line_of_sight_blocker(
    primitives: &ScenePrimitives,
    camera: &Camera,
    target: crate::geometry::ObjectId,
    center: &Point3<f64>,
) -> Option<crate::geometry::ObjectId> {
    let eye = camera.eye();
    let offset = center - eye;
    let distance = offset.norm();
    let direction = offset.try_normalize(1e-12)?;
    // Where the ray enters the target (0 when the camera is inside it); anything met before
    // that blocks the view.
    let entry = primitives
        .ray_entry(target, &eye, &direction, distance)
        .unwrap_or(distance);
    primitives
        .first_hit(&eye, &direction, entry, target)
        .filter(|(_, t)| *t < entry)
        .map(|(id, _)| id)
}

/// The target's pose as a detector with the configured noise would report it.
fn noisy(pose: &Pose, detection: &DetectionConfig, rng: &mut ChaCha8Rng) -> Pose {
    if detection.position_noise == 0.0 && detection.yaw_noise == 0.0 {
        return *pose;
    }
    let offset =
        Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * detection.position_noise;
    let yaw =
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), gaussian(rng) * detection.yaw_noise);
    Pose::from_parts(
        Translation3::from(pose.translation.vector + offset),
        yaw * pose.rotation,
    )
}

/// A standard normal sample (Box–Muller), so the noise needs no extra dependency.
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
