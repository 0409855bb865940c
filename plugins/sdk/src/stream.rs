//! The `Stream` trait a plugin author implements, mirroring the host's.

use crate::batch::BatchOutputs;
use crate::context::Context;
use crate::value::{Grasp, Pose, Value};

/// What a stream produces for one input tuple.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StreamKind {
    /// Many output tuples, drawn lazily (grasps, placements, viewpoints).
    Sampler,
    /// Exactly one output tuple, or failure (inverse kinematics, motion planning).
    Function,
    /// No outputs: holds (one empty output) or not (exhausted at once).
    Test,
    /// A cost: one empty output carrying a finite, non-negative number.
    Cost,
}

impl StreamKind {
    /// The wire code.
    pub fn code(self) -> u32 {
        match self {
            StreamKind::Sampler => crate::abi::KIND_SAMPLER,
            StreamKind::Function => crate::abi::KIND_FUNCTION,
            StreamKind::Test => crate::abi::KIND_TEST,
            StreamKind::Cost => crate::abi::KIND_COST,
        }
    }

    /// The kind of a wire code.
    pub fn from_code(code: u32) -> Option<StreamKind> {
        Some(match code {
            crate::abi::KIND_SAMPLER => StreamKind::Sampler,
            crate::abi::KIND_FUNCTION => StreamKind::Function,
            crate::abi::KIND_TEST => StreamKind::Test,
            crate::abi::KIND_COST => StreamKind::Cost,
            _ => return None,
        })
    }

    /// Lower-case name, as the host writes it.
    pub fn name(self) -> &'static str {
        match self {
            StreamKind::Sampler => "sampler",
            StreamKind::Function => "function",
            StreamKind::Test => "test",
            StreamKind::Cost => "cost",
        }
    }
}

/// How many inputs and outputs a stream takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamArity {
    /// Number of input values.
    pub inputs: usize,
    /// Number of output values per tuple (0 for tests and costs).
    pub outputs: usize,
}

impl StreamArity {
    /// `inputs` in, `outputs` out.
    pub const fn new(inputs: usize, outputs: usize) -> Self {
        StreamArity { inputs, outputs }
    }
}

/// One output tuple (samplers, functions), an empty tuple (a test that holds) or a cost.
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

/// Why a stream call did not produce an output. The host reports each with the plugin's file
/// and the stream's name.
#[derive(Debug, Clone, PartialEq)]
pub enum StreamError {
    /// The stream ran and found nothing: an ordinary outcome, not a bug.
    Failed(String),
    /// Input `index` is not what the stream takes.
    BadInput {
        /// Position among the inputs.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The stream is broken (an invariant failed); the host counts it as misbehaviour.
    Internal(String),
}

impl StreamError {
    /// A [`StreamError::Failed`].
    pub fn failed(reason: impl Into<String>) -> Self {
        StreamError::Failed(reason.into())
    }

    /// A [`StreamError::BadInput`].
    pub fn bad_input(index: usize, reason: impl Into<String>) -> Self {
        StreamError::BadInput {
            index,
            reason: reason.into(),
        }
    }

    /// The wire status.
    pub fn status(&self) -> crate::abi::Status {
        match self {
            StreamError::Failed(_) => crate::abi::STATUS_FAILED,
            StreamError::BadInput { .. } => crate::abi::STATUS_BAD_INPUT,
            StreamError::Internal(_) => crate::abi::STATUS_INTERNAL,
        }
    }
}

impl std::fmt::Display for StreamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StreamError::Failed(reason) | StreamError::Internal(reason) => f.write_str(reason),
            StreamError::BadInput { index, reason } => write!(f, "input {index} {reason}"),
        }
    }
}

impl std::error::Error for StreamError {}

/// One instance of a stream: its inputs are fixed, and each [`StreamInstance::next`] draws the
/// next output. `Ok(None)` means exhausted.
///
/// Unlike the host's trait, `next` gets no context: an instance sees the context it was
/// created with, and copies from it what it needs in [`Stream::instantiate`].
pub trait StreamInstance: Send {
    /// The next output, `Ok(None)` when there is none.
    fn next(&mut self) -> Result<Option<StreamOutput>, StreamError>;
}

/// A stream implementation exported by a plugin.
///
/// It must be deterministic given the context's seed and its inputs, and safe to call from
/// several threads at once (the host may call it in parallel).
pub trait Stream: Send + Sync {
    /// The name a run config binds: `{ plugin = "…", stream = "NAME" }`.
    fn name(&self) -> &str;

    /// What it produces.
    fn kind(&self) -> StreamKind;

    /// How many inputs and outputs it takes; the host checks this against the stream file.
    fn arity(&self) -> StreamArity;

    /// One line saying what it does, for `imagine-tamp streams`.
    fn description(&self) -> &str {
        ""
    }

    /// An instance for `inputs` (already checked against [`Stream::arity`] by the SDK).
    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &Context<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError>;

    /// Up to `max_outputs` outputs for one input tuple, each handed to `emit` as it is drawn:
    /// what the host's one-tuple calls (a function, test or cost priced one at a time) cross
    /// the ABI for. An error `emit` returns (the host refused an output) ends the call.
    ///
    /// The default draws from one instance. Override it when the answer is one computation
    /// (no instance to allocate); it must give what [`Stream::evaluate_batch`] gives for a
    /// batch of this one tuple.
    fn call(
        &self,
        inputs: &[Value],
        ctx: &Context<'_>,
        max_outputs: usize,
        emit: &mut dyn FnMut(StreamOutput) -> Result<(), StreamError>,
    ) -> Result<(), StreamError> {
        let mut instance = self.instantiate(inputs, ctx)?;
        for _ in 0..max_outputs {
            match instance.next()? {
                Some(output) => emit(output)?,
                None => break,
            }
        }
        Ok(())
    }

    /// Evaluates many input tuples at once, at most `max_outputs` outputs each, writing each
    /// tuple's outputs to `out` and closing it ([`BatchOutputs::end_tuple`]), in order; an
    /// error returned here fails the whole batch.
    ///
    /// The default answers each tuple with [`Stream::call`]; the host crosses the ABI once
    /// for the whole batch either way. Override it to share work between tuples.
    fn evaluate_batch(
        &self,
        inputs: &[Vec<Value>],
        ctx: &Context<'_>,
        max_outputs: usize,
        out: &mut BatchOutputs<'_>,
    ) -> Result<(), StreamError> {
        for tuple in inputs {
            let result = self.call(tuple, ctx, max_outputs, &mut |output| out.output(output));
            out.end_tuple(result)?;
        }
        Ok(())
    }
}

/// An instance that yields one precomputed answer, then is exhausted: what functions, tests
/// and costs usually return from [`Stream::instantiate`].
///
/// ```
/// use imagine_tamp_plugin_sdk::{Once, StreamInstance, StreamOutput};
/// let mut instance = Once::new(Some(StreamOutput::cost(1.5)));
/// assert_eq!(instance.next(), Ok(Some(StreamOutput::cost(1.5))));
/// assert_eq!(instance.next(), Ok(None));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Once(Option<StreamOutput>);

impl Once {
    /// Yields `output` (if any) once.
    pub fn new(output: Option<StreamOutput>) -> Self {
        Once(output)
    }

    /// Boxed, as [`Stream::instantiate`] returns it.
    pub fn boxed<'s>(output: Option<StreamOutput>) -> Box<dyn StreamInstance + 's> {
        Box::new(Once(output))
    }
}

impl StreamInstance for Once {
    fn next(&mut self) -> Result<Option<StreamOutput>, StreamError> {
        Ok(self.0.take())
    }
}

/// Typed access to a stream's inputs, with [`StreamError::BadInput`] for the wrong kind.
///
/// ```
/// use imagine_tamp_plugin_sdk::{Inputs, Value};
/// let inputs = [Value::Symbol("box".into()), Value::Conf(vec![0.0, 1.0])];
/// assert_eq!(inputs.symbol(0), Ok("box"));
/// assert_eq!(inputs.conf(1).map(<[f64]>::len), Ok(2));
/// assert!(inputs.number(1).is_err());
/// assert!(inputs.pose(5).is_err());
/// ```
pub trait Inputs {
    /// Input `i` as a symbol's name.
    fn symbol(&self, i: usize) -> Result<&str, StreamError>;
    /// Input `i` as a pose.
    fn pose(&self, i: usize) -> Result<&Pose, StreamError>;
    /// Input `i` as a grasp.
    fn grasp(&self, i: usize) -> Result<&Grasp, StreamError>;
    /// Input `i` as a configuration.
    fn conf(&self, i: usize) -> Result<&[f64], StreamError>;
    /// Input `i` as a number.
    fn number(&self, i: usize) -> Result<f64, StreamError>;
}

fn expect<'v, T>(
    inputs: &'v [Value],
    i: usize,
    what: &str,
    get: impl FnOnce(&'v Value) -> Option<T>,
) -> Result<T, StreamError> {
    let value = inputs
        .get(i)
        .ok_or_else(|| StreamError::bad_input(i, format!("is missing ({} given)", inputs.len())))?;
    get(value).ok_or_else(|| {
        StreamError::bad_input(
            i,
            format!("should be a {what}, got a {}", value.kind_name()),
        )
    })
}

impl Inputs for [Value] {
    fn symbol(&self, i: usize) -> Result<&str, StreamError> {
        expect(self, i, "symbol", Value::as_symbol)
    }

    fn pose(&self, i: usize) -> Result<&Pose, StreamError> {
        expect(self, i, "pose", Value::as_pose)
    }

    fn grasp(&self, i: usize) -> Result<&Grasp, StreamError> {
        expect(self, i, "grasp", Value::as_grasp)
    }

    fn conf(&self, i: usize) -> Result<&[f64], StreamError> {
        expect(self, i, "configuration", Value::as_conf)
    }

    fn number(&self, i: usize) -> Result<f64, StreamError> {
        expect(self, i, "number", Value::as_number)
    }
}
