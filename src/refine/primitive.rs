//! What an action asks of the executor once its arm motion is done.
//!
//! No predicate or action name is fixed here. An action whose effects add a fact about a
//! grasp value closes the gripper on the plain object of that fact; one whose effects delete
//! such a fact opens it; one bound to a viewpoint captures an image. A run config can say
//! otherwise for any action (`[actions.NAME] primitive = "grasp"`, with `object = "?b"`),
//! which [`ActionPrimitives`] carries.

use std::collections::BTreeMap;

use crate::config::{ActionBinding, PrimitiveKind};
use crate::streams::{Grasp, Value, ViewpointValue};
use crate::task::{AtomId, GroundAction, GroundTask};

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

/// The primitives a run config names for some action schemas; the others are inferred.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ActionPrimitives {
    /// Schema name → primitive and the parameter naming its object (index and name).
    given: BTreeMap<String, (PrimitiveKind, Option<(usize, String)>)>,
}

impl ActionPrimitives {
    /// Infers every action's primitive from its effects and values.
    pub fn inferred() -> Self {
        Self::default()
    }

    /// The config's `[actions]` entries, checked against `domain`: an entry naming no
    /// action, or an `object` that is not a parameter of it, is an error naming the entry.
    pub fn from_config(
        actions: &BTreeMap<String, ActionBinding>,
        domain: &crate::pddl::ast::Domain,
    ) -> Result<Self, String> {
        let mut given = BTreeMap::new();
        for (name, binding) in actions {
            let Some(action) = domain.actions.iter().find(|a| a.name.text == *name) else {
                let names: Vec<&str> = domain.actions.iter().map(|a| a.name.as_str()).collect();
                return Err(format!(
                    "{}: `actions.{name}`: the domain `{}` has no action `{name}` (its actions: {})",
                    binding.location,
                    domain.name.text,
                    names.join(", ")
                ));
            };
            let object = match &binding.object {
                None => None,
                Some(param) => Some((
                    action
                        .params
                        .iter()
                        .position(|p| p.var.text == *param)
                        .ok_or_else(|| {
                            let params: Vec<&str> =
                                action.params.iter().map(|p| p.var.as_str()).collect();
                            format!(
                                "{}: `actions.{name}.object`: `{param}` is not a parameter of `{name}` (its parameters: {})",
                                binding.location,
                                params.join(" ")
                            )
                        })?,
                    param.clone(),
                )),
            };
            given.insert(name.clone(), (binding.primitive, object));
        }
        Ok(ActionPrimitives { given })
    }

    /// The primitive of `action` whose arguments have the values `values` (same order; `None`
    /// for a plain object).
    pub fn of(
        &self,
        task: &GroundTask,
        action: &GroundAction,
        values: &[Option<Value>],
    ) -> ExecutionPrimitive {
        let plain = |i: usize| matches!(values.get(i), Some(None | Some(Value::Symbol(_))));
        let first_plain = || {
            (0..action.args.len())
                .find(|&i| plain(i))
                .and_then(|i| action.args.get(i).cloned())
        };
        let grasp = || {
            values.iter().flatten().find_map(|v| match v {
                Value::Grasp(g) => Some(g.clone()),
                _ => None,
            })
        };
        let viewpoint = || {
            values
                .iter()
                .flatten()
                .find_map(|v| v.as_viewpoint().cloned())
        };
        if let Some((kind, object)) = self.given.get(&action.schema) {
            let object = object
                .as_ref()
                .and_then(|(i, _)| action.args.get(*i).cloned())
                .or_else(first_plain)
                .unwrap_or_default();
            return match kind {
                PrimitiveKind::Grasp => ExecutionPrimitive::Grasp {
                    object,
                    grasp: grasp(),
                },
                PrimitiveKind::Release => ExecutionPrimitive::Release { object },
                PrimitiveKind::Sense => match viewpoint() {
                    Some(viewpoint) => ExecutionPrimitive::Sense { object, viewpoint },
                    None => ExecutionPrimitive::Move,
                },
                PrimitiveKind::None => ExecutionPrimitive::Move,
            };
        }
        // The plain object of an effect fact that also names one of the action's grasps.
        let grasped = |ids: &[AtomId]| {
            ids.iter()
                .filter_map(|a| task.atoms.get(a.index()))
                .find_map(|atom| {
                    let position = |name: &String| action.args.iter().position(|a| a == name);
                    let names_grasp = atom.args.iter().any(|name| {
                        position(name)
                            .is_some_and(|i| matches!(values.get(i), Some(Some(Value::Grasp(_)))))
                    });
                    names_grasp
                        .then(|| {
                            atom.args
                                .iter()
                                .find(|name| position(name).is_some_and(plain))
                                .cloned()
                        })
                        .flatten()
                })
        };
        for effect in &action.effects {
            if let Some(object) = grasped(&effect.add) {
                return ExecutionPrimitive::Grasp {
                    object,
                    grasp: grasp(),
                };
            }
        }
        for effect in &action.effects {
            if let Some(object) = grasped(&effect.del) {
                return ExecutionPrimitive::Release { object };
            }
        }
        if let Some(viewpoint) = viewpoint() {
            return ExecutionPrimitive::Sense {
                object: action.args.first().cloned().unwrap_or_default(),
                viewpoint,
            };
        }
        ExecutionPrimitive::Move
    }
}

impl ActionPrimitives {
    /// Why the config's `object` of `schema` cannot be what its primitive acts on, given
    /// what each of the action's arguments is (`None` for a plain object, else the kind of
    /// value it stands for): it stands for a value.
    pub fn misbound_object(&self, schema: &str, kinds: &[Option<&str>]) -> Option<String> {
        let (_, Some((index, param))) = self.given.get(schema)? else {
            return None;
        };
        match kinds.get(*index) {
            Some(Some(kind)) => Some(format!(
                "`actions.{schema}.object`: `{param}` stands for a {kind}, not for an object of the scene"
            )),
            _ => None,
        }
    }
}

impl ExecutionPrimitive {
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
