//! One result of a stream: an output tuple, or a cost.

use super::value::Value;

/// One output tuple of a stream instance.
///
/// Samplers and functions fill `values` (one per declared output); a test that holds yields
/// an empty tuple; a cost stream yields an empty tuple with `cost` set. The certified facts
/// are not part of it: the runtime derives them from the declaration's `:certified`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StreamOutput {
    /// Output values, in `:outputs` order.
    pub values: Vec<Value>,
    /// The cost, for cost streams.
    pub cost: Option<f64>,
}

impl StreamOutput {
    /// An output tuple.
    pub fn values(values: Vec<Value>) -> Self {
        StreamOutput { values, cost: None }
    }

    /// A single output value.
    pub fn one(value: Value) -> Self {
        StreamOutput::values(vec![value])
    }

    /// The answer of a test that holds.
    pub fn holds() -> Self {
        StreamOutput::default()
    }

    /// A cost.
    pub fn cost(cost: f64) -> Self {
        StreamOutput {
            values: Vec::new(),
            cost: Some(cost),
        }
    }
}
