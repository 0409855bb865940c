//! Deliberately broken streams, one way each, for the host's error handling tests. Each takes
//! one number and, where it gets that far, gives one.

use imagine_tamp_plugin_sdk::{
    Context, Inputs, Once, Stream, StreamArity, StreamError, StreamInstance, StreamKind,
    StreamOutput, Value, export_plugin,
};

/// How each stream misbehaves.
#[derive(Clone, Copy)]
enum Fault {
    Panics,
    ReturnsNan,
    Fails,
    RejectsInput,
    Hangs,
    Sleeps,
    WrongOutputCount,
    Internal,
    NegativeCost,
}

struct Broken {
    name: &'static str,
    kind: StreamKind,
    fault: Fault,
}

impl Stream for Broken {
    fn name(&self) -> &str {
        self.name
    }

    fn kind(&self) -> StreamKind {
        self.kind
    }

    fn arity(&self) -> StreamArity {
        match self.kind {
            StreamKind::Cost | StreamKind::Test => StreamArity::new(1, 0),
            _ => StreamArity::new(1, 1),
        }
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        _ctx: &Context<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        let output = match self.fault {
            Fault::RejectsInput => {
                let name = inputs.symbol(0)?;
                StreamOutput::one(Value::Symbol(name.into()))
            }
            Fault::Panics => {
                let x = inputs.number(0)?;
                panic!("deliberate panic on input {x}"); // PANIC-HERE
            }
            Fault::ReturnsNan => StreamOutput::one(Value::Number(f64::NAN)),
            Fault::Fails => {
                let x = inputs.number(0)?;
                return Err(StreamError::failed(format!("nothing found for {x}")));
            }
            Fault::Hangs => loop {
                // A deadlock: blocks forever without burning a core.
                std::thread::park();
            },
            Fault::Sleeps => {
                // A slow but well-behaved call: sleeps its input in seconds, then echoes it.
                let seconds = inputs.number(0)?;
                std::thread::sleep(std::time::Duration::from_secs_f64(seconds.clamp(0.0, 60.0)));
                StreamOutput::one(Value::Number(seconds))
            }
            Fault::WrongOutputCount => {
                StreamOutput::values(vec![Value::Number(1.0), Value::Number(2.0)])
            }
            Fault::Internal => {
                return Err(StreamError::Internal(
                    "an invariant of the plugin broke".into(),
                ));
            }
            Fault::NegativeCost => StreamOutput::cost(-1.0),
        };
        Ok(Once::boxed(Some(output)))
    }
}

const fn broken(name: &'static str, kind: StreamKind, fault: Fault) -> Broken {
    Broken { name, kind, fault }
}

export_plugin!(
    "misbehaving",
    [
        broken("panics", StreamKind::Function, Fault::Panics),
        broken("returns-nan", StreamKind::Function, Fault::ReturnsNan),
        broken("fails", StreamKind::Function, Fault::Fails),
        broken("rejects-input", StreamKind::Function, Fault::RejectsInput),
        broken("hangs", StreamKind::Function, Fault::Hangs),
        broken("sleeps", StreamKind::Function, Fault::Sleeps),
        broken(
            "wrong-output-count",
            StreamKind::Function,
            Fault::WrongOutputCount
        ),
        broken("internal", StreamKind::Function, Fault::Internal),
        broken("negative-cost", StreamKind::Cost, Fault::NegativeCost),
    ]
);
