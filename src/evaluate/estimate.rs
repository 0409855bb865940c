//! What an evaluator says about a skeleton: its total and per-action cost terms.

use serde::Serialize;

use crate::streams::ValueTable;

/// Which of the paper's terms priced an action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CostTerm {
    /// One per action (unit-cost ranking).
    Unit,
    /// ĉ_effort: min over sampled parameters of d̄_opt.
    Effort,
    /// ĉ_view: min over candidate viewpoints of c_view.
    View,
    /// A cost function of the user's domain other than the two above.
    Other,
    /// No cost term: the action's cost is its constant search cost.
    Constant,
}

/// One action's estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActionEstimate {
    /// The action in PDDL syntax.
    pub action: String,
    /// The term that priced it.
    pub term: CostTerm,
    /// Its cost.
    pub cost: f64,
    /// Candidate parameter tuples tried: |Θ| (`samples_per_action`), or one when the
    /// action's sampler hands out its outputs best first by the action's own cost (a detect's
    /// viewpoints by c_view), since the first is then the cheapest of any number drawn.
    pub candidates: usize,
    /// False when no candidate was feasible (the cost is then the infeasibility penalty).
    pub feasible: bool,
}

/// A skeleton's estimate Ĵ(π) = Σ ĉ(a_h).
#[derive(Debug, Clone, Default)]
pub struct SkeletonEstimate {
    /// Ĵ(π).
    pub total: f64,
    /// Per action, in order.
    pub actions: Vec<ActionEstimate>,
    /// The cheapest parameter found for each placeholder (refinement tries these first).
    pub bindings: ValueTable,
}

impl SkeletonEstimate {
    /// True when every action had a feasible candidate.
    pub fn feasible(&self) -> bool {
        self.actions.iter().all(|a| a.feasible)
    }
}
