//! A plugin's stream as a host [`Stream`]: values converted both ways, calls under the
//! stream's time limit, and every failure worded with the plugin's file and the stream.

use std::sync::Arc;

use imagine_tamp_plugin_sdk::abi;

use super::super::context::StreamContext;
use super::super::error::StreamError;
use super::super::kind::{StreamArity, StreamKind};
use super::super::output::StreamOutput;
use super::super::stream::{Stream, StreamInstance, draw};
use super::super::value::Value;
use super::calls::{self, CallFailure, InstanceHandle};
use super::codec::{self, WireValues};
use super::context_view::WireContext;
use super::error::PluginLoadError;
use super::library::{PluginLibrary, PluginStreamInfo};
use super::sink::{NO_COST, OutputCollector, TupleOutcome};
use super::timeout::CallLimiter;

/// One stream of a loaded plugin, bound to a declared name.
#[derive(Debug)]
pub struct PluginStream {
    library: Arc<PluginLibrary>,
    info: PluginStreamInfo,
    declared: String,
    limiter: CallLimiter,
}

impl PluginStream {
    /// The stream `stream` of `library`, bound as `declared`, its calls run by `limiter`.
    pub fn new(
        library: Arc<PluginLibrary>,
        stream: &str,
        declared: &str,
        limiter: CallLimiter,
    ) -> Result<PluginStream, PluginLoadError> {
        let info = library.stream(stream)?.clone();
        Ok(PluginStream {
            library,
            info,
            declared: declared.to_string(),
            limiter,
        })
    }

    /// The library it comes from.
    pub fn library(&self) -> &Arc<PluginLibrary> {
        &self.library
    }

    /// What the plugin says about it.
    pub fn info(&self) -> &PluginStreamInfo {
        &self.info
    }

    /// The name it is bound to.
    pub fn declared(&self) -> &str {
        &self.declared
    }

    /// Abandoned calls of this stream still running past their limit.
    pub fn hung_calls(&self) -> usize {
        self.limiter.hung_calls()
    }

    fn single_output(&self) -> bool {
        self.info.kind != StreamKind::Sampler
    }

    /// Words a failure as a [`StreamError`] naming the plugin's file and the stream.
    fn error(&self, failure: CallFailure) -> StreamError {
        let plugin = self.library.path().display().to_string();
        let stream = self.declared.clone();
        // When the declared name differs from the plugin's own, say which one ran.
        let differs = self.declared != self.info.name;
        let subject = if differs {
            format!("its stream `{}` ", self.info.name)
        } else {
            String::new()
        };
        let plugin_error = |reason: String| StreamError::Plugin {
            plugin: plugin.clone(),
            stream: stream.clone(),
            reason: format!("{subject}{reason}"),
        };
        match failure {
            CallFailure::Status(abi::STATUS_FAILED, message) => StreamError::Failed {
                stream: stream.clone(),
                reason: if differs {
                    format!(
                        "plugin {plugin} (its stream `{}`): {message}",
                        self.info.name
                    )
                } else {
                    format!("plugin {plugin}: {message}")
                },
            },
            CallFailure::Status(abi::STATUS_BAD_INPUT, message) => {
                plugin_error(format!("rejected its inputs: {message}"))
            }
            CallFailure::Status(abi::STATUS_INTERNAL, message) => {
                plugin_error(format!("failed internally: {message}"))
            }
            CallFailure::Status(status, message) => {
                plugin_error(format!("returned unknown status {status}: {message}"))
            }
            CallFailure::Malformed(reason) => {
                plugin_error(format!("returned an invalid output: {reason}"))
            }
            CallFailure::TimedOut(limit) => StreamError::TimedOut {
                // The variant has no field for the plugin; the name carries it.
                stream: format!("{stream}` of plugin `{plugin}"),
                seconds: limit.as_secs_f64(),
            },
            CallFailure::Refused(reason) => plugin_error(format!("is refused: {reason}")),
            CallFailure::Internal(reason) => plugin_error(format!("could not be called: {reason}")),
        }
    }

    /// Checks an output's shape against what the plugin declared.
    fn checked(&self, output: StreamOutput) -> Result<StreamOutput, CallFailure> {
        self.check_shape(&output)?;
        Ok(output)
    }

    fn check_shape(&self, output: &StreamOutput) -> Result<(), CallFailure> {
        let expected = self.info.arity.outputs;
        if output.values.len() != expected {
            return Err(CallFailure::Malformed(format!(
                "{} values where the stream has {expected} outputs",
                output.values.len()
            )));
        }
        if self.info.kind == StreamKind::Cost && output.cost.is_none() {
            return Err(CallFailure::Malformed(NO_COST.into()));
        }
        Ok(())
    }

    #[inline]
    fn check_width(&self, inputs: &[Value]) -> Result<(), StreamError> {
        if inputs.len() == self.info.arity.inputs {
            return Ok(());
        }
        Err(self.width_error(inputs))
    }

    /// Kept out of line so that the check above stays a comparison in every call.
    #[cold]
    fn width_error(&self, inputs: &[Value]) -> StreamError {
        let expected = self.info.arity.inputs;
        StreamError::Plugin {
            plugin: self.library.path().display().to_string(),
            stream: self.declared.clone(),
            reason: format!(
                "given {} inputs, the plugin's stream `{}` takes {expected}",
                inputs.len(),
                self.info.name
            ),
        }
    }

    /// The host's default batch: one instance per tuple.
    fn evaluate_each(
        &self,
        inputs: &[Vec<Value>],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Vec<Result<Vec<StreamOutput>, StreamError>> {
        inputs
            .iter()
            .map(|tuple| self.call_through_instance(tuple, ctx, max_outputs))
            .collect()
    }

    fn call_through_instance(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        draw(self.instantiate(inputs, ctx)?, ctx, max_outputs)
    }

    /// One crossing of the plugin's batch entry for `tuples` valid tuples whose inputs
    /// `values` lists one after another, the outputs decoded as they arrive and handed to
    /// `take` once the plugin closed every tuple.
    ///
    /// Without a time limit the call runs here, on views that borrow the inputs; under one,
    /// owned copies of the inputs and the collector travel to a worker and back.
    fn cross<'v, R>(
        &self,
        values: impl Iterator<Item = &'v Value> + Clone,
        tuples: usize,
        ctx: &StreamContext<'_>,
        max_outputs: usize,
        take: impl FnOnce(&mut OutputCollector) -> R,
    ) -> Result<R, CallFailure> {
        let index = self.info.index;
        let mut collector =
            OutputCollector::for_batch(tuples, max_outputs, self.info.arity.outputs)
                .of_kind(self.info.kind);
        let ended = |collector: &OutputCollector| {
            let ended = collector.tuples_ended();
            if ended == tuples {
                Ok(())
            } else {
                Err(CallFailure::Malformed(format!(
                    "evaluate_batch ended {ended} tuples of {tuples}"
                )))
            }
        };
        let wire_ctx = WireContext::new(ctx);
        if self.limiter.limit().is_none() {
            let raw_ctx = wire_ctx.raw();
            codec::with_views(values, |raw| {
                calls::evaluate_batch(
                    &self.library,
                    index,
                    raw,
                    tuples,
                    &raw_ctx,
                    max_outputs,
                    &mut collector,
                )
            })?;
            ended(&collector)?;
            return Ok(take(&mut collector));
        }
        let wire = WireValues::encode(values);
        let library = Arc::clone(&self.library);
        let (result, mut collector, wire, wire_ctx) = self.limiter.run(
            move || {
                let mut collector = collector;
                let result = calls::evaluate_batch(
                    &library,
                    index,
                    wire.as_slice(),
                    tuples,
                    &wire_ctx.raw(),
                    max_outputs,
                    &mut collector,
                );
                (result, collector, wire, wire_ctx)
            },
            |_| {},
        )?;
        // The buffers go back to this thread's spares.
        drop((wire, wire_ctx));
        result?;
        ended(&collector)?;
        Ok(take(&mut collector))
    }

    /// Each result of one crossing of the batch entry for `tuples` tuples of the right width,
    /// whose inputs `values` lists one after another.
    fn batch_of<'v>(
        &self,
        values: impl Iterator<Item = &'v Value> + Clone,
        tuples: usize,
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Vec<Result<Vec<StreamOutput>, StreamError>> {
        if tuples == 0 {
            return Vec::new();
        }
        match self.cross(
            values,
            tuples,
            ctx,
            max_outputs,
            OutputCollector::take_tuples,
        ) {
            Ok(outcomes) => outcomes.into_iter().map(|o| self.tuple_result(o)).collect(),
            Err(failure) => vec![Err(self.error(failure)); tuples],
        }
    }

    /// A tuple's result; its outputs were checked against the declaration as they arrived
    /// (width, count, cost: [`OutputCollector::of_kind`]).
    fn tuple_result(&self, outcome: TupleOutcome) -> Result<Vec<StreamOutput>, StreamError> {
        match outcome {
            TupleOutcome::Outputs(outputs) => Ok(outputs),
            TupleOutcome::Status(status, message) => {
                Err(self.error(CallFailure::Status(status, message)))
            }
            TupleOutcome::Malformed(reason) => Err(self.error(CallFailure::Malformed(reason))),
        }
    }
}

/// Where an instance is in its life. Instantiation is deferred to the first `next`, so a
/// function call crosses the ABI (and, under a time limit, the thread boundary) once.
enum InstanceState {
    Pending(WireValues, WireContext),
    Live(InstanceHandle),
    Done,
}

struct PluginInstance<'s> {
    stream: &'s PluginStream,
    state: InstanceState,
}

/// What one step of an instance leaves: the handle if the instance lives on, whether an
/// output was written, the collector holding it, and the inputs' buffers, handed back to be
/// recycled on the caller's thread.
struct Step {
    handle: Option<InstanceHandle>,
    result: Result<bool, CallFailure>,
    collector: OutputCollector,
    inputs: Option<(WireValues, WireContext)>,
}

/// One `next` of an instance, instantiating it first if need be and destroying it once it
/// can give nothing more.
fn step(
    library: &PluginLibrary,
    info: (u32, usize),
    state: InstanceState,
    single_output: bool,
    mut collector: OutputCollector,
) -> Step {
    let (handle, inputs) = match state {
        InstanceState::Done => {
            return Step {
                handle: None,
                result: Ok(false),
                collector,
                inputs: None,
            };
        }
        InstanceState::Live(handle) => (handle, None),
        InstanceState::Pending(inputs, ctx) => {
            match calls::instantiate(library, info.0, inputs.as_slice(), &ctx.raw()) {
                Ok(handle) => (handle, Some((inputs, ctx))),
                Err(e) => {
                    return Step {
                        handle: None,
                        result: Err(e),
                        collector,
                        inputs: Some((inputs, ctx)),
                    };
                }
            }
        }
    };
    let result = calls::next(library, &handle, &mut collector);
    let handle = if matches!(result, Ok(true)) && !single_output {
        Some(handle)
    } else {
        calls::destroy(library, handle);
        None
    };
    Step {
        handle,
        result,
        collector,
        inputs,
    }
}

impl StreamInstance for PluginInstance<'_> {
    fn next(&mut self, _ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        let state = std::mem::replace(&mut self.state, InstanceState::Done);
        if matches!(state, InstanceState::Done) {
            return Ok(None);
        }
        let stream = self.stream;
        let index = (stream.info.index, stream.info.arity.outputs);
        let single = stream.single_output();
        let collector =
            OutputCollector::for_next(stream.info.arity.outputs).of_kind(stream.info.kind);
        let Step {
            handle,
            result,
            mut collector,
            inputs,
        } = if stream.limiter.limit().is_none() {
            // On the caller's thread: no need to share the library with a worker.
            step(&stream.library, index, state, single, collector)
        } else {
            let library = Arc::clone(&stream.library);
            let late = Arc::clone(&stream.library);
            stream
                .limiter
                .run(
                    move || step(&library, index, state, single, collector),
                    // An abandoned call that returns after all still owns its instance.
                    move |done| {
                        if let Some(handle) = done.handle {
                            calls::destroy(&late, handle);
                        }
                    },
                )
                .map_err(|f| stream.error(f))?
        };
        // The inputs' buffers go back to this thread's spares.
        drop(inputs);
        if let Some(handle) = handle {
            self.state = InstanceState::Live(handle);
        }
        match result {
            Ok(true) => collector
                .take_output()
                .map_err(CallFailure::Malformed)
                .and_then(|o| stream.checked(o))
                .map(Some)
                .map_err(|f| stream.error(f)),
            Ok(false) => Ok(None),
            Err(f) => Err(stream.error(f)),
        }
    }
}

impl Drop for PluginInstance<'_> {
    fn drop(&mut self) {
        let InstanceState::Live(handle) = std::mem::replace(&mut self.state, InstanceState::Done)
        else {
            return;
        };
        let library = Arc::clone(&self.stream.library);
        // A destroy past the limit is abandoned like any call; nothing is left to clean.
        let _ = self
            .stream
            .limiter
            .run(move || calls::destroy(&library, handle), |()| {});
    }
}

impl Stream for PluginStream {
    fn name(&self) -> &str {
        &self.info.name
    }

    fn kind(&self) -> StreamKind {
        self.info.kind
    }

    fn arity(&self) -> StreamArity {
        self.info.arity
    }

    fn description(&self) -> &str {
        &self.info.description
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        self.check_width(inputs)?;
        Ok(Box::new(PluginInstance {
            stream: self,
            state: InstanceState::Pending(WireValues::encode(inputs), WireContext::new(ctx)),
        }))
    }

    /// One crossing of the ABI (`evaluate_batch` with one tuple) when the plugin has a batch
    /// entry, instead of `instantiate`, `next` and `destroy_instance`.
    fn call(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        if !self.info.has_batch {
            return self.call_through_instance(inputs, ctx, max_outputs);
        }
        self.check_width(inputs)?;
        match self.cross(
            inputs.iter(),
            1,
            ctx,
            max_outputs,
            OutputCollector::take_first,
        ) {
            Ok(Some(outcome)) => self.tuple_result(outcome),
            Ok(None) => Ok(Vec::new()),
            Err(failure) => Err(self.error(failure)),
        }
    }

    fn evaluate_batch(
        &self,
        inputs: &[Vec<Value>],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Vec<Result<Vec<StreamOutput>, StreamError>> {
        if !self.info.has_batch {
            return self.evaluate_each(inputs, ctx, max_outputs);
        }
        let width = self.info.arity.inputs;
        if inputs.iter().all(|t| t.len() == width) {
            // The usual case: no tuple to set aside and put back in its place.
            return self.batch_of(inputs.iter().flatten(), inputs.len(), ctx, max_outputs);
        }
        let widths: Vec<Result<(), StreamError>> =
            inputs.iter().map(|t| self.check_width(t)).collect();
        let valid: Vec<&Vec<Value>> = inputs
            .iter()
            .zip(&widths)
            .filter(|(_, w)| w.is_ok())
            .map(|(t, _)| t)
            .collect();
        let mut outcomes = self
            .batch_of(
                valid.iter().flat_map(|t| t.iter()),
                valid.len(),
                ctx,
                max_outputs,
            )
            .into_iter();
        widths
            .into_iter()
            .map(|w| match w {
                Err(e) => Err(e),
                Ok(()) => outcomes.next().unwrap_or_else(|| Ok(Vec::new())),
            })
            .collect()
    }
}
