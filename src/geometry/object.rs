//! Scene objects: a named, posed, coloured shape with a semantic label.

use std::fmt;

use super::aabb::Aabb;
use super::colour::Colour;
use super::pose::Pose;
use super::shape::Shape;

/// Typed handle of an object in one [`crate::geometry::Scene`]; never reused after removal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjectId(pub(crate) u32);

impl ObjectId {
    /// Dense index (insertion order), for per-object arrays.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for ObjectId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// One rigid body of the scene: a movable object or a static fixture part.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    pub(crate) id: ObjectId,
    name: String,
    pose: Pose,
    shape: Shape,
    colour: Colour,
    label: Option<String>,
    movable: bool,
    fixture: Option<String>,
}

impl SceneObject {
    /// A movable object with a grey colour and no label; the id is assigned on insertion.
    pub fn new(name: impl Into<String>, shape: Shape, pose: Pose) -> Self {
        Self {
            id: ObjectId(u32::MAX),
            name: name.into(),
            pose,
            shape,
            colour: Colour::GREY,
            label: None,
            movable: true,
            fixture: None,
        }
    }

    /// Sets the colour.
    pub fn with_colour(mut self, colour: Colour) -> Self {
        self.colour = colour;
        self
    }

    /// Sets the semantic label (e.g. "soup can").
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// Sets whether the robot may move it.
    pub fn with_movable(mut self, movable: bool) -> Self {
        self.movable = movable;
        self
    }

    /// Marks it as a part of the named fixture (static, not movable).
    pub fn as_fixture_part(mut self, fixture: impl Into<String>) -> Self {
        self.fixture = Some(fixture.into());
        self.movable = false;
        self
    }

    /// The handle in its scene.
    pub fn id(&self) -> ObjectId {
        self.id
    }

    /// Unique name; fixture parts are named `fixture/part`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Pose of the shape's local frame in the world.
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    pub(crate) fn set_pose(&mut self, pose: Pose) {
        self.pose = pose;
    }

    /// The shape in its local frame.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// Display colour.
    pub fn colour(&self) -> Colour {
        self.colour
    }

    /// Semantic label, e.g. "cereal box".
    pub fn label(&self) -> Option<&str> {
        self.label.as_deref()
    }

    /// Whether the robot may pick it up (false for fixtures).
    pub fn is_movable(&self) -> bool {
        self.movable
    }

    /// Whether it is part of a static fixture (shelf, table).
    pub fn is_fixture(&self) -> bool {
        self.fixture.is_some()
    }

    /// The fixture it belongs to.
    pub fn fixture_name(&self) -> Option<&str> {
        self.fixture.as_deref()
    }

    /// World box around the object.
    pub fn aabb(&self) -> Aabb {
        self.shape.aabb(&self.pose)
    }
}
