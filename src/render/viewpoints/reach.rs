//! Reach filtering: keep only viewpoints the robot can put its camera at.
//!
//! The renderer does not know the robot; it asks a [`ReachFilter`]. A filter usually maps the
//! camera pose to the pose of the link carrying the camera ([`CameraMount`]) and runs inverse
//! kinematics on it. Closures are filters too, which keeps tests and custom robots simple.

use rayon::prelude::*;

use super::viewpoint::Viewpoint;
use crate::geometry::Pose;
use crate::render::RenderError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::robot::{IkConfig, IkFilter, IkSolution, IkSolver, RobotModel, derive_seed};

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
    let keep: Vec<bool> = viewpoints
        .par_iter()
        .map(|v| filter.is_reachable(v))
        .collect();
    viewpoints
        .into_iter()
        .zip(keep)
        .filter_map(|(v, k)| k.then_some(v))
        .collect()
}

/// Reachability by inverse kinematics: a viewpoint is kept when the link carrying the camera
/// can reach the pose that puts the camera there, within the solver's tolerances and joint
/// limits.
///
/// Each viewpoint's IK restarts are seeded from the filter's seed mixed with the viewpoint's
/// coordinates, so the verdict depends only on (seed, viewpoint), never on thread scheduling.
#[derive(Debug, Clone)]
pub struct IkReach {
    solver: IkSolver,
    mount: CameraMount,
    world_from_base: Pose,
    seed: u64,
}

impl IkReach {
    /// The Panda's hand (`panda_hand`) carrying the camera by `mount`, its base at
    /// `world_from_base` (e.g. [`crate::geometry::Scene::robot_base`]).
    pub fn panda(
        mount: CameraMount,
        world_from_base: Pose,
        seed: u64,
    ) -> Result<Self, RenderError> {
        let model = RobotModel::try_panda().map_err(|e| RenderError::Robot(Box::new(e)))?;
        let hand = model
            .require_link(PANDA_CAMERA_LINK)
            .map_err(RenderError::Kinematics)?;
        let solver = IkSolver::new(&model, hand).map_err(RenderError::Kinematics)?;
        // Uniform restarts only: these verdicts decide which viewpoints a scene offers,
        // and those stay what they were before the seed library.
        let uniform = IkConfig {
            library_restarts: 0,
            ..*solver.config()
        };
        let solver = solver.with_config(uniform);
        Ok(Self::new(solver, mount, world_from_base, seed))
    }

    /// Any robot: `solver` solves for the link that carries the camera.
    pub fn new(solver: IkSolver, mount: CameraMount, world_from_base: Pose, seed: u64) -> Self {
        Self {
            solver,
            mount,
            world_from_base,
            seed,
        }
    }

    /// The IK solution placing the camera at `viewpoint`, if one exists.
    pub fn solve(&self, viewpoint: &Viewpoint) -> Option<IkSolution> {
        self.solve_filtered(viewpoint, &crate::robot::AcceptAll)
    }

    /// The IK solution placing the camera at `viewpoint` that `filter` accepts (e.g. one
    /// free of collisions), if the solver's restarts find one.
    pub fn solve_filtered(
        &self,
        viewpoint: &Viewpoint,
        filter: &dyn IkFilter,
    ) -> Option<IkSolution> {
        let link_in_world = self.mount.link_pose(&viewpoint.pose);
        let link_in_base = self.world_from_base.inverse() * link_in_world;
        let mut rng = ChaCha8Rng::seed_from_u64(viewpoint_seed(self.seed, viewpoint));
        self.solver
            .solve_with(&link_in_base, None, filter, &mut rng)
            .ok()
    }
}

impl ReachFilter for IkReach {
    fn is_reachable(&self, viewpoint: &Viewpoint) -> bool {
        self.solve(viewpoint).is_some()
    }
}

/// The Panda link that carries a wrist camera.
pub const PANDA_CAMERA_LINK: &str = "panda_hand";

/// Mixes `seed` with the bits of the viewpoint's eye and look-at point.
fn viewpoint_seed(seed: u64, viewpoint: &Viewpoint) -> u64 {
    viewpoint
        .eye
        .iter()
        .chain(viewpoint.look_at.iter())
        .fold(seed, |acc, c| derive_seed(acc, c.to_bits()))
}
