//! The focused algorithm in its adaptive form, on an executor, replanning from the observed
//! state until the goal holds on the world.
//!
//! Each iteration: instantiate the current problem optimistically (placeholders for
//! sampled values; tests on known values evaluated at once), ground it, search the K best
//! skeletons, price them with the bound cost streams (`--method`), and bind the cheapest
//! feasible ones in order: each action's placeholders from its streams, in the state the
//! earlier actions leave, with an arm motion to each configuration, backtracking over
//! candidates; a fully bound skeleton is accepted only when it is valid on the problem its
//! values certify (tests and test predicates evaluated on them). A test that fails on
//! problem objects is blocked and the search repeated; when every skeleton fails, K and then
//! the level grow. The plan runs on the executor, the state is advanced and re-observed
//! ([`WorldState`]), and the loop repeats until the goal holds on the world, the replan
//! budget is spent or the time limit passes.

use std::time::{Duration, Instant};

use crate::exec::{Executor, Observation};
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{ObjectId, Scene};
use crate::record::{NullRecorder, RecordError, Recorder};
use crate::refine::RefinedAction;
use crate::robot::JointTrajectory;
use crate::robot::{RobotModel, derive_seed};
use crate::streams::StreamParams;
use crate::task::{Plan, PlanStep, ground};

use super::answers::TestEvaluator;
use super::error::TampError;
use super::execution::{Done, Execution, ExecutionWatch, Proceed};
use super::focused::{Bound, PlanOutcome};
use super::narrator::Narrator;
use super::record::{GoalAtomRecord, PhaseTimes, StreamPlanStep, TampIteration, TampRecord};
use super::replanning::{Application, Engine, Posed, PosedProblem, run};
use super::setup::{TampSetup, panda_context, stream_params};
use super::symbolic_memo::SymbolicMemo;
use super::world_binding::bind_world;
use super::world_state::WorldState;
use crate::evaluate::infer_pose_fluent;

/// Objects a plan does not act on may move this much before the solve counts as a failure,
/// metres.
pub const UNMOVED_TOLERANCE: f64 = 0.01;

/// The problem-file task as an application of the engine: the user's problem advanced to
/// the observed state at each iteration, done when its goal holds on the world.
struct ProblemFileTask<'s> {
    setup: &'s TampSetup,
    narrator: &'s mut dyn Narrator,
    model: RobotModel,
    params: StreamParams,
    world: WorldState,
    times: PhaseTimes,
    iterations: Vec<TampIteration>,
    plan_steps: Vec<String>,
    stream_plan: Vec<StreamPlanStep>,
    acted_on: Vec<String>,
    last_goal: Vec<(String, bool)>,
    joint_travel: f64,
    motion_time: f64,
    skeletons_tried: usize,
    executing: Option<Instant>,
    recorder: &'s mut dyn Recorder,
    /// Run time for the log: executed motion time plus a fixed time per capture, seconds.
    clock: f64,
}

/// Log time one capture takes, seconds (as in object search's logs).
const CAPTURE_TIME: f64 = 0.5;

/// Solves `setup`'s problem on `exec`, narrating to `narrator`.
pub fn solve(
    setup: &TampSetup,
    exec: &mut dyn Executor,
    narrator: &mut dyn Narrator,
) -> Result<TampRecord, TampError> {
    solve_recorded(setup, exec, narrator, &mut NullRecorder)
}

/// [`solve`], logging the world, the robot, every executed motion and capture and the
/// planner's iterations to `recorder` (the caller finishes it).
pub fn solve_recorded(
    setup: &TampSetup,
    exec: &mut dyn Executor,
    narrator: &mut dyn Narrator,
    recorder: &mut dyn Recorder,
) -> Result<TampRecord, TampError> {
    let start = Instant::now();
    let limit = Duration::try_from_secs_f64(setup.params.time_limit_s)
        .map_err(|e| TampError::BadInput(format!("planner.time_limit_s: {e}")))?;
    setup.streams.reset_stats();
    // A first look: a robot's executor knows the movable objects only once perceived.
    let first = exec.capture(&crate::exec::CaptureSource::Mounted)?;
    let initial_truth = match exec.scene_snapshot() {
        Ok(truth) => truth,
        Err(_) => planning_scene(&setup.scene, &exec.perceived_scene()?),
    };
    let joints = exec.robot_state()?.joints;
    let binding = bind_world(
        &setup.domain,
        &setup.problem,
        &setup.scene,
        &initial_truth,
        &setup.values,
        &joints,
    )?;
    let mut task = ProblemFileTask {
        setup,
        narrator,
        model: RobotModel::panda(),
        params: stream_params(&setup.params),
        world: WorldState::new(setup.problem.clone(), binding.values),
        times: PhaseTimes::default(),
        iterations: Vec::new(),
        plan_steps: Vec::new(),
        stream_plan: Vec::new(),
        acted_on: Vec::new(),
        last_goal: Vec::new(),
        joint_travel: 0.0,
        motion_time: 0.0,
        skeletons_tried: 0,
        executing: None,
        recorder,
        clock: 0.0,
    };
    task.log_capture(&first)?;
    let memo = SymbolicMemo::new();
    let engine = Engine {
        domain: &setup.domain,
        stream_file: &setup.stream_file,
        streams: &setup.streams,
        planner: &setup.params,
        refiner: &setup.refiner,
        deadline: Some(start + limit),
        memo: Some(&memo),
    };
    let mut ended = run(&engine, &mut task, exec)?;
    // After a lost link the robot side cannot be asked anything: the verdict rests on the
    // last judged state, and the run fails.
    let link_lost = ended.starts_with(super::execution::LINK_LOST);
    if !link_lost {
        task.log_state(exec)?;
    }
    let ProblemFileTask {
        mut world,
        mut times,
        mut last_goal,
        ..
    } = task;
    let params = stream_params(&setup.params);
    let mut disturbed = Vec::new();
    if !link_lost {
        // The goal on the true final state, where the executor knows it.
        let final_scene = match exec.scene_snapshot() {
            Ok(truth) => truth,
            Err(_) => planning_scene(&setup.scene, &exec.perceived_scene()?),
        };
        let model = RobotModel::panda();
        let robot = panda_context(&model, &exec.robot_state()?).map_err(TampError::Engine)?;
        let collision = CollisionWorld::new(&final_scene);
        let evaluator = TestEvaluator {
            streams: &setup.streams,
            scene: &final_scene,
            world: &collision,
            robot: &robot,
            params: &params,
            seed: setup.params.seed,
        };
        let pose_fluent = pose_fluent_of(&setup.domain, &world);
        world.observe(&setup.stream_file, pose_fluent.as_deref(), &final_scene);
        let judged = Instant::now();
        if let Ok(goal) = world.judge(&setup.domain, &setup.stream_file, &evaluator) {
            last_goal = goal;
        }
        times.judging_s += judged.elapsed().as_secs_f64();
        disturbed = self::disturbed(&initial_truth, &final_scene, &task.acted_on);
    }
    let goal_reached = !link_lost
        && (!last_goal.is_empty() && last_goal.iter().all(|(_, h)| *h)
            || last_goal.is_empty() && ended == "goal reached");
    if goal_reached && !disturbed.is_empty() {
        ended = format!(
            "goal reached, but {} moved though the plan did not act on it",
            disturbed
                .iter()
                .map(|(o, d)| format!("{o} ({:.1} cm)", d * 100.0))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    times.total_s = start.elapsed().as_secs_f64();
    let success = goal_reached && disturbed.is_empty();
    let goal_atoms: Vec<GoalAtomRecord> = last_goal
        .into_iter()
        .map(|(atom, holds)| GoalAtomRecord { atom, holds })
        .collect();
    task.recorder
        .event(
            task.clock,
            "outcome",
            &serde_json::json!({
                "success": success,
                "ended": ended,
                "goal_atoms": goal_atoms,
                "disturbed": disturbed,
            }),
        )
        .map_err(run_log)?;
    Ok(TampRecord {
        problem: setup.problem_path.display().to_string(),
        method: setup.params.method.name().to_string(),
        seed: setup.params.seed,
        success,
        interrupted: ended == super::replanning::INTERRUPTED,
        ended,
        goal_atoms,
        plan: task.plan_steps,
        stream_plan: task.stream_plan,
        disturbed,
        joint_travel_rad: task.joint_travel,
        motion_time_s: task.motion_time,
        replans: task.iterations.len().saturating_sub(1),
        skeletons_tried: task.skeletons_tried,
        times,
        iterations: task.iterations,
        streams: setup.streams.named_stats(),
        streams_never_succeeded: setup.streams.never_succeeded(),
    })
}

/// The world file's scene with every object the executor perceives at its perceived pose:
/// a robot's executor reports only what it has seen, and the planner assumes the others
/// rest where the world file puts them. (A simulator perceives everything.) Ids are the
/// world file's, which both executors share.
fn planning_scene(world_file: &Scene, perceived: &Scene) -> Scene {
    let mut scene = world_file.clone();
    let moved: Vec<_> = world_file
        .movable_objects()
        .filter_map(|o| perceived.find(o.name()).map(|seen| (o.id(), *seen.pose())))
        .collect();
    for (id, pose) in moved {
        let _ = scene.set_pose(id, pose);
    }
    scene
}

/// The pose fluent of the state's problem, inferred on its grounding.
fn pose_fluent_of(domain: &crate::pddl::ast::Domain, world: &WorldState) -> Option<String> {
    let task = ground(domain, &world.problem).ok()?;
    infer_pose_fluent(&task, &world.values)
}

/// Objects that moved more than [`UNMOVED_TOLERANCE`] between `before` and `after`, other
/// than those in `acted_on`.
fn disturbed(before: &Scene, after: &Scene, acted_on: &[String]) -> Vec<(String, f64)> {
    before
        .movable_objects()
        .filter(|o| !acted_on.iter().any(|a| a == o.name()))
        .filter_map(|o| {
            let now = after.find(o.name())?;
            let d = (now.pose().translation.vector - o.pose().translation.vector).norm();
            (d > UNMOVED_TOLERANCE).then(|| (o.name().to_string(), d))
        })
        .collect()
}

impl ProblemFileTask<'_> {
    /// Logs the world as the executor reports it and the robot, at the current time.
    fn log_state(&mut self, exec: &mut dyn Executor) -> Result<(), TampError> {
        let truth = match exec.scene_snapshot() {
            Ok(truth) => truth,
            Err(_) => planning_scene(&self.setup.scene, &exec.perceived_scene()?),
        };
        self.recorder
            .scene(self.clock, "/scene/truth", &truth)
            .map_err(run_log)?;
        let state = exec.robot_state()?;
        self.recorder
            .robot(self.clock, &self.model, &state.base, &state.joints)
            .map_err(run_log)
    }

    /// Logs a capture of the mounted camera.
    fn log_capture(&mut self, observation: &Observation) -> Result<(), TampError> {
        self.clock += CAPTURE_TIME;
        self.recorder
            .camera(self.clock, "mounted", &observation.camera)
            .map_err(run_log)?;
        self.recorder
            .observation(self.clock, "mounted", observation)
            .map_err(run_log)
    }
}

fn run_log(e: RecordError) -> TampError {
    TampError::Engine(format!("run log: {e}"))
}

impl ExecutionWatch for ProblemFileTask<'_> {
    type Error = TampError;

    fn object_id(
        &mut self,
        name: &str,
        exec: &mut dyn Executor,
    ) -> Result<Option<ObjectId>, TampError> {
        let scene = planning_scene(&self.setup.scene, &exec.perceived_scene()?);
        Ok(scene.find(name).map(|o| o.id()))
    }

    fn before_motion(
        &mut self,
        _action: &RefinedAction,
        motion: &JointTrajectory,
        exec: &mut dyn Executor,
    ) -> Result<(), TampError> {
        let base = exec.robot_state()?.base;
        self.recorder
            .trajectory(self.clock, &self.model, &base, motion)
            .map_err(run_log)?;
        self.clock += motion.duration();
        Ok(())
    }

    fn after_action(
        &mut self,
        _action: &RefinedAction,
        done: Done<'_>,
        exec: &mut dyn Executor,
    ) -> Result<Proceed, TampError> {
        match done {
            Done::Grasped { object, .. } => {
                if !self.acted_on.iter().any(|a| a == object) {
                    self.acted_on.push(object.to_string());
                }
            }
            Done::Captured(observation) => self.log_capture(&observation)?,
            Done::Released { .. } | Done::Moved => {}
        }
        self.log_state(exec)?;
        Ok(Proceed::Next)
    }
}

impl Application for ProblemFileTask<'_> {
    fn narrator(&mut self) -> &mut dyn Narrator {
        self.narrator
    }

    fn pose(&mut self, iteration: usize, exec: &mut dyn Executor) -> Result<Posed, TampError> {
        let setup = self.setup;
        let scene = planning_scene(&setup.scene, &exec.perceived_scene()?);
        let robot = panda_context(&self.model, &exec.robot_state()?).map_err(TampError::Engine)?;
        let seed = derive_seed(setup.params.seed, 1 + iteration as u64);
        let collision = CollisionWorld::new(&scene);
        let evaluator = TestEvaluator {
            streams: &setup.streams,
            scene: &scene,
            world: &collision,
            robot: &robot,
            params: &self.params,
            seed,
        };
        let judged = Instant::now();
        self.last_goal = self
            .world
            .judge(&setup.domain, &setup.stream_file, &evaluator)?;
        self.times.judging_s += judged.elapsed().as_secs_f64();
        self.log_state(exec)?;
        if self.last_goal.iter().all(|(_, holds)| *holds) {
            return Ok(Posed::Done("goal reached".into()));
        }
        self.narrator.say(&format!("iteration {iteration}:"));
        drop(collision);
        Ok(Posed::Plan(Box::new(PosedProblem {
            problem: self.world.problem.clone(),
            values: self.world.values.clone(),
            scene,
            robot,
            params: self.params.clone(),
            seed,
        })))
    }

    fn planned(
        &mut self,
        iteration: usize,
        _posed: &PosedProblem,
        outcome: &PlanOutcome,
    ) -> Result<(), TampError> {
        self.times.add(&outcome.times);
        self.skeletons_tried += outcome.refinement.skeletons_tried;
        let mut record = TampIteration {
            iteration,
            rounds: outcome.rounds.clone(),
            plan: Vec::new(),
            estimated_cost: None,
            executed: 0,
            outcome: String::new(),
        };
        match &outcome.bound {
            Some(bound) => {
                record.plan = bound.plan.actions.iter().map(|a| a.pddl.clone()).collect();
                record.estimated_cost = Some(bound.estimate.total);
                self.narrator.say(&format!(
                    "  refined {} (estimated cost {:.3})",
                    record.plan.join(" "),
                    bound.estimate.total
                ));
                self.executing = Some(Instant::now());
            }
            None => {
                self.narrator
                    .say(&format!("  no plan could be bound: {}", outcome.failure));
            }
        }
        self.iterations.push(record);
        Ok(())
    }

    fn executed(
        &mut self,
        posed: &PosedProblem,
        bound: &Bound,
        execution: &Execution,
        exec: &mut dyn Executor,
    ) -> Result<(), TampError> {
        let setup = self.setup;
        if let Some(t) = self.executing.take() {
            self.times.execution_s += t.elapsed().as_secs_f64();
        }
        let executed = execution.completed;
        for motion in bound
            .plan
            .actions
            .iter()
            .take(executed)
            .filter_map(|a| a.motion.as_ref())
        {
            self.joint_travel += motion.joint_path_length();
            self.motion_time += motion.duration();
        }
        if let Some(record) = self.iterations.last_mut() {
            record.executed = executed;
            record.outcome = execution.outcome.clone();
            let event = serde_json::to_value(&*record)
                .map_err(|e| TampError::Engine(format!("run log: iteration: {e}")))?;
            self.recorder
                .event(self.clock, "iteration", &event)
                .map_err(run_log)?;
        }
        self.narrator.say(&format!("  -> {}", execution.outcome));
        let steps: Vec<PlanStep> = bound
            .skeleton
            .actions
            .iter()
            .take(executed)
            .map(|a| PlanStep::new(a.schema.clone(), a.args.clone()))
            .collect();
        self.plan_steps.extend(
            bound
                .plan
                .actions
                .iter()
                .take(executed)
                .map(|a| a.pddl.clone()),
        );
        for p in &bound.symbolic.optimistic.placeholders {
            if let Some(v) = bound.plan.bindings.get(&p.name)
                && steps.iter().any(|s| s.args.contains(&p.name))
            {
                self.stream_plan.push(StreamPlanStep {
                    output: p.name.clone(),
                    stream: p.stream.clone(),
                    inputs: p.inputs.clone(),
                    kind: v.kind_name(),
                });
            }
        }
        let collision = CollisionWorld::new(&posed.scene);
        let evaluator = TestEvaluator {
            streams: &setup.streams,
            scene: &posed.scene,
            world: &collision,
            robot: &posed.robot,
            params: &posed.params,
            seed: posed.seed,
        };
        let observed = planning_scene(&setup.scene, &exec.perceived_scene()?);
        self.world.advance(
            &setup.domain,
            &setup.stream_file,
            &bound.symbolic.optimistic,
            &bound.options,
            &Plan::from_steps(steps),
            &bound.plan.bindings,
            &evaluator,
            bound.pose_fluent.as_deref(),
            &observed,
        )?;
        Ok(())
    }
}
