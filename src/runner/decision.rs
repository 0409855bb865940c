//! One task-level decision (the paper's Sec. IV-E…H): the iteration's problem, written from
//! the scene hypothesis, and the engine's first planning round on it — optimistic
//! instantiation, the K best skeletons and their prices under the chosen evaluator
//! ([`crate::tamp::price_round`]). This is what the decision time measures; the loop hands
//! the same problem to the engine's planner, which refines, and goes on to further rounds
//! when no skeleton refines. When a [`SymbolicMemo`] is given and the iteration's PDDL text
//! is one it holds, instantiation, grounding and search are taken from it.

use std::sync::Arc;
use std::time::Instant;

use hashbrown::HashSet;

use crate::config::PlannerParams;
use crate::evaluate::{Skeleton, SkeletonEstimate};
use crate::geometry::Scene;
use crate::geometry::collision::CollisionWorld;
use crate::pddl::ast::{Domain, StreamFile};
use crate::render::Camera;
use crate::streams::{RobotContext, StreamParams, StreamSet};
use crate::tamp::answers::TestEvaluator;
use crate::tamp::{PlanningInput, SymbolicMemo, SymbolicPlan, price_round};

use super::error::RunError;
use super::occluders::occluders_of_target;
use super::planning_problem::{PlanningProblem, ProblemState};

/// Everything one decision reads.
pub struct DecisionInput<'a> {
    /// The domain.
    pub domain: &'a Domain,
    /// Its streams, all files merged.
    pub stream_file: &'a StreamFile,
    /// The bound streams.
    pub streams: &'a StreamSet,
    /// The determinized scene (the ghost is its target).
    pub scene: &'a Scene,
    /// The robot now.
    pub robot: &'a RobotContext,
    /// The planner's parameters.
    pub params: &'a PlannerParams,
    /// The streams' parameters (the paper's λs and σ).
    pub stream_params: &'a StreamParams,
    /// Whether the target has been detected.
    pub target_located: bool,
    /// What the hand holds, with its grasp.
    pub held: Option<(&'a str, crate::streams::Grasp)>,
    /// Cameras from which occluders are judged.
    pub cameras: &'a [Camera],
    /// Most objects offered as occluders.
    pub max_occluders: usize,
    /// The objects to offer as movable, when the caller chose them (the loop adds what
    /// blocks grasps, [`super::blockers`]); `None`: the occluders of the target seen from
    /// `cameras`.
    pub offered: Option<&'a [String]>,
    /// How the objects no grasp reaches can be cleared
    /// ([`super::blockers::Obstructions::options`]).
    pub grasp_options: &'a [(String, super::blockers::GraspOptions)],
    /// Seed of this decision.
    pub seed: u64,
    /// The trial's memo of recent symbolic plans, when the caller keeps one: a problem
    /// whose text it holds (with the same answers to its eager tests) is not instantiated,
    /// grounded and searched again, and a new one is kept.
    pub memo: Option<&'a SymbolicMemo>,
}

/// The outcome of one decision.
pub struct Decision {
    /// The iteration's problem.
    pub problem: PlanningProblem,
    /// Its optimistic instantiation, grounding and K skeletons.
    pub symbolic: Arc<SymbolicPlan>,
    /// The skeletons' prices, in search order.
    pub estimates: Vec<SkeletonEstimate>,
    /// Skeleton indices best first (feasible before infeasible, then by cost).
    pub order: Vec<usize>,
    /// Wall time of the decision, seconds.
    pub time_s: f64,
}

impl Decision {
    /// The K skeletons, in search order.
    pub fn skeletons(&self) -> &[Skeleton] {
        &self.symbolic.skeletons
    }
}

pub use crate::evaluate::evaluator;
pub use crate::tamp::on_pool;

/// Makes one decision (on the rayon pool, see [`on_pool`]).
pub fn decide(input: &DecisionInput<'_>) -> Result<Decision, RunError> {
    let start = Instant::now();
    on_pool(|| decide_from(input, start))
}

/// The iteration's problem for `input`: the ghost target, the objects offered as movable
/// (the caller's, or the occluders of the target seen from `input.cameras`) and the hand.
pub fn iteration_problem(input: &DecisionInput<'_>) -> Result<PlanningProblem, RunError> {
    let target = input
        .scene
        .target()
        .map(|t| t.name().to_string())
        .ok_or_else(|| RunError::NoGhost("<target>".into()))?;
    let occluders = match input.offered {
        Some(offered) => offered.to_vec(),
        None => occluders_of_target(input.scene, input.cameras, input.max_occluders),
    };
    PlanningProblem::object_search(
        input.domain,
        input.scene,
        &ProblemState {
            target: &target,
            target_located: input.target_located,
            occluders: &occluders,
            held: input.held.clone(),
            grasp_options: input.grasp_options,
        },
    )
}

fn decide_from(input: &DecisionInput<'_>, start: Instant) -> Result<Decision, RunError> {
    let problem = iteration_problem(input)?;
    let collision = CollisionWorld::new(input.scene);
    let world = TestEvaluator {
        streams: input.streams,
        scene: input.scene,
        world: &collision,
        robot: input.robot,
        params: input.stream_params,
        seed: input.seed,
    };
    let planning = PlanningInput {
        domain: input.domain,
        stream_file: input.stream_file,
        problem: &problem.problem,
        values: &problem.values,
        world: &world,
        planner: input.params,
        memo: input.memo,
        deadline: None,
    };
    let round = price_round(
        &planning,
        input.params.k.max(1),
        input.params.max_level,
        &HashSet::new(),
    )
    .map_err(|e| RunError::Problem(e.to_string()))?;
    Ok(Decision {
        symbolic: round.symbolic,
        estimates: round.estimates,
        order: round.order,
        time_s: start.elapsed().as_secs_f64(),
        problem,
    })
}
