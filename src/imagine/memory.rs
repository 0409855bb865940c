//! What an imagination remembers between observations: every object it has seen, with where
//! it last saw it, and the unknown space carved so far.

use std::collections::{BTreeMap, BTreeSet};

use crate::exec::Observation;
use crate::geometry::{ObjectId, Pose, Scene, SceneObject};
use crate::render::PreparedScene;

use super::error::ImagineError;
use super::imagination::{ImaginedScene, Provenance};
use super::scene_assembly::SceneAssembly;
use super::unknown_space::{UnknownSpace, UnknownSpaceConfig};

/// A remembered object's pixels must show something at least this far behind where its front
/// surface would be to count as evidence that it is gone, metres.
const SEE_THROUGH_TOLERANCE: f32 = 0.01;
/// Fewest see-through pixels that make a remembered object's place count as empty.
const MIN_SEE_THROUGH_PIXELS: usize = 2;
/// Share of a remembered object's projected pixels that must be see-through.
const SEE_THROUGH_FRACTION: f64 = 0.5;

/// One remembered object.
#[derive(Clone, Debug)]
pub(crate) struct Remembered {
    /// Its model (name, shape, colour, label) at the pose it is believed at.
    pub object: SceneObject,
    /// How it entered the scene when last seen.
    pub seen_as: Provenance,
    /// The prior scene's pose of this object when it was last seen, if the prior had it: when
    /// the prior later moves the object (the robot carried it), the memory moves with it.
    pub anchor: Option<Pose>,
}

/// The memory shared by the built-in imaginations.
#[derive(Clone, Debug)]
pub(crate) struct SceneMemory {
    objects: BTreeMap<ObjectId, Remembered>,
    unknown: Option<UnknownSpace>,
    config: UnknownSpaceConfig,
}

impl SceneMemory {
    pub(crate) fn new(config: UnknownSpaceConfig) -> Result<Self, ImagineError> {
        config.validate()?;
        Ok(Self {
            objects: BTreeMap::new(),
            unknown: None,
            config,
        })
    }

    pub(crate) fn get(&self, id: ObjectId) -> Option<&Remembered> {
        self.objects.get(&id)
    }

    /// Carves the observation into the unknown space (created over the prior's surfaces on
    /// the first call).
    pub(crate) fn integrate(
        &mut self,
        prior: &Scene,
        observation: &Observation,
    ) -> Result<(), ImagineError> {
        let unknown = match &mut self.unknown {
            Some(u) => u,
            None => self
                .unknown
                .insert(UnknownSpace::for_scene(prior, self.config)?),
        };
        unknown.integrate_observation(observation)?;
        Ok(())
    }

    /// Records `object` as seen now at its pose.
    pub(crate) fn observe(
        &mut self,
        id: ObjectId,
        object: SceneObject,
        seen_as: Provenance,
        prior: &Scene,
    ) {
        let anchor = prior
            .object(id)
            .filter(|o| !o.is_fixture())
            .map(|o| *o.pose());
        self.objects.insert(
            id,
            Remembered {
                object,
                seen_as,
                anchor,
            },
        );
    }

    /// For every remembered object not among `seen`: follows the prior's moves of it, then
    /// forgets it when `observation` sees through the place it would occupy.
    pub(crate) fn update_unseen(
        &mut self,
        seen: &BTreeSet<ObjectId>,
        prior: &Scene,
        observation: &Observation,
    ) -> Result<(), ImagineError> {
        let mut gone = Vec::new();
        for (id, entry) in self.objects.iter_mut().filter(|(id, _)| !seen.contains(id)) {
            if let (Some(anchor), Some(now)) =
                (entry.anchor, prior.object(*id).filter(|o| !o.is_fixture()))
            {
                let displaced = now.pose() * anchor.inverse() * entry.object.pose();
                entry.object.set_pose(displaced);
                entry.anchor = Some(*now.pose());
            }
            if seen_empty(&entry.object, *id, observation)? {
                gone.push(*id);
            }
        }
        for id in gone {
            self.objects.remove(&id);
        }
        Ok(())
    }

    /// The imagined scene: `prior`'s frame with every remembered object at its id, `target`
    /// as the scene target when it is among them.
    pub(crate) fn assemble(
        &self,
        prior: &Scene,
        seen: &BTreeSet<ObjectId>,
        target: Option<ObjectId>,
    ) -> Result<ImaginedScene, ImagineError> {
        let mut assembly = SceneAssembly::with_fixtures_of(prior);
        let mut provenance = BTreeMap::new();
        for (id, entry) in &self.objects {
            assembly.insert(*id, entry.object.clone())?;
            let p = if seen.contains(id) {
                entry.seen_as
            } else {
                Provenance::Remembered
            };
            provenance.insert(*id, p);
        }
        let scene = assembly.build(prior, target)?;
        let unknown = match &self.unknown {
            Some(u) => u.clone(),
            None => UnknownSpace::for_scene(prior, self.config)?,
        };
        Ok(ImaginedScene::new(scene, unknown, provenance))
    }
}

/// Whether `observation` shows what lies behind the place `object` would occupy: most of the
/// pixels it would cover see farther than its front surface.
pub(crate) fn seen_empty(
    object: &SceneObject,
    id: ObjectId,
    observation: &Observation,
) -> Result<bool, ImagineError> {
    let mut prepared = PreparedScene::empty(None);
    prepared
        .push(
            id,
            object.name(),
            object.pose(),
            object.shape(),
            object.colour().to_array(),
        )
        .map_err(ImagineError::render(format!(
            "projecting the remembered `{}` into the new image",
            object.name()
        )))?;
    let expected = prepared.segment(&observation.camera);
    let observed = observation.depth.as_slice();
    let (mut covered, mut see_through) = (0usize, 0usize);
    for (model, seen) in expected.depths().iter().zip(observed) {
        if !model.is_finite() {
            continue;
        }
        covered += 1;
        // Unmeasured pixels say nothing; background is infinitely far.
        if !seen.is_nan() && *seen > model + SEE_THROUGH_TOLERANCE {
            see_through += 1;
        }
    }
    Ok(see_through >= MIN_SEE_THROUGH_PIXELS
        && see_through as f64 >= SEE_THROUGH_FRACTION * covered as f64)
}
