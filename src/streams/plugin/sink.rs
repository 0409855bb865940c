//! The host's side of [`ImtOutputSink`]: callbacks that copy what a plugin writes into flat,
//! host-owned buffers, refusing non-finite numbers as they arrive; the values are decoded
//! into owned [`StreamOutput`]s only after the call, on the caller's thread.
//!
//! A callback therefore allocates nothing once the buffers have grown to fit (collectors are
//! kept per thread and reused), and a call that ran on a worker thread under a time limit
//! builds none of its outputs there: the buffers travel back with the call, so no output is
//! allocated on one thread and freed on another.

use std::cell::RefCell;
use std::ffi::c_void;
use std::ops::Range;
use std::panic::{AssertUnwindSafe, catch_unwind};

use imagine_tamp_plugin_sdk::abi::{self, ImtOutputSink, ImtStr, ImtValue, Status};

use super::super::output::StreamOutput;
use super::super::value::Value;
use super::codec;

/// How one input tuple of a batch ended, as the plugin reported it.
#[derive(Debug, Clone, PartialEq)]
pub enum TupleOutcome {
    /// The outputs.
    Outputs(Vec<StreamOutput>),
    /// A status other than OK, with the plugin's message.
    Status(Status, String),
    /// The host refused something the plugin wrote for this tuple.
    Malformed(String),
}

/// A value as the plugin wrote it: its kind, and where its numbers and name were copied.
#[derive(Debug, Clone)]
struct RawValue {
    kind: u32,
    numbers: Range<usize>,
    name: Range<usize>,
}

/// A closed output: its values end at `values_end` (they start where the previous one's end).
#[derive(Debug, Clone, Copy)]
struct RawOutput {
    values_end: usize,
    cost: Option<f64>,
}

/// How a closed tuple ended.
#[derive(Debug, Clone)]
enum RawEnd {
    /// OK: its outputs end at this index of the outputs (they start where the previous
    /// tuple's end).
    Outputs(usize),
    /// A status other than OK; the message's bytes in the text buffer.
    Status(Status, Range<usize>),
    /// Refused by the host.
    Malformed(String),
}

/// Collects what a plugin writes during one `next` or `evaluate_batch` call.
#[derive(Debug, Default)]
pub struct OutputCollector {
    numbers: Vec<f64>,
    text: Vec<u8>,
    values: Vec<RawValue>,
    outputs: Vec<RawOutput>,
    tuples: Vec<RawEnd>,
    /// Where the open output's values start.
    open_values: usize,
    /// Where the open tuple's outputs start.
    open_outputs: usize,
    cost: Option<f64>,
    wrote_something: bool,
    /// The first problem with the open tuple (batch) or output (`next`).
    error: Option<String>,
    max_outputs: usize,
    batch: bool,
}

/// At most this many spare collectors per thread.
const POOL_SIZE: usize = 4;
/// Collectors whose buffers grew past this many bytes are freed rather than kept.
const POOL_MAX_BYTES: usize = 1 << 20;

thread_local! {
    static POOL: RefCell<Vec<OutputCollector>> = const { RefCell::new(Vec::new()) };
    /// The collector of calls made on this thread without a time limit, lent in place so a
    /// call moves no collector around.
    static IN_PLACE: RefCell<OutputCollector> = RefCell::new(OutputCollector::default());
}

impl OutputCollector {
    fn pooled() -> OutputCollector {
        POOL.try_with(|pool| pool.try_borrow_mut().ok().and_then(|mut p| p.pop()))
            .ok()
            .flatten()
            .unwrap_or_default()
    }

    /// A collector for one `next` call (buffers reused from this thread's spares).
    pub fn for_next() -> OutputCollector {
        OutputCollector::pooled()
    }

    /// A collector for a batch of at most `max_outputs` outputs per tuple.
    pub fn for_batch(max_outputs: usize) -> OutputCollector {
        OutputCollector {
            max_outputs,
            batch: true,
            ..OutputCollector::pooled()
        }
    }

    /// Runs `f` with this thread's in-place collector, set up for a batch of at most
    /// `max_outputs` outputs per tuple and emptied afterwards (with a fresh one when that one
    /// is already lent, as in a plugin call made from inside another); `None` when the thread
    /// is being torn down and has no collector left to lend.
    pub fn with_batch<R>(
        max_outputs: usize,
        f: impl FnOnce(&mut OutputCollector) -> R,
    ) -> Option<R> {
        IN_PLACE
            .try_with(|cell| match cell.try_borrow_mut() {
                Ok(mut collector) => {
                    collector.max_outputs = max_outputs;
                    collector.batch = true;
                    let result = f(&mut collector);
                    collector.clear();
                    result
                }
                Err(_) => {
                    let mut collector = OutputCollector::for_batch(max_outputs);
                    let result = f(&mut collector);
                    collector.recycle();
                    result
                }
            })
            .ok()
    }

    /// Bytes the buffers hold on to.
    fn capacity_bytes(&self) -> usize {
        self.numbers.capacity() * std::mem::size_of::<f64>()
            + self.text.capacity()
            + self.values.capacity() * std::mem::size_of::<RawValue>()
            + self.outputs.capacity() * std::mem::size_of::<RawOutput>()
            + self.tuples.capacity() * std::mem::size_of::<RawEnd>()
    }

    /// Empties every buffer and resets the state, keeping the capacity unless it grew past
    /// what a spare may hold.
    fn clear(&mut self) {
        if self.capacity_bytes() > POOL_MAX_BYTES {
            *self = OutputCollector::default();
            return;
        }
        self.numbers.clear();
        self.text.clear();
        self.values.clear();
        self.outputs.clear();
        self.tuples.clear();
        self.open_values = 0;
        self.open_outputs = 0;
        self.cost = None;
        self.wrote_something = false;
        self.error = None;
    }

    /// How many input tuples the plugin has closed.
    pub fn tuples_ended(&self) -> usize {
        self.tuples.len()
    }

    /// Empties the buffers (keeping their capacity) and keeps them as this thread's spare.
    pub fn recycle(mut self) {
        if self.capacity_bytes() > POOL_MAX_BYTES {
            return;
        }
        self.clear();
        let spare = OutputCollector {
            max_outputs: 0,
            batch: false,
            ..self
        };
        let _ = POOL.try_with(|pool| {
            if let Ok(mut pool) = pool.try_borrow_mut()
                && pool.len() < POOL_SIZE
            {
                pool.push(spare);
            }
        });
    }

    /// The sink to hand to the plugin; valid while `self` is not moved.
    pub fn sink(&mut self) -> ImtOutputSink {
        ImtOutputSink {
            host: (self as *mut OutputCollector).cast(),
            push_value,
            set_cost,
            end_output,
            end_tuple,
        }
    }

    /// Whether the plugin wrote anything (for `next` returning EXHAUSTED, which must not).
    pub fn wrote_something(&self) -> bool {
        self.wrote_something
    }

    /// What the host refused while the plugin wrote (`next`), if anything.
    pub fn refusal(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// After `next` returned OK: the output it wrote, or why it is refused.
    pub fn take_output(&mut self) -> Result<StreamOutput, String> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let values = self.decode_values(0..self.values.len())?;
        Ok(StreamOutput {
            values,
            cost: self.cost.take(),
        })
    }

    /// After `evaluate_batch` returned OK: each tuple's outcome, in order.
    pub fn take_tuples(&mut self) -> Vec<TupleOutcome> {
        let mut outputs_start = 0;
        let mut values_start = 0;
        let mut outcomes = Vec::with_capacity(self.tuples.len());
        for end in &self.tuples {
            outcomes.push(self.outcome(end, &mut outputs_start, &mut values_start));
        }
        outcomes
    }

    /// After `evaluate_batch` of one tuple returned OK: its outcome (none if the plugin
    /// closed no tuple; the caller checks [`OutputCollector::tuples_ended`]).
    pub fn take_first(&mut self) -> Option<TupleOutcome> {
        let end = self.tuples.first()?;
        Some(self.outcome(end, &mut 0, &mut 0))
    }

    /// The outcome of the tuple that ended with `end`, its outputs starting at
    /// `outputs_start` and their values at `values_start` (both moved past it).
    fn outcome(
        &self,
        end: &RawEnd,
        outputs_start: &mut usize,
        values_start: &mut usize,
    ) -> TupleOutcome {
        match end {
            RawEnd::Outputs(outputs_end) => {
                let mut decoded = Vec::with_capacity(outputs_end - *outputs_start);
                let mut failure = None;
                for output in &self.outputs[*outputs_start..*outputs_end] {
                    let range = *values_start..output.values_end;
                    *values_start = output.values_end;
                    match self.decode_values(range) {
                        Ok(values) => decoded.push(StreamOutput {
                            values,
                            cost: output.cost,
                        }),
                        Err(e) => {
                            failure.get_or_insert(e);
                        }
                    }
                }
                *outputs_start = *outputs_end;
                match failure {
                    Some(e) => TupleOutcome::Malformed(e),
                    None => TupleOutcome::Outputs(decoded),
                }
            }
            RawEnd::Status(status, message) => TupleOutcome::Status(
                *status,
                String::from_utf8_lossy(&self.text[message.clone()]).into_owned(),
            ),
            RawEnd::Malformed(reason) => TupleOutcome::Malformed(reason.clone()),
        }
    }

    /// The values at `range`, decoded; a refusal names the value's place in its output.
    fn decode_values(&self, range: Range<usize>) -> Result<Vec<Value>, String> {
        self.values[range]
            .iter()
            .enumerate()
            .map(|(i, v)| {
                codec::decode_parts(
                    v.kind,
                    &self.numbers[v.numbers.clone()],
                    &self.text[v.name.clone()],
                )
                .map_err(|reason| format!("output value {i}: {reason}"))
            })
            .collect()
    }

    fn refuse(&mut self, reason: String) -> Status {
        if self.error.is_none() {
            self.error = Some(reason);
        }
        // In a batch, keep going so the other tuples still count; in `next`, stop the plugin.
        if self.batch {
            abi::STATUS_OK
        } else {
            abi::STATUS_BAD_INPUT
        }
    }

    fn push(&mut self, raw: &ImtValue) -> Status {
        self.wrote_something = true;
        if self.error.is_some() {
            // The output is refused already; what follows is not kept.
            return self.refuse(String::new());
        }
        let data = if raw.len == 0 || raw.data.is_null() {
            &[][..]
        } else {
            // SAFETY: the plugin's value is valid for the duration of this callback.
            unsafe { std::slice::from_raw_parts(raw.data, raw.len) }
        };
        if let Err(reason) = codec::check_finite(raw.kind, data) {
            let index = self.values.len() - self.open_values;
            return self.refuse(format!("output value {index}: {reason}"));
        }
        // SAFETY: as above.
        let name = unsafe { raw.name.as_bytes() };
        let numbers = self.numbers.len()..self.numbers.len() + data.len();
        self.numbers.extend_from_slice(data);
        let text = self.text.len()..self.text.len() + name.len();
        self.text.extend_from_slice(name);
        self.values.push(RawValue {
            kind: raw.kind,
            numbers,
            name: text,
        });
        abi::STATUS_OK
    }

    fn set_cost(&mut self, cost: f64) -> Status {
        self.wrote_something = true;
        if !cost.is_finite() || cost < 0.0 {
            return self.refuse(format!("cost {cost} is not a finite non-negative number"));
        }
        self.cost = Some(cost);
        abi::STATUS_OK
    }

    fn end_output(&mut self) -> Status {
        if !self.batch {
            return abi::STATUS_OK;
        }
        self.outputs.push(RawOutput {
            values_end: self.values.len(),
            cost: self.cost.take(),
        });
        self.open_values = self.values.len();
        if self.outputs.len() - self.open_outputs > self.max_outputs && self.error.is_none() {
            self.error = Some(format!(
                "gave more than the {} outputs asked for",
                self.max_outputs
            ));
        }
        abi::STATUS_OK
    }

    fn end_tuple(&mut self, status: Status, message: ImtStr) -> Status {
        if !self.batch {
            return abi::STATUS_OK;
        }
        let leftover = self.values.len() > self.open_values || self.cost.is_some();
        // Values written without closing their output belong to no output.
        self.values.truncate(self.open_values);
        self.cost = None;
        let end = match self.error.take() {
            Some(e) => RawEnd::Malformed(e),
            None if status != abi::STATUS_OK => {
                // SAFETY: the plugin's message is valid for the duration of this callback.
                let bytes = unsafe { message.as_bytes() };
                let at = self.text.len()..self.text.len() + bytes.len();
                self.text.extend_from_slice(bytes);
                RawEnd::Status(status, at)
            }
            None if leftover => RawEnd::Malformed(
                "wrote output values without closing the output (end_output)".into(),
            ),
            None => RawEnd::Outputs(self.outputs.len()),
        };
        if !matches!(end, RawEnd::Outputs(_)) {
            // The tuple's outputs are not kept; the next tuple's start after the last kept.
            let kept = self.open_outputs;
            let values_end = kept
                .checked_sub(1)
                .and_then(|i| self.outputs.get(i))
                .map_or(0, |o| o.values_end);
            self.outputs.truncate(kept);
            self.values.truncate(values_end);
            self.open_values = values_end;
        }
        self.open_outputs = self.outputs.len();
        self.tuples.push(end);
        abi::STATUS_OK
    }
}

/// Runs a callback body, never letting a host panic unwind into the plugin.
fn callback(host: *mut c_void, f: impl FnOnce(&mut OutputCollector) -> Status) -> Status {
    // SAFETY: `host` is the collector `sink()` was called on, alive and not otherwise
    // borrowed during the plugin call that invokes this callback.
    let Some(collector) = (unsafe { host.cast::<OutputCollector>().as_mut() }) else {
        return abi::STATUS_INTERNAL;
    };
    catch_unwind(AssertUnwindSafe(|| f(collector))).unwrap_or(abi::STATUS_INTERNAL)
}

unsafe extern "C" fn push_value(host: *mut c_void, value: *const ImtValue) -> Status {
    callback(host, |c| {
        // SAFETY: the plugin passes a valid value or null.
        match unsafe { value.as_ref() } {
            Some(raw) => c.push(raw),
            None => c.refuse("push_value was given a null value".into()),
        }
    })
}

unsafe extern "C" fn set_cost(host: *mut c_void, cost: f64) -> Status {
    callback(host, |c| c.set_cost(cost))
}

unsafe extern "C" fn end_output(host: *mut c_void) -> Status {
    callback(host, OutputCollector::end_output)
}

unsafe extern "C" fn end_tuple(host: *mut c_void, status: Status, message: ImtStr) -> Status {
    callback(host, |c| c.end_tuple(status, message))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn number(x: &f64) -> ImtValue {
        ImtValue {
            kind: abi::VALUE_NUMBER,
            reserved: 0,
            data: x,
            len: 1,
            name: ImtStr::EMPTY,
        }
    }

    #[test]
    fn a_next_call_collects_one_output_and_stops_at_garbage() {
        let mut c = OutputCollector::for_next();
        let sink = c.sink();
        // SAFETY: `c` outlives the calls and is not moved meanwhile.
        unsafe {
            assert_eq!((sink.push_value)(sink.host, &number(&1.5)), abi::STATUS_OK);
            assert_eq!(
                (sink.push_value)(sink.host, &number(&f64::NAN)),
                abi::STATUS_BAD_INPUT
            );
        }
        assert_eq!(
            c.take_output().unwrap_err(),
            "output value 1: entry 0 of a number value is NaN, not a finite number"
        );
    }

    #[test]
    fn a_batch_keeps_each_tuple_apart() {
        let mut c = OutputCollector::for_batch(1);
        let sink = c.sink();
        let message = "no grasp fits";
        // SAFETY: as above.
        unsafe {
            (sink.push_value)(sink.host, &number(&1.0));
            (sink.end_output)(sink.host);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
            (sink.end_tuple)(sink.host, abi::STATUS_FAILED, ImtStr::new(message));
            (sink.push_value)(sink.host, &number(&2.0));
            (sink.end_output)(sink.host);
            (sink.push_value)(sink.host, &number(&3.0));
            (sink.end_output)(sink.host);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
            // What a refused tuple wrote does not leak into the next.
            (sink.push_value)(sink.host, &number(&4.0));
            (sink.end_output)(sink.host);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
            (sink.push_value)(sink.host, &number(&5.0));
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
            let short_pose = [0.0; 3];
            let pose = ImtValue {
                kind: abi::VALUE_POSE,
                len: 3,
                data: short_pose.as_ptr(),
                ..number(&0.0)
            };
            (sink.push_value)(sink.host, &pose);
            (sink.end_output)(sink.host);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
            (sink.push_value)(sink.host, &number(&7.0));
            (sink.end_output)(sink.host);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
        }
        let tuples = c.take_tuples();
        let one = |x: f64| TupleOutcome::Outputs(vec![StreamOutput::one(Value::Number(x))]);
        assert_eq!(
            tuples,
            vec![
                one(1.0),
                TupleOutcome::Status(abi::STATUS_FAILED, message.into()),
                TupleOutcome::Malformed("gave more than the 1 outputs asked for".into()),
                one(4.0),
                TupleOutcome::Malformed(
                    "wrote output values without closing the output (end_output)".into()
                ),
                TupleOutcome::Malformed("output value 0: a pose needs 7 numbers, got 3".into()),
                one(7.0),
            ]
        );
        // A recycled collector starts empty.
        c.recycle();
        let mut again = OutputCollector::for_batch(1);
        assert_eq!(again.take_tuples(), vec![]);
        again.recycle();
    }
}
