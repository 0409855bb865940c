//! PDDLStream's focused algorithm in its adaptive form, for one state of the world.
//!
//! A round instantiates the problem optimistically (placeholders for sampled values; tests on
//! known values evaluated at once, [`EagerTests`]), grounds it, searches the K best
//! skeletons and prices them with the bound cost streams (`--method`): [`price_round`]. The
//! planner ([`plan`]) then binds the cheapest feasible skeletons in order with the refiner:
//! each action's placeholders from its streams, in the state the earlier actions leave, with
//! an arm motion to each configuration, backtracking over candidates. A bound plan is
//! accepted only when it is valid on the problem its values certify (tests and test
//! predicates evaluated on them). A test that fails on problem objects is blocked and the
//! search repeated; when every skeleton fails, K and then the level grow. The time limit
//! bounds every phase.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use hashbrown::HashSet;

use crate::config::{DistinctSkeletons, PlannerParams};
use crate::evaluate::{
    EvaluationProblem, Skeleton, SkeletonEstimate, evaluator, infer_pose_fluent, observing_schemas,
};
use crate::pddl::ast::{Domain, Problem, StreamFile};
use crate::refine::{
    RefineError, RefineHorizon, RefinedPlan, RefinementReport, Refiner, RefinerConfig,
};
use crate::search::{PlanIdentity, SearchConfig, search};
use crate::streams::{Value, ValueTable};
use crate::task::optimistic::{OptimisticOptions, OptimisticProblem, instantiate_with};
use crate::task::{
    GroundError, GroundLimits, GroundTask, Plan, PlanStep, ValidationReport, ground_within,
    simulate, validate,
};

use super::answers::{BoundAnswers, EagerTests, TestEvaluator, is_placeholder, judging_tests};
use super::error::TampError;
use super::narrator::{Narrator, say_best_skeletons};
use super::record::{PhaseTimes, RoundRecord};
use super::symbolic_memo::{MemoKey, SymbolicMemo, SymbolicPlan};

/// Most planning rounds for one state.
const MAX_ROUNDS: usize = 6;
/// K never grows past this.
const MAX_K: usize = 80;
/// The level never grows past this.
const MAX_LEVEL: usize = 4;

/// What planning for one state reads.
pub struct PlanningInput<'a> {
    /// The domain.
    pub domain: &'a Domain,
    /// Its streams, all files merged.
    pub stream_file: &'a StreamFile,
    /// The problem of this state.
    pub problem: &'a Problem,
    /// The continuous values its objects stand for.
    pub values: &'a ValueTable,
    /// The bound streams with the scene, robot, stream parameters and seed they run in.
    pub world: &'a TestEvaluator<'a>,
    /// The planner's parameters (K, level, method, samples per action).
    pub planner: &'a PlannerParams,
    /// Recent symbolic plans of this run, when the caller keeps them.
    pub memo: Option<&'a SymbolicMemo>,
    /// When planning gives up, wherever it is.
    pub deadline: Option<Instant>,
}

/// One round's skeletons and their prices.
pub struct PricedRound {
    /// The instantiation, grounding and skeletons (shared with the memo).
    pub symbolic: Arc<SymbolicPlan>,
    /// The instantiation's bounds.
    pub options: OptimisticOptions,
    /// The skeletons' prices, in search order.
    pub estimates: Vec<SkeletonEstimate>,
    /// Skeleton indices best first (feasible before infeasible, then by cost).
    pub order: Vec<usize>,
    /// The fluent saying where objects rest ([`infer_pose_fluent`]).
    pub pose_fluent: Option<String>,
    /// Time per phase.
    pub times: PhaseTimes,
    /// Whether the symbolic half came from the memo.
    pub from_memo: bool,
}

impl PricedRound {
    /// The problem the round's skeletons are priced and refined in.
    pub fn evaluation_problem<'p>(&'p self, input: &'p PlanningInput<'p>) -> EvaluationProblem<'p> {
        EvaluationProblem {
            domain: input.domain,
            task: &self.symbolic.task,
            placeholders: &self.symbolic.optimistic.placeholders,
            streams: input.world.streams,
            values: input.values,
            scene: input.world.scene,
            robot: input.world.robot,
            params: input.world.params,
            pose_fluent: self.pose_fluent.as_deref().unwrap_or(""),
            samples_per_action: input.planner.samples_per_action,
            seed: input.world.seed,
        }
    }

    /// The skeletons.
    pub fn skeletons(&self) -> &[Skeleton] {
        &self.symbolic.skeletons
    }
}

/// A plan bound for one state.
pub struct Bound {
    /// The round's symbolic plan it was bound in.
    pub symbolic: Arc<SymbolicPlan>,
    /// The instantiation's bounds.
    pub options: OptimisticOptions,
    /// The skeleton.
    pub skeleton: Skeleton,
    /// Its estimate under the method.
    pub estimate: SkeletonEstimate,
    /// The refined plan.
    pub plan: RefinedPlan,
    /// The pose fluent of the task.
    pub pose_fluent: Option<String>,
}

/// What planning for one state did.
pub struct PlanOutcome {
    /// The bound plan, if one was found.
    pub bound: Option<Bound>,
    /// Every round.
    pub rounds: Vec<RoundRecord>,
    /// Time per phase, summed over the rounds.
    pub times: PhaseTimes,
    /// The first round's time without refinement (what a decision costs), seconds.
    pub decision_time_s: f64,
    /// Skeletons the first round found.
    pub skeletons_considered: usize,
    /// Refinement over the rounds.
    pub refinement: RefinementReport,
    /// Why no plan was bound (empty when one was).
    pub failure: String,
}

/// How the round's search tells skeletons apart (`planner.distinct_skeletons`).
fn plan_identity(input: &PlanningInput<'_>, task: &GroundTask) -> PlanIdentity {
    match input.planner.distinct_skeletons {
        DistinctSkeletons::Sequences => PlanIdentity::Sequence,
        DistinctSkeletons::Observations | DistinctSkeletons::FirstObservation => {
            let observing = observing_schemas(input.domain, input.world.streams);
            let flags: std::sync::Arc<[bool]> = task
                .actions
                .iter()
                .map(|a| observing.contains(&a.schema))
                .collect();
            if input.planner.distinct_skeletons == DistinctSkeletons::FirstObservation {
                PlanIdentity::BeforeFirstObservation(flags)
            } else {
                PlanIdentity::BetweenObservations(flags)
            }
        }
    }
}

/// Instantiation, grounding, top-K search and pricing of one round, with `blocked`
/// instances failing; from `input.memo` where it holds the same problem with the same eager
/// answers (and nothing is blocked).
pub fn price_round(
    input: &PlanningInput<'_>,
    k: usize,
    level: usize,
    blocked: &HashSet<String>,
) -> Result<PricedRound, TampError> {
    let mut times = PhaseTimes::default();
    let options = OptimisticOptions {
        max_level: level,
        ..OptimisticOptions::default()
    };
    let key = MemoKey {
        text: input.problem.file.text().to_string(),
        k,
        level,
    };
    let memo = input.memo.filter(|_| blocked.is_empty());
    let t = Instant::now();
    let kept = memo.and_then(|m| {
        m.get(&key, |e| {
            let inputs: Vec<Value> = e.inputs.iter().map(|n| value_of(n, input.values)).collect();
            input.world.holds(&e.stream, &inputs).unwrap_or(true)
        })
    });
    let from_memo = kept.is_some();
    let symbolic = match kept {
        Some(plan) => {
            times.instantiation_s += t.elapsed().as_secs_f64();
            plan
        }
        None => {
            let judging = judging_tests(input.stream_file);
            let mut answers = EagerTests::new(input.world, input.values, blocked, &judging);
            let optimistic = instantiate_with(
                input.domain,
                input.problem,
                input.stream_file,
                &options,
                &mut answers,
            )
            .map_err(|e| TampError::BadInput(e.to_string()))?;
            let eager = std::mem::take(&mut answers.asked);
            times.instantiation_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let limits = GroundLimits {
                deadline: input.deadline,
                ..GroundLimits::default()
            };
            let task =
                ground_within(input.domain, &optimistic.problem, &limits).map_err(|e| match e {
                    GroundError::TimeLimit { .. } => TampError::TimeLimit("grounding".into()),
                    e => TampError::BadInput(e.to_string()),
                })?;
            times.grounding_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let mut config = SearchConfig {
                heuristic: input.planner.search_heuristic,
                identity: plan_identity(input, &task),
                ..SearchConfig::top_k(k.max(1))
            };
            config.limits.time_limit = input
                .deadline
                .map(|d| d.saturating_duration_since(Instant::now()));
            let skeletons: Vec<Skeleton> = match search(&task, &config) {
                Ok(result) => result
                    .plans
                    .iter()
                    .map(|p| Skeleton::from_plan(p, &task))
                    .collect(),
                Err(_) => Vec::new(),
            };
            times.search_s += t.elapsed().as_secs_f64();
            let plan = Arc::new(SymbolicPlan {
                optimistic,
                task,
                skeletons,
                eager,
            });
            if let Some(m) = memo {
                m.insert(key, Arc::clone(&plan));
            }
            plan
        }
    };
    let pose_fluent = infer_pose_fluent(&symbolic.task, input.values);
    let mut round = PricedRound {
        symbolic,
        options,
        estimates: Vec::new(),
        order: Vec::new(),
        pose_fluent,
        times,
        from_memo,
    };
    let t = Instant::now();
    let estimates = evaluator(input.planner.method)
        .evaluate(&round.symbolic.skeletons, &round.evaluation_problem(input));
    round.times.pricing_s += t.elapsed().as_secs_f64();
    round.order = crate::evaluate::feasible_first(&estimates);
    round.estimates = estimates;
    Ok(round)
}

/// The value of object `name`: its bound value, or itself as a symbol.
fn value_of(name: &str, values: &ValueTable) -> Value {
    values
        .get(name)
        .cloned()
        .unwrap_or_else(|| Value::Symbol(name.to_string()))
}

/// The rounds of the focused algorithm for the state `input` describes: a bound plan, or
/// none with the reason in [`PlanOutcome::failure`]. Refinement stops at `refiner.deadline`
/// and so does the search.
pub fn plan(
    input: &PlanningInput<'_>,
    refiner: &RefinerConfig,
    narrator: &mut dyn Narrator,
) -> Result<PlanOutcome, TampError> {
    let mut outcome = PlanOutcome {
        bound: None,
        rounds: Vec::new(),
        times: PhaseTimes::default(),
        decision_time_s: 0.0,
        skeletons_considered: 0,
        refinement: RefinementReport::default(),
        failure: String::new(),
    };
    let time_up = || {
        input.deadline.is_some_and(|d| Instant::now() >= d)
            || super::interrupt::requested().is_some()
    };
    let refiner = RefinerConfig {
        deadline: refiner.deadline.or(input.deadline),
        ..refiner.clone()
    };
    let mut k = input.planner.k.max(1);
    let mut level = input.planner.max_level;
    let mut blocked: HashSet<String> = HashSet::new();
    // Skeletons refinement gave up on, by their canonical actions: a later round tries the
    // ones it has not (a larger K brings them), not the same cheapest ones again.
    let mut tried: HashSet<Vec<String>> = HashSet::new();
    for round in 0..MAX_ROUNDS {
        let mut record = RoundRecord {
            k,
            max_level: level,
            instances: 0,
            skeletons: 0,
            feasible: 0,
            feasible_costs: Vec::new(),
            refinement: Default::default(),
            failure: String::new(),
        };
        if time_up() {
            record.failure = if super::interrupt::requested().is_some() {
                super::replanning::INTERRUPTED.to_string()
            } else {
                format!("time limit ({} s) reached", input.planner.time_limit_s)
            };
            outcome.failure = record.failure.clone();
            outcome.rounds.push(record);
            return Ok(outcome);
        }
        let started = Instant::now();
        let priced = match price_round(input, k, level, &blocked) {
            Ok(priced) => priced,
            Err(TampError::TimeLimit(phase)) => {
                record.failure = format!(
                    "time limit ({} s) reached while {phase}",
                    input.planner.time_limit_s
                );
                outcome.failure = record.failure.clone();
                outcome.rounds.push(record);
                return Ok(outcome);
            }
            Err(e) => return Err(e),
        };
        outcome.times.add(&priced.times);
        if round == 0 {
            outcome.decision_time_s = started.elapsed().as_secs_f64();
            outcome.skeletons_considered = priced.skeletons().len();
        }
        let symbolic = Arc::clone(&priced.symbolic);
        let optimistic: &OptimisticProblem = &symbolic.optimistic;
        record.instances = optimistic.instances;
        record.skeletons = symbolic.skeletons.len();
        check_primitives(input, &refiner, &symbolic.skeletons)?;
        narrator.say(&format!(
            "  round {}: {} stream instances, {} skeletons (K = {k}, level {level}{}) in {:.1} ms",
            round + 1,
            optimistic.instances,
            symbolic.skeletons.len(),
            if priced.from_memo {
                ", as posed before"
            } else {
                ""
            },
            started.elapsed().as_secs_f64() * 1e3,
        ));
        if symbolic.skeletons.is_empty() {
            if optimistic.truncated && level < MAX_LEVEL {
                record.failure = "no skeleton within the level; the level grows".into();
                outcome.rounds.push(record);
                level += 1;
                continue;
            }
            record.failure = format!(
                "no skeleton reaches the goal even with every stream succeeding{}",
                idle_note(optimistic)
            );
            outcome.failure = record.failure.clone();
            outcome.rounds.push(record);
            return Ok(outcome);
        }
        record.feasible = priced.estimates.iter().filter(|e| e.feasible()).count();
        record.feasible_costs = priced
            .order
            .iter()
            .filter_map(|&i| priced.estimates.get(i))
            .filter(|e| e.feasible())
            .map(|e| e.total)
            .collect();
        say_best_skeletons(
            narrator,
            &symbolic.skeletons,
            &priced.estimates,
            &priced.order,
        );
        let failed_tests: Mutex<Vec<String>> = Mutex::new(Vec::new());
        let accept = |skeleton: &Skeleton, bindings: &ValueTable| {
            accept_binding(input, &priced, skeleton, bindings, &failed_tests)
        };
        let keys: Vec<Vec<String>> = symbolic
            .skeletons
            .iter()
            .map(|s| skeleton_key(s, optimistic))
            .collect();
        let order: Vec<usize> = priced
            .order
            .iter()
            .copied()
            .filter(|&i| !tried.contains(&keys[i]))
            .collect();
        let t = Instant::now();
        let problem = priced.evaluation_problem(input);
        let binder = Refiner::new(&problem, input.world.params.clone(), refiner.clone())
            .map_err(|e| TampError::BadInput(e.to_string()))?
            .with_acceptance(&accept);
        // The whole horizon is bound only on skeletons the evaluation found feasible that
        // far: binding seven actions to learn that the fifth has no placement left costs
        // seconds, and the estimate already said so.
        let first_pass: Vec<usize> = if refiner.horizon == RefineHorizon::FirstObservation {
            order
                .iter()
                .copied()
                .filter(|&i| {
                    let within = binder.horizon_len(&symbolic.skeletons[i]);
                    priced
                        .estimates
                        .get(i)
                        .is_some_and(|e| e.actions.iter().take(within).all(|a| a.feasible))
                })
                .collect()
        } else {
            order.clone()
        };
        let (mut result, mut report) = binder.refine_first(&symbolic.skeletons, &first_pass);
        let mut tried_in: &[usize] = &first_pass;
        if result.is_err() && refiner.horizon == RefineHorizon::FirstObservation && !time_up() {
            // None binds up to its observation: the progress that can be made now (up to a
            // removal, say) is worth more than a larger K of the same.
            let partial = RefinerConfig {
                horizon: RefineHorizon::FirstChange,
                ..refiner.clone()
            };
            let fallback = Refiner::new(&problem, input.world.params.clone(), partial)
                .map_err(|e| TampError::BadInput(e.to_string()))?
                .with_acceptance(&accept);
            let (again, more) = fallback.refine_first(&symbolic.skeletons, &order);
            let given_up = report.skeletons_tried.max(more.skeletons_tried);
            report.add(&more);
            report.skeletons_tried = given_up;
            result = again;
            tried_in = &order;
        }
        tried.extend(
            tried_in
                .iter()
                .take(report.skeletons_tried)
                .map(|&i| keys[i].clone()),
        );
        outcome.times.refinement_s += t.elapsed().as_secs_f64();
        outcome.refinement.add(&report);
        record.refinement = report;
        match result {
            Ok(plan) => {
                let estimate = priced
                    .estimates
                    .get(plan.skeleton)
                    .cloned()
                    .unwrap_or_default();
                let skeleton = symbolic.skeletons[plan.skeleton].clone();
                outcome.rounds.push(record);
                outcome.bound = Some(Bound {
                    symbolic: Arc::clone(&symbolic),
                    options: priced.options.clone(),
                    skeleton,
                    estimate,
                    plan,
                    pose_fluent: priced.pose_fluent.clone(),
                });
                return Ok(outcome);
            }
            Err(e) => {
                record.failure = e.to_string();
                outcome.failure = record.failure.clone();
                narrator.say(&format!("  {e}"));
                if matches!(e, RefineError::NoMotionStream(_)) {
                    outcome.rounds.push(record);
                    return Ok(outcome);
                }
            }
        }
        outcome.rounds.push(record);
        let newly: Vec<String> = failed_tests
            .into_inner()
            .unwrap_or_default()
            .into_iter()
            .filter(|key| !blocked.contains(key))
            .collect();
        if !newly.is_empty() {
            blocked.extend(newly);
        } else if k < MAX_K && symbolic.skeletons.len() >= k {
            k = (k * 2).min(MAX_K);
        } else if optimistic.truncated && level < MAX_LEVEL {
            level += 1;
        } else {
            return Ok(outcome);
        }
    }
    Ok(outcome)
}

/// `skeleton`'s actions with each placeholder spelled as the stream instance that makes it,
/// the same in every round whatever the placeholders are called there.
fn skeleton_key(skeleton: &Skeleton, optimistic: &OptimisticProblem) -> Vec<String> {
    skeleton
        .actions
        .iter()
        .map(|a| {
            let mut key = a.schema.clone();
            for arg in &a.args {
                key.push(' ');
                match optimistic.placeholders.iter().position(|p| p.name == *arg) {
                    Some(i) => {
                        let p = &optimistic.placeholders[i];
                        let made_by = optimistic
                            .placeholder_keys
                            .get(i)
                            .map_or("", String::as_str);
                        key.push_str(&format!("{made_by}#{}", p.output_index));
                    }
                    None => key.push_str(arg),
                }
            }
            key
        })
        .collect()
}

/// A skeleton whose action asks the executor to grasp a value that is not an object is the
/// user's mistake: an error naming the action.
fn check_primitives(
    input: &PlanningInput<'_>,
    refiner: &RefinerConfig,
    skeletons: &[Skeleton],
) -> Result<(), TampError> {
    for action in skeletons.iter().flat_map(|s| &s.actions) {
        let kinds: Vec<Option<&str>> = action
            .args
            .iter()
            .map(|a| {
                if is_placeholder(a) {
                    Some("sampled value")
                } else {
                    input.values.get(a).map(|v| v.kind_name())
                }
            })
            .collect();
        if let Some(why) = refiner.primitives.misbound_object(&action.schema, &kinds) {
            return Err(TampError::BadInput(why));
        }
    }
    Ok(())
}

/// Whether the values refinement bound for `skeleton` hold on the problem they certify:
/// instantiated again with the samplers answering with those values and every test
/// evaluated on them, the bound actions (those before the first with a placeholder
/// refinement left unbound, at its horizon) must apply in order, and a fully bound plan must
/// reach the goal. Tests found false on problem objects go to `failed`, to be blocked.
fn accept_binding(
    input: &PlanningInput<'_>,
    priced: &PricedRound,
    skeleton: &Skeleton,
    bindings: &ValueTable,
    failed: &Mutex<Vec<String>>,
) -> Result<(), String> {
    let mut answers = BoundAnswers::new(
        input.world,
        input.values,
        &priced.symbolic.optimistic,
        bindings,
    );
    let bound = instantiate_with(
        input.domain,
        input.problem,
        input.stream_file,
        &priced.options,
        &mut answers,
    )
    .map_err(|e| e.to_string())?;
    if let Ok(mut failed) = failed.lock() {
        failed.extend(answers.failed_on_objects.drain(..));
    }
    let unbound = |a: &String| is_placeholder(a) && bindings.get(a).is_none();
    let bound_actions = skeleton
        .actions
        .iter()
        .position(|a| a.args.iter().any(unbound))
        .unwrap_or(skeleton.actions.len());
    let plan = Plan::from_steps(
        skeleton.actions[..bound_actions]
            .iter()
            .map(|a| PlanStep::new(a.schema.clone(), a.args.clone()))
            .collect(),
    );
    if bound_actions < skeleton.actions.len() {
        return simulate(input.domain, &bound.problem, &plan)
            .map(|_| ())
            .map_err(|f| format!("the bound values do not hold: {f}"));
    }
    match validate(input.domain, &bound.problem, &plan) {
        ValidationReport::Valid { .. } => Ok(()),
        ValidationReport::Invalid(f) => Err(format!("the bound values do not hold: {f}")),
    }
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
