//! A camera as Foxglove sees one: its optical frame in the transform tree, its calibration
//! (so images can be projected into the 3D view) and its frustum drawn as lines.

use foxglove::messages::{
    CameraCalibration, FrameTransform, FrameTransforms, LinePrimitive, SceneUpdate, Timestamp,
    line_primitive,
};
use nalgebra::Point3;

use super::convert;
use super::scene_update::{WORLD_FRAME, delete_all_before, pair, world_entity};
use crate::render::Camera;

/// How far (z-depth, metres) the frustum is drawn when the camera's far distance does not
/// cut it shorter: long enough to show what it looks at, short enough not to clutter.
pub const DEFAULT_FRUSTUM_DEPTH: f64 = 0.35;

const FRUSTUM_RGB: [u8; 3] = [255, 190, 30];
/// Line width in screen pixels.
const FRUSTUM_LINE_WIDTH: f64 = 2.0;

/// The optical frame's name for camera `name`.
pub(crate) fn camera_frame(name: &str) -> String {
    format!("camera/{name}")
}

/// The world → optical-frame transform of the camera.
pub(crate) fn camera_transform(name: &str, camera: &Camera, stamp: Timestamp) -> FrameTransforms {
    let pose = camera.pose();
    FrameTransforms {
        transforms: vec![FrameTransform {
            timestamp: Some(stamp),
            parent_frame_id: WORLD_FRAME.to_owned(),
            child_frame_id: camera_frame(name),
            translation: Some(convert::vector(&pose.translation.vector)),
            rotation: Some(convert::quaternion(&pose.rotation)),
        }],
    }
}

/// Pinhole intrinsics without distortion.
///
/// The project's images put pixel `(u, v)`'s centre at `(u + 0.5, v + 0.5)`; Foxglove, like
/// ROS and OpenCV, puts it at `(u, v)`, so the principal point moves by half a pixel.
pub(crate) fn calibration(name: &str, camera: &Camera, stamp: Timestamp) -> CameraCalibration {
    let f = camera.focal_length_pixels();
    let (cx, cy) = camera.principal_point();
    let (cx, cy) = (cx - 0.5, cy - 0.5);
    CameraCalibration {
        timestamp: Some(stamp),
        frame_id: camera_frame(name),
        width: camera.width(),
        height: camera.height(),
        distortion_model: "plumb_bob".to_owned(),
        d: vec![0.0; 5],
        k: vec![f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
        r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: vec![f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    }
}

/// The frustum's corners in the optical frame at z-depth `depth`, in image order: top-left,
/// top-right, bottom-right, bottom-left.
pub(crate) fn frustum_corners(camera: &Camera, depth: f64) -> [Point3<f64>; 4] {
    let f = camera.focal_length_pixels();
    let (cx, cy) = camera.principal_point();
    let (w, h) = (f64::from(camera.width()), f64::from(camera.height()));
    [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        .map(|(x, y)| Point3::new((x - cx) / f * depth, (y - cy) / f * depth, depth))
}

/// The frustum as a line list in the world: four edges from the eye and the rectangle at
/// `depth` (clamped into the camera's near–far range).
pub(crate) fn frustum_update(
    name: &str,
    camera: &Camera,
    depth: f64,
    stamp: Timestamp,
) -> SceneUpdate {
    let depth = depth.min(camera.far()).max(camera.near());
    let corners = frustum_corners(camera, depth);
    let eye = Point3::origin();
    let mut points = Vec::with_capacity(16);
    for (i, corner) in corners.iter().enumerate() {
        let next = &corners[(i + 1) % corners.len()];
        for p in [&eye, corner, corner, next] {
            points.push(convert::point(p));
        }
    }
    let mut entity = world_entity(format!("frustum/{name}"), stamp);
    entity.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineList as i32,
        pose: Some(convert::pose(camera.pose())),
        thickness: FRUSTUM_LINE_WIDTH,
        scale_invariant: true,
        points,
        color: Some(convert::rgb8(FRUSTUM_RGB, 1.0)),
        colors: Vec::new(),
        indices: Vec::new(),
    });
    entity.metadata.push(pair("camera", name));
    entity.metadata.push(pair(
        "image",
        format!("{}x{}", camera.width(), camera.height()),
    ));
    entity.metadata.push(pair(
        "vertical_fov_deg",
        format!("{:.2}", camera.vertical_fov().to_degrees()),
    ));
    SceneUpdate {
        deletions: vec![delete_all_before(stamp)],
        entities: vec![entity],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn frustum_corners_project_onto_the_image_corners() {
        let camera = Camera::look_at(
            &Point3::new(0.2, -0.3, 0.9),
            &Point3::new(0.7, 0.1, 0.5),
            &Vector3::z(),
            48,
            32,
        )
        .unwrap();
        let pose = camera.pose();
        let expected = [(0.0, 0.0), (48.0, 0.0), (48.0, 32.0), (0.0, 32.0)];
        for (corner, (x, y)) in frustum_corners(&camera, 0.4).iter().zip(expected) {
            let (u, v, depth) = camera.project(&(pose * corner)).unwrap();
            assert!((u - x).abs() < 1e-9 && (v - y).abs() < 1e-9, "{u} {v}");
            assert!((depth - 0.4).abs() < 1e-12);
        }
    }

    #[test]
    fn calibration_projects_like_the_camera_with_pixel_centres_at_integers() {
        let camera = Camera::new(nalgebra::Isometry3::identity(), 64, 48).unwrap();
        let c = calibration("hand", &camera, Timestamp::new(0, 0));
        let point = Point3::new(0.05, -0.02, 0.6);
        let (x, y, _) = camera.project(&point).unwrap();
        let u = c.k[0] * point.x / point.z + c.k[2];
        let v = c.k[4] * point.y / point.z + c.k[5];
        assert!((u - (x - 0.5)).abs() < 1e-9 && (v - (y - 0.5)).abs() < 1e-9);
        assert_eq!(c.frame_id, "camera/hand");
    }
}
