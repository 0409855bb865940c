//! What an action asks of the executor once its arm motion is done, read off the domain's
//! own effects rather than its action names: an action that makes the `holding` fluent true
//! closes the gripper, one that makes it false opens it, and one bound to a viewpoint
//! captures an image.

use crate::streams::{Grasp, Value, ViewpointValue};
use crate::task::{GroundAction, GroundTask};

/// The fluent the domain uses for what the hand holds (shared with `plan-motion`).
pub const HOLDING_FLUENT: &str = "holding";

/// The executor command that follows an action's motion.
#[derive(Clone, Debug, PartialEq)]
pub enum ExecutionPrimitive {
    /// Capture an image from `viewpoint` and test for the target `object`.
    Sense {
        /// The object looked for (the action's first argument).
        object: String,
        /// Where the camera is put.
        viewpoint: ViewpointValue,
    },
    /// Close the gripper on `object` with `grasp`.
    Grasp {
        /// The object picked.
        object: String,
        /// The grasp, when the action binds one.
        grasp: Option<Grasp>,
    },
    /// Open the gripper, leaving `object` where the motion put it.
    Release {
        /// The object placed.
        object: String,
    },
    /// Nothing beyond the motion.
    Move,
}

impl ExecutionPrimitive {
    /// The primitive of `action` whose arguments have the values `values` (same order).
    pub fn of(task: &GroundTask, action: &GroundAction, values: &[Option<Value>]) -> Self {
        for effect in &action.effects {
            let holding = |ids: &[crate::task::AtomId]| {
                ids.iter()
                    .filter_map(|a| task.atoms.get(a.index()))
                    .find(|atom| atom.predicate == HOLDING_FLUENT)
                    .and_then(|atom| atom.args.first().cloned())
            };
            if let Some(object) = holding(&effect.add) {
                let grasp = values.iter().flatten().find_map(|v| match v {
                    Value::Grasp(g) => Some(g.clone()),
                    _ => None,
                });
                return ExecutionPrimitive::Grasp { object, grasp };
            }
            if let Some(object) = holding(&effect.del) {
                return ExecutionPrimitive::Release { object };
            }
        }
        if let Some(viewpoint) = values
            .iter()
            .flatten()
            .find_map(|v| v.as_viewpoint().cloned())
        {
            return ExecutionPrimitive::Sense {
                object: action.args.first().cloned().unwrap_or_default(),
                viewpoint,
            };
        }
        ExecutionPrimitive::Move
    }

    /// A short name for narration.
    pub fn label(&self) -> &'static str {
        match self {
            ExecutionPrimitive::Sense { .. } => "sense",
            ExecutionPrimitive::Grasp { .. } => "grasp",
            ExecutionPrimitive::Release { .. } => "release",
            ExecutionPrimitive::Move => "move",
        }
    }
}
