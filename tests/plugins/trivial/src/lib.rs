//! The cheapest possible plugin streams, for measuring the cost of the plugin boundary: `echo`
//! gives back its one input through an instance, as most functions are written;
//! `echo-call` does the same in one `Stream::call`, the SDK's way for a function to skip the
//! instance.

use imagine_tamp_plugin_sdk::{
    Context, Once, Stream, StreamArity, StreamError, StreamInstance, StreamKind, StreamOutput,
    Value, export_plugin,
};

struct Echo;

impl Stream for Echo {
    fn name(&self) -> &str {
        "echo"
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Function
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(1, 1)
    }

    fn description(&self) -> &str {
        "gives back its input"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        _ctx: &Context<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        let value = inputs
            .first()
            .cloned()
            .ok_or_else(|| StreamError::bad_input(0, "is missing"))?;
        Ok(Once::boxed(Some(StreamOutput::one(value))))
    }
}

/// [`Echo`] answered in one computation: no instance to box per call.
struct EchoCall;

impl Stream for EchoCall {
    fn name(&self) -> &str {
        "echo-call"
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Function
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(1, 1)
    }

    fn description(&self) -> &str {
        "gives back its input, without an instance"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &Context<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        Echo.instantiate(inputs, ctx)
    }

    fn call(
        &self,
        inputs: &[Value],
        _ctx: &Context<'_>,
        _max_outputs: usize,
        emit: &mut dyn FnMut(StreamOutput) -> Result<(), StreamError>,
    ) -> Result<(), StreamError> {
        let value = inputs
            .first()
            .cloned()
            .ok_or_else(|| StreamError::bad_input(0, "is missing"))?;
        emit(StreamOutput::one(value))
    }
}

export_plugin!("trivial", [Echo, EchoCall]);
