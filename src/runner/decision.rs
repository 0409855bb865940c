//! One task-level decision (the paper's Sec. IV-E…H): the iteration's problem, its optimistic
//! instantiation, the K best skeletons, and their prices under the chosen evaluator. This is
//! what the decision time measures; refinement and execution come after it. When the trial
//! keeps a [`SymbolicMemo`] and the iteration's PDDL text is one it holds, instantiation,
//! grounding and search are taken from it.

use std::time::Instant;

use crate::config::PlannerParams;
use crate::evaluate::{EvaluationProblem, Skeleton, SkeletonEstimate};
use crate::geometry::Scene;
use crate::pddl::ast::{Domain, StreamFile};
use crate::render::Camera;
use crate::search::{SearchConfig, search};
use crate::streams::{RobotContext, StreamParams, StreamSet};
use crate::task::optimistic::{OptimisticOptions, OptimisticProblem, instantiate};
use crate::task::{GroundTask, ground};

use super::error::RunError;
use super::occluders::occluders_of_target;
use super::planning_problem::{PlanningProblem, ProblemState};
use super::symbolic_memo::{SymbolicMemo, SymbolicPlan};

/// The search for a decision's K skeletons.
fn skeleton_search(params: &PlannerParams) -> SearchConfig {
    SearchConfig {
        heuristic: params.search_heuristic,
        ..SearchConfig::top_k(params.k.max(1))
    }
}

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
    /// Seed of this decision.
    pub seed: u64,
    /// The trial's memo of recent symbolic plans, when the caller keeps one: a problem
    /// whose text it holds is not instantiated, grounded and searched again. The caller
    /// hands finished decisions to [`SymbolicMemo::keep`].
    pub memo: Option<&'a SymbolicMemo>,
}

/// The outcome of one decision.
pub struct Decision {
    /// The iteration's problem.
    pub problem: PlanningProblem,
    /// Its optimistic instantiation.
    pub optimistic: OptimisticProblem,
    /// The grounded task.
    pub task: GroundTask,
    /// The K skeletons, in search order.
    pub skeletons: Vec<Skeleton>,
    /// Their prices, same order.
    pub estimates: Vec<SkeletonEstimate>,
    /// Skeleton indices best first (feasible before infeasible, then by cost).
    pub order: Vec<usize>,
    /// Wall time of the decision, seconds.
    pub time_s: f64,
    /// The fluent saying where objects rest ([`crate::evaluate::infer_pose_fluent`]).
    pub pose_fluent: String,
}

impl Decision {
    /// The evaluation problem of this decision, for refinement.
    pub fn evaluation_problem<'a>(&'a self, input: &DecisionInput<'a>) -> EvaluationProblem<'a> {
        EvaluationProblem {
            domain: input.domain,
            task: &self.task,
            placeholders: &self.optimistic.placeholders,
            streams: input.streams,
            values: &self.problem.values,
            scene: input.scene,
            robot: input.robot,
            params: input.stream_params,
            pose_fluent: &self.pose_fluent,
            samples_per_action: input.params.samples_per_action,
            seed: input.seed,
        }
    }
}

pub use crate::evaluate::evaluator;

/// Runs `work` on a thread of the rayon pool, the caller waiting, and returns its result;
/// on a pool thread already it simply runs `work`.
///
/// A decision alternates serial symbolic work with dozens of parallel stream calls (each
/// node of the skeletons' prefix tree, each IK batch, each viewpoint ranking). Made from a
/// thread outside the pool, every one of them queues a job, wakes a pool thread, puts the
/// caller to sleep and wakes it again when the job is done; on the two-core machine those
/// handovers cost the decision bench a tenth to a fifth of its time. Made from a pool thread, a
/// parallel call starts at once on that thread and idle pool threads steal from it. The
/// results are the same either way: parallel calls collect in order.
pub fn on_pool<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| work())
}

/// Makes one decision (on the rayon pool, see [`on_pool`]).
pub fn decide(input: &DecisionInput<'_>) -> Result<Decision, RunError> {
    let start = Instant::now();
    on_pool(|| decide_from(input, start))
}

/// The optimistic instantiation, grounding and K skeletons of `problem`.
fn symbolic_plan(
    input: &DecisionInput<'_>,
    problem: &PlanningProblem,
) -> Result<SymbolicPlan, RunError> {
    let optimistic = instantiate(
        input.domain,
        &problem.problem,
        input.stream_file,
        &OptimisticOptions::default(),
    )
    .map_err(|e| RunError::Problem(e.to_string()))?;
    let task =
        ground(input.domain, &optimistic.problem).map_err(|e| RunError::Problem(e.to_string()))?;
    let skeletons: Vec<Skeleton> = match search(&task, &skeleton_search(input.params)) {
        Ok(result) => result
            .plans
            .iter()
            .map(|p| Skeleton::from_plan(p, &task))
            .collect(),
        Err(_) => Vec::new(),
    };
    Ok(SymbolicPlan {
        optimistic,
        task,
        skeletons,
    })
}

fn decide_from(input: &DecisionInput<'_>, start: Instant) -> Result<Decision, RunError> {
    let target = input
        .scene
        .target()
        .map(|t| t.name().to_string())
        .ok_or_else(|| RunError::NoGhost("<target>".into()))?;
    let occluders = match input.offered {
        Some(offered) => offered.to_vec(),
        None => occluders_of_target(input.scene, input.cameras, input.max_occluders),
    };
    let problem = PlanningProblem::object_search(
        input.domain,
        input.scene,
        &ProblemState {
            target: &target,
            target_located: input.target_located,
            occluders: &occluders,
            held: input.held.clone(),
        },
    )?;
    let text = problem.problem.file.text();
    let SymbolicPlan {
        optimistic,
        task,
        skeletons,
    } = match input.memo.and_then(|memo| memo.get(text)) {
        Some(plan) => SymbolicPlan::clone(&plan),
        None => symbolic_plan(input, &problem)?,
    };
    let pose_fluent =
        crate::evaluate::infer_pose_fluent(&task, &problem.values).unwrap_or_default();
    let mut decision = Decision {
        problem,
        optimistic,
        task,
        skeletons,
        estimates: Vec::new(),
        order: Vec::new(),
        time_s: 0.0,
        pose_fluent,
    };
    let estimates = {
        let problem = decision.evaluation_problem(input);
        evaluator(input.params.method).evaluate(&decision.skeletons, &problem)
    };
    let order = crate::evaluate::feasible_first(&estimates);
    decision.estimates = estimates;
    decision.order = order;
    decision.time_s = start.elapsed().as_secs_f64();
    Ok(decision)
}
