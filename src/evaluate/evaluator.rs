//! The `SkeletonEvaluator` seam and the paper's three evaluators: unit cost, effort only, and
//! effort plus visibility.

use rayon::prelude::*;

use crate::robot::IkConfig;
use crate::task::ActionId;

use super::estimate::{ActionEstimate, CostTerm, SkeletonEstimate};
use super::problem::{EvaluationProblem, cost_terms};
use super::propagation::{Hypothesis, Stepper};
use super::skeleton::Skeleton;

/// Prices candidate skeletons; the planner refines the cheapest.
pub trait SkeletonEvaluator: Send + Sync {
    /// The evaluator's name (`uc`, `effort`, `mc`, or a user's).
    fn name(&self) -> &str;

    /// Estimates for `skeletons`, in the same order.
    fn evaluate(
        &self,
        skeletons: &[Skeleton],
        problem: &EvaluationProblem<'_>,
    ) -> Vec<SkeletonEstimate>;
}

/// The evaluator of `method`.
pub fn evaluator(method: crate::config::Method) -> Box<dyn SkeletonEvaluator> {
    use crate::config::Method;
    match method {
        Method::Uc => Box::new(UnitCostEvaluator),
        Method::Effort => Box::new(GeometricEvaluator::effort_only()),
        Method::Mc => Box::new(GeometricEvaluator::effort_and_visibility()),
    }
}

/// Unit cost: Ĵ(π) = number of actions (the paper's UC baseline, BFS depth).
#[derive(Debug, Clone, Copy, Default)]
pub struct UnitCostEvaluator;

impl SkeletonEvaluator for UnitCostEvaluator {
    fn name(&self) -> &str {
        "uc"
    }

    fn evaluate(
        &self,
        skeletons: &[Skeleton],
        _problem: &EvaluationProblem<'_>,
    ) -> Vec<SkeletonEstimate> {
        skeletons
            .iter()
            .map(|s| SkeletonEstimate {
                total: s.len() as f64,
                actions: s
                    .actions
                    .iter()
                    .map(|a| ActionEstimate {
                        action: a.pddl(),
                        term: CostTerm::Unit,
                        cost: 1.0,
                        candidates: 0,
                        feasible: true,
                    })
                    .collect(),
                bindings: Default::default(),
            })
            .collect()
    }
}

/// IK restarts per solve while pricing skeletons (refinement keeps the robot's own budget).
///
/// Evaluation is approximate by design (Sec. IV-F prices an action by the IK-feasible
/// parameters it happens to sample); most of its time went into IK calls whose 50 seeded
/// restarts all failed. A solution found within this many attempts is found exactly as with
/// the full budget (the first attempts draw the same seeds), so capping only turns the rare
/// late successes into infeasible candidates.
pub const EVALUATION_IK_ATTEMPTS: usize = 16;

/// Iteration budget of one IK attempt while pricing (refinement keeps the solver's own).
///
/// Attempts that fail cost most of the pricing's IK time: in the first `mc` decision on the
/// generated 15-occluder shelf (seed 0), 123 of 295 attempts failed and took 73 % of the
/// 4,899 iterations (29 on average, most ending at the stall test), while 95 % of the
/// attempts that converged did so within 17 iterations. With this budget and
/// [`EVALUATION_IK_STALL`] the same decision takes 3,437 iterations and prices every
/// skeleton exactly as before. Past the budget an attempt counts as failed and the next
/// seed is tried.
pub const EVALUATION_IK_ITERATIONS: usize = 20;

/// Iterations without a 1 % error decrease after which a pricing attempt is abandoned.
pub const EVALUATION_IK_STALL: usize = 6;

/// Filter refusals after which a pricing solve gives up ([`IkConfig::max_rejections`]).
///
/// On the cluttered shelf most of the pricing's IK time went into solves that converged
/// again and again to postures that collide: over six solves of the 20-shelf acceptance
/// (seeds 0–3, 7 and 19, `mc`), the 363 pricing solves that failed took 58 % of the pricing
/// iterations, most after several refusals, each of which also costs a collision check and
/// an approach solve. Of the 3,072 that succeeded, 5 did so after six or more refusals.
///
/// With six, failing solves still took half of the pricing's IK iterations. Over the
/// decisions of eight acceptance solves (seeds 0–3, 7, 11, 15, 19), giving up at the fourth
/// refusal instead saves 15.5 % of the iterations (main and approach descents together), and
/// 22 of the 3,401 successful pricing solves (0.65 %) needed a fourth or fifth refusal
/// first; giving up at the third would save 22 % and lose 41.
pub const EVALUATION_IK_REJECTIONS: usize = 4;

/// Non-unit geometric costs: ĉ_effort for manipulation, ĉ_view for detection, each priced in
/// the state the skeleton's earlier actions leave. With `visibility` off this is the
/// paper's `effort` evaluator (λ_vis = 0); with it on, `mc`.
#[derive(Debug, Clone, Copy)]
pub struct GeometricEvaluator {
    visibility: bool,
    ik_attempts: usize,
}

impl GeometricEvaluator {
    /// Effort plus visibility (`mc`).
    pub fn effort_and_visibility() -> Self {
        GeometricEvaluator {
            visibility: true,
            ik_attempts: EVALUATION_IK_ATTEMPTS,
        }
    }

    /// Effort only (`effort`): λ_vis is taken as 0.
    pub fn effort_only() -> Self {
        GeometricEvaluator {
            visibility: false,
            ik_attempts: EVALUATION_IK_ATTEMPTS,
        }
    }

    /// At most `attempts` IK restarts per solve while pricing (at least 1; never more than
    /// the robot's own solver allows). `usize::MAX` keeps the robot's budget.
    pub fn with_ik_attempts(mut self, attempts: usize) -> Self {
        self.ik_attempts = attempts.max(1);
        self
    }
}

impl SkeletonEvaluator for GeometricEvaluator {
    fn name(&self) -> &str {
        if self.visibility { "mc" } else { "effort" }
    }

    fn evaluate(
        &self,
        skeletons: &[Skeleton],
        problem: &EvaluationProblem<'_>,
    ) -> Vec<SkeletonEstimate> {
        let mut params = problem.params.clone();
        if !self.visibility {
            params.lambda_vis = 0.0;
        }
        let terms = cost_terms(problem.domain);
        let stepper = Stepper::new(problem, &params, &terms);
        let mut root = Hypothesis::initial(problem);
        let ik = *root.robot.ik.config();
        let pricing = IkConfig {
            max_attempts: ik.max_attempts.min(self.ik_attempts),
            max_iterations: ik.max_iterations.min(EVALUATION_IK_ITERATIONS),
            stall_iterations: ik.stall_iterations.min(EVALUATION_IK_STALL),
            max_rejections: ik.max_rejections.min(EVALUATION_IK_REJECTIONS),
            ..ik
        };
        if pricing != ik {
            root.robot.ik = root.robot.ik.clone().with_config(pricing);
        }
        let members: Vec<usize> = (0..skeletons.len()).collect();
        let mut priced = price_prefix_tree(&stepper, skeletons, &root, 0, PREFIX_SALT, &members);
        // Every member comes back exactly once.
        priced.sort_by_key(|(index, _)| *index);
        priced.into_iter().map(|(_, estimate)| estimate).collect()
    }
}

/// The salt of the empty prefix; each action's id is folded in (FNV-1a over the ids), so a
/// prefix's streams draw the same values whichever skeletons share it.
const PREFIX_SALT: u64 = 0xcbf2_9ce4_8422_2325;

fn extend_salt(salt: u64, action: ActionId) -> u64 {
    (salt ^ u64::from(action.0)).wrapping_mul(0x0100_0000_01b3)
}

/// Prices the skeletons `members` (indices into `skeletons`), which share their first
/// `depth` actions and reach `h` after them: each distinct next action is priced once for
/// every skeleton that takes it, and the branches, which share nothing, run in parallel.
/// Returns each member's estimate.
fn price_prefix_tree(
    stepper: &Stepper<'_, '_>,
    skeletons: &[Skeleton],
    h: &Hypothesis,
    depth: usize,
    salt: u64,
    members: &[usize],
) -> Vec<(usize, SkeletonEstimate)> {
    let mut done = Vec::new();
    // Branches in the order their first skeleton comes, each with its members in order.
    let mut branches: Vec<(ActionId, Vec<usize>)> = Vec::new();
    for &m in members {
        match skeletons[m].actions.get(depth) {
            None => done.push((
                m,
                SkeletonEstimate {
                    total: h.total,
                    actions: h.estimates.clone(),
                    bindings: h.bindings.clone(),
                },
            )),
            Some(action) => match branches.iter_mut().find(|(id, _)| *id == action.id) {
                Some((_, group)) => group.push(m),
                None => branches.push((action.id, vec![m])),
            },
        }
    }
    let priced: Vec<Vec<(usize, SkeletonEstimate)>> = branches
        .par_iter()
        .map(|(id, group)| {
            let action = &skeletons[group[0]].actions[depth];
            let salt = extend_salt(salt, *id);
            let next = stepper.step(h, action, salt);
            price_prefix_tree(stepper, skeletons, &next, depth + 1, salt, group)
        })
        .collect();
    done.extend(priced.into_iter().flatten());
    done
}

/// Skeleton indices best first, as refinement takes them: feasible before infeasible, then
/// by estimated cost, then in search order.
pub fn feasible_first(estimates: &[SkeletonEstimate]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..estimates.len()).collect();
    order.sort_by(|&a, &b| {
        let (ea, eb) = (&estimates[a], &estimates[b]);
        eb.feasible()
            .cmp(&ea.feasible())
            .then(ea.total.total_cmp(&eb.total))
            .then(a.cmp(&b))
    });
    order
}

/// The index of the cheapest estimate (ties: the earlier, i.e. shorter, skeleton).
pub fn cheapest(estimates: &[SkeletonEstimate]) -> Option<usize> {
    estimates
        .iter()
        .enumerate()
        .min_by(|(i, a), (j, b)| a.total.total_cmp(&b.total).then(i.cmp(j)))
        .map(|(i, _)| i)
}
