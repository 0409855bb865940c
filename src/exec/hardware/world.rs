//! What the hardware executor knows of the world without ground truth: the planner's world
//! file (fixtures, object models by name, the robot's base), the objects the robot side's
//! perception has reported (at the reported poses), and the names on the wire.

use std::collections::BTreeSet;

use crate::geometry::{ObjectId, Pose, Scene};

/// The world as reported, and the names ↔ ids table of the wire.
///
/// Ids are the world file's: an object the robot side names and the world file lacks gets a
/// fresh id past the file's, so masks can still label it (without a model it is not part of
/// the collision scene).
#[derive(Clone, Debug)]
pub struct KnownWorld {
    /// The world file's scene, every reported pose written into it.
    models: Scene,
    /// Movable objects of `models` perception has reported.
    perceived: BTreeSet<ObjectId>,
    /// Names the robot side used that `models` lacks, in order of appearance.
    unmodelled: Vec<String>,
}

impl KnownWorld {
    /// Starts from the world file `models`: its fixtures are known, its movable objects are
    /// not until reported.
    pub fn new(models: Scene) -> Self {
        Self {
            models,
            perceived: BTreeSet::new(),
            unmodelled: Vec::new(),
        }
    }

    /// The id of the object the wire calls `name` (assigning one to a name never seen).
    pub fn id_of(&mut self, name: &str) -> ObjectId {
        if let Some(object) = self.models.find(name) {
            return object.id();
        }
        let index = match self.unmodelled.iter().position(|n| n == name) {
            Some(i) => i,
            None => {
                self.unmodelled.push(name.to_owned());
                self.unmodelled.len() - 1
            }
        };
        ObjectId((self.models.object_set().id_bound() + index) as u32)
    }

    /// The wire name of `id`, if it has one.
    pub fn name_of(&self, id: ObjectId) -> Option<String> {
        if let Some(object) = self.models.object(id) {
            return Some(object.name().to_owned());
        }
        id.index()
            .checked_sub(self.models.object_set().id_bound())
            .and_then(|i| self.unmodelled.get(i))
            .cloned()
    }

    /// The robot side reports `name` at `pose`; returns its id. Objects without a model
    /// only get an id.
    pub fn report(&mut self, name: &str, pose: Pose) -> ObjectId {
        let id = self.id_of(name);
        if self.models.set_pose(id, pose).is_ok() && self.is_movable(id) {
            self.perceived.insert(id);
        }
        id
    }

    /// Moves a known object without marking it perceived (the held object following the
    /// hand); objects without a model are ignored.
    pub fn set_pose(&mut self, id: ObjectId, pose: Pose) {
        let _ = self.models.set_pose(id, pose);
    }

    /// The object's model and pose, when the world file has one.
    pub fn model(&self, id: ObjectId) -> Option<&crate::geometry::SceneObject> {
        self.models.object(id)
    }

    fn is_movable(&self, id: ObjectId) -> bool {
        self.models
            .object(id)
            .is_some_and(|o| o.is_movable() && !o.is_fixture())
    }

    /// The scene as known: fixtures and every reported movable object at its last reported
    /// pose (ids as in the world file; unreported objects are absent).
    pub fn scene(&self) -> Scene {
        let mut scene = self.models.clone();
        let unknown: Vec<ObjectId> = scene
            .movable_objects()
            .map(|o| o.id())
            .filter(|id| !self.perceived.contains(id))
            .collect();
        for id in unknown {
            scene.remove(id);
        }
        scene
    }

    /// The world file's robot base.
    pub fn robot_base(&self) -> &Pose {
        self.models.robot_base()
    }
}
