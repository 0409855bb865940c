//! Space that motions keep out of although no known body fills it: the space no camera has
//! seen yet, where an object the robot does not know of may stand.

use nalgebra::Vector3;

use super::{Pose, Shape};

/// A box of space to keep out of.
#[derive(Clone, Debug, PartialEq)]
pub struct KeepOutBox {
    /// World pose of the box's centre.
    pub pose: Pose,
    /// Half side lengths along the box's own axes, metres.
    pub half_extents: Vector3<f64>,
}

impl KeepOutBox {
    /// The box as a shape (to be placed at [`KeepOutBox::pose`]).
    pub fn shape(&self) -> Shape {
        Shape::Box {
            half_extents: self.half_extents,
        }
    }
}
