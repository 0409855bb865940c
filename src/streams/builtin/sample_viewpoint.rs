//! `sample-viewpoint`: reachable camera viewpoints on object `o` hypothesised at pose `p`,
//! best c_view first (the paper's Sec. IV-G).
//!
//! The candidates are the scene's layout around the object's centre at `p`
//! ([`scene_viewpoints`]: a frontal grid when `o` rests on a shelf tier, a hemisphere
//! otherwise, as configured in [`StreamParams::viewpoints`]). All of them are rendered in one
//! batch as `render_size`² (64 × 64) target-pixel counts of the context's scene with `o`
//! moved to `p`, scored by c_view (visibility and reach effort from the camera's current
//! position, exactly as `visibility-cost` scores them) and sorted, best first (ties keep the
//! layout's order); with [`ViewpointOrder::Sampled`] (the baselines') they are shuffled by its
//! seed instead. They are then handed out lazily: each `next` solves IK for the camera's
//! link (the tool link carrying [`RobotContext::camera_mount`]) of the next candidate,
//! starting from the current configuration, and skips candidates the arm cannot reach
//! without colliding with the scene (with `o` at `p`) or itself. Every output carries its
//! IK configuration. Before IK is run for a candidate, the hand (with the camera it carries)
//! is checked where the viewpoint puts it ([`hand_check`](super::hand_check)): a viewpoint
//! whose hand collides at every configuration IK could return is skipped at once, exactly
//! as all its rejected restarts would have skipped it.
//!
//! [`StreamParams::viewpoints`]: crate::streams::StreamParams::viewpoints
//! [`RobotContext::camera_mount`]: crate::streams::RobotContext::camera_mount

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::hand_check::HandModel;
use super::inputs;
use super::seeding::call_seed;
use super::view_scoring::{
    camera_position, score_viewpoints, tool_target, view_params, with_target_at,
};
use super::visibility_cost;
use crate::evaluate::ViewCostTerms;
use crate::geometry::collision::{CollisionWorld, RobotCollisionChecker};
use crate::render::viewpoints::{Viewpoint, ViewpointLayout, scene_viewpoints};
use crate::robot::derive_seed;
use crate::streams::context::{RobotContext, StreamContext, ViewpointOrder};
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{Stream, StreamInstance};
use crate::streams::value::{Value, ViewpointValue};

/// The built-in's name.
pub const NAME: &str = "sample-viewpoint";

/// Candidate viewpoints sorted by c_view, filtered lazily by reachability.
#[derive(Debug, Clone, Copy)]
pub struct SampleViewpoint {
    hand_check: bool,
}

impl Default for SampleViewpoint {
    /// With the hand check before IK.
    fn default() -> Self {
        SampleViewpoint { hand_check: true }
    }
}

/// One scored candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoredViewpoint {
    /// The viewpoint.
    pub viewpoint: Viewpoint,
    /// Its position in the layout.
    pub layout_index: usize,
    /// n_vis, c_vis, c̄_effort and c_view.
    pub terms: ViewCostTerms,
}

impl SampleViewpoint {
    /// The same stream without the hand check before IK (see the module docs): every
    /// candidate runs the full solve. Outputs are the same; unreachable candidates only take
    /// longer to skip.
    pub fn without_hand_check(mut self) -> Self {
        self.hand_check = false;
        self
    }

    /// The layout indices of the ranked candidates whose hand (with the camera it carries)
    /// collides wherever IK could put the arm: those the check before IK skips, in ranked
    /// order.
    pub fn hand_blocked(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Vec<usize>, StreamError> {
        let (ranked, world) = self.candidates_and_world(inputs, ctx)?;
        let robot = inputs::robot(NAME, ctx)?;
        let hand = HandModel::new(robot, &robot.conf);
        Ok(ranked
            .iter()
            .filter(|c| hand.blocked_at(robot, &world, &[], &tool_target(robot, &c.viewpoint)))
            .map(|c| c.layout_index)
            .collect())
    }

    /// Every candidate viewpoint on `(object, pose)` with its cost terms, best c_view first
    /// (or shuffled, with [`ViewpointOrder::Sampled`]), and the layout used. Nothing is
    /// checked for reachability.
    pub fn ranked(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<(ViewpointLayout, Vec<ScoredViewpoint>), StreamError> {
        let scene = inputs::scene(NAME, ctx)?;
        let robot = inputs::robot(NAME, ctx)?;
        let object = inputs::scene_object(NAME, scene, inputs, 0)?;
        let pose = inputs::pose(NAME, inputs, 1)?;
        let params = view_params(NAME, ctx.params)?;
        let hypothesis = with_target_at(NAME, scene, object, pose)?;
        let centre = object.shape().aabb(pose).center();
        let (layout, viewpoints) = scene_viewpoints(&hypothesis, &centre, &ctx.params.viewpoints)
            .map_err(|e| {
            StreamError::failed(
                NAME,
                format!("no viewpoints around `{}`: {e}", object.name()),
            )
        })?;
        // A capture from where the camera already looked at this scene repeats that image.
        let laid_out = viewpoints.len();
        let viewpoints: Vec<Viewpoint> = viewpoints
            .into_iter()
            .filter(|v| !ctx.params.is_exhausted(&v.pose))
            .collect();
        if viewpoints.is_empty() && laid_out > 0 {
            return Err(StreamError::failed(
                NAME,
                format!(
                    "all {laid_out} viewpoints around `{}` repeat views already captured of this scene",
                    object.name()
                ),
            ));
        }
        let p_current = camera_position(NAME, robot, &robot.conf)?;
        let terms = score_viewpoints(
            NAME,
            &hypothesis,
            &viewpoints,
            ctx.params.render_size,
            &p_current,
            &params,
        )?;
        let mut scored: Vec<ScoredViewpoint> = viewpoints
            .into_iter()
            .zip(terms)
            .enumerate()
            .map(|(layout_index, (viewpoint, terms))| ScoredViewpoint {
                viewpoint,
                layout_index,
                terms,
            })
            .collect();
        match ctx.params.viewpoint_order {
            ViewpointOrder::BestFirst => {
                let min = ctx.params.min_view_pixels;
                let scored_count = scored.len();
                scored.retain(|s| s.terms.n_vis >= min);
                if scored.is_empty() && scored_count > 0 {
                    return Err(StreamError::failed(
                        NAME,
                        format!(
                            "none of the {scored_count} viewpoints shows `{}` at the queried pose (a detection needs {min} pixels)",
                            object.name()
                        ),
                    ));
                }
                scored.sort_by(|a, b| {
                    a.terms
                        .c_view
                        .total_cmp(&b.terms.c_view)
                        .then(a.layout_index.cmp(&b.layout_index))
                });
            }
            ViewpointOrder::Sampled { seed } => {
                let mut rng = ChaCha8Rng::seed_from_u64(call_seed(seed, NAME, inputs));
                scored.shuffle(&mut rng);
            }
        }
        Ok((layout, scored))
    }
}

struct ViewpointInstance {
    /// The hand at the instance's finger setting, when it is checked before IK.
    hand: Option<HandModel>,
    candidates: std::vec::IntoIter<ScoredViewpoint>,
    total: usize,
    produced: usize,
    seed: u64,
    /// The scene's bodies with the object at the queried pose.
    world: CollisionWorld,
}

impl StreamInstance for ViewpointInstance {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        let robot = inputs::robot(NAME, ctx)?;
        let checker = RobotCollisionChecker::new(&robot.model, &self.world, robot.world_from_base);
        let hand = self.hand.as_ref().map(|h| (h, &self.world));
        for candidate in self.candidates.by_ref() {
            if let Some(output) = reach(robot, &checker, hand, self.seed, &candidate) {
                self.produced += 1;
                return Ok(Some(output));
            }
        }
        if self.produced > 0 {
            return Ok(None);
        }
        Err(unreachable(self.total))
    }
}

/// The candidate as an output, with the arm configuration IK finds for it from the current
/// one (seeded by the candidate's place in the layout), or `None` when the arm cannot reach
/// it within its limits and without collision. With `hand` (the hand at the current finger
/// setting and the checker's world), the hand is checked there before IK.
fn reach(
    robot: &RobotContext,
    checker: &RobotCollisionChecker<'_>,
    hand: Option<(&HandModel, &CollisionWorld)>,
    seed: u64,
    candidate: &ScoredViewpoint,
) -> Option<StreamOutput> {
    let free = |q: &[f64]| robot.model.within_limits(q, 1e-9) && checker.is_free(q);
    let target = tool_target(robot, &candidate.viewpoint);
    if let Some((hand, world)) = hand
        && hand.blocked_at(robot, world, &[], &target)
    {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, candidate.layout_index as u64));
    let solution = robot
        .ik
        .solve_with(&target, Some(robot.conf.as_slice()), &free, &mut rng)
        .ok()?;
    Some(StreamOutput::one(Value::Viewpoint(ViewpointValue {
        viewpoint: candidate.viewpoint.clone(),
        conf: solution.q,
    })))
}

fn unreachable(total: usize) -> StreamError {
    StreamError::failed(
        NAME,
        format!("none of the {total} candidate viewpoints is reachable without collision"),
    )
}

impl Stream for SampleViewpoint {
    fn name(&self) -> &str {
        NAME
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Sampler
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(2, 1)
    }

    fn description(&self) -> &str {
        "reachable camera viewpoints on a hypothesised target, best c_view first"
    }

    /// c_view, as `visibility-cost` computes it for the same object, pose and viewpoint.
    fn ranks_outputs_by(&self) -> Option<&str> {
        Some(visibility_cost::NAME)
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        let (ranked, world) = self.candidates_and_world(inputs, ctx)?;
        let robot = inputs::robot(NAME, ctx)?;
        Ok(Box::new(ViewpointInstance {
            hand: self.hand_check.then(|| HandModel::new(robot, &robot.conf)),
            total: ranked.len(),
            candidates: ranked.into_iter(),
            produced: 0,
            seed: call_seed(ctx.seed, NAME, inputs),
            world,
        }))
    }

    /// What an instance gives first, with IK solved for as many candidates at once, in
    /// parallel, as outputs are still wanted: the same candidates are solved as one by one
    /// (a round never tries more than the outputs it may still give), and they are kept in
    /// ranked order.
    fn call(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        if max_outputs == 0 {
            return Ok(Vec::new());
        }
        let (ranked, world) = self.candidates_and_world(inputs, ctx)?;
        let robot = inputs::robot(NAME, ctx)?;
        let checker = RobotCollisionChecker::new(&robot.model, &world, robot.world_from_base);
        let seed = call_seed(ctx.seed, NAME, inputs);
        let hand_model = self.hand_check.then(|| HandModel::new(robot, &robot.conf));
        let hand = hand_model.as_ref().map(|h| (h, &world));
        let mut outputs = Vec::new();
        let mut next = 0;
        while outputs.len() < max_outputs && next < ranked.len() {
            let round = &ranked[next..ranked.len().min(next + max_outputs - outputs.len())];
            let reached: Vec<Option<StreamOutput>> = round
                .par_iter()
                .map(|candidate| reach(robot, &checker, hand, seed, candidate))
                .collect();
            outputs.extend(reached.into_iter().flatten());
            next += round.len();
        }
        if outputs.is_empty() {
            return Err(unreachable(ranked.len()));
        }
        Ok(outputs)
    }
}

impl SampleViewpoint {
    /// The ranked candidates and the scene's bodies with the object at the queried pose.
    fn candidates_and_world(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<(Vec<ScoredViewpoint>, CollisionWorld), StreamError> {
        let (_, ranked) = self.ranked(inputs, ctx)?;
        let scene = inputs::scene(NAME, ctx)?;
        let object = inputs::scene_object(NAME, scene, inputs, 0)?;
        let pose = inputs::pose(NAME, inputs, 1)?;
        let mut world = inputs::collision_world(NAME, ctx)?.into_owned();
        if world.set_pose(object.id(), *pose).is_err() {
            // The caller's world does not hold the object: rebuild it from the hypothesis.
            let margin = world.margin();
            world = CollisionWorld::new(&with_target_at(NAME, scene, object, pose)?);
            world.set_margin(margin);
        }
        Ok((ranked, world))
    }
}
