//! Reach filtering: keep only viewpoints the robot can put its camera at.
//!
//! The renderer does not know the robot; it asks a [`ReachFilter`]. A filter usually maps the
//! camera pose to the pose of the link carrying the camera ([`CameraMount`]) and runs inverse
//! kinematics on it. Closures are filters too, which keeps tests and custom robots simple.

use rayon::prelude::*;

use super::viewpoint::Viewpoint;
use crate::geometry::Pose;

/// Decides whether the robot can realise a viewpoint.
pub trait ReachFilter: Sync {
    /// Whether the camera can be placed at `viewpoint.pose`.
    fn is_reachable(&self, viewpoint: &Viewpoint) -> bool;
}

impl<F: Fn(&Viewpoint) -> bool + Sync> ReachFilter for F {
    fn is_reachable(&self, viewpoint: &Viewpoint) -> bool {
        self(viewpoint)
    }
}

/// Accepts every viewpoint (no robot model, or reachability checked later).
#[derive(Debug, Clone, Copy, Default)]
pub struct AcceptAll;

impl ReachFilter for AcceptAll {
    fn is_reachable(&self, _viewpoint: &Viewpoint) -> bool {
        true
    }
}

/// Where the camera sits on the link that carries it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraMount {
    /// The camera's optical frame expressed in the carrying link's frame.
    pub link_from_camera: Pose,
}

impl Default for CameraMount {
    /// The optical frame coincides with the link frame: the camera looks along the link's
    /// `+z` (the Panda hand's approach axis), image-right along the link's `+x`.
    fn default() -> Self {
        Self {
            link_from_camera: Pose::identity(),
        }
    }
}

impl CameraMount {
    /// The pose the carrying link must reach for the camera to be at `camera_pose`.
    pub fn link_pose(&self, camera_pose: &Pose) -> Pose {
        camera_pose * self.link_from_camera.inverse()
    }
}

/// The viewpoints `filter` accepts, in their original order. Filters run in parallel, so a
/// deterministic filter gives the same result however many threads there are.
pub fn filter_reachable(viewpoints: Vec<Viewpoint>, filter: &dyn ReachFilter) -> Vec<Viewpoint> {
    let keep: Vec<bool> = viewpoints.par_iter().map(|v| filter.is_reachable(v)).collect();
    viewpoints
        .into_iter()
        .zip(keep)
        .filter_map(|(v, k)| k.then_some(v))
        .collect()
}
