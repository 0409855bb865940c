//! Reading a built-in's inputs and context, with the errors the runtime expects.
//!
//! A wrong kind of value, or a symbol that names nothing in the scene, is a
//! [`StreamError::BadInput`] naming the input's position; a context without the scene or the
//! robot a stream needs is a [`StreamError::MissingContext`].

use std::borrow::Cow;

use crate::evaluate::CostTermError;
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{PlacementRegion, Pose, Scene, SceneObject};
use crate::streams::context::{RobotContext, StreamContext};
use crate::streams::error::StreamError;
use crate::streams::value::{Grasp, Value, ViewpointValue};

/// The value at `index`, or a `BadInput` when there are too few inputs.
fn input<'v>(stream: &str, inputs: &'v [Value], index: usize) -> Result<&'v Value, StreamError> {
    inputs
        .get(index)
        .ok_or_else(|| StreamError::bad_input(stream, index, "is missing"))
}

fn wrong_kind(stream: &str, index: usize, expected: &str, got: &Value) -> StreamError {
    StreamError::bad_input(
        stream,
        index,
        format!("must be a {expected}, got a {}", got.kind_name()),
    )
}

/// Input `index` as a symbol.
pub(crate) fn symbol<'v>(
    stream: &str,
    inputs: &'v [Value],
    index: usize,
) -> Result<&'v str, StreamError> {
    let value = input(stream, inputs, index)?;
    value
        .as_symbol()
        .ok_or_else(|| wrong_kind(stream, index, "symbol", value))
}

/// Input `index` as a pose.
pub(crate) fn pose<'v>(
    stream: &str,
    inputs: &'v [Value],
    index: usize,
) -> Result<&'v Pose, StreamError> {
    let value = input(stream, inputs, index)?;
    value
        .as_pose()
        .ok_or_else(|| wrong_kind(stream, index, "pose", value))
}

/// Input `index` as a grasp.
pub(crate) fn grasp<'v>(
    stream: &str,
    inputs: &'v [Value],
    index: usize,
) -> Result<&'v Grasp, StreamError> {
    let value = input(stream, inputs, index)?;
    value
        .as_grasp()
        .ok_or_else(|| wrong_kind(stream, index, "grasp", value))
}

/// Input `index` as a viewpoint.
pub(crate) fn viewpoint<'v>(
    stream: &str,
    inputs: &'v [Value],
    index: usize,
) -> Result<&'v ViewpointValue, StreamError> {
    let value = input(stream, inputs, index)?;
    value
        .as_viewpoint()
        .ok_or_else(|| wrong_kind(stream, index, "viewpoint", value))
}

/// Input `index` as a robot configuration of `robot`'s model (a viewpoint's configuration
/// counts), checked for length.
pub(crate) fn conf<'v>(
    stream: &str,
    inputs: &'v [Value],
    index: usize,
    robot: &RobotContext,
) -> Result<&'v [f64], StreamError> {
    let value = input(stream, inputs, index)?;
    let q = value
        .as_conf()
        .ok_or_else(|| wrong_kind(stream, index, "configuration", value))?;
    let dof = robot.model.dof();
    if q.len() != dof {
        return Err(StreamError::bad_input(
            stream,
            index,
            format!(
                "has {} values but the robot `{}` has {dof}",
                q.len(),
                robot.model.name()
            ),
        ));
    }
    Ok(q)
}

/// The scene of the context.
pub(crate) fn scene<'a>(stream: &str, ctx: &StreamContext<'a>) -> Result<&'a Scene, StreamError> {
    ctx.scene.ok_or_else(|| StreamError::MissingContext {
        stream: stream.to_string(),
        what: "a scene",
    })
}

/// The robot of the context, its current configuration checked against its model.
pub(crate) fn robot<'a>(
    stream: &str,
    ctx: &StreamContext<'a>,
) -> Result<&'a RobotContext, StreamError> {
    let robot = ctx.robot.ok_or_else(|| StreamError::MissingContext {
        stream: stream.to_string(),
        what: "a robot",
    })?;
    if robot.conf.len() != robot.model.dof() || robot.conf.iter().any(|v| !v.is_finite()) {
        return Err(StreamError::MissingContext {
            stream: stream.to_string(),
            what: "a finite current robot configuration of the model's length",
        });
    }
    Ok(robot)
}

/// The collision world of the context, built from the scene when the caller gave none.
pub(crate) fn collision_world<'a>(
    stream: &str,
    ctx: &StreamContext<'a>,
) -> Result<Cow<'a, CollisionWorld>, StreamError> {
    match ctx.collision {
        Some(world) => Ok(Cow::Borrowed(world)),
        None => Ok(Cow::Owned(CollisionWorld::new(scene(stream, ctx)?))),
    }
}

/// The scene object named by symbol input `index`.
pub(crate) fn scene_object<'s>(
    stream: &str,
    scene: &'s Scene,
    inputs: &[Value],
    index: usize,
) -> Result<&'s SceneObject, StreamError> {
    let name = symbol(stream, inputs, index)?;
    scene.find(name).ok_or_else(|| {
        StreamError::bad_input(
            stream,
            index,
            format!("names `{name}`, which is not an object of the scene"),
        )
    })
}

/// The placement region named by symbol input `index`.
pub(crate) fn region<'s>(
    stream: &str,
    scene: &'s Scene,
    inputs: &[Value],
    index: usize,
) -> Result<&'s PlacementRegion, StreamError> {
    let name = symbol(stream, inputs, index)?;
    scene.region(name).ok_or_else(|| {
        let known: Vec<&str> = scene.regions().iter().map(|r| r.name.as_str()).collect();
        StreamError::bad_input(
            stream,
            index,
            format!(
                "names `{name}`, which is not a placement region of the scene (regions: {})",
                known.join(", ")
            ),
        )
    })
}

/// A cost parameter out of its domain: a configuration problem of the run, reported as
/// missing context so it is never mistaken for an ordinary stream failure.
pub(crate) fn bad_parameters(stream: &str, error: &CostTermError) -> StreamError {
    let what = match error {
        CostTermError::InvalidParameter { name, .. } => match *name {
            "sigma_pix" => "a finite, positive `sigma_pix` parameter",
            "d_max" => "a finite, positive `d_max` parameter",
            _ => "non-negative `lambda_vis` and `lambda_effort` parameters with a positive sum",
        },
        _ => "valid cost parameters",
    };
    StreamError::MissingContext {
        stream: stream.to_string(),
        what,
    }
}
