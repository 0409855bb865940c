//! The planner's parameters, named as in the paper.

use serde::Serialize;

use crate::search::{HeuristicChoice, HeuristicKind};

/// How candidate skeletons are ranked (the paper's evaluators).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Unit cost: the shortest skeleton first.
    Uc,
    /// Effort only (λ_vis = 0).
    Effort,
    /// Effort plus visibility (the paper's Imagine-TAMP).
    Mc,
}

impl Method {
    /// Parses `uc`, `effort` or `mc`.
    pub fn parse(text: &str) -> Option<Method> {
        match text.to_ascii_lowercase().as_str() {
            "uc" => Some(Method::Uc),
            "effort" => Some(Method::Effort),
            "mc" => Some(Method::Mc),
            _ => None,
        }
    }

    /// The name configs and the CLI use.
    pub fn name(self) -> &'static str {
        match self {
            Method::Uc => "uc",
            Method::Effort => "effort",
            Method::Mc => "mc",
        }
    }
}

/// When two skeletons of one decision count as the same (`planner.distinct_skeletons`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DistinctSkeletons {
    /// Skeletons that do the same actions (in any order) before their first observation and
    /// make the same first observation are one skeleton (the first found): what a loop that
    /// replans at every observation executes of it is all that tells two apart. K then
    /// counts what to do before the next look — "look now", "remove A, then look", "remove A
    /// and B, then look" — however many removals the grasp needs afterwards. Skeletons that
    /// cannot observe are told apart by their sequences.
    #[serde(rename = "first-observation")]
    FirstObservation,
    /// Skeletons that only reorder the actions between two observations are one skeleton
    /// (the first found): K then counts observation strategies, so "remove A, remove B, look"
    /// is not crowded out by "remove B, remove A, look". Observations are the actions priced
    /// by a visibility cost; skeletons that cannot observe (none can, once the target is
    /// located) are told apart by their sequences.
    Observations,
    /// Every distinct action sequence is a skeleton of its own.
    Sequences,
}

impl DistinctSkeletons {
    /// The names configs use.
    pub const NAMES: [&'static str; 3] = ["first-observation", "observations", "sequences"];

    /// Parses `first-observation`, `observations` or `sequences`.
    pub fn parse(text: &str) -> Option<DistinctSkeletons> {
        match text {
            "first-observation" => Some(DistinctSkeletons::FirstObservation),
            "observations" => Some(DistinctSkeletons::Observations),
            "sequences" => Some(DistinctSkeletons::Sequences),
            _ => None,
        }
    }

    /// The name configs use.
    pub fn name(self) -> &'static str {
        match self {
            DistinctSkeletons::FirstObservation => "first-observation",
            DistinctSkeletons::Observations => "observations",
            DistinctSkeletons::Sequences => "sequences",
        }
    }
}

/// Everything the loop's decisions depend on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannerParams {
    /// Skeleton evaluator.
    pub method: Method,
    /// K: skeletons generated per decision.
    pub k: usize,
    /// The heuristic of the skeleton search. Blind A* by default: the loop offers at most
    /// six movable objects, where it finds the K skeletons with a quarter fewer instructions
    /// than A* under LM-cut (whose per-state cost the small state space does not repay);
    /// `auto` races the two, for larger domains.
    pub search_heuristic: HeuristicChoice,
    /// When two of the K skeletons count as one.
    pub distinct_skeletons: DistinctSkeletons,
    /// λ_vis: weight of visibility in c_view (the `effort` method forces 0).
    pub lambda_vis: f64,
    /// λ_effort: weight of reach effort in c_view.
    pub lambda_effort: f64,
    /// σ_pix: pixel scale of c_vis.
    pub sigma_pix: f64,
    /// d_max: workspace distance normalising viewpoint reach effort (m).
    pub d_max: f64,
    /// p_det: probability of detecting a visible target.
    pub p_det: f64,
    /// λ_sem: strength of semantic shaping.
    pub lambda_sem: f64,
    /// N: particles in the belief.
    pub particles: usize,
    /// Replans allowed before giving up.
    pub replan_budget: usize,
    /// Target pixels a detection needs.
    pub min_target_pixels: usize,
    /// Candidate parameters sampled per manipulation action when pricing it (|Θ(a)|).
    pub samples_per_action: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Support surfaces or placement regions the target is searched on (by name, e.g.
    /// `shelf.tier0`); empty: every support surface of the scene.
    pub search_supports: Vec<String>,
    /// Wall-clock budget of one TAMP solve (every phase, every replan), seconds.
    pub time_limit_s: f64,
    /// Deepest placeholder level optimistic instantiation starts from (the focused
    /// algorithm grows it when no skeleton binds).
    pub max_level: usize,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            method: Method::Mc,
            k: 10,
            search_heuristic: HeuristicChoice::Fixed(HeuristicKind::Blind),
            distinct_skeletons: DistinctSkeletons::FirstObservation,
            lambda_vis: 2.5,
            lambda_effort: 1.0,
            sigma_pix: 50.0,
            d_max: 1.5,
            p_det: 0.9,
            lambda_sem: 1.0,
            particles: 500,
            replan_budget: 20,
            min_target_pixels: 20,
            samples_per_action: 8,
            seed: 0,
            search_supports: Vec::new(),
            time_limit_s: 60.0,
            max_level: 2,
        }
    }
}
