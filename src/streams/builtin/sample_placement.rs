//! `sample-placement`: stable, collision-free poses of an object inside a placement region.
//!
//! A placement stands the object upright on the region's surface (its local z along the
//! surface normal, its lowest point `lift` above the surface so it rests on it without
//! touching in the collision check), turned by a random yaw, at a random spot whose whole
//! footprint stays `margin` inside the region's rectangle. Candidates whose shape intersects
//! any other body of the context's scene (objects and fixture parts) are rejected; each
//! `next` draws up to [`StreamParams::samples_per_call`] candidates. The object's own body
//! in the scene is ignored: it is the one being moved.
//!
//! [`StreamParams::samples_per_call`]: crate::streams::StreamParams::samples_per_call

use std::f64::consts::PI;

use nalgebra::{Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::inputs;
use super::seeding::call_seed;
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{ObjectId, PlacementRegion, Pose, Shape};
use crate::streams::context::StreamContext;
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{Stream, StreamInstance};
use crate::streams::value::Value;

/// The built-in's name.
pub const NAME: &str = "sample-placement";

/// Stable placements in a region, free of the scene's other bodies.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplePlacement {
    /// Distance kept between the object's footprint and the region's edges, metres.
    pub margin: f64,
    /// Gap between the object's lowest point and the surface, metres.
    pub lift: f64,
}

impl Default for SamplePlacement {
    /// 1 cm from the edges, 1 mm above the surface.
    fn default() -> Self {
        SamplePlacement {
            margin: 0.01,
            lift: 0.001,
        }
    }
}

impl SamplePlacement {
    /// The pose of `shape` at region-local `(x, y)` turned by `yaw`, resting on the surface.
    pub fn pose_at(
        &self,
        region: &PlacementRegion,
        shape: &Shape,
        x: f64,
        y: f64,
        yaw: f64,
    ) -> Pose {
        region.placement_pose(x, y, yaw, shape.half_height_z() + self.lift)
    }

    /// A random placement of `shape` on `region` (not checked for collisions), or why none
    /// fits.
    pub fn draw(
        &self,
        region: &PlacementRegion,
        shape: &Shape,
        rng: &mut ChaCha8Rng,
    ) -> Result<Pose, String> {
        let yaw = rng.random_range(-PI..PI);
        // The footprint of the turned shape in the region's frame.
        let turned = Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        );
        let footprint = shape.aabb(&turned).half_extents();
        let hx = region.half_extents[0] - footprint.x - self.margin;
        let hy = region.half_extents[1] - footprint.y - self.margin;
        if hx < 0.0 || hy < 0.0 {
            return Err(format!(
                "a {:.3} m × {:.3} m footprint does not fit in region `{}` ({:.3} m × {:.3} m) \
                 with a {:.3} m margin",
                2.0 * footprint.x,
                2.0 * footprint.y,
                region.name,
                2.0 * region.half_extents[0],
                2.0 * region.half_extents[1],
                self.margin
            ));
        }
        let x = if hx > 0.0 {
            rng.random_range(-hx..=hx)
        } else {
            0.0
        };
        let y = if hy > 0.0 {
            rng.random_range(-hy..=hy)
        } else {
            0.0
        };
        Ok(self.pose_at(region, shape, x, y, yaw))
    }

    /// Whether `shape` fits in the region's height band when resting on it.
    fn fits_height(&self, region: &PlacementRegion, shape: &Shape) -> bool {
        let local = shape.local_aabb();
        let top = local.maxs.z - local.mins.z + self.lift;
        top <= region.height_range[1]
    }
}

struct PlacementInstance {
    sampler: SamplePlacement,
    object: ObjectId,
    object_name: String,
    shape: Shape,
    region: PlacementRegion,
    rng: ChaCha8Rng,
    budget: usize,
    produced: usize,
    /// The collision world when the context gave none.
    own_world: Option<CollisionWorld>,
}

impl StreamInstance for PlacementInstance {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        if ctx.collision.is_none() && self.own_world.is_none() {
            self.own_world = Some(CollisionWorld::new(inputs::scene(NAME, ctx)?));
        }
        let world = ctx.collision.or(self.own_world.as_ref()).ok_or_else(|| {
            StreamError::MissingContext {
                stream: NAME.into(),
                what: "a collision world",
            }
        })?;
        let mut last_reason = None;
        for _ in 0..self.budget {
            match self.sampler.draw(&self.region, &self.shape, &mut self.rng) {
                Ok(pose) => {
                    if !world.shape_collides(&self.shape, &pose, &[self.object]) {
                        self.produced += 1;
                        return Ok(Some(StreamOutput::one(Value::Pose(pose))));
                    }
                }
                Err(reason) => last_reason = Some(reason),
            }
        }
        if self.produced > 0 {
            // Later calls of a productive instance just run dry for this call.
            return Ok(None);
        }
        Err(StreamError::failed(
            NAME,
            last_reason.unwrap_or_else(|| {
                format!(
                    "no collision-free placement of `{}` in region `{}` after {} draws",
                    self.object_name, self.region.name, self.budget
                )
            }),
        ))
    }
}

impl Stream for SamplePlacement {
    fn name(&self) -> &str {
        NAME
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Sampler
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(2, 1)
    }

    fn description(&self) -> &str {
        "stable, collision-free poses of an object inside a placement region"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        let scene = inputs::scene(NAME, ctx)?;
        let object = inputs::scene_object(NAME, scene, inputs, 0)?;
        let region = inputs::region(NAME, scene, inputs, 1)?;
        if !object.is_movable() {
            return Err(StreamError::bad_input(
                NAME,
                0,
                format!("names `{}`, a fixed part of the scene", object.name()),
            ));
        }
        if !self.fits_height(region, object.shape()) {
            return Err(StreamError::failed(
                NAME,
                format!(
                    "`{}` is taller than region `{}` allows ({:.3} m)",
                    object.name(),
                    region.name,
                    region.height_range[1]
                ),
            ));
        }
        Ok(Box::new(PlacementInstance {
            sampler: self.clone(),
            object: object.id(),
            object_name: object.name().to_string(),
            shape: object.shape().clone(),
            region: region.clone(),
            rng: ChaCha8Rng::seed_from_u64(call_seed(ctx.seed, NAME, inputs)),
            budget: ctx.params.samples_per_call.max(1),
            produced: 0,
            own_world: None,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_yaw;
    use nalgebra::Point3;

    fn region() -> PlacementRegion {
        PlacementRegion {
            name: "r".into(),
            surface: "table.top".into(),
            pose: pose_from_position_yaw([0.5, 0.2, 0.7], 0.4),
            half_extents: [0.15, 0.1],
            height_range: [0.0, 0.3],
        }
    }

    #[test]
    fn draws_rest_on_the_surface_inside_the_footprint() {
        let sampler = SamplePlacement::default();
        let shape = Shape::cuboid(0.04, 0.08, 0.12);
        let region = region();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let pose = sampler.draw(&region, &shape, &mut rng).unwrap();
            let aabb = shape.aabb(&(region.pose.inverse() * pose));
            // Inside the rectangle with the margin, bottom `lift` above the surface.
            assert!(aabb.mins.x >= -0.15 + 0.01 - 1e-9 && aabb.maxs.x <= 0.15 - 0.01 + 1e-9);
            assert!(aabb.mins.y >= -0.1 + 0.01 - 1e-9 && aabb.maxs.y <= 0.1 - 0.01 + 1e-9);
            assert!((aabb.mins.z - 0.001).abs() < 1e-9, "{aabb:?}");
            // Upright: the object's z is the surface normal.
            let up = pose.rotation * nalgebra::Vector3::z();
            assert!((up - nalgebra::Vector3::z()).norm() < 1e-9);
            assert!(region.contains_footprint(&Point3::from(pose.translation.vector)));
        }
    }

    #[test]
    fn too_large_objects_do_not_fit() {
        let sampler = SamplePlacement::default();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let wide = Shape::cuboid(0.5, 0.5, 0.1);
        assert!(sampler.draw(&region(), &wide, &mut rng).is_err());
        assert!(!sampler.fits_height(&region(), &Shape::cuboid(0.05, 0.05, 0.4)));
    }
}
