//! The [`Imagination`] trait: from the latest observation and the planner's prior scene to a
//! scene hypothesis `Ĝ_t` with the unobserved space marked (Sec. IV-C).

use std::collections::BTreeMap;

use crate::exec::Observation;
use crate::geometry::{ObjectId, Scene, SceneObject};

use super::error::ImagineError;
use super::unknown_space::UnknownSpace;

/// Which object is the search target, so that it is kept out of the imagined scene until a
/// detection has located it (the planner does not know where the hidden target is).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TargetIdentity {
    /// The target's name, as the domain and the belief's target model call it.
    pub name: String,
    /// The target's id among the executor's segmentation labels, when the caller knows it.
    /// When `None` it is looked up in the observation's detection verdict, then by name in the
    /// prior scene (and in a model catalogue, for imaginations that have one).
    pub id: Option<ObjectId>,
}

impl TargetIdentity {
    /// A target known by name only.
    pub fn named(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            id: None,
        }
    }

    /// A target known by name and by its label id.
    pub fn with_id(name: impl Into<String>, id: ObjectId) -> Self {
        Self {
            name: name.into(),
            id: Some(id),
        }
    }

    /// The target's label id: the given one, else the verdict's, else the id of the object of
    /// that name in one of `scenes` (first match).
    pub fn resolve(&self, observation: &Observation, scenes: &[&Scene]) -> Option<ObjectId> {
        self.id
            .or_else(|| observation.verdict.as_ref().map(|v| v.target))
            .or_else(|| {
                scenes
                    .iter()
                    .find_map(|s| s.find(&self.name).map(SceneObject::id))
            })
    }
}

/// What an imagination is given at each planning iteration.
#[derive(Clone, Copy, Debug)]
pub struct ImaginationInput<'a> {
    /// The latest camera capture (camera, depth, segmentation, detection).
    pub observation: &'a Observation,
    /// The planner's scene before this observation: fixtures, placement regions, robot base and
    /// camera settings, and the objects it knew, with their executor ids and its latest
    /// knowledge of their poses (including objects the robot has moved since it last saw
    /// them). Movable objects in it that no observation has shown are not copied into the
    /// imagined scene, and neither is the target (nor a ghost of it) unless it is detected.
    pub prior: &'a Scene,
    /// The search target.
    pub target: &'a TargetIdentity,
}

/// Where an object of the imagined scene comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Provenance {
    /// A known model at the pose this step's observation shows it at.
    Observed,
    /// Seen in an earlier observation and not contradicted since (hidden, or out of view).
    Remembered,
    /// A box or cylinder fitted to this step's depth and segmentation and completed at the back.
    CompletedPrimitive,
}

/// The scene hypothesis `Ĝ_t`: the planning scene (fixtures, regions, robot and the objects
/// imagined), the space no camera has seen, and where each object came from.
///
/// Object ids are the executor's segmentation labels, so a plan over this scene names the
/// executor's objects. Its target is set only when the target has been detected.
#[derive(Clone, Debug)]
pub struct ImaginedScene {
    scene: Scene,
    unknown: UnknownSpace,
    provenance: BTreeMap<ObjectId, Provenance>,
}

impl ImaginedScene {
    /// Bundles a scene with its unknown space and the provenance of its movable objects.
    pub fn new(
        scene: Scene,
        unknown: UnknownSpace,
        provenance: BTreeMap<ObjectId, Provenance>,
    ) -> Self {
        Self {
            scene,
            unknown,
            provenance,
        }
    }

    /// The planning scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The space no camera has passed through yet.
    pub fn unknown_space(&self) -> &UnknownSpace {
        &self.unknown
    }

    /// Where the object `id` came from (`None` for fixture parts and unknown ids).
    pub fn provenance(&self, id: ObjectId) -> Option<Provenance> {
        self.provenance.get(&id).copied()
    }

    /// Every imagined (non-fixture) object with its provenance, in id order.
    pub fn provenances(&self) -> impl Iterator<Item = (ObjectId, Provenance)> + '_ {
        self.provenance.iter().map(|(id, p)| (*id, *p))
    }

    /// The ids of objects with provenance `which`, in id order.
    pub fn objects_with(&self, which: Provenance) -> Vec<ObjectId> {
        self.provenances()
            .filter(|(_, p)| *p == which)
            .map(|(id, _)| id)
            .collect()
    }

    /// The parts: scene, unknown space, provenance.
    pub fn into_parts(self) -> (Scene, UnknownSpace, BTreeMap<ObjectId, Provenance>) {
        (self.scene, self.unknown, self.provenance)
    }
}

/// A generative scene model `p_φ(G_hidden | I_t)`: turns the latest observation and the prior
/// scene into a deterministic scene hypothesis. Implementations keep their own memory across
/// calls (what was seen before, which space has been observed). Object safe, so a plugin or a
/// remote service (e.g. a learned 3-D reconstruction) can stand in for the built-in ones.
pub trait Imagination {
    /// A short name for logs (`known-geometry`, `primitive-completion`).
    fn name(&self) -> &str;

    /// The scene hypothesis after `input.observation`.
    fn imagine(&mut self, input: &ImaginationInput<'_>) -> Result<ImaginedScene, ImagineError>;
}
