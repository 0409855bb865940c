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

use std::sync::Mutex;
use std::time::{Duration, Instant};

use hashbrown::HashSet;

use crate::evaluate::{EvaluationProblem, Skeleton, evaluator, infer_pose_fluent};
use crate::exec::{CaptureSource, ExecError, Executor};
use crate::geometry::Scene;
use crate::geometry::collision::CollisionWorld;
use crate::refine::{ExecutionPrimitive, RefinedPlan, Refiner, RefinerConfig};
use crate::robot::{RobotModel, derive_seed};
use crate::search::{SearchConfig, search};
use crate::streams::{RobotContext, StreamParams, ValueTable};
use crate::task::optimistic::{OptimisticOptions, OptimisticProblem, instantiate_with};
use crate::task::{GroundTask, Plan, PlanStep, ground, validate};

use super::answers::{BoundAnswers, EagerTests, TestEvaluator, is_placeholder, judging_tests};
use super::error::TampError;
use super::narrator::Narrator;
use super::record::{
    GoalAtomRecord, PhaseTimes, RoundRecord, StreamPlanStep, TampIteration, TampRecord,
};
use super::setup::{TampSetup, panda_context, stream_params};
use super::world_binding::bind_world;
use super::world_state::WorldState;

/// Objects a plan does not act on may move this much before the solve counts as a failure,
/// metres.
pub const UNMOVED_TOLERANCE: f64 = 0.01;

/// Most planning rounds of one iteration.
const MAX_ROUNDS: usize = 6;
/// K never grows past this.
const MAX_K: usize = 80;
/// The level never grows past this.
const MAX_LEVEL: usize = 4;

/// A bound plan and what it was bound in.
struct Bound {
    optimistic: OptimisticProblem,
    task: GroundTask,
    skeleton: Skeleton,
    plan: RefinedPlan,
    estimate: f64,
    options: OptimisticOptions,
    pose_fluent: Option<String>,
}

/// The state of one solve.
struct Solve<'s> {
    setup: &'s TampSetup,
    narrator: &'s mut dyn Narrator,
    model: RobotModel,
    params: StreamParams,
    deadline: Instant,
    times: PhaseTimes,
    skeletons_tried: usize,
}

/// Solves `setup`'s problem on `exec`, narrating to `narrator`.
pub fn solve(
    setup: &TampSetup,
    exec: &mut dyn Executor,
    narrator: &mut dyn Narrator,
) -> Result<TampRecord, TampError> {
    let start = Instant::now();
    let limit = Duration::try_from_secs_f64(setup.params.time_limit_s)
        .map_err(|e| TampError::BadInput(format!("planner.time_limit_s: {e}")))?;
    let mut solve = Solve {
        setup,
        narrator,
        model: RobotModel::panda(),
        params: stream_params(&setup.params),
        deadline: start + limit,
        times: PhaseTimes::default(),
        skeletons_tried: 0,
    };
    let params = solve.params.clone();
    setup.streams.reset_stats();
    // A first look: a robot's executor knows the movable objects only once perceived.
    exec.capture(&CaptureSource::Mounted)?;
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
    let mut world = WorldState::new(setup.problem.clone(), binding.values);
    let mut iterations = Vec::new();
    let mut plan_steps: Vec<String> = Vec::new();
    let mut stream_plan: Vec<StreamPlanStep> = Vec::new();
    let mut acted_on: Vec<String> = Vec::new();
    let mut ended = String::from("replan budget spent");
    let mut last_goal: Vec<(String, bool)> = Vec::new();
    let (mut joint_travel, mut motion_time) = (0.0, 0.0);
    for iteration in 0..=setup.params.replan_budget {
        let scene = planning_scene(&setup.scene, &exec.perceived_scene()?);
        let robot = panda_context(&solve.model, &exec.robot_state()?).map_err(TampError::Engine)?;
        let collision = CollisionWorld::new(&scene);
        let seed = derive_seed(setup.params.seed, 1 + iteration as u64);
        let evaluator = TestEvaluator {
            streams: &setup.streams,
            scene: &scene,
            world: &collision,
            robot: &robot,
            params: &params,
            seed,
        };
        let judged = Instant::now();
        last_goal = world.judge(&setup.domain, &setup.stream_file, &evaluator)?;
        solve.times.judging_s += judged.elapsed().as_secs_f64();
        if last_goal.iter().all(|(_, holds)| *holds) {
            ended = "goal reached".into();
            break;
        }
        if Instant::now() >= solve.deadline {
            ended = format!("time limit ({} s) reached", setup.params.time_limit_s);
            break;
        }
        let mut record = TampIteration {
            iteration,
            rounds: Vec::new(),
            plan: Vec::new(),
            estimated_cost: None,
            executed: 0,
            outcome: String::new(),
        };
        let bound = solve.decide(&world, &scene, &robot, &evaluator, seed, &mut record)?;
        let Some(bound) = bound else {
            let why = record
                .rounds
                .last()
                .map_or_else(String::new, |r| r.failure.clone());
            ended = format!("no plan could be bound: {why}");
            solve.narrator.say(&format!("  {ended}"));
            iterations.push(record);
            break;
        };
        record.plan = bound.plan.actions.iter().map(|a| a.pddl.clone()).collect();
        record.estimated_cost = Some(bound.estimate);
        solve.narrator.say(&format!(
            "  refined {} (estimated cost {:.3})",
            record.plan.join(" "),
            bound.estimate
        ));
        let executing = Instant::now();
        let (executed, outcome) = execute(&bound.plan, &setup.scene, exec, &mut acted_on)?;
        for motion in bound
            .plan
            .actions
            .iter()
            .take(executed)
            .filter_map(|a| a.motion.as_ref())
        {
            joint_travel += motion.joint_path_length();
            motion_time += motion.duration();
        }
        solve.times.execution_s += executing.elapsed().as_secs_f64();
        record.executed = executed;
        record.outcome = outcome.clone();
        solve.narrator.say(&format!("  -> {outcome}"));
        let steps: Vec<PlanStep> = bound
            .skeleton
            .actions
            .iter()
            .take(executed)
            .map(|a| PlanStep::new(a.schema.clone(), a.args.clone()))
            .collect();
        plan_steps.extend(
            bound
                .plan
                .actions
                .iter()
                .take(executed)
                .map(|a| a.pddl.clone()),
        );
        for p in &bound.optimistic.placeholders {
            if let Some(v) = bound.plan.bindings.get(&p.name)
                && steps.iter().any(|s| s.args.contains(&p.name))
            {
                stream_plan.push(StreamPlanStep {
                    output: p.name.clone(),
                    stream: p.stream.clone(),
                    inputs: p.inputs.clone(),
                    kind: v.kind_name(),
                });
            }
        }
        let observed = planning_scene(&setup.scene, &exec.perceived_scene()?);
        world.advance(
            &setup.domain,
            &setup.stream_file,
            &bound.optimistic,
            &bound.options,
            &Plan::from_steps(steps),
            &bound.plan.bindings,
            &evaluator,
            bound.pose_fluent.as_deref(),
            &observed,
        )?;
        drop(bound.task);
        iterations.push(record);
    }
    // The goal on the true final state, where the executor knows it.
    let final_scene = match exec.scene_snapshot() {
        Ok(truth) => truth,
        Err(_) => planning_scene(&setup.scene, &exec.perceived_scene()?),
    };
    let robot = panda_context(&solve.model, &exec.robot_state()?).map_err(TampError::Engine)?;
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
    solve.times.judging_s += judged.elapsed().as_secs_f64();
    let disturbed = disturbed(&initial_truth, &final_scene, &acted_on);
    let goal_reached = !last_goal.is_empty() && last_goal.iter().all(|(_, h)| *h)
        || last_goal.is_empty() && ended == "goal reached";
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
    solve.times.total_s = start.elapsed().as_secs_f64();
    let success = goal_reached && disturbed.is_empty();
    Ok(TampRecord {
        problem: setup.problem_path.display().to_string(),
        method: setup.params.method.name().to_string(),
        seed: setup.params.seed,
        success,
        ended,
        goal_atoms: last_goal
            .into_iter()
            .map(|(atom, holds)| GoalAtomRecord { atom, holds })
            .collect(),
        plan: plan_steps,
        stream_plan,
        disturbed,
        joint_travel_rad: joint_travel,
        motion_time_s: motion_time,
        replans: iterations.len().saturating_sub(1),
        skeletons_tried: solve.skeletons_tried,
        times: solve.times,
        iterations,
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

/// Runs `plan` on `exec` (objects named as in `world_file`): each action's motion, then its
/// primitive. Returns how many actions completed and what happened; names every object
/// grasped into `acted_on`.
fn execute(
    plan: &RefinedPlan,
    world_file: &Scene,
    exec: &mut dyn Executor,
    acted_on: &mut Vec<String>,
) -> Result<(usize, String), TampError> {
    for (i, action) in plan.actions.iter().enumerate() {
        let scene = planning_scene(world_file, &exec.perceived_scene()?);
        let object = match &action.primitive {
            ExecutionPrimitive::Grasp { object, .. } | ExecutionPrimitive::Release { object } => {
                scene.find(object).map(|o| o.id())
            }
            _ => None,
        };
        let contacts: Vec<_> = object.into_iter().collect();
        if let Some(motion) = &action.motion {
            match exec.execute_trajectory(motion, &contacts) {
                Ok(_) => {}
                Err(e @ ExecError::Link(_)) => return Err(e.into()),
                Err(e) => return Ok((i, format!("motion of {} refused: {e}", action.pddl))),
            }
        }
        match &action.primitive {
            ExecutionPrimitive::Grasp { object: name, .. } => {
                let Some(id) = object else {
                    return Ok((i, format!("{}: no object {name} to grasp", action.pddl)));
                };
                if let Err(e) = exec.grasp(id) {
                    return Ok((i, format!("{}: grasp failed: {e}", action.pddl)));
                }
                if !acted_on.contains(name) {
                    acted_on.push(name.clone());
                }
            }
            ExecutionPrimitive::Release { .. } => {
                if let Err(e) = exec.release() {
                    return Ok((i, format!("{}: release failed: {e}", action.pddl)));
                }
            }
            ExecutionPrimitive::Sense { .. } => {
                exec.capture(&CaptureSource::Mounted)?;
            }
            ExecutionPrimitive::Move => {}
        }
    }
    Ok((plan.actions.len(), "plan executed".into()))
}

impl Solve<'_> {
    /// Time left before the deadline.
    fn remaining(&self) -> Duration {
        self.deadline.saturating_duration_since(Instant::now())
    }

    /// The rounds of the focused algorithm for one state: a bound plan, or `None` with the
    /// reason in the last round's record.
    fn decide(
        &mut self,
        world: &WorldState,
        scene: &Scene,
        robot: &RobotContext,
        evaluator: &TestEvaluator<'_>,
        seed: u64,
        record: &mut TampIteration,
    ) -> Result<Option<Bound>, TampError> {
        let setup = self.setup;
        let mut k = setup.params.k.max(1);
        let mut level = setup.params.max_level;
        let mut blocked: HashSet<String> = HashSet::new();
        let judging = judging_tests(&setup.stream_file);
        for round in 0..MAX_ROUNDS {
            let mut round_record = RoundRecord {
                k,
                max_level: level,
                instances: 0,
                skeletons: 0,
                feasible: 0,
                feasible_costs: Vec::new(),
                refinement: Default::default(),
                failure: String::new(),
            };
            if self.remaining().is_zero() {
                round_record.failure =
                    format!("time limit ({} s) reached", setup.params.time_limit_s);
                record.rounds.push(round_record);
                return Ok(None);
            }
            let options = OptimisticOptions {
                max_level: level,
                ..OptimisticOptions::default()
            };
            let t = Instant::now();
            let mut answers = EagerTests::new(evaluator, &world.values, &blocked, &judging);
            let optimistic = instantiate_with(
                &setup.domain,
                &world.problem,
                &setup.stream_file,
                &options,
                &mut answers,
            )
            .map_err(|e| TampError::BadInput(e.to_string()))?;
            self.times.instantiation_s += t.elapsed().as_secs_f64();
            round_record.instances = optimistic.instances;
            let t = Instant::now();
            let task = ground(&setup.domain, &optimistic.problem)
                .map_err(|e| TampError::BadInput(e.to_string()))?;
            self.times.grounding_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let mut config = SearchConfig {
                heuristic: setup.params.search_heuristic,
                ..SearchConfig::top_k(k)
            };
            config.limits.time_limit = Some(self.remaining());
            let skeletons: Vec<Skeleton> = match search(&task, &config) {
                Ok(result) => result
                    .plans
                    .iter()
                    .map(|p| Skeleton::from_plan(p, &task))
                    .collect(),
                Err(_) => Vec::new(),
            };
            self.times.search_s += t.elapsed().as_secs_f64();
            round_record.skeletons = skeletons.len();
            for action in skeletons.iter().flat_map(|s| &s.actions) {
                let kinds: Vec<Option<&str>> = action
                    .args
                    .iter()
                    .map(|a| {
                        if is_placeholder(a) {
                            Some("sampled value")
                        } else {
                            world.values.get(a).map(|v| v.kind_name())
                        }
                    })
                    .collect();
                if let Some(why) = setup
                    .refiner
                    .primitives
                    .misbound_object(&action.schema, &kinds)
                {
                    return Err(TampError::BadInput(why));
                }
            }
            self.narrator.say(&format!(
                "iteration {}, round {}: {} stream instances, {} skeletons (K = {k}, level {level})",
                record.iteration,
                round + 1,
                optimistic.instances,
                skeletons.len()
            ));
            if skeletons.is_empty() {
                if optimistic.truncated && level < MAX_LEVEL {
                    round_record.failure = "no skeleton within the level; the level grows".into();
                    record.rounds.push(round_record);
                    level += 1;
                    continue;
                }
                round_record.failure = format!(
                    "no skeleton reaches the goal even with every stream succeeding{}",
                    idle_note(&optimistic)
                );
                record.rounds.push(round_record);
                return Ok(None);
            }
            let pose_fluent = infer_pose_fluent(&task, &world.values);
            let problem = EvaluationProblem {
                domain: &setup.domain,
                task: &task,
                placeholders: &optimistic.placeholders,
                streams: &setup.streams,
                values: &world.values,
                scene,
                robot,
                params: &self.params,
                pose_fluent: pose_fluent.as_deref().unwrap_or(""),
                samples_per_action: setup.params.samples_per_action,
                seed,
            };
            let t = Instant::now();
            let estimates = evaluator_for(setup).evaluate(&skeletons, &problem);
            self.times.pricing_s += t.elapsed().as_secs_f64();
            let mut order: Vec<usize> = (0..estimates.len()).collect();
            order.sort_by(|&a, &b| {
                let (ea, eb) = (&estimates[a], &estimates[b]);
                eb.feasible()
                    .cmp(&ea.feasible())
                    .then(ea.total.total_cmp(&eb.total))
                    .then(a.cmp(&b))
            });
            round_record.feasible = estimates.iter().filter(|e| e.feasible()).count();
            round_record.feasible_costs = order
                .iter()
                .filter_map(|&i| estimates.get(i))
                .filter(|e| e.feasible())
                .map(|e| e.total)
                .collect();
            for &i in order.iter().take(3) {
                if let (Some(s), Some(e)) = (skeletons.get(i), estimates.get(i)) {
                    let terms: Vec<String> =
                        e.actions.iter().map(|a| format!("{:.3}", a.cost)).collect();
                    self.narrator.say(&format!(
                        "  {:>7.3}  {}  [{}]",
                        e.total,
                        s.outline(),
                        terms.join(" + ")
                    ));
                }
            }
            let failed_tests: Mutex<Vec<String>> = Mutex::new(Vec::new());
            let accept = |skeleton: &Skeleton, bindings: &ValueTable| -> Result<(), String> {
                let mut answers =
                    BoundAnswers::new(evaluator, &world.values, &optimistic, bindings);
                let bound = instantiate_with(
                    &setup.domain,
                    &world.problem,
                    &setup.stream_file,
                    &options,
                    &mut answers,
                )
                .map_err(|e| e.to_string())?;
                if let Ok(mut failed) = failed_tests.lock() {
                    failed.extend(answers.failed_on_objects.drain(..));
                }
                let plan = Plan::from_steps(
                    skeleton
                        .actions
                        .iter()
                        .map(|a| PlanStep::new(a.schema.clone(), a.args.clone()))
                        .collect(),
                );
                match validate(&setup.domain, &bound.problem, &plan) {
                    crate::task::ValidationReport::Valid { .. } => Ok(()),
                    crate::task::ValidationReport::Invalid(f) => {
                        Err(format!("the bound values do not hold: {f}"))
                    }
                }
            };
            let refiner_config = RefinerConfig {
                deadline: Some(self.deadline),
                ..setup.refiner.clone()
            };
            let t = Instant::now();
            let refiner = Refiner::new(&problem, self.params.clone(), refiner_config)
                .map_err(|e| TampError::BadInput(e.to_string()))?
                .with_acceptance(&accept);
            let (result, report) = refiner.refine_first(&skeletons, &order);
            self.times.refinement_s += t.elapsed().as_secs_f64();
            self.skeletons_tried += report.skeletons_tried;
            round_record.refinement = report;
            match result {
                Ok(plan) => {
                    let estimate = estimates.get(plan.skeleton).map_or(0.0, |e| e.total);
                    let skeleton = skeletons[plan.skeleton].clone();
                    record.rounds.push(round_record);
                    return Ok(Some(Bound {
                        optimistic,
                        task,
                        skeleton,
                        plan,
                        estimate,
                        options,
                        pose_fluent,
                    }));
                }
                Err(e) => {
                    round_record.failure = e.to_string();
                    self.narrator.say(&format!("  {e}"));
                }
            }
            record.rounds.push(round_record);
            let newly: Vec<String> = failed_tests
                .into_inner()
                .unwrap_or_default()
                .into_iter()
                .filter(|key| !blocked.contains(key))
                .collect();
            if !newly.is_empty() {
                blocked.extend(newly);
            } else if k < MAX_K && skeletons.len() >= k {
                k = (k * 2).min(MAX_K);
            } else if optimistic.truncated && level < MAX_LEVEL {
                level += 1;
            } else {
                return Ok(None);
            }
        }
        Ok(None)
    }
}

fn evaluator_for(setup: &TampSetup) -> Box<dyn crate::evaluate::SkeletonEvaluator> {
    evaluator(setup.params.method)
}

/// ", and these streams never fired: ..." when some did not.
fn idle_note(optimistic: &OptimisticProblem) -> String {
    let idle = crate::task::optimistic::idle_streams(optimistic);
    if idle.is_empty() {
        String::new()
    } else {
        format!(
            " (these streams never fired, their domain facts missing from the problem: {})",
            idle.join(", ")
        )
    }
}
