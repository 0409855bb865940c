//! `test-cfree`: whether object `o` at pose `p` is clear of object `o2` at pose `p2`.
//!
//! Holds iff the two objects' exact shapes (from the context's scene) placed at the given
//! poses do not intersect; shapes that touch count as intersecting. An object never blocks
//! itself: `o = o2` holds whatever the poses (the domain asks about `o` against every resting
//! object, `o` included).

use super::inputs;
use crate::geometry::convert::shape_to_parry;
use crate::geometry::{Pose, Shape};
use crate::streams::context::StreamContext;
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{Stream, StreamInstance};
use crate::streams::value::Value;

/// The built-in's name.
pub const NAME: &str = "test-cfree";

/// Pairwise collision test of two placed objects.
#[derive(Debug, Clone, Copy, Default)]
pub struct TestCfree;

/// Whether `a` at `pose_a` and `b` at `pose_b` intersect (touching counts); `None` when parry
/// has no test for the pair.
pub fn shapes_intersect(a: &Shape, pose_a: &Pose, b: &Shape, pose_b: &Pose) -> Option<bool> {
    // A cheap rejection first: most pairs of a scene are far apart.
    if !a.aabb(pose_a).loosened(1e-6).intersects(&b.aabb(pose_b)) {
        return Some(false);
    }
    let pa = shape_to_parry(a);
    let pb = shape_to_parry(b);
    parry3d::query::intersection_test(
        &pa.world_pose(pose_a),
        &*pa.shape,
        &pb.world_pose(pose_b),
        &*pb.shape,
    )
    .ok()
    .map(|i| i.intersecting)
}

impl TestCfree {
    /// The test on `(o, p, o2, p2)`.
    pub fn holds(&self, inputs: &[Value], ctx: &StreamContext<'_>) -> Result<bool, StreamError> {
        let scene = inputs::scene(NAME, ctx)?;
        let a = inputs::scene_object(NAME, scene, inputs, 0)?;
        let pose_a = inputs::pose(NAME, inputs, 1)?;
        let b = inputs::scene_object(NAME, scene, inputs, 2)?;
        let pose_b = inputs::pose(NAME, inputs, 3)?;
        if a.id() == b.id() {
            return Ok(true);
        }
        match shapes_intersect(a.shape(), pose_a, b.shape(), pose_b) {
            Some(hit) => Ok(!hit),
            None => Err(StreamError::failed(
                NAME,
                format!(
                    "no intersection test between a {} and a {}",
                    a.shape().kind_name(),
                    b.shape().kind_name()
                ),
            )),
        }
    }
}

struct CfreeInstance<'s> {
    stream: &'s TestCfree,
    inputs: Option<Vec<Value>>,
}

impl StreamInstance for CfreeInstance<'_> {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        match self.inputs.take() {
            Some(inputs) => Ok(self.stream.holds(&inputs, ctx)?.then(StreamOutput::holds)),
            None => Ok(None),
        }
    }
}

impl Stream for TestCfree {
    fn name(&self) -> &str {
        NAME
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Test
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(4, 0)
    }

    fn description(&self) -> &str {
        "whether two objects at two poses are free of each other"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        _ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        Ok(Box::new(CfreeInstance {
            stream: self,
            inputs: Some(inputs.to_vec()),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_and_cylinders_intersect_exactly() {
        let cube = Shape::cuboid(0.1, 0.1, 0.1);
        let can = Shape::cylinder(0.06, 0.1);
        let at = |x: f64| Pose::translation(x, 0.0, 0.0);
        // Centres 0.079 apart: 0.05 + 0.03 = 0.08 > 0.079 → overlap.
        assert_eq!(
            shapes_intersect(&cube, &at(0.0), &can, &at(0.079)),
            Some(true)
        );
        assert_eq!(
            shapes_intersect(&cube, &at(0.0), &can, &at(0.082)),
            Some(false)
        );
        // Diagonal: the cylinder near the cube's corner, inside the boxes' overlap but apart.
        let diagonal = Pose::translation(0.072, 0.072, 0.0);
        assert_eq!(
            shapes_intersect(&cube, &at(0.0), &can, &diagonal),
            Some(false)
        );
    }
}
