//! The planner's scene hypothesis across a trial (the paper's Sec. IV-C): what the configured
//! [`Imagination`] makes of each capture, on top of what the robot itself did.

use crate::config::ImaginationKind;
use crate::exec::{Executor, Observation};
use crate::geometry::{KeepOutBox, ObjectId, Scene};
use crate::imagine::{
    Imagination, ImaginationInput, PrimitiveCompletionConfig, TargetIdentity, UnknownSpace,
    UnknownSpaceConfig, imagination_from_config,
};

/// Largest side of a keep-out box, in unknown-space cells (2 cm each by default): a motion
/// that starts or ends inside unseen space leaves out only the few boxes it reaches into.
const KEEP_OUT_MAX_CELLS: usize = 6;

use super::error::RunError;

/// The scene the planner believes in.
pub struct SceneMemory {
    scene: Scene,
    target: TargetIdentity,
    /// `None` for `known-geometry`: every object a capture shows enters with its simulator
    /// model at its simulator pose (perfect recognition and pose estimation; on hardware, the
    /// world file's model at the pose the robot side's perception reported, see
    /// [`Executor::perceived_scene`]). The library's
    /// [`crate::imagine::KnownGeometry`] registers those models to the depth image instead;
    /// its millimetre errors made the arm graze neighbours the plan thought clear, so the
    /// loop keeps the exact poses until motion planning keeps a clearance.
    imagination: Option<Box<dyn Imagination>>,
    /// The simulator's models and poses, for `known-geometry`.
    catalogue: Scene,
    kind: ImaginationKind,
    /// The space over the clutter's surfaces no capture has seen into, where an object the
    /// robot does not know of may stand. The surfaces of placement regions are left out:
    /// the robot puts objects there and knows what it put.
    unknown: UnknownSpace,
}

impl SceneMemory {
    /// Starts from the fixed world of `truth` (fixtures, regions, robot, camera): movable
    /// objects enter once the imagination makes them out in a capture, and the target does
    /// not until it is detected. `truth` is also the model catalogue of `known-geometry`
    /// (the simulator's object models); `primitive-completion` does not read it.
    pub fn new(truth: &Scene, kind: ImaginationKind) -> Result<Self, RunError> {
        let mut scene = truth.clone();
        let target = truth
            .target()
            .map(|t| TargetIdentity::with_id(t.name(), t.id()))
            .ok_or_else(|| RunError::Setup("the scene names no target".into()))?;
        let movable: Vec<_> = scene.movable_objects().map(|o| o.id()).collect();
        for id in movable {
            scene.remove(id);
        }
        let _ = scene.set_target(None);
        let imagination = match kind {
            ImaginationKind::KnownGeometry => None,
            ImaginationKind::PrimitiveCompletion => Some(
                imagination_from_config(kind, truth, PrimitiveCompletionConfig::default())
                    .map_err(|e| RunError::Imagine(e.to_string()))?,
            ),
        };
        let region_surfaces: Vec<&str> =
            truth.regions().iter().map(|r| r.surface.as_str()).collect();
        let clutter: Vec<_> = truth
            .surfaces()
            .into_iter()
            .filter(|s| !region_surfaces.contains(&s.name.as_str()))
            .collect();
        let unknown = UnknownSpace::new(&clutter, UnknownSpaceConfig::default())
            .map_err(|e| RunError::Imagine(e.to_string()))?;
        Ok(SceneMemory {
            scene,
            target,
            imagination,
            catalogue: truth.clone(),
            kind,
            unknown,
        })
    }

    /// The current hypothesis (the target only once detected).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Which imagination this memory uses.
    pub fn kind(&self) -> ImaginationKind {
        self.kind
    }

    /// The executor's id of the object the hypothesis calls `name` (ids are the executor's
    /// segmentation labels, whatever the imagination named the object).
    pub fn id_of(&self, name: &str) -> Option<ObjectId> {
        match self.imagination {
            // Copied models were given fresh ids here; the executor's are the catalogue's.
            None => self.catalogue.find(name).map(|o| o.id()),
            Some(_) => self.scene.find(name).map(|o| o.id()),
        }
    }

    /// Imagines the scene after `observation`; `exec` reports the models and poses of what
    /// it shows, for `known-geometry`.
    pub fn observe(
        &mut self,
        observation: &Observation,
        exec: &dyn Executor,
    ) -> Result<(), RunError> {
        self.unknown
            .integrate_observation(observation)
            .map_err(|e| RunError::Imagine(e.to_string()))?;
        let Some(imagination) = self.imagination.as_mut() else {
            let Some(segmentation) = &observation.segmentation else {
                return Ok(());
            };
            self.catalogue = exec.perceived_scene()?;
            for id in segmentation.visible_objects() {
                let Some(object) = self.catalogue.object(id) else {
                    continue;
                };
                if object.is_movable() && object.name() != self.target.name {
                    let object = object.clone();
                    self.upsert(&object);
                }
            }
            return Ok(());
        };
        let imagined = imagination
            .imagine(&ImaginationInput {
                observation,
                prior: &self.scene,
                target: &self.target,
            })
            .map_err(|e| RunError::Imagine(e.to_string()))?;
        self.scene = imagined.into_parts().0;
        Ok(())
    }

    fn upsert(&mut self, object: &crate::geometry::SceneObject) {
        match self.scene.find(object.name()).map(|o| o.id()) {
            Some(id) => {
                let _ = self.scene.set_pose(id, *object.pose());
            }
            None => {
                let _ = self.scene.insert(object.clone());
            }
        }
    }

    /// The unseen space outside the objects of `scene` (the hypothesis, with its ghost), as
    /// boxes for motions to keep out of.
    pub fn keep_out(&self, scene: &Scene) -> Vec<KeepOutBox> {
        self.unknown
            .unknown_boxes_outside_at_most(scene, KEEP_OUT_MAX_CELLS)
            .into_iter()
            .map(|b| KeepOutBox {
                pose: b.pose,
                half_extents: b.half_extents,
            })
            .collect()
    }

    /// The robot put `name` down: it knows where (the executor reports the settled pose).
    pub fn moved(&mut self, name: &str, exec: &dyn Executor) -> Result<(), RunError> {
        let Some(id) = self.id_of(name) else {
            return Ok(());
        };
        let truth = exec.perceived_scene()?;
        if let Some(object) = truth.object(id) {
            match self.imagination {
                None => {
                    let object = object.clone();
                    self.upsert(&object);
                }
                Some(_) => {
                    let _ = self.scene.set_pose(id, *object.pose());
                }
            }
        }
        Ok(())
    }
}
