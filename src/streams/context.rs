//! What a stream call may look at: the scene hypothesis, the robot, fluents and parameters.
//!
//! Streams get their geometric context through this typed value, never through globals, so
//! the same stream can price a hypothetical scene (an occluder already moved) and refine the
//! real one, and tests can hand it any scene they like.

use std::sync::Arc;

use crate::geometry::collision::CollisionWorld;
use crate::geometry::{Pose, Scene};
use crate::render::viewpoints::{CameraMount, ViewpointOptions};
use crate::robot::{IkSolver, LinkId, RobotModel};

use super::value::Value;

/// The robot as streams see it.
///
/// Evaluation clones a context for every hypothetical state it steps into, so the model is
/// shared rather than copied.
#[derive(Debug, Clone)]
pub struct RobotContext {
    /// The kinematic model.
    pub model: Arc<RobotModel>,
    /// An IK solver for the tool link.
    pub ik: IkSolver,
    /// The tool (TCP) link the solver targets.
    pub tool_link: LinkId,
    /// World pose of the robot's base.
    pub world_from_base: Pose,
    /// The current configuration.
    pub conf: Vec<f64>,
    /// Where the camera sits on the tool link.
    pub camera_mount: CameraMount,
}

impl RobotContext {
    /// The context of `model` at configuration `conf`, with the IK solver for `tool_link`.
    pub fn new(
        model: RobotModel,
        tool_link: LinkId,
        world_from_base: Pose,
        conf: Vec<f64>,
    ) -> Result<Self, crate::robot::KinematicsError> {
        let ik = IkSolver::new(&model, tool_link)?;
        Ok(RobotContext {
            model: Arc::new(model),
            ik,
            tool_link,
            world_from_base,
            conf,
            camera_mount: CameraMount::default(),
        })
    }
}

/// A fluent fact handed to streams that declare `:fluents`: the predicate and its arguments'
/// values in the state where the stream's output will be used.
#[derive(Debug, Clone, PartialEq)]
pub struct FluentFact {
    /// The predicate's name (lower case).
    pub predicate: String,
    /// Its arguments' values.
    pub args: Vec<Value>,
}

/// Tunable parameters shared by the built-in streams; the names follow the paper.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamParams {
    /// λ_vis: weight of the visibility term in c_view.
    pub lambda_vis: f64,
    /// λ_effort: weight of the reach-effort term in c_view.
    pub lambda_effort: f64,
    /// σ_pix: pixel scale of c_vis = exp(−n_vis/σ_pix).
    pub sigma_pix: f64,
    /// d_max: workspace distance normalising the viewpoint reach effort, metres.
    pub d_max: f64,
    /// Side of the square segmentation renders used for visibility (64 in the paper).
    pub render_size: u32,
    /// Viewpoint layouts (frontal grid for shelves, hemisphere otherwise).
    pub viewpoints: ViewpointOptions,
    /// The order `sample-viewpoint` hands its candidates out in.
    pub viewpoint_order: ViewpointOrder,
    /// With [`ViewpointOrder::BestFirst`], viewpoints whose render shows fewer target pixels
    /// than this are not offered: in the determinized scene a detection from them fails, so
    /// a look that cannot see the hypothesised target is infeasible, not merely expensive,
    /// and a skeleton whose removals expose it ranks first (0: every viewpoint is offered).
    pub min_view_pixels: usize,
    /// How many candidates a sampler draws per call before giving up.
    pub samples_per_call: usize,
    /// Cost of an action with no IK-feasible parameter (the paper's "high penalty").
    pub infeasible_penalty: f64,
    /// Joint-space resolution of dense collision checks, radians.
    pub collision_resolution: f64,
    /// Camera poses the current scene has already been captured from, nothing having moved
    /// since: a capture there would repeat an image already had, so `sample-viewpoint` skips
    /// viewpoints within [`SAME_VIEW_DISTANCE`] and [`SAME_VIEW_ANGLE`] of them.
    pub exhausted_views: Vec<crate::geometry::Pose>,
    /// Space arm motions keep out of although no known body fills it (the application's
    /// unobserved space): `plan-motion` treats each box as an obstacle unless the arm or
    /// the held object is inside it at either end of the motion.
    pub keep_out: std::sync::Arc<[crate::geometry::KeepOutBox]>,
}

/// The order `sample-viewpoint` hands out its candidates in, and in which a detect's
/// viewpoints are tried.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewpointOrder {
    /// Best c_view first (visibility and reach effort): the paper's Imagine-TAMP, whose
    /// evaluator "provides candidate viewpoints in best-first order".
    #[default]
    BestFirst,
    /// The layout shuffled by `seed`: a sampler's order with neither a visibility ranking nor
    /// a bias towards the nearest view, as the paper's baselines choose viewpoints. A detect
    /// takes the first reachable one; its price (for `effort`) is that viewpoint's c_view.
    Sampled {
        /// Seed of the shuffle, mixed with the object and pose of each call.
        seed: u64,
    },
}

/// Viewpoints closer than this to an exhausted camera pose count as the same view, metres.
pub const SAME_VIEW_DISTANCE: f64 = 0.01;
/// Viewpoints turned less than this from an exhausted camera pose count as the same view,
/// radians (about 2°).
pub const SAME_VIEW_ANGLE: f64 = 0.035;

impl StreamParams {
    /// Whether a camera at `pose` would repeat an exhausted view.
    pub fn is_exhausted(&self, pose: &crate::geometry::Pose) -> bool {
        self.exhausted_views.iter().any(|seen| {
            (seen.translation.vector - pose.translation.vector).norm() < SAME_VIEW_DISTANCE
                && seen.rotation.angle_to(&pose.rotation) < SAME_VIEW_ANGLE
        })
    }
}

impl Default for StreamParams {
    fn default() -> Self {
        StreamParams {
            lambda_vis: 2.5,
            lambda_effort: 1.0,
            sigma_pix: 50.0,
            d_max: 1.5,
            render_size: 64,
            viewpoints: ViewpointOptions::default(),
            viewpoint_order: ViewpointOrder::BestFirst,
            samples_per_call: 16,
            infeasible_penalty: 10.0,
            collision_resolution: 0.005,
            exhausted_views: Vec::new(),
            keep_out: std::sync::Arc::from(Vec::new()),
            min_view_pixels: 0,
        }
    }
}

/// Everything a stream call may read. Fields a purely symbolic run lacks are `None`; a stream
/// that needs them answers [`super::StreamError::MissingContext`].
#[derive(Debug, Clone, Copy)]
pub struct StreamContext<'a> {
    /// The planning scene (imagined geometry plus the ghost target).
    pub scene: Option<&'a Scene>,
    /// Its collision world, kept in step with `scene`.
    pub collision: Option<&'a CollisionWorld>,
    /// The robot.
    pub robot: Option<&'a RobotContext>,
    /// Fluent facts, for streams that declare `:fluents`.
    pub fluents: &'a [FluentFact],
    /// Parameters.
    pub params: &'a StreamParams,
    /// The seed every random choice of the call derives from.
    pub seed: u64,
}

impl<'a> StreamContext<'a> {
    /// A context with no geometry: enough for symbolic streams and tests.
    pub fn symbolic(params: &'a StreamParams, seed: u64) -> Self {
        StreamContext {
            scene: None,
            collision: None,
            robot: None,
            fluents: &[],
            params,
            seed,
        }
    }

    /// The same context over another scene and collision world (a hypothetical state).
    pub fn with_scene(self, scene: &'a Scene, collision: &'a CollisionWorld) -> Self {
        StreamContext {
            scene: Some(scene),
            collision: Some(collision),
            ..self
        }
    }

    /// The same context with the robot.
    pub fn with_robot(self, robot: &'a RobotContext) -> Self {
        StreamContext {
            robot: Some(robot),
            ..self
        }
    }

    /// The same context with fluent facts.
    pub fn with_fluents(self, fluents: &'a [FluentFact]) -> Self {
        StreamContext { fluents, ..self }
    }

    /// The same context with another seed.
    pub fn with_seed(self, seed: u64) -> Self {
        StreamContext { seed, ..self }
    }
}
