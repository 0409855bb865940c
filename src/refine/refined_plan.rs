//! A skeleton with every parameter bound and every arm motion planned.

use serde::Serialize;

use super::primitive::ExecutionPrimitive;
use crate::evaluate::CostTerm;
use crate::robot::JointTrajectory;
use crate::streams::{Value, ValueTable};

/// One refined action: its motion and the executor command after it.
#[derive(Clone, Debug)]
pub struct RefinedAction {
    /// The ground action in PDDL syntax with placeholder names, e.g. `(pick soup_can p-soup_can #g0 #q0)`.
    pub pddl: String,
    /// The action schema.
    pub schema: String,
    /// Each argument's value (`None` for a plain object).
    pub values: Vec<Option<Value>>,
    /// What the executor does once the motion is done.
    pub primitive: ExecutionPrimitive,
    /// The arm motion to the action's configuration; `None` when the action needs none.
    pub motion: Option<JointTrajectory>,
    /// The action's cost under the refinement's pricing.
    pub cost: f64,
    /// Which term priced it.
    pub term: CostTerm,
}

/// A refined skeleton, ready to execute in order.
#[derive(Clone, Debug)]
pub struct RefinedPlan {
    /// Index of the skeleton in the ranking handed to refinement.
    pub skeleton: usize,
    /// Its actions.
    pub actions: Vec<RefinedAction>,
    /// The value of every placeholder the refined actions bound.
    pub bindings: ValueTable,
}

impl RefinedPlan {
    /// Total cost of the refined actions.
    pub fn cost(&self) -> f64 {
        self.actions.iter().map(|a| a.cost).sum()
    }

    /// A one-line outline such as `detect -> pick`.
    pub fn outline(&self) -> String {
        self.actions
            .iter()
            .map(|a| a.schema.as_str())
            .collect::<Vec<_>>()
            .join(" -> ")
    }
}

/// The serialisable summary of one refined action, for records.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RefinedActionRecord {
    /// The action in PDDL syntax.
    pub action: String,
    /// The executor primitive (`sense`, `grasp`, `release`, `move`).
    pub primitive: &'static str,
    /// Its cost and term.
    pub cost: f64,
    /// Which term priced it.
    pub term: CostTerm,
    /// Waypoints of its motion (0 without one).
    pub waypoints: usize,
    /// Duration of its motion, seconds.
    pub motion_s: f64,
}

impl From<&RefinedAction> for RefinedActionRecord {
    fn from(a: &RefinedAction) -> Self {
        RefinedActionRecord {
            action: a.pddl.clone(),
            primitive: a.primitive.label(),
            cost: a.cost,
            term: a.term,
            waypoints: a.motion.as_ref().map_or(0, |m| m.len()),
            motion_s: a.motion.as_ref().map_or(0.0, |m| m.duration()),
        }
    }
}
