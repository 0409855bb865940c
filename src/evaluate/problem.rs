//! Everything skeleton evaluation reads: the grounded task, its placeholders, the bound
//! streams, the determinized scene and the robot.

use hashbrown::{HashMap, HashSet};

use super::estimate::CostTerm;

use crate::geometry::Scene;
use crate::pddl::ast::{CostExpr, Domain, EffectKind, Term};
use crate::streams::{RobotContext, StreamParams, StreamSet, ValueTable};
use crate::task::GroundTask;
use crate::task::optimistic::Placeholder;

/// One planning iteration's inputs to evaluation.
pub struct EvaluationProblem<'a> {
    /// The domain (for its cost terms).
    pub domain: &'a Domain,
    /// The grounded optimistic task the skeletons come from.
    pub task: &'a GroundTask,
    /// The placeholders of the optimistic problem and the stream instances producing them.
    pub placeholders: &'a [Placeholder],
    /// Bound streams.
    pub streams: &'a StreamSet,
    /// Values of the problem's real objects (pose objects, viewpoints, ...).
    pub values: &'a ValueTable,
    /// The determinized scene: imagined geometry with the ghost target.
    pub scene: &'a Scene,
    /// The robot at its current configuration.
    pub robot: &'a RobotContext,
    /// Stream parameters (λ_vis, λ_effort, σ_pix, d_max, ...).
    pub params: &'a StreamParams,
    /// The fluent that says where an object rests, `(at-pose ?o ?p)` by default.
    pub pose_fluent: &'a str,
    /// |Θ(a)|: candidate parameters sampled per action.
    pub samples_per_action: usize,
    /// Seed of every sample.
    pub seed: u64,
}

/// The fluent that says where an object rests, read off the task rather than its name: the
/// predicate of a two-argument atom that some action adds or deletes and whose second
/// argument stands for a pose in `values` (`(at-pose box p-box)`). `None` when the problem
/// binds no pose.
pub fn infer_pose_fluent(task: &GroundTask, values: &ValueTable) -> Option<String> {
    let mut changed = vec![false; task.atoms.len()];
    for action in &task.actions {
        for effect in &action.effects {
            for a in effect.add.iter().chain(&effect.del) {
                if let Some(slot) = changed.get_mut(a.index()) {
                    *slot = true;
                }
            }
        }
    }
    task.atoms
        .iter()
        .zip(&changed)
        .find(|(atom, changed)| {
            **changed
                && !atom.derived
                && atom.args.len() == 2
                && matches!(
                    values.get(&atom.args[1]),
                    Some(crate::streams::Value::Pose(_))
                )
        })
        .map(|(atom, _)| atom.predicate.clone())
}

/// Which of the paper's terms the stream bound to cost function `function` computes.
pub(crate) fn cost_kind(streams: &StreamSet, function: &str) -> CostTerm {
    streams
        .id(function)
        .and_then(|id| streams.get(id))
        .map_or(CostTerm::Constant, |b| match b.implementation.name() {
            "effort-cost" => CostTerm::Effort,
            "visibility-cost" => CostTerm::View,
            _ => CostTerm::Other,
        })
}

/// The action schemas that observe as far as pricing can tell: those whose cost is a
/// visibility cost (a `detect` priced by how well its viewpoint shows the target).
pub fn observing_schemas(domain: &Domain, streams: &StreamSet) -> HashSet<String> {
    cost_terms(domain)
        .into_iter()
        .filter(|(_, (f, _))| cost_kind(streams, f) == CostTerm::View)
        .map(|(schema, _)| schema)
        .collect()
}

/// Where an action's cost function takes its arguments from.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum CostArg {
    /// The action's parameter at this position.
    Param(usize),
    /// A constant object.
    Object(String),
}

/// The cost function term of each action schema that has one.
pub(crate) fn cost_terms(domain: &Domain) -> HashMap<String, (String, Vec<CostArg>)> {
    let mut out = HashMap::new();
    for action in &domain.actions {
        let mut stack = vec![&action.effect];
        while let Some(e) = stack.pop() {
            match &e.kind {
                EffectKind::And(parts) => stack.extend(parts),
                EffectKind::IncreaseCost(CostExpr::Function(f)) => {
                    let args = f
                        .args
                        .iter()
                        .map(|t| match t {
                            Term::Variable(v) => action
                                .params
                                .iter()
                                .position(|p| p.var.text == v.text)
                                .map_or_else(|| CostArg::Object(v.text.clone()), CostArg::Param),
                            Term::Constant(c) => CostArg::Object(c.text.clone()),
                        })
                        .collect();
                    out.insert(action.name.text.clone(), (f.name.text.clone(), args));
                }
                _ => {}
            }
        }
    }
    out
}
