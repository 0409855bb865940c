//! The per-trial record (issue "the loop", item 10): what `solve --json` prints and what the
//! experiment tables aggregate.

use serde::Serialize;

use crate::belief::BeliefSummary;
use crate::evaluate::ActionEstimate;
use crate::refine::RefinementReport;
use crate::refine::refined_plan::RefinedActionRecord;
pub use crate::streams::NamedStreamStats;

/// One planning iteration: the belief, the decision, the refined plan and what happened.
#[derive(Clone, Debug, Serialize)]
pub struct IterationRecord {
    /// Iteration number, from 0.
    pub iteration: usize,
    /// The belief before deciding.
    pub belief: BeliefRecord,
    /// Where the ghost target stood, metres (world frame).
    pub ghost: [f64; 3],
    /// The objects offered as occluders.
    pub occluders: Vec<String>,
    /// Skeletons found by the search.
    pub skeletons_considered: usize,
    /// The chosen (refined) skeleton's outline, e.g. `pick -> place -> detect -> pick`.
    pub chosen: Option<String>,
    /// Its estimated total cost.
    pub estimated_cost: Option<f64>,
    /// The evaluator's per-action cost terms of the chosen skeleton.
    pub cost_terms: Vec<ActionEstimate>,
    /// The refined actions executed (up to the one that ended the iteration).
    pub executed: Vec<RefinedActionRecord>,
    /// Task-level decision time, seconds (problem, instantiation, search, evaluation).
    pub decision_time_s: f64,
    /// Refinement.
    pub refinement: RefinementReport,
    /// How the iteration ended.
    pub outcome: String,
}

/// A whole trial.
#[derive(Clone, Debug, Serialize)]
pub struct TrialRecord {
    /// The evaluator (`uc`, `effort`, `mc`).
    pub method: String,
    /// The semantic scorer.
    pub semantic: String,
    /// The seed.
    pub seed: u64,
    /// Target detected within the budget and, where the goal asks, grasped.
    pub success: bool,
    /// Target detected.
    pub detected: bool,
    /// Target grasped.
    pub grasped: bool,
    /// Replans: iterations after the first.
    pub replans: usize,
    /// Replans before the iteration whose capture detected the target (`None`: never
    /// detected by a capture).
    pub replans_to_detection: Option<usize>,
    /// Occluders moved before the capture that detected the target (`None`: never detected
    /// by a capture).
    #[serde(default)]
    pub removals_to_detection: Option<usize>,
    /// Occluders moved.
    pub occluders_removed: usize,
    /// Cumulative planar distance to sensing poses and manipulated objects, metres.
    pub trajectory_length_m: f64,
    /// Total task-level decision time, seconds.
    pub decision_time_s: f64,
    /// Median decision time, seconds.
    pub median_decision_time_s: f64,
    /// Total refinement time, seconds.
    pub refinement_time_s: f64,
    /// Skeletons considered over all decisions.
    pub skeletons_considered: usize,
    /// Skeletons refinement tried over all decisions.
    pub skeletons_tried: usize,
    /// Candidate bindings refinement tried over all decisions.
    pub candidates_tried: usize,
    /// Detections attempted.
    pub detections: usize,
    /// Why the trial ended.
    pub ended: String,
    /// The run was asked to stop (SIGINT or SIGTERM) before it ended on its own.
    pub interrupted: bool,
    /// Per iteration.
    pub iterations: Vec<IterationRecord>,
    /// Per stream: calls, successes, failures, time.
    pub streams: Vec<NamedStreamStats>,
    /// Streams that never succeeded (a hint when no plan was found).
    pub streams_never_succeeded: Vec<String>,
}

/// The belief at a glance (see [`BeliefSummary`]).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BeliefRecord {
    /// Number of particles.
    pub particles: usize,
    /// Effective sample size.
    pub effective_sample_size: f64,
    /// Entropy of the weights, nats.
    pub entropy: f64,
    /// `ln N`.
    pub max_entropy: f64,
    /// The heaviest cell's mean position.
    pub mode: Option<[f64; 3]>,
    /// Its mass.
    pub mode_mass: f64,
    /// Whether the target has been detected.
    pub detected: bool,
}

impl From<&BeliefSummary> for BeliefRecord {
    fn from(s: &BeliefSummary) -> Self {
        BeliefRecord {
            particles: s.particles,
            effective_sample_size: s.effective_sample_size,
            entropy: s.entropy,
            max_entropy: s.max_entropy,
            mode: s
                .top_mode
                .as_ref()
                .map(|m| [m.position.x, m.position.y, m.position.z]),
            mode_mass: s.top_mode.as_ref().map_or(0.0, |m| m.mass),
            detected: s.detected,
        }
    }
}

/// The median of `values` (0 for none).
pub fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[]), 0.0);
    }
}
