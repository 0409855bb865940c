//! The `extern "C"` side of the ABI: a plugin's state and the functions its descriptor
//! points to, generated for a list of [`Stream`]s by [`crate::export_plugin!`].
//!
//! Every entry point runs the author's code inside `catch_unwind`, so a panic becomes
//! [`abi::STATUS_INTERNAL`] with the panic's message and location, never an unwind into the
//! host. (A plugin must therefore not be built with `panic = "abort"`.)

use std::cell::{Cell, RefCell};
use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::abi::{
    self, ImtContext, ImtOutputSink, ImtPluginDescriptor, ImtStr, ImtStreamInfo, ImtValue, Status,
};
use crate::batch::BatchOutputs;
use crate::context::{Context, empty_context};
use crate::stream::{Stream, StreamError, StreamInstance, StreamOutput};
use crate::value::Value;

/// Everything a loaded plugin owns; the descriptor handed to the host points into it.
struct PluginState {
    descriptor: ImtPluginDescriptor,
    _name: String,
    _version: String,
    streams: Vec<Box<dyn Stream>>,
    _infos: Vec<ImtStreamInfo>,
}

/// An instance as the host holds it: a thin pointer to this box.
type InstanceBox = Box<dyn StreamInstance + 'static>;

/// Spare handle boxes per thread: a handle is a thin pointer to a box holding the instance's
/// fat pointer, and reusing those boxes spares a stream call one allocation.
const SPARE_HANDLES: usize = 32;

thread_local! {
    #[allow(clippy::vec_box, reason = "the box's address is the handle the host holds")]
    static HANDLES: RefCell<Vec<Box<Option<InstanceBox>>>> = const { RefCell::new(Vec::new()) };
}

/// A handle box holding `instance`.
fn boxed_instance(instance: InstanceBox) -> Box<Option<InstanceBox>> {
    let spare = HANDLES
        .try_with(|h| h.try_borrow_mut().ok().and_then(|mut h| h.pop()))
        .ok()
        .flatten();
    match spare {
        Some(mut slot) => {
            *slot = Some(instance);
            slot
        }
        None => Box::new(Some(instance)),
    }
}

/// Drops the instance in `slot` and keeps the box for the next one.
fn recycle(mut slot: Box<Option<InstanceBox>>) {
    drop(slot.take());
    let _ = HANDLES.try_with(|h| {
        if let Ok(mut h) = h.try_borrow_mut() {
            if h.len() < SPARE_HANDLES {
                h.push(slot);
            }
        }
    });
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
    static PANIC_LOCATION: Cell<Option<String>> = const { Cell::new(None) };
}

/// Builds the plugin called `name` (version `version`) from `make`'s streams and returns its
/// descriptor; null if `make` panicked. Called by the entry symbol [`crate::export_plugin!`]
/// defines; not meant to be called directly.
#[doc(hidden)]
pub fn entry(
    name: &str,
    version: &str,
    make: impl FnOnce() -> Vec<Box<dyn Stream>>,
) -> *const ImtPluginDescriptor {
    install_panic_hook();
    let built = catch_unwind(AssertUnwindSafe(|| build(name, version, make())));
    match built {
        Ok(descriptor) => descriptor,
        Err(payload) => {
            // The host cannot ask `last_error` without a descriptor; stderr is all there is.
            eprintln!(
                "imagine-tamp plugin `{name}`: creating its streams panicked: {}",
                panic_message(payload.as_ref())
            );
            std::ptr::null()
        }
    }
}

fn build(name: &str, version: &str, streams: Vec<Box<dyn Stream>>) -> *const ImtPluginDescriptor {
    let name = name.to_string();
    let version = version.to_string();
    let infos: Vec<ImtStreamInfo> = streams
        .iter()
        .map(|s| {
            let arity = s.arity();
            ImtStreamInfo {
                // The streams are boxed and never mutated, so their strings stay put.
                name: ImtStr::new(s.name()),
                description: ImtStr::new(s.description()),
                kind: s.kind().code(),
                inputs: u32::try_from(arity.inputs).unwrap_or(u32::MAX),
                outputs: u32::try_from(arity.outputs).unwrap_or(u32::MAX),
                flags: abi::STREAM_HAS_BATCH,
            }
        })
        .collect();
    let mut state = Box::new(PluginState {
        descriptor: ImtPluginDescriptor {
            abi_version: abi::ABI_VERSION,
            struct_size: std::mem::size_of::<ImtPluginDescriptor>() as u32,
            plugin_name: ImtStr::new(&name),
            plugin_version: ImtStr::new(&version),
            streams: infos.as_ptr(),
            stream_count: infos.len(),
            plugin: std::ptr::null_mut(),
            instantiate: Some(instantiate),
            next: Some(next),
            destroy_instance: Some(destroy_instance),
            evaluate_batch: Some(evaluate_batch),
            last_error: Some(last_error),
            destroy_plugin: Some(destroy_plugin),
        },
        _name: name,
        _version: version,
        streams,
        _infos: infos,
    });
    let raw: *mut PluginState = &mut *state;
    state.descriptor.plugin = raw.cast();
    let state = Box::leak(state);
    &state.descriptor
}

fn install_panic_hook() {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    // This is the plugin's own copy of std, so the hook only sees the plugin's panics. It
    // records where the panic happened for the error message and keeps the previous hook's
    // report on stderr.
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let location = info
                .location()
                .map(|l| format!("{}:{}:{}", l.file(), l.line(), l.column()));
            let _ = PANIC_LOCATION.try_with(|cell| cell.set(location));
            previous(info);
        }));
    });
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(a panic payload that is not a string)".into())
}

fn set_last_error(message: String) {
    let _ = LAST_ERROR.try_with(|e| {
        if let Ok(mut e) = e.try_borrow_mut() {
            *e = message;
        }
    });
}

/// Runs `f`, turning an error into its status (message kept for `last_error`) and a panic
/// into [`abi::STATUS_INTERNAL`].
fn guard(f: impl FnOnce() -> Result<Status, StreamError>) -> Status {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(status)) => status,
        Ok(Err(error)) => {
            set_last_error(error.to_string());
            error.status()
        }
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            let location = PANIC_LOCATION.try_with(|cell| cell.take()).ok().flatten();
            set_last_error(match location {
                Some(at) => format!("panicked at {at}: {message}"),
                None => format!("panicked: {message}"),
            });
            abi::STATUS_INTERNAL
        }
    }
}

/// # Safety
/// `plugin` must be null or the state pointer of a descriptor this module built.
unsafe fn state<'a>(plugin: *mut c_void) -> Result<&'a PluginState, StreamError> {
    // SAFETY: per the contract, a non-null pointer is a live `PluginState`.
    unsafe { plugin.cast::<PluginState>().as_ref() }
        .ok_or_else(|| StreamError::Internal("called with a null plugin pointer".into()))
}

impl PluginState {
    fn stream(&self, index: u32) -> Result<&dyn Stream, StreamError> {
        self.streams
            .get(index as usize)
            .map(|s| s.as_ref())
            .ok_or_else(|| {
                StreamError::Internal(format!(
                    "no stream number {index} (the plugin has {})",
                    self.streams.len()
                ))
            })
    }
}

/// Runs `f` with a view of `ctx` (the empty context when null), refusing a context struct
/// smaller than this SDK's.
///
/// # Safety
/// `ctx` must be null or a valid context for the duration of the call.
unsafe fn with_context<R>(
    ctx: *const ImtContext,
    f: impl FnOnce(&Context<'_>) -> Result<R, StreamError>,
) -> Result<R, StreamError> {
    let empty;
    // SAFETY: per the contract.
    let raw = match unsafe { ctx.as_ref() } {
        Some(raw) => raw,
        None => {
            empty = empty_context();
            &empty
        }
    };
    let needed = std::mem::size_of::<ImtContext>();
    if (raw.struct_size as usize) < needed {
        return Err(StreamError::Internal(format!(
            "the host's context is {} bytes but this plugin's SDK needs {needed}: \
             the host is older than the SDK the plugin was built with",
            raw.struct_size
        )));
    }
    // SAFETY: the host keeps the context alive for the call, which bounds the view.
    f(&unsafe { Context::from_raw(raw) })
}

/// # Safety
/// `ptr` must be null with `len` 0 or point to `len` values valid for the call.
unsafe fn values<'a>(ptr: *const ImtValue, len: usize) -> &'a [ImtValue] {
    if len == 0 || ptr.is_null() {
        &[]
    } else {
        // SAFETY: per the contract.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

/// Most decoded-tuple buffers kept per thread between batches.
const SPARE_TUPLES: usize = 4096;

thread_local! {
    // Decoded inputs of `instantiate`, reused so a call allocates only what its values need.
    static INPUTS: Cell<Vec<Value>> = const { Cell::new(Vec::new()) };
    // Decoded tuples of `evaluate_batch`, reused likewise.
    static BATCH_INPUTS: Cell<Vec<Vec<Value>>> = const { Cell::new(Vec::new()) };
}

/// Runs `f` with this thread's (empty) input buffer.
fn with_input_buffer<R>(f: impl FnOnce(&mut Vec<Value>) -> R) -> R {
    let mut buffer = INPUTS.try_with(Cell::take).unwrap_or_default();
    let result = f(&mut buffer);
    buffer.clear();
    let _ = INPUTS.try_with(|cell| cell.set(buffer));
    result
}

fn decode_into(raw: &[ImtValue], expected: usize, out: &mut Vec<Value>) -> Result<(), StreamError> {
    if raw.len() != expected {
        // The host checks arity before calling, so this is the host's mistake.
        return Err(StreamError::Internal(format!(
            "given {} inputs, the stream takes {expected}",
            raw.len()
        )));
    }
    for (i, v) in raw.iter().enumerate() {
        // SAFETY: the host keeps the inputs alive for the call.
        match unsafe { Value::decode(v) } {
            Ok(value) => out.push(value),
            Err(e) => return Err(StreamError::bad_input(i, e.0)),
        }
    }
    Ok(())
}

/// Hands `output` (its values and cost) to the host in one `push_output` call.
#[inline]
pub(crate) fn write_output(sink: &ImtOutputSink, output: &StreamOutput) -> Result<(), StreamError> {
    let cost = output
        .cost
        .as_ref()
        .map_or(std::ptr::null(), |c| c as *const f64);
    let status = Value::with_all_encoded(&output.values, |raw| {
        // SAFETY: the sink's callback is the host's, valid for this call; the views and the
        // cost live for the duration of the callback.
        unsafe { (sink.push_output)(sink.host, raw.as_ptr(), raw.len(), cost) }
    });
    if status != abi::STATUS_OK {
        return Err(StreamError::Internal(format!(
            "the host refused an output (status {status})"
        )));
    }
    Ok(())
}

unsafe extern "C" fn instantiate(
    plugin: *mut c_void,
    stream: u32,
    inputs: *const ImtValue,
    inputs_len: usize,
    ctx: *const ImtContext,
    instance_out: *mut *mut c_void,
) -> Status {
    guard(|| {
        // SAFETY: the host passes the descriptor's own plugin pointer.
        let stream = unsafe { state(plugin) }?.stream(stream)?;
        if instance_out.is_null() {
            return Err(StreamError::Internal("instance_out is null".into()));
        }
        // SAFETY: the host's inputs are valid for the call.
        let raw = unsafe { values(inputs, inputs_len) };
        let inputs = with_input_buffer(|buffer| {
            decode_into(raw, stream.arity().inputs, buffer)?;
            // SAFETY: the host's context is valid for the call.
            unsafe { with_context(ctx, |ctx| stream.instantiate(buffer, ctx)) }
        });
        let instance = inputs?;
        // SAFETY: the instance may borrow the stream, which lives in the plugin state; the
        // ABI requires every instance to be destroyed before `destroy_plugin`, so the borrow
        // never outlives what it points to.
        let instance: InstanceBox =
            unsafe { std::mem::transmute::<Box<dyn StreamInstance + '_>, InstanceBox>(instance) };
        let handle = Box::into_raw(boxed_instance(instance));
        // SAFETY: checked non-null above; the host owns the slot.
        unsafe { instance_out.write(handle.cast()) };
        Ok(abi::STATUS_OK)
    })
}

unsafe extern "C" fn next(
    _plugin: *mut c_void,
    instance: *mut c_void,
    sink: *const ImtOutputSink,
) -> Status {
    guard(|| {
        // SAFETY: a non-null handle is one `instantiate` returned and that is not destroyed;
        // the host never runs two calls on one instance at once.
        let instance = unsafe { instance.cast::<Option<InstanceBox>>().as_mut() }
            .and_then(Option::as_mut)
            .ok_or_else(|| StreamError::Internal("next called with a null instance".into()))?;
        // SAFETY: the host's sink is valid for the call.
        let sink = unsafe { sink.as_ref() }
            .ok_or_else(|| StreamError::Internal("next called with a null sink".into()))?;
        match instance.next()? {
            None => Ok(abi::STATUS_EXHAUSTED),
            Some(output) => {
                write_output(sink, &output)?;
                Ok(abi::STATUS_OK)
            }
        }
    })
}

unsafe extern "C" fn destroy_instance(_plugin: *mut c_void, instance: *mut c_void) {
    if instance.is_null() {
        return;
    }
    guard(|| {
        // SAFETY: the handle came from `instantiate` and the host destroys it exactly once.
        recycle(unsafe { Box::from_raw(instance.cast::<Option<InstanceBox>>()) });
        Ok(abi::STATUS_OK)
    });
}

unsafe extern "C" fn evaluate_batch(
    plugin: *mut c_void,
    stream: u32,
    inputs: *const ImtValue,
    tuples: usize,
    ctx: *const ImtContext,
    max_outputs: usize,
    sink: *const ImtOutputSink,
) -> Status {
    guard(|| {
        // SAFETY: the host passes the descriptor's own plugin pointer.
        let stream = unsafe { state(plugin) }?.stream(stream)?;
        // SAFETY: the host's sink is valid for the call.
        let sink = unsafe { sink.as_ref() }.ok_or_else(|| {
            StreamError::Internal("evaluate_batch called with a null sink".into())
        })?;
        let width = stream.arity().inputs;
        let total = tuples.checked_mul(width).ok_or_else(|| {
            StreamError::Internal(format!("{tuples} tuples of {width} inputs overflow"))
        })?;
        // SAFETY: the host's inputs are valid for the call.
        let raw = unsafe { values(inputs, total) };
        if tuples == 1 {
            // SAFETY: the host's context is valid for the call.
            return unsafe { answer_one(stream, raw, width, ctx, max_outputs, sink) };
        }
        // Tuples that do not decode are answered alone; the rest go to the stream together,
        // decoded into this thread's reused tuple buffers.
        let mut valid = BATCH_INPUTS.try_with(Cell::take).unwrap_or_default();
        valid.truncate(tuples);
        let mut used = 0;
        let mut refused: Vec<(usize, StreamError)> = Vec::new();
        for t in 0..tuples {
            if used == valid.len() {
                valid.push(Vec::with_capacity(width));
            }
            let tuple = &mut valid[used];
            tuple.clear();
            match decode_into(&raw[t * width..(t + 1) * width], width, tuple) {
                Ok(()) => used += 1,
                Err(e) => refused.push((t, e)),
            }
        }
        let mut out = BatchOutputs::to_sink(sink, refused);
        // SAFETY: the host's context is valid for the call.
        let result = unsafe {
            with_context(ctx, |ctx| {
                stream.evaluate_batch(&valid[..used], ctx, max_outputs, &mut out)
            })
        };
        valid.truncate(SPARE_TUPLES);
        for tuple in &mut valid {
            tuple.clear();
        }
        let _ = BATCH_INPUTS.try_with(|cell| cell.set(valid));
        result?;
        out.finish(used)?;
        Ok(abi::STATUS_OK)
    })
}

/// One input tuple, answered through [`Stream::call`] with each output written to the sink
/// as it is drawn: no batch of results, nor a [`BatchOutputs`], is built around it.
///
/// # Safety
/// `raw` and `ctx` must be valid for the call.
unsafe fn answer_one(
    stream: &dyn Stream,
    raw: &[ImtValue],
    width: usize,
    ctx: *const ImtContext,
    max_outputs: usize,
    sink: &ImtOutputSink,
) -> Result<Status, StreamError> {
    let result = with_input_buffer(|buffer| {
        decode_into(raw, width, buffer)?;
        let mut emit = |output: StreamOutput| write_output(sink, &output);
        // SAFETY: the host's context is valid for the call.
        unsafe { with_context(ctx, |ctx| stream.call(buffer, ctx, max_outputs, &mut emit)) }
    });
    crate::batch::end_tuple(sink, result)?;
    Ok(abi::STATUS_OK)
}

unsafe extern "C" fn last_error(_plugin: *mut c_void, buffer: *mut u8, capacity: usize) -> usize {
    LAST_ERROR
        .try_with(|e| {
            let Ok(e) = e.try_borrow() else { return 0 };
            let bytes = e.as_bytes();
            let n = bytes.len().min(capacity);
            if n > 0 && !buffer.is_null() {
                // SAFETY: the host's buffer holds `capacity` ≥ `n` bytes.
                unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), buffer, n) };
            }
            bytes.len()
        })
        .unwrap_or(0)
}

unsafe extern "C" fn destroy_plugin(plugin: *mut c_void) {
    if plugin.is_null() {
        return;
    }
    guard(|| {
        // SAFETY: `plugin` is the state `build` leaked; the host destroys it once, after
        // every instance.
        drop(unsafe { Box::from_raw(plugin.cast::<PluginState>()) });
        Ok(abi::STATUS_OK)
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::{Once, StreamArity, StreamKind};

    struct Doubler;

    impl Stream for Doubler {
        fn name(&self) -> &str {
            "double"
        }
        fn kind(&self) -> StreamKind {
            StreamKind::Function
        }
        fn arity(&self) -> StreamArity {
            StreamArity::new(1, 1)
        }
        fn instantiate<'s>(
            &'s self,
            inputs: &[Value],
            _ctx: &Context<'_>,
        ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
            use crate::stream::Inputs;
            let x = inputs.number(0)?;
            if x < 0.0 {
                panic!("negative input {x}");
            }
            Ok(Once::boxed(Some(StreamOutput::one(Value::Number(2.0 * x)))))
        }
    }

    #[derive(Default)]
    struct Collected {
        values: Vec<Value>,
        ends: Vec<(Status, String)>,
    }

    unsafe extern "C" fn push(
        host: *mut c_void,
        values: *const ImtValue,
        len: usize,
        _cost: *const f64,
    ) -> Status {
        let c = unsafe { &mut *host.cast::<Collected>() };
        for value in unsafe { std::slice::from_raw_parts(values, len) } {
            c.values.push(unsafe { Value::decode(value) }.unwrap());
        }
        abi::STATUS_OK
    }
    unsafe extern "C" fn end_tuple(host: *mut c_void, status: Status, message: ImtStr) -> Status {
        let c = unsafe { &mut *host.cast::<Collected>() };
        let text = String::from_utf8(unsafe { message.as_bytes() }.to_vec()).unwrap();
        c.ends.push((status, text));
        abi::STATUS_OK
    }

    fn error_text(d: &ImtPluginDescriptor) -> String {
        let mut buf = [0u8; 256];
        let n = unsafe { d.last_error.unwrap()(d.plugin, buf.as_mut_ptr(), buf.len()) };
        String::from_utf8_lossy(&buf[..n.min(buf.len())]).into_owned()
    }

    #[test]
    fn the_descriptor_serves_instances_batches_and_errors() {
        let d = unsafe { &*entry("test", "0.1.0", || vec![Box::new(Doubler)]) };
        assert_eq!(d.abi_version, abi::ABI_VERSION);
        assert_eq!(d.stream_count, 1);
        let mut collected = Collected::default();
        let sink = ImtOutputSink {
            host: (&mut collected as *mut Collected).cast(),
            push_output: push,
            end_tuple,
        };
        let input = Value::Number(3.0);
        let mut handle = std::ptr::null_mut();
        let status = input.with_encoded(|raw| unsafe {
            d.instantiate.unwrap()(d.plugin, 0, raw, 1, std::ptr::null(), &mut handle)
        });
        assert_eq!(status, abi::STATUS_OK);
        let next = d.next.unwrap();
        assert_eq!(unsafe { next(d.plugin, handle, &sink) }, abi::STATUS_OK);
        assert_eq!(
            unsafe { next(d.plugin, handle, &sink) },
            abi::STATUS_EXHAUSTED
        );
        unsafe { d.destroy_instance.unwrap()(d.plugin, handle) };
        assert_eq!(collected.values, vec![Value::Number(6.0)]);

        // A panic comes back as INTERNAL with its message and location.
        let bad = Value::Number(-1.0);
        let status = bad.with_encoded(|raw| unsafe {
            d.instantiate.unwrap()(d.plugin, 0, raw, 1, std::ptr::null(), &mut handle)
        });
        assert_eq!(status, abi::STATUS_INTERNAL);
        let message = error_text(d);
        assert!(message.starts_with("panicked at "), "{message}");
        assert!(message.ends_with("negative input -1"), "{message}");

        // A wrong input kind is BAD_INPUT; a wrong stream index is INTERNAL.
        let symbol = Value::Symbol("x".into());
        let status = symbol.with_encoded(|raw| unsafe {
            d.instantiate.unwrap()(d.plugin, 0, raw, 1, std::ptr::null(), &mut handle)
        });
        assert_eq!(status, abi::STATUS_BAD_INPUT);
        assert_eq!(error_text(d), "input 0 should be a number, got a symbol");
        let status = input.with_encoded(|raw| unsafe {
            d.instantiate.unwrap()(d.plugin, 7, raw, 1, std::ptr::null(), &mut handle)
        });
        assert_eq!(status, abi::STATUS_INTERNAL);
        assert_eq!(error_text(d), "no stream number 7 (the plugin has 1)");

        // A batch answers tuple by tuple.
        collected.values.clear();
        let tuples = [
            Value::Number(1.0),
            Value::Symbol("y".into()),
            Value::Number(4.0),
        ];
        let raw: Vec<ImtValue> = tuples.iter().map(|v| v.with_encoded(|raw| *raw)).collect();
        // Symbols and numbers encode without temporaries that the copies above could outlive,
        // except the number's stack slot, so re-point the numbers at stable storage.
        let numbers = [1.0, 4.0];
        let mut raw = raw;
        raw[0].data = &numbers[0];
        raw[2].data = &numbers[1];
        let status = unsafe {
            d.evaluate_batch.unwrap()(d.plugin, 0, raw.as_ptr(), 3, std::ptr::null(), 4, &sink)
        };
        assert_eq!(status, abi::STATUS_OK);
        assert_eq!(
            collected.values,
            vec![Value::Number(2.0), Value::Number(8.0)]
        );
        assert_eq!(collected.ends.len(), 3);
        assert_eq!(collected.ends[0], (abi::STATUS_OK, String::new()));
        assert_eq!(collected.ends[1].0, abi::STATUS_BAD_INPUT);
        assert_eq!(collected.ends[2], (abi::STATUS_OK, String::new()));

        // A one-tuple batch (the host's single call) answers through `Stream::call`.
        collected.values.clear();
        collected.ends.clear();
        let status = Value::Number(2.5).with_encoded(|raw| unsafe {
            d.evaluate_batch.unwrap()(d.plugin, 0, raw, 1, std::ptr::null(), 1, &sink)
        });
        assert_eq!(status, abi::STATUS_OK);
        assert_eq!(collected.values, vec![Value::Number(5.0)]);
        assert_eq!(collected.ends, vec![(abi::STATUS_OK, String::new())]);
        let status = symbol.with_encoded(|raw| unsafe {
            d.evaluate_batch.unwrap()(d.plugin, 0, raw, 1, std::ptr::null(), 1, &sink)
        });
        assert_eq!(status, abi::STATUS_OK);
        assert_eq!(collected.ends[1].0, abi::STATUS_BAD_INPUT);
        let status = Value::Number(-2.0).with_encoded(|raw| unsafe {
            d.evaluate_batch.unwrap()(d.plugin, 0, raw, 1, std::ptr::null(), 1, &sink)
        });
        // A panic fails the whole call, as in a longer batch.
        assert_eq!(status, abi::STATUS_INTERNAL);
        assert!(
            error_text(d).ends_with("negative input -2"),
            "{}",
            error_text(d)
        );
        unsafe { d.destroy_plugin.unwrap()(d.plugin) };
    }

    /// A stream whose batch closes fewer tuples than it was given.
    struct ShortBatch;

    impl Stream for ShortBatch {
        fn name(&self) -> &str {
            "short"
        }
        fn kind(&self) -> StreamKind {
            StreamKind::Function
        }
        fn arity(&self) -> StreamArity {
            StreamArity::new(1, 1)
        }
        fn instantiate<'s>(
            &'s self,
            inputs: &[Value],
            _ctx: &Context<'_>,
        ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
            Ok(Once::boxed(Some(StreamOutput::one(inputs[0].clone()))))
        }
        fn evaluate_batch(
            &self,
            _inputs: &[Vec<Value>],
            _ctx: &Context<'_>,
            _max_outputs: usize,
            out: &mut crate::BatchOutputs<'_>,
        ) -> Result<(), StreamError> {
            out.output(StreamOutput::one(Value::Number(0.0)))?;
            out.end_tuple(Ok(()))
        }
    }

    #[test]
    fn a_batch_that_closes_too_few_tuples_is_an_internal_error() {
        let d = unsafe { &*entry("test", "0.1.0", || vec![Box::new(ShortBatch)]) };
        let mut collected = Collected::default();
        let sink = ImtOutputSink {
            host: (&mut collected as *mut Collected).cast(),
            push_output: push,
            end_tuple,
        };
        let numbers = [1.0, 2.0];
        let raw: Vec<ImtValue> = numbers
            .iter()
            .map(|x| ImtValue {
                kind: abi::VALUE_NUMBER,
                reserved: 0,
                data: x,
                len: 1,
                name: ImtStr::EMPTY,
            })
            .collect();
        let status = unsafe {
            d.evaluate_batch.unwrap()(d.plugin, 0, raw.as_ptr(), 2, std::ptr::null(), 1, &sink)
        };
        assert_eq!(status, abi::STATUS_INTERNAL);
        assert_eq!(
            error_text(d),
            "evaluate_batch ended 1 of its 2 input tuples"
        );
        unsafe { d.destroy_plugin.unwrap()(d.plugin) };
    }
}
