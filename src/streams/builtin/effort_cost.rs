//! `effort-cost` (bound to the domain's `effort`): the paper's normalised joint displacement
//! d̄_opt(q_current, q) from the current configuration to `q` (Sec. IV-F).
//!
//! d̄_opt(q, q′) = sqrt(1/D Σ_j ((q_j − q′_j) / (q_j^max − q_j^min))²) over the D joints of
//! the arm: the joints of the kinematic chain from the robot's root to its tool link (for the
//! Panda, joints 1–7, D = 7). The finger joint is not included: it hangs off the hand, not on
//! the chain that moves the tool, its travel is set by the grasp width rather than by where
//! the action happens, and counting it would make a pick cost more than a place at the same
//! arm configuration. The formula is [`crate::evaluate::normalized_joint_distance`].

use super::inputs;
use crate::evaluate::{CostTermError, normalized_joint_distance};
use crate::streams::context::{RobotContext, StreamContext};
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{Stream, StreamInstance};
use crate::streams::value::Value;

/// The built-in's name.
pub const NAME: &str = "effort-cost";

/// d̄_opt from the current configuration.
#[derive(Debug, Clone, Copy, Default)]
pub struct EffortCost;

impl EffortCost {
    /// d̄_opt(q_current, q) over the arm joints of `robot`, for a full configuration `q`.
    pub fn effort(robot: &RobotContext, q: &[f64]) -> Result<f64, StreamError> {
        let chain = robot.ik.chain();
        let arm = |full: &[f64]| -> Vec<f64> {
            chain
                .variables()
                .iter()
                .map(|&v| full.get(v).copied().unwrap_or(f64::NAN))
                .collect()
        };
        normalized_joint_distance(&arm(&robot.conf), &arm(q), chain.limits()).map_err(|e| match e {
            CostTermError::NonFiniteJoint { joint } => {
                StreamError::bad_input(NAME, 0, format!("arm joint {joint} is not finite"))
            }
            _ => StreamError::MissingContext {
                stream: NAME.into(),
                what: "a robot whose arm joints have finite, non-empty ranges",
            },
        })
    }
}

struct EffortInstance {
    inputs: Option<Vec<Value>>,
}

impl StreamInstance for EffortInstance {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        let Some(inputs) = self.inputs.take() else {
            return Ok(None);
        };
        let robot = inputs::robot(NAME, ctx)?;
        let q = inputs::conf(NAME, &inputs, 0, robot)?;
        Ok(Some(StreamOutput::cost(EffortCost::effort(robot, q)?)))
    }
}

impl Stream for EffortCost {
    fn name(&self) -> &str {
        NAME
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Cost
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(1, 0)
    }

    fn description(&self) -> &str {
        "d_opt: range-normalised RMS arm-joint displacement from the current configuration"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        _ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        Ok(Box::new(EffortInstance {
            inputs: Some(inputs.to_vec()),
        }))
    }
}
