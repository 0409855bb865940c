//! Backtracking refinement over each action's priced candidates.
//!
//! Refinement walks the skeleton through the hypothetical states the evaluation used: for
//! each action it draws the candidate bindings of its free parameters (grasps, placements,
//! viewpoints, IK configurations), tries them cheapest first, and for each one plans the arm
//! motion from where the previous action left the arm, in the scene the previous actions
//! left, carrying what the hand holds. The first candidate whose motion exists is kept; when
//! none of an action's candidates works, the previous action's next candidate is tried (a
//! single best sample is not enough in practice), within a budget of motion attempts.

use std::time::Instant;

use serde::Serialize;
use thiserror::Error;

use super::primitive::{ActionPrimitives, ExecutionPrimitive};
use super::refined_plan::{RefinedAction, RefinedPlan};
use crate::evaluate::problem::cost_terms;
use crate::evaluate::propagation::{Hypothesis, RankedCandidates, Stepper};
use crate::evaluate::{EvaluationProblem, Skeleton, SkeletonAction};
use crate::geometry::collision::CollisionWorld;
use crate::robot::JointTrajectory;
use crate::robot::trajectory::joint_distance;
use crate::streams::{FluentFact, StreamContext, StreamId, StreamParams, Value, ValueTable};

/// Configurations closer than this (radians, summed over joints) need no motion.
const SAME_CONF: f64 = 1e-6;

/// The fluent under which the motion stream is told what the hand carries, whatever the
/// domain calls it: `(holding OBJECT GRASP)`, the interface of the built-in `plan-motion`
/// (`docs/builtin-streams.md`).
pub const MOTION_HOLDING_FLUENT: &str = "holding";

/// How far into a skeleton refinement binds before execution starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RefineHorizon {
    /// Up to and including the first action that senses something: what comes after
    /// depends on what it reveals, so the loop replans there (object search, Sec. III).
    #[default]
    FirstObservation,
    /// Up to and including the first action that senses or releases something: the
    /// fallback when no skeleton binds up to its first observation, so that the loop makes
    /// the progress it can (a removal) and replans from the changed scene.
    FirstChange,
    /// The whole skeleton (a task whose outcome the plan fully determines).
    WholePlan,
}

/// A check of a fully bound skeleton before refinement accepts it: the skeleton and the
/// value of every placeholder bound, `Err(reason)` to reject those values and backtrack.
pub type AcceptBinding<'c> = dyn Fn(&Skeleton, &ValueTable) -> Result<(), String> + Sync + 'c;

/// Budgets of refinement.
#[derive(Clone, Debug, PartialEq)]
pub struct RefinerConfig {
    /// Candidates tried per action (cheapest first) before backtracking.
    pub candidates_per_action: usize,
    /// Motion plans attempted per skeleton.
    pub motion_attempts: usize,
    /// Skeletons tried before refinement gives up.
    pub max_skeletons: usize,
    /// The stream that plans arm motions (inputs: two configurations; output: a trajectory).
    pub motion_stream: String,
    /// What each action asks of the executor.
    pub primitives: ActionPrimitives,
    /// How far refinement binds.
    pub horizon: RefineHorizon,
    /// When refinement gives up, wherever it is (`None`: only the budgets above bound it).
    pub deadline: Option<Instant>,
}

impl Default for RefinerConfig {
    fn default() -> Self {
        RefinerConfig {
            candidates_per_action: 4,
            motion_attempts: 24,
            max_skeletons: 10,
            motion_stream: "plan-motion".into(),
            primitives: ActionPrimitives::inferred(),
            horizon: RefineHorizon::FirstObservation,
            deadline: None,
        }
    }
}

/// How many skeletons' failures [`RefineError::Exhausted`] spells out.
const MAX_REASONS_SHOWN: usize = 3;

/// Why no skeleton could be refined.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RefineError {
    /// The stream set has no motion planner under the configured name.
    #[error("no stream `{0}` is bound to plan arm motions (refinement needs one)")]
    NoMotionStream(String),
    /// Every skeleton tried failed.
    #[error("none of the {tried} skeletons tried could be refined ({reasons})")]
    Exhausted {
        /// Skeletons tried.
        tried: usize,
        /// The first failing action of each, `; `-separated.
        reasons: String,
    },
}

/// What refinement did, for the per-trial record.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct RefinementReport {
    /// Skeletons tried (1 when the cheapest refined).
    pub skeletons_tried: usize,
    /// Candidate bindings tried over all actions.
    pub candidates_tried: usize,
    /// Motions planned successfully.
    pub motions_planned: usize,
    /// Motions that failed.
    pub motion_failures: usize,
    /// Wall time, seconds.
    pub time_s: f64,
}

impl RefinementReport {
    /// Adds `part` (another round's refinement) to this report.
    pub fn add(&mut self, part: &RefinementReport) {
        self.skeletons_tried += part.skeletons_tried;
        self.candidates_tried += part.candidates_tried;
        self.motions_planned += part.motions_planned;
        self.motion_failures += part.motion_failures;
        self.time_s += part.time_s;
    }
}

/// Refines skeletons of one evaluation problem.
pub struct Refiner<'p, 'a> {
    problem: &'p EvaluationProblem<'a>,
    params: StreamParams,
    config: RefinerConfig,
    motion: StreamId,
    accept: Option<&'p AcceptBinding<'p>>,
}

/// The depth-first search's running state.
struct Search {
    /// Motion plans still allowed.
    budget: usize,
    /// The deepest action reached.
    deepest: usize,
    /// The refined actions, in reverse, once the walk succeeds.
    out: Vec<RefinedAction>,
    /// Every placeholder's value, once the walk succeeds.
    bindings: ValueTable,
    /// The first reason acceptance gave for refusing a fully bound skeleton.
    rejected: Option<String>,
    /// The deepest action whose streams produced no candidate at all.
    empty_at: Option<usize>,
}

/// The state of the walk after a prefix: the hypothesis plus what the hand holds.
#[derive(Clone)]
struct Walk {
    hypothesis: Hypothesis,
    held: Option<(String, Value)>,
}

impl<'p, 'a> Refiner<'p, 'a> {
    /// A refiner pricing candidates with `params` (the evaluator's parameters, so viewpoints
    /// and grasps are tried in the order the method prefers).
    pub fn new(
        problem: &'p EvaluationProblem<'a>,
        params: StreamParams,
        config: RefinerConfig,
    ) -> Result<Self, RefineError> {
        let motion = problem
            .streams
            .id(&config.motion_stream)
            .ok_or_else(|| RefineError::NoMotionStream(config.motion_stream.clone()))?;
        Ok(Refiner {
            problem,
            params,
            config,
            motion,
            accept: None,
        })
    }

    /// The same refiner checking every fully bound skeleton with `accept` before taking it
    /// (a rejection backtracks to the next candidate, as a failed motion does).
    pub fn with_acceptance(mut self, accept: &'p AcceptBinding<'p>) -> Self {
        self.accept = Some(accept);
        self
    }

    /// How many of `skeleton`'s leading actions this refiner binds: up to and including the
    /// first that ends its horizon ([`RefineHorizon`]), or all of them.
    pub fn horizon_len(&self, skeleton: &Skeleton) -> usize {
        if self.config.horizon == RefineHorizon::WholePlan {
            return skeleton.len();
        }
        let releases = self.config.horizon == RefineHorizon::FirstChange;
        skeleton
            .actions
            .iter()
            .position(|a| {
                let values: Vec<Option<Value>> = a
                    .args
                    .iter()
                    .map(|n| self.problem.values.get(n).cloned())
                    .collect();
                ends_horizon(
                    a,
                    &values,
                    self.problem.task,
                    &self.config.primitives,
                    releases,
                )
            })
            .map_or(skeleton.len(), |i| i + 1)
    }

    /// Refines the first of `order` (indices into `skeletons`) that can be refined.
    pub fn refine_first(
        &self,
        skeletons: &[Skeleton],
        order: &[usize],
    ) -> (Result<RefinedPlan, RefineError>, RefinementReport) {
        let start = Instant::now();
        let mut report = RefinementReport::default();
        let mut reasons = Vec::new();
        for &index in order.iter().take(self.config.max_skeletons) {
            let Some(skeleton) = skeletons.get(index) else {
                continue;
            };
            report.skeletons_tried += 1;
            match self.refine(skeleton, index, &mut report) {
                Ok(plan) => {
                    report.time_s = start.elapsed().as_secs_f64();
                    return (Ok(plan), report);
                }
                Err(reason) => reasons.push(format!("{}: {reason}", skeleton.outline())),
            }
        }
        report.time_s = start.elapsed().as_secs_f64();
        // The first few reasons say why; dozens of near-identical ones only bury them.
        let shown = reasons.len().min(MAX_REASONS_SHOWN);
        let mut said = reasons[..shown].join("; ");
        if reasons.len() > shown {
            said.push_str(&format!("; and {} more", reasons.len() - shown));
        }
        (
            Err(RefineError::Exhausted {
                tried: report.skeletons_tried,
                reasons: said,
            }),
            report,
        )
    }

    /// Refines one skeleton; the error names the action that could not be refined.
    fn refine(
        &self,
        skeleton: &Skeleton,
        index: usize,
        report: &mut RefinementReport,
    ) -> Result<RefinedPlan, String> {
        let terms = cost_terms(self.problem.domain);
        let stepper = Stepper::new(self.problem, &self.params, &terms);
        let root = Walk {
            hypothesis: Hypothesis::initial(self.problem),
            held: initially_held(self.problem),
        };
        let mut search = Search {
            budget: self.config.motion_attempts,
            deepest: 0,
            out: Vec::with_capacity(skeleton.len()),
            bindings: ValueTable::new(),
            rejected: None,
            empty_at: None,
        };
        if self.walk(&stepper, skeleton, 0, &root, &mut search, report) {
            search.out.reverse();
            return Ok(RefinedPlan {
                skeleton: index,
                actions: search.out,
                bindings: search.bindings,
            });
        }
        if let Some(reason) = search.rejected {
            return Err(reason);
        }
        let failed = skeleton
            .actions
            .get(search.deepest)
            .map_or_else(|| "?".to_string(), SkeletonAction::pddl);
        Err(if search.budget == 0 {
            format!("motion budget spent at {failed}")
        } else if search.empty_at == Some(search.deepest) {
            format!("{failed} has no candidate: its streams produced none")
        } else {
            format!("no candidate of {failed} has a motion")
        })
    }

    /// Whether the walk, having bound every action it refines, is accepted.
    fn accepted(&self, skeleton: &Skeleton, walk: &Walk, search: &mut Search) -> bool {
        let Some(accept) = self.accept else {
            search.bindings = walk.hypothesis.bindings.clone();
            return true;
        };
        match accept(skeleton, &walk.hypothesis.bindings) {
            Ok(()) => {
                search.bindings = walk.hypothesis.bindings.clone();
                true
            }
            Err(reason) => {
                search.rejected.get_or_insert(reason);
                false
            }
        }
    }

    /// Depth-first over candidates; pushes the refined actions in reverse on success.
    fn walk(
        &self,
        stepper: &Stepper<'_, 'a>,
        skeleton: &Skeleton,
        depth: usize,
        walk: &Walk,
        search: &mut Search,
        report: &mut RefinementReport,
    ) -> bool {
        let Some(action) = skeleton.actions.get(depth) else {
            return self.accepted(skeleton, walk, search);
        };
        // Execution stops at the horizon and replans from what it learns there; the actions
        // after it are only estimated, not refined.
        if self.config.horizon != RefineHorizon::WholePlan
            && out_of_horizon(
                depth,
                skeleton,
                self.problem.task,
                walk,
                &self.config.primitives,
                self.config.horizon == RefineHorizon::FirstChange,
            )
        {
            return self.accepted(skeleton, walk, search);
        }
        search.deepest = search.deepest.max(depth);
        let salt = 0x5eed_0f4e_f10e_u64 ^ ((depth as u64) << 32) ^ u64::from(action.id.0);
        let ranked: RankedCandidates = stepper.ranked_candidates(&walk.hypothesis, action, salt);
        if ranked.candidates.is_empty() {
            search.empty_at = Some(depth);
        }
        for candidate in ranked
            .candidates
            .iter()
            .take(self.config.candidates_per_action)
        {
            if search.budget == 0 || self.config.deadline.is_some_and(|d| Instant::now() >= d) {
                return false;
            }
            report.candidates_tried += 1;
            let next = stepper.advance(&walk.hypothesis, action, &ranked, Some(candidate.clone()));
            let values: Vec<Option<Value>> = action
                .args
                .iter()
                .map(|a| {
                    next.bindings
                        .get(a)
                        .or_else(|| self.problem.values.get(a))
                        .cloned()
                })
                .collect();
            let Some(ground) = self.problem.task.actions.get(action.id.index()) else {
                return false;
            };
            let primitive = self
                .config
                .primitives
                .of(self.problem.task, ground, &values);
            let motion =
                if joint_distance(&walk.hypothesis.robot.conf, &next.robot.conf) > SAME_CONF {
                    search.budget -= 1;
                    match self.plan_motion(walk, &next.robot.conf) {
                        Some(t) => {
                            report.motions_planned += 1;
                            Some(t)
                        }
                        None => {
                            report.motion_failures += 1;
                            continue;
                        }
                    }
                } else {
                    None
                };
            let held = match &primitive {
                ExecutionPrimitive::Grasp { object, grasp } => grasp
                    .clone()
                    .map(|g| (object.clone(), Value::Grasp(g)))
                    .or_else(|| walk.held.clone()),
                ExecutionPrimitive::Release { .. } => None,
                _ => walk.held.clone(),
            };
            let after = Walk {
                hypothesis: next,
                held,
            };
            if self.walk(stepper, skeleton, depth + 1, &after, search, report) {
                search.out.push(RefinedAction {
                    pddl: action.pddl(),
                    schema: action.schema.clone(),
                    values,
                    primitive,
                    motion,
                    cost: candidate.0,
                    term: ranked.term,
                });
                return true;
            }
        }
        false
    }

    /// The arm motion from the walk's configuration to `goal` in the walk's scene.
    fn plan_motion(&self, walk: &Walk, goal: &[f64]) -> Option<JointTrajectory> {
        let h = &walk.hypothesis;
        let fluents: Vec<FluentFact> = walk
            .held
            .iter()
            .map(|(object, grasp)| FluentFact {
                predicate: MOTION_HOLDING_FLUENT.into(),
                args: vec![Value::Symbol(object.clone()), grasp.clone()],
            })
            .collect();
        let world: &CollisionWorld = &h.world;
        let ctx = StreamContext::symbolic(&self.params, self.problem.seed)
            .with_scene(&h.scene, world)
            .with_robot(&h.robot)
            .with_fluents(&fluents);
        let inputs = [
            Value::Conf(h.robot.conf.clone()),
            Value::Conf(goal.to_vec()),
        ];
        let outputs = self
            .problem
            .streams
            .call(self.motion, &inputs, &ctx, 1)
            .ok()?;
        outputs
            .into_iter()
            .next()
            .and_then(|o| o.values.into_iter().next())
            .and_then(|v| match v {
                Value::Trajectory(t) => Some(t),
                _ => None,
            })
    }
}

/// What the hand holds when the plan starts, with its grasp: an initial fluent (a fact some
/// action deletes, unlike a static `(grasp box g-box)`) whose first argument is a plain object
/// and whose second stands for a grasp (`(holding box g-box)` after a carry that was
/// refused), so the first motion carries it too.
fn initially_held(problem: &EvaluationProblem<'_>) -> Option<(String, Value)> {
    let task = problem.task;
    let mut deleted = vec![false; task.atoms.len()];
    for effect in task.actions.iter().flat_map(|a| &a.effects) {
        for d in &effect.del {
            if let Some(slot) = deleted.get_mut(d.index()) {
                *slot = true;
            }
        }
    }
    task.init.iter().find_map(|i| {
        let atom = task
            .atoms
            .get(i)
            .filter(|a| !a.derived && a.args.len() == 2 && deleted.get(i) == Some(&true))?;
        let (object, grasp) = (&atom.args[0], &atom.args[1]);
        match (problem.values.get(object), problem.values.get(grasp)) {
            (None | Some(Value::Symbol(_)), Some(Value::Grasp(g))) => {
                Some((object.clone(), Value::Grasp(g.clone())))
            }
            _ => None,
        }
    })
}

/// Whether the action at `depth` lies beyond the refinement horizon: after the first action
/// that senses something (or, with `releases`, that releases something).
fn out_of_horizon(
    depth: usize,
    skeleton: &Skeleton,
    task: &crate::task::GroundTask,
    walk: &Walk,
    primitives: &ActionPrimitives,
    releases: bool,
) -> bool {
    skeleton.actions.iter().take(depth).any(|a| {
        let values: Vec<Option<Value>> = a
            .args
            .iter()
            .map(|n| walk.hypothesis.bindings.get(n).cloned())
            .collect();
        ends_horizon(a, &values, task, primitives, releases)
    })
}

/// Whether refinement stops after `action` (bound to `values`): it senses, or it releases
/// and `releases` counts releases too.
fn ends_horizon(
    action: &SkeletonAction,
    values: &[Option<Value>],
    task: &crate::task::GroundTask,
    primitives: &ActionPrimitives,
    releases: bool,
) -> bool {
    task.actions
        .get(action.id.index())
        .is_some_and(|g| match primitives.of(task, g, values) {
            ExecutionPrimitive::Sense { .. } => true,
            ExecutionPrimitive::Release { .. } => releases,
            _ => false,
        })
}
