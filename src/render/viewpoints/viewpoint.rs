//! A candidate sensing pose: where the camera is, what it looks at, and its optical frame.

use nalgebra::{Point3, Vector3};

use crate::geometry::Pose;
use crate::render::{Camera, RenderError, look_at_pose};

/// A camera placement aimed at a point.
#[derive(Debug, Clone, PartialEq)]
pub struct Viewpoint {
    /// Camera centre in the world.
    pub eye: Point3<f64>,
    /// The point the optical axis passes through.
    pub look_at: Point3<f64>,
    /// Optical frame to world (`+z` forward, `+x` right, `+y` down; see [`Camera`]).
    pub pose: Pose,
}

impl Viewpoint {
    /// A viewpoint at `eye` looking at `look_at` with `up` appearing upwards in the image.
    ///
    /// Straight above or below the target (`up` parallel to the view) the image's up is taken
    /// from `fallback_up` instead, so hemisphere poles stay usable.
    pub fn aimed(
        eye: Point3<f64>,
        look_at: Point3<f64>,
        up: &Vector3<f64>,
        fallback_up: &Vector3<f64>,
    ) -> Result<Self, RenderError> {
        let forward = (look_at - eye).try_normalize(1e-12);
        let parallel = forward.is_some_and(|f| f.cross(up).norm() < 1e-9 * up.norm().max(1e-300));
        let pose = look_at_pose(&eye, &look_at, if parallel { fallback_up } else { up })?;
        Ok(Self { eye, look_at, pose })
    }

    /// A camera at this viewpoint with the default field of view.
    pub fn camera(&self, width: u32, height: u32) -> Result<Camera, RenderError> {
        Camera::new(self.pose, width, height)
    }

    /// Distance from the eye to the look-at point.
    pub fn distance(&self) -> f64 {
        (self.look_at - self.eye).norm()
    }
}
