//! A joint trajectory as the path of the robot's tool point (a line strip in the world) and
//! as its joint values over time (JSON).

use foxglove::messages::{LinePrimitive, SceneUpdate, Timestamp, line_primitive};
use nalgebra::{Isometry3, Point3};
use schemars::JsonSchema;
use serde::Serialize;

use super::convert;
use super::scene_update::{delete_all_before, pair, world_entity};
use crate::robot::{JointTrajectory, KinematicsError, LinkId, RobotModel};

/// Schema name of [`TrajectoryMessage`].
pub(crate) const TRAJECTORY_SCHEMA: &str = "imagine_tamp.JointTrajectory";

/// Largest joint step (radians, max-norm) between drawn tool points: fine enough that the
/// drawn path follows the arc the tool really sweeps between waypoints.
const PATH_RESOLUTION: f64 = 0.05;
const PATH_RGB: [u8; 3] = [230, 60, 140];
/// Line width in screen pixels.
const PATH_LINE_WIDTH: f64 = 3.0;

/// The link whose origin traces the path: `preferred` when the model has it, else the first
/// link whose name contains `tcp`, else the link deepest in the tree (the first one on ties).
pub(crate) fn tool_link(model: &RobotModel, preferred: Option<&str>) -> LinkId {
    if let Some(id) = preferred.and_then(|name| model.link_id(name)) {
        return id;
    }
    let links = model.links();
    if let Some(i) = links
        .iter()
        .position(|l| l.name.to_ascii_lowercase().contains("tcp"))
    {
        return LinkId(i);
    }
    let mut best = (model.root(), 0);
    for i in 0..links.len() {
        let depth = model.path_from_root(LinkId(i)).len();
        if depth > best.1 {
            best = (LinkId(i), depth);
        }
    }
    best.0
}

/// The tool point's world positions along `trajectory`, densified so consecutive points are at
/// most [`PATH_RESOLUTION`] apart in joint space.
pub(crate) fn tool_path(
    model: &RobotModel,
    world_from_base: &Isometry3<f64>,
    trajectory: &JointTrajectory,
    tool: LinkId,
) -> Result<Vec<Point3<f64>>, KinematicsError> {
    trajectory.validate()?;
    let mut poses = Vec::with_capacity(model.links().len());
    let mut path = Vec::new();
    for q in trajectory.densified(PATH_RESOLUTION) {
        model.link_poses_into(&q, &mut poses)?;
        let tool_pose = poses
            .get(tool.0)
            .ok_or_else(|| KinematicsError::UnknownLink(format!("#{}", tool.0)))?;
        path.push(world_from_base * Point3::from(tool_pose.translation.vector));
    }
    Ok(path)
}

/// The path as a line strip entity `trajectory` (replacing the previous one).
pub(crate) fn path_update(
    model: &RobotModel,
    tool: LinkId,
    path: &[Point3<f64>],
    stamp: Timestamp,
) -> SceneUpdate {
    let mut entity = world_entity("trajectory".to_owned(), stamp);
    entity.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(convert::pose(&Isometry3::identity())),
        thickness: PATH_LINE_WIDTH,
        scale_invariant: true,
        points: path.iter().map(convert::point).collect(),
        color: Some(convert::rgb8(PATH_RGB, 1.0)),
        colors: Vec::new(),
        indices: Vec::new(),
    });
    entity.metadata.push(pair("robot", model.name()));
    if let Some(link) = model.link(tool) {
        entity.metadata.push(pair("tool_link", link.name.clone()));
    }
    SceneUpdate {
        deletions: vec![delete_all_before(stamp)],
        entities: vec![entity],
    }
}

/// A trajectory's joint values over time, in the layout of `foxglove.JointStates` per waypoint.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct TrajectoryMessage {
    /// The robot model's name.
    robot: String,
    /// The link whose path is drawn on the trajectory topic.
    tool_link: String,
    /// Active joint names, the order of every `positions` row.
    joint_names: Vec<String>,
    /// Seconds from the trajectory's start, one per waypoint.
    times: Vec<f64>,
    /// Joint values per waypoint (radians or metres).
    positions: Vec<Vec<f64>>,
    /// Duration in seconds.
    duration: f64,
}

impl TrajectoryMessage {
    /// The message of `trajectory` (validated by [`tool_path`]).
    pub(crate) fn new(model: &RobotModel, tool: LinkId, trajectory: &JointTrajectory) -> Self {
        Self {
            robot: model.name().to_owned(),
            tool_link: model.link(tool).map(|l| l.name.clone()).unwrap_or_default(),
            joint_names: model
                .active_joint_names()
                .into_iter()
                .map(str::to_owned)
                .collect(),
            times: trajectory.times.clone(),
            positions: trajectory.waypoints.clone(),
            duration: trajectory.duration(),
        }
    }
}
