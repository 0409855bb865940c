//! One target hypothesis of the particle belief.

use nalgebra::Point3;

use crate::geometry::Pose;

/// A candidate target pose `x^(i)`: the upright target standing on a support (or an
/// observed pose after a detection).
#[derive(Clone, Debug, PartialEq)]
pub struct Particle {
    pose: Pose,
    support: Option<usize>,
}

impl Particle {
    /// A particle at `pose` standing on support `support` of the belief's
    /// [`crate::belief::SupportSet`] (`None` when it rests on no known support, e.g. an
    /// observed pose).
    pub fn new(pose: Pose, support: Option<usize>) -> Self {
        Self { pose, support }
    }

    /// The hypothesised pose of the target's local frame.
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// The hypothesised position of the target's origin (its centre).
    pub fn position(&self) -> Point3<f64> {
        Point3::from(self.pose.translation.vector)
    }

    /// Rotation about the world vertical, radians in `(−π, π]` (meaningful only for targets
    /// that are not yaw-symmetric).
    pub fn yaw(&self) -> f64 {
        self.pose.rotation.euler_angles().2
    }

    /// Index of the support it stands on.
    pub fn support(&self) -> Option<usize> {
        self.support
    }
}
