//! Belief-guided determinization (Sec. IV-D): a ghost target at the most likely hypothesis.
//!
//! The ghost does not claim the target is there; with the imagined geometry it makes one
//! concrete scene the task planner can generate strategies and continuous parameters in. It
//! carries the target model's name (the name the domain's `(target ?o)` facts use), shape,
//! label and colour, and becomes the scene's target.

use crate::belief::ParticleBelief;
use crate::geometry::{ObjectId, Pose, Scene, SceneObject};

use super::error::ImagineError;
use super::scene_assembly::SceneAssembly;

/// A scene with a ghost target inserted.
#[derive(Clone, Debug)]
pub struct GhostTarget {
    /// The determinized scene; its target is the ghost.
    pub scene: Scene,
    /// The ghost's id in [`Self::scene`].
    pub id: ObjectId,
    /// The ghost's pose: the detected pose, else the maximum-weight particle's.
    pub pose: Pose,
    /// The weight of the hypothesis (1 for a detection).
    pub weight: f64,
    /// Whether the pose is a detection rather than a hypothesis.
    pub detected: bool,
}

/// A copy of `scene` with the ghost target at the belief's detected pose or, without a
/// detection, at its maximum-weight particle (the first on ties). An object of the scene that
/// already has the target's name (an earlier ghost, the detected target) is replaced and its
/// id reused; otherwise the ghost takes a fresh id.
pub fn insert_ghost_target(
    scene: &Scene,
    belief: &ParticleBelief,
) -> Result<GhostTarget, ImagineError> {
    let id = scene
        .find(belief.target().name())
        .map(SceneObject::id)
        .unwrap_or(ObjectId(scene.object_set().id_bound() as u32));
    insert_ghost_target_with_id(scene, belief, id)
}

/// [`insert_ghost_target`] with the ghost at `id`, e.g. the executor's id of the real target,
/// so that a plan that grasps the ghost names the real object once it is found. Fails when
/// another object (not one of the target's name) holds `id`.
pub fn insert_ghost_target_with_id(
    scene: &Scene,
    belief: &ParticleBelief,
    id: ObjectId,
) -> Result<GhostTarget, ImagineError> {
    let model = belief.target();
    let (pose, weight, detected) = match belief.detected() {
        Some(pose) => (*pose, 1.0, true),
        None => {
            let (particle, weight) =
                belief
                    .most_likely()
                    .ok_or_else(|| ImagineError::EmptyBelief {
                        target: model.name().to_owned(),
                    })?;
            (*particle.pose(), weight, false)
        }
    };
    if let Some(occupant) = scene.object(id)
        && occupant.name() != model.name()
    {
        return Err(ImagineError::GhostIdTaken {
            target: model.name().to_owned(),
            id,
            occupant: occupant.name().to_owned(),
        });
    }
    let mut assembly = SceneAssembly::with_fixtures_of(scene);
    for object in scene
        .objects()
        .filter(|o| !o.is_fixture() && o.name() != model.name())
    {
        assembly.insert(object.id(), object.clone())?;
    }
    let mut ghost =
        SceneObject::new(model.name(), model.shape().clone(), pose).with_colour(model.colour());
    if let Some(label) = model.label() {
        ghost = ghost.with_label(label);
    }
    assembly.insert(id, ghost)?;
    let scene = assembly.build(scene, Some(id))?;
    Ok(GhostTarget {
        scene,
        id,
        pose,
        weight,
        detected,
    })
}
