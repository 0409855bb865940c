//! The engine's loop: pose the problem of the world as it is now, plan for it (the focused
//! algorithm, [`super::focused`]), execute the plan until it ends or the application asks
//! for a replan, and repeat, within a replan budget and a deadline.
//!
//! An [`Application`] says what the problem is at each iteration and follows execution.
//! The problem-file solve ([`super::solve`]) poses the user's problem in the observed state
//! and ends when its goal holds on the world; object search
//! ([`crate::runner::run_trial`]) poses the problem its belief, imagination and ghost
//! target give, and ends when the target is in hand.

use std::time::Instant;

use crate::config::PlannerParams;
use crate::exec::Executor;
use crate::geometry::Scene;
use crate::geometry::collision::CollisionWorld;
use crate::pddl::ast::{Domain, Problem, StreamFile};
use crate::refine::RefinerConfig;
use crate::streams::{RobotContext, StreamParams, StreamSet, ValueTable};

use super::answers::TestEvaluator;
use super::error::TampError;
use super::execution::{Execution, ExecutionWatch, execute};
use super::focused::{Bound, PlanOutcome, PlanningInput, plan};
use super::narrator::Narrator;
use super::symbolic_memo::SymbolicMemo;

/// How a run that was asked to stop ([`super::interrupt`]) ended.
pub const INTERRUPTED: &str = "interrupted";

/// The problem of one iteration, in the world as the application sees it now.
pub struct PosedProblem {
    /// The problem.
    pub problem: Problem,
    /// The continuous values its objects stand for.
    pub values: ValueTable,
    /// The planning scene (for object search, the imagined scene with the ghost).
    pub scene: Scene,
    /// The robot now.
    pub robot: RobotContext,
    /// The streams' parameters for this iteration.
    pub params: StreamParams,
    /// The seed of this iteration's stream calls.
    pub seed: u64,
}

/// What an application asks at the start of an iteration.
pub enum Posed {
    /// Plan for this problem.
    Plan(Box<PosedProblem>),
    /// The run is over, for this reason.
    Done(String),
}

/// An application of the engine.
pub trait Application: ExecutionWatch
where
    Self::Error: From<TampError>,
{
    /// Where the engine narrates what it does.
    fn narrator(&mut self) -> &mut dyn Narrator;

    /// The problem to plan for at `iteration`, or why the run ends.
    fn pose(&mut self, iteration: usize, exec: &mut dyn Executor) -> Result<Posed, Self::Error>;

    /// What planning for `posed` gave, before anything executes.
    fn planned(
        &mut self,
        iteration: usize,
        posed: &PosedProblem,
        outcome: &PlanOutcome,
    ) -> Result<(), Self::Error>;

    /// Whether the loop goes on when planning bound no plan (`outcome.failure` says why):
    /// by default the run ends. An application whose next iteration poses something else
    /// (new samples from the next iteration's seed, a changed belief) may ask for it,
    /// within the replan budget.
    fn replan_without_plan(&mut self, _outcome: &PlanOutcome) -> bool {
        false
    }

    /// What executing `bound` did.
    fn executed(
        &mut self,
        posed: &PosedProblem,
        bound: &Bound,
        execution: &Execution,
        exec: &mut dyn Executor,
    ) -> Result<(), Self::Error>;
}

/// What the loop plans with, the same at every iteration.
pub struct Engine<'a> {
    /// The domain.
    pub domain: &'a Domain,
    /// Its streams, all files merged.
    pub stream_file: &'a StreamFile,
    /// The bound streams.
    pub streams: &'a StreamSet,
    /// The planner's parameters (K, level, method, replan budget, ...).
    pub planner: &'a PlannerParams,
    /// Refinement budgets and the actions' primitives.
    pub refiner: &'a RefinerConfig,
    /// When the run gives up, wherever it is.
    pub deadline: Option<Instant>,
    /// Recent symbolic plans, kept across iterations.
    pub memo: Option<&'a SymbolicMemo>,
}

/// Runs `app` on `exec` until it is done, no plan can be bound, the replan budget is spent
/// or the deadline passes; returns why it ended.
pub fn run<A>(engine: &Engine<'_>, app: &mut A, exec: &mut dyn Executor) -> Result<String, A::Error>
where
    A: Application,
    A::Error: From<TampError>,
{
    // Why the last iteration bound no plan, when it did not and the loop went on.
    let mut last_failure: Option<String> = None;
    for iteration in 0..=engine.planner.replan_budget {
        let posed = match app.pose(iteration, exec)? {
            Posed::Plan(p) => p,
            Posed::Done(why) => return Ok(why),
        };
        if super::interrupt::requested().is_some() {
            return Ok(INTERRUPTED.into());
        }
        if engine.deadline.is_some_and(|d| Instant::now() >= d) {
            return Ok(format!(
                "time limit ({} s) reached",
                engine.planner.time_limit_s
            ));
        }
        let collision = CollisionWorld::new(&posed.scene);
        let world = TestEvaluator {
            streams: engine.streams,
            scene: &posed.scene,
            world: &collision,
            robot: &posed.robot,
            params: &posed.params,
            seed: posed.seed,
        };
        let input = PlanningInput {
            domain: engine.domain,
            stream_file: engine.stream_file,
            problem: &posed.problem,
            values: &posed.values,
            world: &world,
            planner: engine.planner,
            memo: engine.memo,
            deadline: engine.deadline,
        };
        let narrator = app.narrator();
        let outcome = on_pool(|| plan(&input, engine.refiner, narrator))?;
        app.planned(iteration, &posed, &outcome)?;
        if outcome.bound.is_none() && super::interrupt::requested().is_some() {
            return Ok(INTERRUPTED.into());
        }
        let Some(bound) = &outcome.bound else {
            let ended = format!("no plan could be bound: {}", outcome.failure);
            if iteration < engine.planner.replan_budget && app.replan_without_plan(&outcome) {
                last_failure = Some(ended);
                continue;
            }
            return Ok(ended);
        };
        last_failure = None;
        let execution = execute(&bound.plan, exec, app)?;
        app.executed(&posed, bound, &execution, exec)?;
        if execution.link_lost {
            // Nothing more can be commanded; the failed command is the run's last outcome.
            return Ok(execution.outcome);
        }
    }
    Ok(last_failure.map_or_else(
        || "replan budget spent".into(),
        |why| format!("replan budget spent; {why}"),
    ))
}

/// Runs `work` on a thread of the rayon pool, the caller waiting, and returns its result;
/// on a pool thread already it simply runs `work`.
///
/// Planning alternates serial symbolic work with dozens of parallel stream calls (each
/// node of the skeletons' prefix tree, each IK batch, each viewpoint ranking). Made from a
/// thread outside the pool, every one of them queues a job, wakes a pool thread, puts the
/// caller to sleep and wakes it again when the job is done; on the two-core machine those
/// handovers cost the decision bench a tenth to a fifth of its time. Made from a pool
/// thread, a parallel call starts at once on that thread and idle pool threads steal from
/// it. The results are the same either way: parallel calls collect in order.
pub fn on_pool<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| work())
}
