//! Admissible goal-distance estimates: blind, h_max and LM-cut, all over the
//! [`RelaxedTask`]. `f64::INFINITY` marks a state from which the goal is unreachable even
//! in the relaxation (a dead end).

use std::fmt;

use super::lmcut::LandmarkCut;
use super::relaxed::RelaxedTask;
use super::successors::action_cost;
use crate::task::{GroundTask, StateBits};

/// Which estimate guides the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeuristicKind {
    /// Zero everywhere (uniform-cost search); never detects dead ends.
    Blind,
    /// The costliest precondition chain in the relaxation; handles conditional effects and
    /// axioms.
    HMax,
    /// Landmark-cut. With conditional effects a cut charges each of its actions once (a cost
    /// partition over actions) and the result is maxed with h_max.
    LmCut,
}

impl HeuristicKind {
    /// The most informed single estimate for `task`: LM-cut, with or without conditional
    /// effects. (`HeuristicChoice::Auto` races A* under it against blind A*, which wins on
    /// tasks where LM-cut costs more per state than it prunes.)
    pub fn automatic(_task: &GroundTask) -> Self {
        HeuristicKind::LmCut
    }

    /// The name used in statistics (`blind`, `hmax`, `lmcut`).
    pub fn name(self) -> &'static str {
        match self {
            HeuristicKind::Blind => "blind",
            HeuristicKind::HMax => "hmax",
            HeuristicKind::LmCut => "lmcut",
        }
    }
}

impl fmt::Display for HeuristicKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Scale applied to costs that are not all integers: relaxed costs are rounded down after
/// scaling, which keeps every estimate admissible.
const FRACTIONAL_COST_SCALE: f64 = 1024.0;

/// Largest integer cost handled exactly.
const MAX_EXACT_COST: f64 = (1u64 << 40) as f64;

/// A heuristic with its scratch buffers (evaluation allocates nothing).
#[derive(Debug)]
pub struct Heuristic {
    kind: HeuristicKind,
    /// The relaxed-exploration engine; `None` for blind search.
    engine: Option<LandmarkCut>,
    /// `(atom, fact)` for atoms whose negation is tracked in the relaxation.
    negated: Vec<(u32, u32)>,
    true_fact: u32,
    /// Relaxed costs are integers: real cost × `scale`, rounded down.
    scale: f64,
    state_facts: Vec<u32>,
}

impl Heuristic {
    /// The heuristic `kind` for `task`.
    pub fn new(task: &GroundTask, kind: HeuristicKind) -> Self {
        if kind == HeuristicKind::Blind {
            return Heuristic {
                kind,
                engine: None,
                negated: Vec::new(),
                true_fact: 0,
                scale: 1.0,
                state_facts: Vec::new(),
            };
        }
        let relaxed = RelaxedTask::new(task);
        let costs: Vec<f64> = task.actions.iter().map(|a| action_cost(task, a)).collect();
        let integral = costs
            .iter()
            .all(|&c| c.fract() == 0.0 && (0.0..=MAX_EXACT_COST).contains(&c));
        let scale = if integral { 1.0 } else { FRACTIONAL_COST_SCALE };
        let scaled: Vec<u64> = costs
            .iter()
            .map(|&c| (c * scale).floor().clamp(0.0, MAX_EXACT_COST) as u64)
            .collect();
        Heuristic {
            kind,
            engine: Some(LandmarkCut::new(&relaxed, &scaled)),
            negated: relaxed.negated.clone(),
            true_fact: relaxed.true_fact(),
            scale,
            state_facts: Vec::new(),
        }
    }

    /// The estimate in use.
    pub fn kind(&self) -> HeuristicKind {
        self.kind
    }

    /// Index entries the relaxed explorations have scanned so far (0 for blind search): a
    /// deterministic measure of evaluation time.
    pub(crate) fn work(&self) -> u64 {
        self.engine.as_ref().map_or(0, LandmarkCut::work)
    }

    /// The estimated cost from `state` (derived atoms completed) to the goal;
    /// `f64::INFINITY` when the relaxation cannot reach it.
    pub fn evaluate(&mut self, state: &StateBits) -> f64 {
        let Some(engine) = self.engine.as_mut() else {
            return 0.0;
        };
        self.state_facts.clear();
        self.state_facts.extend(state.iter().map(|a| a as u32));
        for &(atom, fact) in &self.negated {
            if !state.contains(atom as usize) {
                self.state_facts.push(fact);
            }
        }
        self.state_facts.push(self.true_fact);
        let h = match self.kind {
            HeuristicKind::Blind => Some(0),
            HeuristicKind::HMax => engine.hmax(&self.state_facts),
            HeuristicKind::LmCut => engine.lmcut(&self.state_facts),
        };
        match h {
            None => f64::INFINITY,
            Some(h) if self.scale == 1.0 => h as f64,
            Some(h) => h as f64 / self.scale,
        }
    }
}
