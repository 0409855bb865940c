//! What a TAMP solve reports (`solve --json`).

use serde::Serialize;

use crate::refine::RefinementReport;
use crate::streams::NamedStreamStats;

/// One conjunct of the goal and whether it holds on the world at the end.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GoalAtomRecord {
    /// As written in the problem file.
    pub atom: String,
    /// Its truth on the final state, judged on the executor's poses.
    pub holds: bool,
}

/// A value a plan used and the stream instance that made it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StreamPlanStep {
    /// The placeholder the skeleton named it by (`#p0`).
    pub output: String,
    /// The stream that made it.
    pub stream: String,
    /// The instance's inputs.
    pub inputs: Vec<String>,
    /// The kind of value (`pose`, `grasp`, `configuration`, ...).
    pub kind: &'static str,
}

/// Wall time per phase, seconds, summed over the solve.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct PhaseTimes {
    /// Optimistic instantiation (tests on known values included).
    pub instantiation_s: f64,
    /// Grounding.
    pub grounding_s: f64,
    /// Top-K skeleton search.
    pub search_s: f64,
    /// Pricing the skeletons with the cost streams.
    pub pricing_s: f64,
    /// Binding and refinement (motions included).
    pub refinement_s: f64,
    /// Execution on the executor.
    pub execution_s: f64,
    /// Judging the goal on the world.
    pub judging_s: f64,
    /// The whole solve.
    pub total_s: f64,
}

impl PhaseTimes {
    /// Adds `part`'s planning phases (instantiation to refinement) to these.
    pub fn add(&mut self, part: &PhaseTimes) {
        self.instantiation_s += part.instantiation_s;
        self.grounding_s += part.grounding_s;
        self.search_s += part.search_s;
        self.pricing_s += part.pricing_s;
        self.refinement_s += part.refinement_s;
    }
}

/// One planning round of the focused algorithm.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RoundRecord {
    /// K of the search.
    pub k: usize,
    /// Deepest placeholder level of the instantiation.
    pub max_level: usize,
    /// Stream instances created.
    pub instances: usize,
    /// Skeletons found.
    pub skeletons: usize,
    /// How many of them the pricing found feasible.
    pub feasible: usize,
    /// The estimated cost of each feasible skeleton, cheapest first.
    pub feasible_costs: Vec<f64>,
    /// What refinement did.
    pub refinement: RefinementReport,
    /// Why the round ended without a plan (empty when it bound one).
    pub failure: String,
}

/// One replanning iteration: the rounds it took and what execution did.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TampIteration {
    /// 0 for the first plan.
    pub iteration: usize,
    /// The planning rounds.
    pub rounds: Vec<RoundRecord>,
    /// The refined plan, each action with its placeholders (see `stream_plan`).
    pub plan: Vec<String>,
    /// Its estimated cost under the method.
    pub estimated_cost: Option<f64>,
    /// Actions executed.
    pub executed: usize,
    /// What execution did.
    pub outcome: String,
}

/// The record of one solve.
#[derive(Clone, Debug, Serialize)]
pub struct TampRecord {
    /// The problem file.
    pub problem: String,
    /// The pricing method.
    pub method: String,
    /// The seed.
    pub seed: u64,
    /// The goal holds on the final world state and nothing the plan did not move moved
    /// more than [`super::UNMOVED_TOLERANCE`].
    pub success: bool,
    /// Why the solve ended.
    pub ended: String,
    /// The run was asked to stop (SIGINT or SIGTERM) before it ended on its own.
    pub interrupted: bool,
    /// Each goal conjunct on the final world state.
    pub goal_atoms: Vec<GoalAtomRecord>,
    /// The executed actions, in order, over all iterations.
    pub plan: Vec<String>,
    /// The stream instances that made the executed plan's values.
    pub stream_plan: Vec<StreamPlanStep>,
    /// Objects the plan did not act on that moved more than the tolerance, with how far (m).
    pub disturbed: Vec<(String, f64)>,
    /// Joint-space length of every executed motion, summed (radians).
    pub joint_travel_rad: f64,
    /// Duration of every executed motion, summed (seconds of robot time).
    pub motion_time_s: f64,
    /// Replans after the first plan.
    pub replans: usize,
    /// Skeletons refinement tried, over all rounds.
    pub skeletons_tried: usize,
    /// Times per phase.
    pub times: PhaseTimes,
    /// Every iteration.
    pub iterations: Vec<TampIteration>,
    /// Stream statistics.
    pub streams: Vec<NamedStreamStats>,
    /// Streams called that never produced.
    pub streams_never_succeeded: Vec<String>,
}
