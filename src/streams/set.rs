//! A stream file's declarations bound to implementations, with checked, timed calls.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::time::Instant;

use crate::pddl::ast::StreamFile;

use super::binding::{BindError, Binding, BindingTable, StreamResolver, check_fit};
use super::builtin;
use super::context::StreamContext;
use super::declaration::{StreamDeclaration, declarations};
use super::error::StreamError;
use super::kind::StreamKind;
use super::output::StreamOutput;
use super::stats::{StreamCounters, StreamStats};
use super::stream::Stream;
use super::value::Value;

/// Handle of a bound stream inside its [`StreamSet`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StreamId(pub u32);

impl StreamId {
    /// Position in the set.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One declaration and the implementation bound to it.
pub struct BoundStream {
    /// The declaration.
    pub declaration: StreamDeclaration,
    /// What it is bound to.
    pub binding: Binding,
    /// The implementation.
    pub implementation: Arc<dyn Stream>,
    counters: StreamCounters,
}

impl std::fmt::Debug for BoundStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BoundStream")
            .field("declaration", &self.declaration.name)
            .field("binding", &self.binding)
            .finish_non_exhaustive()
    }
}

/// Every bindable declaration of a stream file, bound.
#[derive(Debug, Default)]
pub struct StreamSet {
    streams: Vec<BoundStream>,
    by_name: HashMap<String, StreamId>,
}

impl StreamSet {
    /// Binds every declaration of `file`: explicit `bindings` first, else the built-in of the
    /// same name. Every declaration must end up bound, every binding must name a declaration,
    /// and every implementation must fit its declaration's kind and arity.
    pub fn bind(
        file: &StreamFile,
        bindings: &BindingTable,
        resolver: &dyn StreamResolver,
    ) -> Result<StreamSet, BindError> {
        Self::bind_files(std::slice::from_ref(file), bindings, resolver)
    }

    /// [`StreamSet::bind`] over several stream files, whose declarations share one namespace.
    pub fn bind_files(
        files: &[StreamFile],
        bindings: &BindingTable,
        resolver: &dyn StreamResolver,
    ) -> Result<StreamSet, BindError> {
        let declared: Vec<StreamDeclaration> = files.iter().flat_map(declarations).collect();
        for (name, _) in bindings.iter() {
            if !declared.iter().any(|d| d.name == name) {
                return Err(BindError::NotDeclared {
                    stream: name.to_string(),
                    declared: declared
                        .iter()
                        .map(|d| d.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
        }
        let mut set = StreamSet::default();
        for declaration in declared {
            let binding =
                bindings
                    .binding_of(&declaration.name)
                    .ok_or_else(|| BindError::Unbound {
                        stream: declaration.name.clone(),
                        location: declaration.location.describe(),
                        builtins: builtin::names().join(", "),
                    })?;
            let implementation = resolver.resolve(&declaration.name, &binding)?;
            check_fit(&declaration, &binding, implementation.as_ref())?;
            set.push(declaration, binding, implementation);
        }
        Ok(set)
    }

    /// Adds one bound stream (for tests and programmatic use); replaces a same-named one.
    pub fn push(
        &mut self,
        declaration: StreamDeclaration,
        binding: Binding,
        implementation: Arc<dyn Stream>,
    ) -> StreamId {
        let bound = BoundStream {
            declaration,
            binding,
            implementation,
            counters: StreamCounters::default(),
        };
        if let Some(&id) = self.by_name.get(&bound.declaration.name) {
            self.streams[id.index()] = bound;
            return id;
        }
        let id = StreamId(self.streams.len() as u32);
        self.by_name.insert(bound.declaration.name.clone(), id);
        self.streams.push(bound);
        id
    }

    /// The handle of the declaration called `name`.
    pub fn id(&self, name: &str) -> Option<StreamId> {
        self.by_name.get(name).copied()
    }

    /// A bound stream.
    pub fn get(&self, id: StreamId) -> Option<&BoundStream> {
        self.streams.get(id.index())
    }

    /// Every bound stream, in declaration order.
    pub fn iter(&self) -> impl Iterator<Item = (StreamId, &BoundStream)> {
        self.streams
            .iter()
            .enumerate()
            .map(|(i, s)| (StreamId(i as u32), s))
    }

    /// Number of bound streams.
    pub fn len(&self) -> usize {
        self.streams.len()
    }

    /// True when nothing is bound.
    pub fn is_empty(&self) -> bool {
        self.streams.is_empty()
    }

    /// Draws up to `max_outputs` outputs of the stream `id` for `inputs`.
    ///
    /// The call is the boundary between the planner and untrusted code: inputs are checked
    /// against the declaration, a panic is caught, and every output is checked (arity, kind,
    /// finite numbers, a finite non-negative cost) before the planner sees it. The outcome is
    /// counted in the stream's statistics.
    pub fn call(
        &self,
        id: StreamId,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        let bound = self.bound(id)?;
        let start = Instant::now();
        let result = bound.checked_inputs(inputs).and_then(|()| {
            contain(&bound.declaration.name, || {
                let outputs = bound.implementation.call(inputs, ctx, max_outputs)?;
                bound.checked_outputs(outputs, max_outputs)
            })
        });
        bound.record(start, &result);
        result
    }

    /// Evaluates the stream `id` on many input tuples through its batch entry point, with the
    /// same checks as [`StreamSet::call`]; each tuple counts as one call in the statistics.
    pub fn call_batch(
        &self,
        id: StreamId,
        inputs: &[Vec<Value>],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Vec<Result<Vec<StreamOutput>, StreamError>> {
        let Ok(bound) = self.bound(id) else {
            return inputs
                .iter()
                .map(|_| Err(StreamError::Unbound(format!("#{}", id.0))))
                .collect();
        };
        let start = Instant::now();
        let valid: Vec<Result<(), StreamError>> =
            inputs.iter().map(|t| bound.checked_inputs(t)).collect();
        let results = contain(&bound.declaration.name, || {
            Ok(bound
                .implementation
                .evaluate_batch(inputs, ctx, max_outputs))
        });
        let results: Vec<Result<Vec<StreamOutput>, StreamError>> = match results {
            Ok(r) if r.len() == inputs.len() => r
                .into_iter()
                .zip(valid)
                .map(|(r, v)| {
                    v?;
                    bound.checked_outputs(r?, max_outputs)
                })
                .collect(),
            Ok(r) => {
                let e = bound.bad_output(format!(
                    "{} batch results for {} input tuples",
                    r.len(),
                    inputs.len()
                ));
                inputs.iter().map(|_| Err(e.clone())).collect()
            }
            Err(e) => inputs.iter().map(|_| Err(e.clone())).collect(),
        };
        let per_call = start.elapsed() / u32::try_from(inputs.len().max(1)).unwrap_or(u32::MAX);
        for r in &results {
            bound
                .counters
                .record(per_call, is_success(r), is_misbehaviour(r));
            if let Err(e) = r {
                bound.counters.note(|| e.to_string());
            }
        }
        results
    }

    /// Convenience: the cost computed by the cost stream `id`, or its error.
    pub fn cost(
        &self,
        id: StreamId,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<f64, StreamError> {
        let outputs = self.call(id, inputs, ctx, 1)?;
        outputs.first().and_then(|o| o.cost).ok_or_else(|| {
            StreamError::failed(self.name_of(id), "the cost stream produced no value")
        })
    }

    /// Statistics per declared stream, in declaration order.
    pub fn stats(&self) -> Vec<(String, StreamStats)> {
        self.streams
            .iter()
            .map(|s| (s.declaration.name.clone(), s.counters.snapshot()))
            .collect()
    }

    /// Statistics and first distinct error messages per declared stream, in declaration
    /// order.
    pub fn named_stats(&self) -> Vec<super::NamedStreamStats> {
        self.streams
            .iter()
            .map(|s| super::NamedStreamStats {
                name: s.declaration.name.clone(),
                stats: s.counters.snapshot(),
                first_errors: s.counters.messages(),
            })
            .collect()
    }

    /// Declared streams that were called but never succeeded.
    pub fn never_succeeded(&self) -> Vec<String> {
        self.stats()
            .into_iter()
            .filter(|(_, s)| s.calls > 0 && s.successes == 0)
            .map(|(n, _)| n)
            .collect()
    }

    /// Sets all statistics back to zero.
    pub fn reset_stats(&self) {
        for s in &self.streams {
            s.counters.reset();
        }
    }

    fn bound(&self, id: StreamId) -> Result<&BoundStream, StreamError> {
        self.streams
            .get(id.index())
            .ok_or_else(|| StreamError::Unbound(format!("#{}", id.0)))
    }

    fn name_of(&self, id: StreamId) -> String {
        self.get(id)
            .map_or_else(|| format!("#{}", id.0), |s| s.declaration.name.clone())
    }
}

impl BoundStream {
    fn checked_inputs(&self, inputs: &[Value]) -> Result<(), StreamError> {
        let expected = self.declaration.arity.inputs;
        if inputs.len() != expected {
            return Err(StreamError::bad_input(
                &self.declaration.name,
                inputs.len(),
                format!("given {} inputs, declared {expected}", inputs.len()),
            ));
        }
        for (i, v) in inputs.iter().enumerate() {
            if let Some(reason) = v.non_finite() {
                return Err(StreamError::bad_input(&self.declaration.name, i, reason));
            }
        }
        Ok(())
    }

    /// At most `max_outputs` outputs, each checked.
    fn checked_outputs(
        &self,
        outputs: Vec<StreamOutput>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        if outputs.len() > max_outputs {
            return Err(self.bad_output(format!(
                "{} outputs where at most {max_outputs} were asked for",
                outputs.len()
            )));
        }
        outputs
            .into_iter()
            .map(|o| self.checked_output(o))
            .collect()
    }

    fn checked_output(&self, output: StreamOutput) -> Result<StreamOutput, StreamError> {
        let declared = self.declaration.arity.outputs;
        if output.values.len() != declared {
            return Err(self.bad_output(format!(
                "{} values where the declaration has {declared} outputs",
                output.values.len()
            )));
        }
        if let Some(reason) = output.values.iter().find_map(Value::non_finite) {
            return Err(self.bad_output(reason));
        }
        match (self.implementation.kind(), output.cost) {
            (StreamKind::Cost, None) => Err(self.bad_output("a cost stream gave no cost".into())),
            (StreamKind::Cost, Some(c)) if !c.is_finite() || c < 0.0 => {
                Err(self.bad_output(format!("cost {c} is not a finite non-negative number")))
            }
            _ => Ok(output),
        }
    }

    fn bad_output(&self, reason: String) -> StreamError {
        StreamError::BadOutput {
            stream: self.declaration.name.clone(),
            reason,
        }
    }

    fn record(&self, start: Instant, result: &Result<Vec<StreamOutput>, StreamError>) {
        self.counters
            .record(start.elapsed(), is_success(result), is_misbehaviour(result));
        if let Err(e) = result {
            self.counters.note(|| e.to_string());
        }
    }
}

fn is_success(result: &Result<Vec<StreamOutput>, StreamError>) -> bool {
    result.as_ref().is_ok_and(|o| !o.is_empty())
}

fn is_misbehaviour(result: &Result<Vec<StreamOutput>, StreamError>) -> bool {
    result.as_ref().is_err_and(|e| !e.is_ordinary_failure())
}

/// Runs `f`, turning a panic into [`StreamError::Panicked`].
fn contain<T>(stream: &str, f: impl FnOnce() -> Result<T, StreamError>) -> Result<T, StreamError> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic payload".into());
        Err(StreamError::Panicked {
            stream: stream.to_string(),
            message,
        })
    })
}
