//! What the searched-for object looks like: its shape, name, label and colour.

use nalgebra::Point3;

use super::error::BeliefError;
use crate::geometry::{Colour, ObjectId, Pose, Scene, Shape};
use crate::render::PreparedScene;

/// The hidden target's model. Particles are poses of this shape standing upright on a support.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetModel {
    name: String,
    label: Option<String>,
    colour: Colour,
    shape: Shape,
}

impl TargetModel {
    /// A target of `shape` called `name`. Fails when the shape cannot be rendered (zero or
    /// non-finite dimensions, a degenerate mesh).
    pub fn new(name: impl Into<String>, shape: Shape) -> Result<Self, BeliefError> {
        let name = name.into();
        // The renderer is the strictest consumer of the shape: if it accepts it, so do the
        // collision checks.
        let mut probe = PreparedScene::empty(None);
        probe
            .push(ObjectId(0), &name, &Pose::identity(), &shape, [0.5; 3])
            .map_err(|e| BeliefError::InvalidTarget {
                name: name.clone(),
                reason: e.to_string(),
            })?;
        Ok(Self {
            name,
            label: None,
            colour: Colour::GREY,
            shape,
        })
    }

    /// The model of the target the scene names (its shape, label and colour; not its pose,
    /// which is what the belief is about).
    pub fn from_scene(scene: &Scene) -> Result<Self, BeliefError> {
        let target = scene.target().ok_or(BeliefError::NoTarget)?;
        let mut model = Self::new(target.name(), target.shape().clone())?;
        model.colour = target.colour();
        model.label = target.label().map(str::to_owned);
        Ok(model)
    }

    /// Sets the semantic label (e.g. "soup can").
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// Sets the colour.
    pub fn with_colour(mut self, colour: Colour) -> Self {
        self.colour = colour;
        self
    }

    /// The target's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The semantic label, when known.
    pub fn label(&self) -> Option<&str> {
        self.label.as_deref()
    }

    /// The label, or the name when there is no label (what a prompt should call it).
    pub fn description(&self) -> &str {
        self.label.as_deref().unwrap_or(&self.name)
    }

    /// The display colour.
    pub fn colour(&self) -> Colour {
        self.colour
    }

    /// The shape in its local frame (standing along local z).
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// Whether turning the upright target about its vertical axis changes nothing
    /// (cylinders, spheres, capsules): its particles then carry no yaw.
    pub fn is_yaw_symmetric(&self) -> bool {
        matches!(
            self.shape,
            Shape::Cylinder { .. } | Shape::Sphere { .. } | Shape::Capsule { .. }
        )
    }

    /// Height of the shape's origin above a surface it stands on upright.
    pub fn rest_height(&self) -> f64 {
        self.shape.half_height_z()
    }

    /// Centre of the target's bounding box when placed at `pose` (what viewpoints aim at).
    pub fn center_at(&self, pose: &Pose) -> Point3<f64> {
        self.shape.aabb(pose).center()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_unrenderable_shapes_and_reports_symmetry() {
        assert!(TargetModel::new("can", Shape::cylinder(0.0, 0.1)).is_err());
        assert!(TargetModel::new("can", Shape::cylinder(f64::NAN, 0.1)).is_err());
        let can = TargetModel::new("can", Shape::cylinder(0.066, 0.1)).unwrap();
        assert!(can.is_yaw_symmetric());
        assert!((can.rest_height() - 0.05).abs() < 1e-12);
        assert_eq!(can.description(), "can");
        let can = can.with_label("soup can");
        assert_eq!(can.description(), "soup can");
        let book = TargetModel::new("book", Shape::cuboid(0.2, 0.15, 0.03)).unwrap();
        assert!(!book.is_yaw_symmetric());
    }
}
