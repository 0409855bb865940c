//! What `sample-viewpoint` and `visibility-cost` share: the scene hypothesis with the target
//! at the queried pose, cameras with the scene's intrinsics, the arm's camera position, and
//! the paper's c_view of a viewpoint (Sec. IV-G).

use nalgebra::Point3;

use super::inputs;
use crate::evaluate::{ViewCostParams, ViewCostTerms};
use crate::geometry::{Pose, Scene, SceneObject};
use crate::render::viewpoints::Viewpoint;
use crate::render::{Camera, Execution, PreparedScene};
use crate::streams::context::{RobotContext, StreamParams};
use crate::streams::error::StreamError;

/// The checked c_view parameters of the run.
pub(crate) fn view_params(
    stream: &str,
    params: &StreamParams,
) -> Result<ViewCostParams, StreamError> {
    ViewCostParams::new(
        params.lambda_vis,
        params.lambda_effort,
        params.sigma_pix,
        params.d_max,
    )
    .map_err(|e| inputs::bad_parameters(stream, &e))
}

/// `scene` with `object` moved to `pose` and made the target whose pixels are counted.
pub(crate) fn with_target_at(
    stream: &str,
    scene: &Scene,
    object: &SceneObject,
    pose: &Pose,
) -> Result<Scene, StreamError> {
    let mut hypothesis = scene.clone();
    let id = object.id();
    hypothesis
        .set_pose(id, *pose)
        .and_then(|()| hypothesis.set_target(Some(id)))
        .map_err(|e| {
            StreamError::failed(stream, format!("cannot move `{}`: {e}", object.name()))
        })?;
    Ok(hypothesis)
}

/// A square `size`-pixel camera at `viewpoint` with the scene's field of view and clipping.
pub(crate) fn camera_at(
    stream: &str,
    viewpoint: &Viewpoint,
    scene: &Scene,
    size: u32,
) -> Result<Camera, StreamError> {
    let settings = scene.camera();
    viewpoint
        .camera(size, size)
        .and_then(|c| c.with_vertical_fov_degrees(settings.fov_deg))
        .and_then(|c| c.with_near(settings.near))
        .and_then(|c| c.with_far(settings.far))
        .map_err(|e| StreamError::failed(stream, format!("cannot render the viewpoint: {e}")))
}

/// World position of the arm's camera at configuration `q`: p_current of the paper when `q`
/// is the current configuration.
pub(crate) fn camera_position(
    stream: &str,
    robot: &RobotContext,
    q: &[f64],
) -> Result<Point3<f64>, StreamError> {
    let link = robot
        .model
        .link_pose(q, robot.tool_link)
        .map_err(|e| StreamError::failed(stream, format!("forward kinematics failed: {e}")))?;
    let camera = robot.world_from_base * link * robot.camera_mount.link_from_camera;
    Ok(Point3::from(camera.translation.vector))
}

/// The pose the tool link must reach, in the robot's base frame, for the camera to be at
/// `viewpoint`.
pub(crate) fn tool_target(robot: &RobotContext, viewpoint: &Viewpoint) -> Pose {
    robot.world_from_base.inverse() * robot.camera_mount.link_pose(&viewpoint.pose)
}

/// c_vis, c̄_effort and c_view of every viewpoint, rendered as one batch of `size`² target
/// counts of `hypothesis` (whose target is the object looked for).
pub(crate) fn score_viewpoints(
    stream: &str,
    hypothesis: &Scene,
    viewpoints: &[Viewpoint],
    size: u32,
    p_current: &Point3<f64>,
    params: &ViewCostParams,
) -> Result<Vec<ViewCostTerms>, StreamError> {
    let cameras = viewpoints
        .iter()
        .map(|v| camera_at(stream, v, hypothesis, size))
        .collect::<Result<Vec<_>, _>>()?;
    let prepared = PreparedScene::new(hypothesis)
        .map_err(|e| StreamError::failed(stream, format!("cannot prepare the scene: {e}")))?;
    // A handful of tiny renders is cheaper on the calling thread than handed to rayon.
    let execution = if cameras.len() > 4 {
        Execution::Parallel
    } else {
        Execution::Sequential
    };
    let counts = prepared.count_target_pixels_many(&cameras, execution);
    viewpoints
        .iter()
        .zip(counts)
        .map(|(v, n_vis)| {
            params
                .evaluate(n_vis, p_current, &v.eye)
                .map_err(|e| inputs::bad_parameters(stream, &e))
        })
        .collect()
}
