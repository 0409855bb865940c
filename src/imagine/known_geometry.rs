//! Known geometry: the simulator's object models for everything the camera has seen.
//!
//! Constructed with the model catalogue (a snapshot of the executor's scene: shapes, names,
//! colours, labels, by id). An object enters the imagined scene once any pixel of it has been
//! seen, at the pose that fits its model to the observed points ([`super::registration`]); it
//! stays, remembered, when later hidden; it moves when it is seen elsewhere; it is removed when
//! a later image sees through the place it would occupy. Objects never seen are absent (the
//! unknown space covers their volume). The catalogue's poses are never used: a first sighting
//! starts from the observed points, a later one from where the object was last believed to be.
//! The target enters only with a detection, at the detected pose. Segments the catalogue has
//! no model for are completed as primitives.

use std::collections::BTreeSet;

use nalgebra::{Translation3, UnitQuaternion, Vector3};

use crate::exec::Observation;
use crate::geometry::{ObjectId, Pose, Scene, SceneObject, Shape, SupportSurface};

use super::error::ImagineError;
use super::imagination::{Imagination, ImaginationInput, ImaginedScene, Provenance};
use super::memory::SceneMemory;
use super::primitive_completion::{PrimitiveCompletionConfig, complete_segment, completed_object};
use super::registration::{PoseFit, register, surface_rms};
use super::segment_points::{SegmentPoints, check_sizes, segment_points};
use super::support_lookup::{support_below, surface_height};

/// A fit this close to the points keeps the pose it started from (no drift on re-sightings).
const KEEP_POSE_RMS: f64 = 0.002;
/// A fitted object whose bottom lies this close to the support below is set down on it.
const SNAP_TO_SUPPORT: f64 = 0.015;

/// The simulator's object models at observed poses, remembered across calls.
#[derive(Clone, Debug)]
pub struct KnownGeometry {
    catalogue: Scene,
    fallback: PrimitiveCompletionConfig,
    memory: SceneMemory,
}

impl KnownGeometry {
    /// Known geometry with the models of `catalogue` (the executor's scene; only its shapes,
    /// names, colours and labels are used) and `config`'s unknown-space grid and minimum
    /// segment size for objects the catalogue lacks.
    pub fn new(catalogue: Scene, config: PrimitiveCompletionConfig) -> Result<Self, ImagineError> {
        Ok(Self {
            memory: SceneMemory::new(config.unknown_space)?,
            catalogue,
            fallback: config,
        })
    }

    /// The model catalogue.
    pub fn catalogue(&self) -> &Scene {
        &self.catalogue
    }

    /// The pose of `model` that best explains `segment`'s points, starting from where it was
    /// last believed to be (`belief`) or, on a first sighting, from the points themselves.
    fn locate(
        &self,
        model: &SceneObject,
        segment: &SegmentPoints,
        belief: Option<Pose>,
        observation: &Observation,
        surfaces: &[SupportSurface],
    ) -> Pose {
        let shape = model.shape();
        let support = support_below(surfaces, &segment.points);
        if let Some(pose) = belief
            && surface_rms(shape, &pose, &segment.points) <= KEEP_POSE_RMS
        {
            return pose;
        }
        // The model's tilt (how it stands) without the catalogue's yaw, which is not observed.
        let (roll, pitch, _) = model.pose().rotation.euler_angles();
        let upright = Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_euler_angles(roll, pitch, 0.0),
        );
        let from_points = first_guess(shape, &upright, segment, observation, support);
        let mut starts = vec![from_points];
        starts.extend(belief);
        let fit = register(shape, &segment.points, &starts, &yaw_offsets(shape));
        let Some(PoseFit { pose, .. }) = fit else {
            return belief.unwrap_or(from_points);
        };
        settle_on(shape, pose, support)
    }
}

/// The yaw turns worth trying on a first sighting: none for shapes symmetric about the
/// vertical, a quarter turn's worth for boxes, a full turn for meshes.
fn yaw_offsets(shape: &Shape) -> Vec<f64> {
    use std::f64::consts::{FRAC_PI_2, TAU};
    let (count, span) = match shape {
        Shape::Cylinder { .. } | Shape::Sphere { .. } | Shape::Capsule { .. } => (1, 0.0),
        Shape::Box { .. } => (4, FRAC_PI_2),
        Shape::ConvexMesh(_) => (12, TAU),
    };
    (0..count).map(|k| span * k as f64 / count as f64).collect()
}

/// A start pose from the points alone: their centroid pushed away from the camera by the
/// model's smaller horizontal half size, resting on the support when there is one.
fn first_guess(
    shape: &Shape,
    upright: &Pose,
    segment: &SegmentPoints,
    observation: &Observation,
    support: Option<&SupportSurface>,
) -> Pose {
    let n = segment.points.len().max(1) as f64;
    let centroid = segment
        .points
        .iter()
        .map(|p| p.coords)
        .sum::<Vector3<f64>>()
        / n;
    let eye = observation.camera.eye();
    let mut view = centroid - eye.coords;
    view.z = 0.0;
    let half = shape.aabb(upright).half_extents();
    let push = half.x.min(half.y);
    let mut position = centroid + view.try_normalize(1e-9).unwrap_or_default() * push;
    if let Some(s) = support {
        position.z = surface_height(s) + half.z;
    }
    Pose::from_parts(Translation3::from(position), upright.rotation)
}

/// `pose` lowered or raised onto the support when its bottom is close to it.
fn settle_on(shape: &Shape, pose: Pose, support: Option<&SupportSurface>) -> Pose {
    let Some(s) = support else {
        return pose;
    };
    let gap = shape.aabb(&pose).mins.z - surface_height(s);
    if gap.abs() > SNAP_TO_SUPPORT {
        return pose;
    }
    Pose::from_parts(
        Translation3::from(pose.translation.vector - Vector3::z() * gap),
        pose.rotation,
    )
}

impl Imagination for KnownGeometry {
    fn name(&self) -> &str {
        "known-geometry"
    }

    fn imagine(&mut self, input: &ImaginationInput<'_>) -> Result<ImaginedScene, ImagineError> {
        let observation = input.observation;
        check_sizes(observation)?;
        let segmentation =
            observation
                .segmentation
                .as_ref()
                .ok_or(ImagineError::NoSegmentation {
                    imagination: "known-geometry",
                })?;
        let prior = input.prior;
        let target = input
            .target
            .resolve(observation, &[prior, &self.catalogue])
            .ok_or_else(|| ImagineError::UnresolvedTarget {
                name: input.target.name.clone(),
            })?;
        self.memory.integrate(prior, observation)?;
        let surfaces = prior.surfaces();
        let is_fixture = |id: ObjectId| {
            prior.object(id).is_some_and(SceneObject::is_fixture)
                || self
                    .catalogue
                    .object(id)
                    .is_some_and(SceneObject::is_fixture)
        };
        let mut seen = BTreeSet::new();
        let mut observed = Vec::new();
        for (id, segment) in segment_points(observation, segmentation) {
            if id == target || is_fixture(id) {
                continue;
            }
            match self.catalogue.object(id) {
                Some(model) => {
                    // Where it was last believed to be: the memory, moved as the prior moved it,
                    // else the prior's pose.
                    let belief = self
                        .memory
                        .get(id)
                        .map(|r| match (r.anchor, prior.object(id)) {
                            (Some(anchor), Some(now)) => {
                                now.pose() * anchor.inverse() * r.object.pose()
                            }
                            _ => *r.object.pose(),
                        })
                        .or_else(|| prior.object(id).map(|o| *o.pose()));
                    let pose = self.locate(model, &segment, belief, observation, &surfaces);
                    let mut object = model.clone();
                    object.set_pose(pose);
                    observed.push((id, object, Provenance::Observed));
                }
                None if segment.len() >= self.fallback.min_segment_points => {
                    if let Some(primitive) =
                        complete_segment(observation, segmentation, id, &segment, &surfaces)
                    {
                        let object =
                            completed_object(&primitive, id, prior, None, observation, &segment);
                        observed.push((id, object, Provenance::CompletedPrimitive));
                    }
                }
                None => {}
            }
        }
        if let Some(pose) = observation.detected {
            let model = self
                .catalogue
                .object(target)
                .or_else(|| prior.object(target))
                .filter(|o| !o.is_fixture());
            if let Some(model) = model {
                let mut object = model.clone();
                object.set_pose(pose);
                observed.push((target, object, Provenance::Observed));
            }
        }
        for (id, object, provenance) in observed {
            self.memory.observe(id, object, provenance, prior);
            seen.insert(id);
        }
        self.memory.update_unseen(&seen, prior, observation)?;
        let scene_target = self.memory.get(target).map(|_| target);
        self.memory.assemble(prior, &seen, scene_target)
    }
}
