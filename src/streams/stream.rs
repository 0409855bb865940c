//! The `Stream` trait: a generator from bound inputs to output tuples.

use super::context::StreamContext;
use super::error::StreamError;
use super::kind::{StreamArity, StreamKind};
use super::output::StreamOutput;
use super::value::Value;

/// One instance of a stream: its inputs are fixed, and each [`StreamInstance::next`] draws the
/// next output tuple. `Ok(None)` means exhausted (a sampler with nothing more, a function
/// already answered, a test that does not hold).
pub trait StreamInstance: Send {
    /// The next output, `Ok(None)` when there is none.
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError>;
}

/// A stream implementation: built in, from a plugin, or a test double.
///
/// Implementations must be deterministic given the context's seed and their inputs, so the
/// same seed gives the same plan.
pub trait Stream: Send + Sync {
    /// The implementation's own name (e.g. `inverse-kinematics`), used in its errors.
    fn name(&self) -> &str;

    /// What it produces.
    fn kind(&self) -> StreamKind;

    /// How many inputs and outputs it takes.
    fn arity(&self) -> StreamArity;

    /// One line saying what it does, for `imagine-tamp streams`.
    fn description(&self) -> &str {
        ""
    }

    /// The name of a cost-function implementation by which this sampler hands out its
    /// outputs best first: applied to the sampler's inputs followed by an output's values, it
    /// never decreases from one output to the next (`sample-viewpoint` and `visibility-cost`,
    /// say). When that function prices an action, evaluation, which keeps only the cheapest
    /// candidate, draws the first output alone. `None` (the default) promises nothing.
    fn ranks_outputs_by(&self) -> Option<&str> {
        None
    }

    /// An instance for `inputs` (checked against [`Stream::arity`] by the runtime first).
    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError>;

    /// Up to `max_outputs` outputs for one input tuple, drawn in order.
    ///
    /// The default draws from one instance; an implementation that can answer in one go
    /// overrides it (a plugin crosses the ABI once instead of instantiating, drawing and
    /// destroying).
    fn call(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        draw(self.instantiate(inputs, ctx)?, ctx, max_outputs)
    }

    /// Evaluates many input tuples at once, at most `max_outputs` outputs each.
    ///
    /// The default answers each tuple in order with [`Stream::call`] (so a stream that
    /// answers calls without an instance answers batches the same way); batched
    /// implementations (IK, visibility, motion) override it to share work, and plugins to
    /// cross the ABI once.
    fn evaluate_batch(
        &self,
        inputs: &[Vec<Value>],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Vec<Result<Vec<StreamOutput>, StreamError>> {
        inputs
            .iter()
            .map(|tuple| self.call(tuple, ctx, max_outputs))
            .collect()
    }
}

/// Up to `max_outputs` outputs of `instance`, in order.
pub(crate) fn draw(
    mut instance: Box<dyn StreamInstance + '_>,
    ctx: &StreamContext<'_>,
    max_outputs: usize,
) -> Result<Vec<StreamOutput>, StreamError> {
    let mut outputs = Vec::new();
    while outputs.len() < max_outputs {
        match instance.next(ctx)? {
            Some(output) => outputs.push(output),
            None => break,
        }
    }
    Ok(outputs)
}

/// The signature of a one-shot evaluation: inputs and context to at most one output.
pub type EvalFn =
    dyn Fn(&[Value], &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> + Send + Sync;

/// A stream of kind function, test or cost from a closure answering at most once per input.
///
/// Handy for built-ins whose work is one computation, and for test doubles.
pub struct OneShotStream {
    name: String,
    kind: StreamKind,
    arity: StreamArity,
    description: String,
    eval: Box<EvalFn>,
}

impl OneShotStream {
    /// A stream called `name` of `kind` and `arity` evaluating `eval`.
    pub fn new(
        name: impl Into<String>,
        kind: StreamKind,
        arity: StreamArity,
        eval: impl Fn(&[Value], &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError>
        + Send
        + Sync
        + 'static,
    ) -> Self {
        OneShotStream {
            name: name.into(),
            kind,
            arity,
            description: String::new(),
            eval: Box::new(eval),
        }
    }

    /// The same stream with a description.
    pub fn with_description(mut self, description: impl Into<String>) -> Self {
        self.description = description.into();
        self
    }
}

struct OneShotInstance<'s> {
    stream: &'s OneShotStream,
    inputs: Option<Vec<Value>>,
}

impl StreamInstance for OneShotInstance<'_> {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        match self.inputs.take() {
            Some(inputs) => (self.stream.eval)(&inputs, ctx),
            None => Ok(None),
        }
    }
}

impl Stream for OneShotStream {
    fn name(&self) -> &str {
        &self.name
    }

    fn kind(&self) -> StreamKind {
        self.kind
    }

    fn arity(&self) -> StreamArity {
        self.arity
    }

    fn description(&self) -> &str {
        &self.description
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        _ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        Ok(Box::new(OneShotInstance {
            stream: self,
            inputs: Some(inputs.to_vec()),
        }))
    }
}
