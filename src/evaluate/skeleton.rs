//! A candidate plan skeleton: a ground action sequence whose continuous arguments may still
//! be optimistic placeholders.

use crate::search::Plan;
use crate::task::{ActionId, GroundTask};

/// One action of a skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct SkeletonAction {
    /// The ground action in the task.
    pub id: ActionId,
    /// Schema name.
    pub schema: String,
    /// Arguments: objects and placeholders (`#g0`).
    pub args: Vec<String>,
}

impl SkeletonAction {
    /// The action in PDDL syntax.
    pub fn pddl(&self) -> String {
        let mut s = format!("({}", self.schema);
        for a in &self.args {
            s.push(' ');
            s.push_str(a);
        }
        s.push(')');
        s
    }
}

/// A skeleton and its symbolic (search) cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    /// The actions, in order.
    pub actions: Vec<SkeletonAction>,
    /// The plan's cost in the search (optimistic values for stream costs).
    pub symbolic_cost: f64,
}

impl Skeleton {
    /// The skeleton of `plan` in `task`.
    pub fn from_plan(plan: &Plan, task: &GroundTask) -> Skeleton {
        Skeleton {
            actions: plan
                .actions
                .iter()
                .filter_map(|&id| {
                    task.actions.get(id.index()).map(|a| SkeletonAction {
                        id,
                        schema: a.schema.clone(),
                        args: a.args.clone(),
                    })
                })
                .collect(),
            symbolic_cost: plan.cost,
        }
    }

    /// Number of actions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// True for the empty skeleton.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// `a → b → c` with schema names only, for narration.
    pub fn outline(&self) -> String {
        self.actions
            .iter()
            .map(|a| format!("{}({})", a.schema, a.args.first().map_or("", |s| s)))
            .collect::<Vec<_>>()
            .join(" → ")
    }
}
