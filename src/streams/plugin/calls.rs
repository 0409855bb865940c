//! The raw ABI calls, each turned into an owned result: nothing returned here points into
//! plugin memory, so results can cross threads and outlive the call.

use std::ffi::c_void;
use std::time::Duration;

use imagine_tamp_plugin_sdk::abi::{self, ImtContext, ImtValue, Status};

use super::library::PluginLibrary;
use super::sink::OutputCollector;

/// Why a plugin call gave no output, before it is worded as a
/// [`crate::streams::StreamError`].
#[derive(Debug, Clone, PartialEq)]
pub enum CallFailure {
    /// The plugin returned a status other than OK or EXHAUSTED, with its message.
    Status(Status, String),
    /// The plugin wrote something the host refuses (malformed, non-finite, too many).
    Malformed(String),
    /// The call ran past its limit and was abandoned.
    TimedOut(Duration),
    /// Earlier calls are still hung; this one was not started.
    Refused(String),
    /// The host could not run the call (no thread, a lost worker).
    Internal(String),
}

/// An instance handle the plugin gave; destroyed exactly once, by [`destroy`].
#[derive(Debug)]
pub struct InstanceHandle(*mut c_void);

// SAFETY: the ABI lets an instance be used from any thread, one call at a time; the handle
// is moved (never shared) between threads.
unsafe impl Send for InstanceHandle {}

/// Longest error message read back from a plugin; longer ones are cut.
const MAX_MESSAGE: usize = 4096;

/// The plugin's message for the failed call just made on this thread.
fn last_error(library: &PluginLibrary) -> String {
    let fns = library.fns();
    let mut buffer = vec![0u8; MAX_MESSAGE];
    // SAFETY: the buffer holds `MAX_MESSAGE` bytes; called on the failing call's thread.
    let len = unsafe { (fns.last_error)(fns.plugin, buffer.as_mut_ptr(), buffer.len()) };
    buffer.truncate(len.min(MAX_MESSAGE));
    let mut text = String::from_utf8_lossy(&buffer).into_owned();
    if len > MAX_MESSAGE {
        text.push('…');
    }
    if text.is_empty() {
        text = "(the plugin gave no message)".into();
    }
    text
}

fn failure(library: &PluginLibrary, status: Status) -> CallFailure {
    CallFailure::Status(status, last_error(library))
}

/// `instantiate` for stream `stream` of `library`, on inputs and a context whose pointers
/// are valid for the call.
pub fn instantiate(
    library: &PluginLibrary,
    stream: u32,
    raw: &[ImtValue],
    ctx: &ImtContext,
) -> Result<InstanceHandle, CallFailure> {
    let fns = library.fns();
    let mut handle: *mut c_void = std::ptr::null_mut();
    // SAFETY: the caller keeps what the inputs and the context point to alive for the whole
    // call; `handle` is a valid out slot.
    let status = unsafe {
        (fns.instantiate)(
            fns.plugin,
            stream,
            raw.as_ptr(),
            raw.len(),
            ctx,
            &mut handle,
        )
    };
    match status {
        abi::STATUS_OK if handle.is_null() => Err(CallFailure::Malformed(
            "instantiate returned OK but no instance".into(),
        )),
        abi::STATUS_OK => Ok(InstanceHandle(handle)),
        s => Err(failure(library, s)),
    }
}

/// `next` on `handle`, writing into `collector` (fresh from [`OutputCollector::for_next`]):
/// `Ok(true)` when the plugin wrote an output (decode it with
/// [`OutputCollector::take_output`]), `Ok(false)` when exhausted.
pub fn next(
    library: &PluginLibrary,
    handle: &InstanceHandle,
    collector: &mut OutputCollector,
) -> Result<bool, CallFailure> {
    let fns = library.fns();
    let sink = collector.sink();
    // SAFETY: `handle` is live and used by this call only; `sink` points at `collector`,
    // which stays put until the call returns.
    let status = unsafe { (fns.next)(fns.plugin, handle.0, &sink) };
    match (status, collector.refusal()) {
        // A refused value stopped the plugin (or it went on regardless): the refusal is the
        // real story.
        (_, Some(reason)) => Err(CallFailure::Malformed(reason.to_string())),
        (abi::STATUS_OK, None) => Ok(true),
        (abi::STATUS_EXHAUSTED, None) if collector.wrote_something() => Err(
            CallFailure::Malformed("next wrote an output but returned EXHAUSTED".into()),
        ),
        (abi::STATUS_EXHAUSTED, None) => Ok(false),
        (s, None) => Err(failure(library, s)),
    }
}

/// `destroy_instance` on `handle`.
pub fn destroy(library: &PluginLibrary, handle: InstanceHandle) {
    let fns = library.fns();
    // SAFETY: the handle is consumed, so it is destroyed exactly once.
    unsafe { (fns.destroy_instance)(fns.plugin, handle.0) };
}

/// `evaluate_batch` of stream `stream` over `tuples` tuples laid out in `raw` (valid for the
/// call, as is `ctx`), writing into `collector` (fresh from [`OutputCollector::for_batch`]);
/// take the tuples with [`OutputCollector::take_tuples`].
pub fn evaluate_batch(
    library: &PluginLibrary,
    stream: u32,
    raw: &[ImtValue],
    tuples: usize,
    ctx: &ImtContext,
    max_outputs: usize,
    collector: &mut OutputCollector,
) -> Result<(), CallFailure> {
    let fns = library.fns();
    let Some(batch) = fns.evaluate_batch else {
        return Err(CallFailure::Internal(
            "the plugin has no evaluate_batch".into(),
        ));
    };
    let sink = collector.sink();
    // SAFETY: as for `instantiate` and `next`.
    let status = unsafe {
        batch(
            fns.plugin,
            stream,
            raw.as_ptr(),
            tuples,
            ctx,
            max_outputs,
            &sink,
        )
    };
    if status != abi::STATUS_OK {
        return Err(failure(library, status));
    }
    Ok(())
}
