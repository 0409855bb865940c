//! Where an object rests, as tests and a sampler over poses: `test-contained` (an object at
//! a pose rests inside a placement region), `test-supported` (an object at a pose rests on
//! another at its pose) and `sample-stacking` (poses of an object resting on top of another).
//!
//! They judge by axis-aligned bounds of the objects' exact shapes at the given poses: a
//! resting object's bottom lies within [`REST_TOLERANCE`] of the supporting top, and its
//! centre above the support's footprint. The TAMP engine uses the two tests to judge a goal
//! on the poses the executor reports after execution (`docs/tamp.md`).

use std::f64::consts::PI;
use std::sync::Arc;

use nalgebra::{Point3, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::inputs;
use super::seeding::call_seed;
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{Aabb, ObjectId, Pose, Shape};
use crate::streams::context::StreamContext;
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{OneShotStream, Stream, StreamInstance};
use crate::streams::value::Value;

/// Name of the region test.
pub const CONTAINED: &str = "test-contained";
/// Name of the support test.
pub const SUPPORTED: &str = "test-supported";
/// Name of the stacking sampler.
pub const STACKING: &str = "sample-stacking";

/// Gap allowed between a resting object's bottom and its support's top, metres: what a
/// physics simulator's contact settling or a placement's lift leaves.
pub const REST_TOLERANCE: f64 = 0.015;

/// Gap between a stacked object's bottom and its support's top when sampled, metres.
const STACK_LIFT: f64 = 0.002;

/// Whether `shape` at `pose` rests inside region `r` of the context's scene: its centre above
/// the region's rectangle, its bottom within [`REST_TOLERANCE`] of the surface.
fn contained(inputs: &[Value], ctx: &StreamContext<'_>) -> Result<bool, StreamError> {
    let scene = inputs::scene(CONTAINED, ctx)?;
    let object = inputs::scene_object(CONTAINED, scene, inputs, 0)?;
    let pose = inputs::pose(CONTAINED, inputs, 1)?;
    let region = inputs::region(CONTAINED, scene, inputs, 2)?;
    let bounds = object.shape().aabb(pose);
    let centre = bounds.center();
    let bottom = Point3::new(centre.x, centre.y, bounds.mins.z);
    let local = region.pose.inverse_transform_point(&bottom);
    Ok(local.x.abs() <= region.half_extents[0]
        && local.y.abs() <= region.half_extents[1]
        && local.z.abs() <= REST_TOLERANCE)
}

/// Whether `top` resting at `top_pose` sits on `base` at `base_pose`.
pub fn rests_on(top: &Shape, top_pose: &Pose, base: &Shape, base_pose: &Pose) -> bool {
    let upper = top.aabb(top_pose);
    let lower = base.aabb(base_pose);
    let centre = upper.center();
    (upper.mins.z - lower.maxs.z).abs() <= REST_TOLERANCE
        && centre.x >= lower.mins.x
        && centre.x <= lower.maxs.x
        && centre.y >= lower.mins.y
        && centre.y <= lower.maxs.y
}

fn supported(inputs: &[Value], ctx: &StreamContext<'_>) -> Result<bool, StreamError> {
    let scene = inputs::scene(SUPPORTED, ctx)?;
    let top = inputs::scene_object(SUPPORTED, scene, inputs, 0)?;
    let top_pose = inputs::pose(SUPPORTED, inputs, 1)?;
    let base = inputs::scene_object(SUPPORTED, scene, inputs, 2)?;
    let base_pose = inputs::pose(SUPPORTED, inputs, 3)?;
    if top.id() == base.id() {
        return Ok(false);
    }
    Ok(rests_on(top.shape(), top_pose, base.shape(), base_pose))
}

fn test(
    name: &'static str,
    inputs: usize,
    description: &'static str,
    holds: fn(&[Value], &StreamContext<'_>) -> Result<bool, StreamError>,
) -> Arc<dyn Stream> {
    Arc::new(
        OneShotStream::new(
            name,
            StreamKind::Test,
            StreamArity::new(inputs, 0),
            move |values, ctx| Ok(holds(values, ctx)?.then(StreamOutput::holds)),
        )
        .with_description(description),
    )
}

/// `test-contained (?o ?p ?r)`.
pub fn test_contained() -> Arc<dyn Stream> {
    test(
        CONTAINED,
        3,
        "whether an object at a pose rests inside a placement region",
        contained,
    )
}

/// `test-supported (?o ?p ?s ?ps)`.
pub fn test_supported() -> Arc<dyn Stream> {
    test(
        SUPPORTED,
        4,
        "whether an object at a pose rests on another object at its pose",
        supported,
    )
}

/// `sample-stacking (?o ?s ?ps) -> (?p)`: upright poses of `o` resting on top of `s` at
/// `ps`, turned by a random yaw, its centre within the top's footprint shrunk by `o`'s own,
/// free of the scene's other bodies (`o` and `s` excepted).
#[derive(Debug, Clone, Copy, Default)]
pub struct SampleStacking;

struct StackingInstance {
    object: ObjectId,
    support: ObjectId,
    shape: Shape,
    top: Aabb,
    rng: ChaCha8Rng,
    budget: usize,
    produced: usize,
    own_world: Option<CollisionWorld>,
}

impl StreamInstance for StackingInstance {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        if ctx.collision.is_none() && self.own_world.is_none() {
            self.own_world = Some(CollisionWorld::new(inputs::scene(STACKING, ctx)?));
        }
        let world = ctx.collision.or(self.own_world.as_ref()).ok_or_else(|| {
            StreamError::MissingContext {
                stream: STACKING.into(),
                what: "a collision world",
            }
        })?;
        for _ in 0..self.budget {
            let yaw = self.rng.random_range(-PI..PI);
            let rotation = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
            let turned = Pose::from_parts(Translation3::identity(), rotation);
            let half = self.shape.aabb(&turned).half_extents();
            let centre = self.top.center();
            let free = self.top.half_extents();
            let (hx, hy) = ((free.x - half.x).max(0.0), (free.y - half.y).max(0.0));
            // Keep the stack near the centre: a third of the free play each way.
            let x = centre.x + self.rng.random_range(-hx / 3.0..=hx / 3.0 + f64::EPSILON);
            let y = centre.y + self.rng.random_range(-hy / 3.0..=hy / 3.0 + f64::EPSILON);
            let z = self.top.maxs.z + self.shape.half_height_z() + STACK_LIFT;
            let pose = Pose::from_parts(Translation3::new(x, y, z), rotation);
            if !world.shape_collides(&self.shape, &pose, &[self.object, self.support]) {
                self.produced += 1;
                return Ok(Some(StreamOutput::one(Value::Pose(pose))));
            }
        }
        if self.produced > 0 {
            return Ok(None);
        }
        Err(StreamError::failed(
            STACKING,
            format!("no collision-free pose on top after {} draws", self.budget),
        ))
    }
}

impl Stream for SampleStacking {
    fn name(&self) -> &str {
        STACKING
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Sampler
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(3, 1)
    }

    fn description(&self) -> &str {
        "upright, collision-free poses of an object resting on top of another"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        let scene = inputs::scene(STACKING, ctx)?;
        let object = inputs::scene_object(STACKING, scene, inputs, 0)?;
        let support = inputs::scene_object(STACKING, scene, inputs, 1)?;
        let support_pose = inputs::pose(STACKING, inputs, 2)?;
        if object.id() == support.id() {
            return Err(StreamError::bad_input(
                STACKING,
                1,
                format!("names `{}`, the object itself", support.name()),
            ));
        }
        Ok(Box::new(StackingInstance {
            object: object.id(),
            support: support.id(),
            shape: object.shape().clone(),
            top: support.shape().aabb(support_pose),
            rng: ChaCha8Rng::seed_from_u64(call_seed(ctx.seed, STACKING, inputs)),
            budget: ctx.params.samples_per_call.max(1),
            produced: 0,
            own_world: None,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cube_rests_on_a_cube_only_when_touching_above_its_footprint() {
        let cube = Shape::cuboid(0.05, 0.05, 0.05);
        let base = Pose::translation(0.5, 0.0, 0.025);
        assert!(rests_on(
            &cube,
            &Pose::translation(0.5, 0.01, 0.076),
            &cube,
            &base
        ));
        // Floating 3 cm above, or beside it.
        assert!(!rests_on(
            &cube,
            &Pose::translation(0.5, 0.0, 0.105),
            &cube,
            &base
        ));
        assert!(!rests_on(
            &cube,
            &Pose::translation(0.56, 0.0, 0.076),
            &cube,
            &base
        ));
    }
}
