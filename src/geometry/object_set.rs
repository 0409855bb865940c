//! The container of a scene's objects, addressed by [`ObjectId`] or by name.

use hashbrown::HashMap;

use super::error::SceneError;
use super::object::{ObjectId, SceneObject};
use super::pose::Pose;

/// Objects by id (dense, never reused) and by unique name.
#[derive(Clone, Debug, Default)]
pub struct ObjectSet {
    slots: Vec<Option<SceneObject>>,
    by_name: HashMap<String, ObjectId>,
}

/// Whether `name` may name a user object: non-empty, letters, digits, `_`, `-`, `.` or space.
/// (`/` is reserved for fixture parts, `fixture/part`.)
pub fn is_valid_object_name(name: &str) -> bool {
    !name.trim().is_empty()
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ' '))
}

impl ObjectSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds an object, assigning its id. Fails on a duplicate name.
    pub fn insert(&mut self, mut object: SceneObject) -> Result<ObjectId, SceneError> {
        if self.by_name.contains_key(object.name()) {
            return Err(SceneError::DuplicateName(object.name().to_owned()));
        }
        let id = ObjectId(self.slots.len() as u32);
        object.id = id;
        self.by_name.insert(object.name().to_owned(), id);
        self.slots.push(Some(object));
        Ok(id)
    }

    /// Removes an object; its id stays unused.
    pub fn remove(&mut self, id: ObjectId) -> Option<SceneObject> {
        let object = self.slots.get_mut(id.index())?.take()?;
        self.by_name.remove(object.name());
        Some(object)
    }

    /// The object with this id.
    pub fn get(&self, id: ObjectId) -> Option<&SceneObject> {
        self.slots.get(id.index())?.as_ref()
    }

    /// The object with this name.
    pub fn find(&self, name: &str) -> Option<&SceneObject> {
        self.by_name.get(name).and_then(|id| self.get(*id))
    }

    /// Moves an object.
    pub fn set_pose(&mut self, id: ObjectId, pose: Pose) -> Result<(), SceneError> {
        let object = self
            .slots
            .get_mut(id.index())
            .and_then(Option::as_mut)
            .ok_or(SceneError::UnknownObject(id))?;
        object.set_pose(pose);
        Ok(())
    }

    /// All objects in id order.
    pub fn iter(&self) -> ObjectIter<'_> {
        ObjectIter {
            slots: self.slots.iter(),
            remaining: self.by_name.len(),
        }
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.by_name.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.by_name.is_empty()
    }

    /// One past the largest id ever given (size for per-id arrays).
    pub fn id_bound(&self) -> usize {
        self.slots.len()
    }
}

/// Iterator over the objects of an [`ObjectSet`] in id order (knows its length).
#[derive(Clone, Debug)]
pub struct ObjectIter<'a> {
    slots: std::slice::Iter<'a, Option<SceneObject>>,
    remaining: usize,
}

impl<'a> Iterator for ObjectIter<'a> {
    type Item = &'a SceneObject;

    fn next(&mut self) -> Option<Self::Item> {
        let next = self.slots.by_ref().flatten().next()?;
        self.remaining = self.remaining.saturating_sub(1);
        Some(next)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.remaining, Some(self.remaining))
    }
}

impl ExactSizeIterator for ObjectIter<'_> {}
