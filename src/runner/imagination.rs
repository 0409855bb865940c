//! The planner's scene hypothesis across a trial: what it knows of the world, built only from
//! what the camera has shown and what the robot itself did.

use crate::config::ImaginationKind;
use crate::exec::{Executor, Observation};
use crate::geometry::Scene;

use super::error::RunError;

/// The scene the planner believes in.
pub struct SceneMemory {
    scene: Scene,
    target: Option<String>,
    kind: ImaginationKind,
}

impl SceneMemory {
    /// Starts from the fixed world of `truth` (fixtures, regions, robot, camera): movable
    /// objects enter once they are seen, and the target never does.
    pub fn new(truth: &Scene, kind: ImaginationKind) -> Self {
        let mut scene = truth.clone();
        let target = truth.target().map(|t| t.name().to_string());
        let movable: Vec<_> = scene.movable_objects().map(|o| o.id()).collect();
        for id in movable {
            scene.remove(id);
        }
        SceneMemory {
            scene,
            target,
            kind,
        }
    }

    /// The current hypothesis (without the target).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Which imagination this memory uses.
    pub fn kind(&self) -> ImaginationKind {
        self.kind
    }

    /// Adds or moves every object the observation shows.
    pub fn observe(
        &mut self,
        observation: &Observation,
        exec: &dyn Executor,
    ) -> Result<(), RunError> {
        let Some(segmentation) = &observation.segmentation else {
            return Ok(());
        };
        let truth = exec.scene_snapshot()?;
        for id in segmentation.visible_objects() {
            let Some(object) = truth.object(id) else {
                continue;
            };
            if !object.is_movable() || Some(object.name()) == self.target.as_deref() {
                continue;
            }
            self.upsert(object);
        }
        Ok(())
    }

    /// The robot moved `name`: it knows where it put it.
    pub fn moved(&mut self, name: &str, exec: &dyn Executor) -> Result<(), RunError> {
        let truth = exec.scene_snapshot()?;
        if let Some(object) = truth.find(name) {
            self.upsert(object);
        }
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
}
