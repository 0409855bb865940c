//! The cheapest possible plugin stream, for measuring the cost of the plugin boundary: `echo`
//! gives back its one input.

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

export_plugin!("trivial", [Echo]);
