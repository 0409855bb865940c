//! The host's side of [`ImtOutputSink`]: callbacks that decode what a plugin writes straight
//! into host [`Value`]s and [`StreamOutput`]s as it arrives, refusing malformed and
//! non-finite values on the spot.
//!
//! Decoding in the callback means the plugin's numbers are read once and land where the
//! caller's result lives: the collector's vectors become the result, so a call allocates only
//! what its result needs (a vector of outputs and one of values per output), like a built-in
//! stream. A collector starts with no buffers, so making one costs nothing.

use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};

use imagine_tamp_plugin_sdk::abi::{self, ImtOutputSink, ImtStr, ImtValue, Status};

use super::super::kind::StreamKind;
use super::super::output::StreamOutput;
use super::super::value::Value;
use super::codec;

/// How one input tuple of a batch ended, as the plugin reported it. Outputs are checked
/// against the stream's declaration as they arrive (see [`OutputCollector::of_kind`]).
#[derive(Debug, Clone, PartialEq)]
pub enum TupleOutcome {
    /// The outputs.
    Outputs(Vec<StreamOutput>),
    /// A status other than OK, with the plugin's message.
    Status(Status, String),
    /// The host refused something the plugin wrote for this tuple.
    Malformed(String),
}

/// Collects what a plugin writes during one `next` or `evaluate_batch` call.
#[derive(Debug, Default)]
pub struct OutputCollector {
    /// The output a `next` call wrote.
    single: Option<StreamOutput>,
    /// Outputs of the open tuple (batch).
    outputs: Vec<StreamOutput>,
    /// The closed tuple of a one-tuple batch: apart, so a single call allocates no list.
    first: Option<TupleOutcome>,
    /// The closed tuples of a longer batch, in order.
    rest: Vec<TupleOutcome>,
    /// Whether the batch has more than one tuple (then every tuple goes to `rest`, so taking
    /// them moves nothing).
    many: bool,
    wrote_something: bool,
    /// The first problem with the open tuple (batch) or output (`next`).
    error: Option<String>,
    max_outputs: usize,
    /// Values per output, as the stream declares.
    width: usize,
    batch: bool,
    /// The stream's kind when it gives one output per tuple (not a sampler): a batch tuple
    /// with more is refused.
    one_per_tuple: Option<StreamKind>,
    /// Outputs of the open tuple past the first of a single-output stream (batch).
    surplus: usize,
    /// Whether each output must carry a cost (a cost stream).
    needs_cost: bool,
}

impl OutputCollector {
    /// A collector for one `next` call of a stream with `width` outputs.
    pub fn for_next(width: usize) -> OutputCollector {
        OutputCollector {
            width,
            ..OutputCollector::default()
        }
    }

    /// A collector for a batch of `tuples` input tuples, at most `max_outputs` outputs per
    /// tuple, `width` values each.
    pub fn for_batch(tuples: usize, max_outputs: usize, width: usize) -> OutputCollector {
        OutputCollector {
            max_outputs,
            width,
            batch: true,
            many: tuples > 1,
            rest: Vec::with_capacity(if tuples > 1 { tuples } else { 0 }),
            ..OutputCollector::default()
        }
    }

    /// Checks each output against what a stream of `kind` gives as it arrives, so the
    /// outcomes need no second pass: one output per tuple unless a sampler, a cost with each
    /// output of a cost stream.
    pub fn of_kind(mut self, kind: StreamKind) -> OutputCollector {
        self.one_per_tuple = (kind != StreamKind::Sampler).then_some(kind);
        self.needs_cost = kind == StreamKind::Cost;
        self
    }

    /// How many input tuples the plugin has closed.
    pub fn tuples_ended(&self) -> usize {
        usize::from(self.first.is_some()) + self.rest.len()
    }

    /// The sink to hand to the plugin; valid while `self` is not moved.
    pub fn sink(&mut self) -> ImtOutputSink {
        ImtOutputSink {
            host: (self as *mut OutputCollector).cast(),
            push_output,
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

    /// After `next` returned OK: the output it wrote (empty if it wrote none: a test that
    /// holds), or why it is refused.
    pub fn take_output(&mut self) -> Result<StreamOutput, String> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        Ok(self.single.take().unwrap_or_default())
    }

    /// After `evaluate_batch` returned OK: each tuple's outcome, in order.
    pub fn take_tuples(&mut self) -> Vec<TupleOutcome> {
        let mut tuples = std::mem::take(&mut self.rest);
        if let Some(first) = self.first.take() {
            // Only a one-tuple batch keeps its tuple apart, so the list is empty here.
            tuples.insert(0, first);
        }
        tuples
    }

    /// After `evaluate_batch` of one tuple returned OK: its outcome (none if the plugin
    /// closed no tuple; the caller checks [`OutputCollector::tuples_ended`]).
    pub fn take_first(&mut self) -> Option<TupleOutcome> {
        self.first.take()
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

    fn push_output(&mut self, raw: &[ImtValue], cost: Option<f64>) -> Status {
        let again = self.wrote_something;
        self.wrote_something = true;
        if self.error.is_some() {
            // The tuple (or the `next` output) is refused already; what follows is not kept.
            return self.refuse(String::new());
        }
        if !self.batch && again {
            return self.refuse("next wrote more than one output".into());
        }
        if self.batch && self.outputs.len() == self.max_outputs {
            return self.refuse(format!(
                "gave more than the {} outputs asked for",
                self.max_outputs
            ));
        }
        if raw.len() != self.width {
            // Checked before anything is read, so a garbage length allocates nothing.
            return self.refuse(format!(
                "{} values where the stream has {} outputs",
                raw.len(),
                self.width
            ));
        }
        if let Some(c) = cost.filter(|c| !c.is_finite() || *c < 0.0) {
            return self.refuse(format!("cost {c} is not a finite non-negative number"));
        }
        let values = match decode_all(raw) {
            Ok(values) => values,
            Err(reason) => return self.refuse(reason),
        };
        if self.needs_cost && cost.is_none() {
            return self.refuse(NO_COST.into());
        }
        let output = StreamOutput { values, cost };
        if self.batch && self.one_per_tuple.is_some() && !self.outputs.is_empty() {
            // Counted for the message at the tuple's end; the tuple is refused then.
            self.surplus += 1;
            return abi::STATUS_OK;
        }
        if !self.batch {
            self.single = Some(output);
        } else if self.outputs.capacity() == 0 {
            // A function, test or cost gives one output; a sampler grows as it goes.
            self.outputs = if self.max_outputs == 1 {
                vec![output]
            } else {
                let mut outputs = Vec::with_capacity(self.max_outputs.clamp(1, 8));
                outputs.push(output);
                outputs
            };
        } else {
            self.outputs.push(output);
        }
        abi::STATUS_OK
    }

    fn end_tuple(&mut self, status: Status, message: ImtStr) -> Status {
        if !self.batch {
            return abi::STATUS_OK;
        }
        let surplus = std::mem::take(&mut self.surplus);
        let end = match (self.error.take(), self.one_per_tuple) {
            (Some(e), _) => TupleOutcome::Malformed(e),
            (None, _) if status != abi::STATUS_OK => {
                // SAFETY: the plugin's message is valid for the duration of this callback.
                let bytes = unsafe { message.as_bytes() };
                TupleOutcome::Status(status, String::from_utf8_lossy(bytes).into_owned())
            }
            (None, Some(kind)) if surplus > 0 => TupleOutcome::Malformed(format!(
                "a {} gave {} outputs for one input tuple",
                kind.name(),
                self.outputs.len() + surplus
            )),
            (None, _) => TupleOutcome::Outputs(std::mem::take(&mut self.outputs)),
        };
        // A refused tuple's outputs are not kept.
        self.outputs.clear();
        if self.many || self.first.is_some() {
            self.rest.push(end);
        } else {
            self.first = Some(end);
        }
        abi::STATUS_OK
    }
}

/// Why a cost stream's output without a cost is refused.
pub const NO_COST: &str = "a cost stream's output has no cost (push_output was given none)";

/// The host values of an output's wire values, or why one is refused.
fn decode_all(raw: &[ImtValue]) -> Result<Vec<Value>, String> {
    let decode = |(index, raw): (usize, &ImtValue)| {
        // SAFETY: the plugin's values are valid for the duration of the callback.
        unsafe { codec::decode(raw) }.map_err(|reason| format!("output value {index}: {reason}"))
    };
    if let [one] = raw {
        // A one-value output, the usual case, allocated at its fixed size directly; a finite
        // number without the general decoder's call.
        if one.kind == abi::VALUE_NUMBER && one.len == 1 && !one.data.is_null() {
            // SAFETY: the plugin's value points to one readable number for the callback.
            let x = unsafe { *one.data };
            if x.is_finite() {
                return Ok(vec![Value::Number(x)]);
            }
        }
        return decode((0, one)).map(|value| vec![value]);
    }
    raw.iter().enumerate().map(decode).collect()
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

unsafe extern "C" fn push_output(
    host: *mut c_void,
    values: *const ImtValue,
    values_len: usize,
    cost: *const f64,
) -> Status {
    callback(host, |c| {
        let raw: &[ImtValue] = if values_len == 0 {
            &[]
        } else if values.is_null() {
            return c.refuse(format!(
                "push_output was given {values_len} values at a null pointer"
            ));
        } else if values_len > isize::MAX as usize / std::mem::size_of::<ImtValue>() {
            return c.refuse(format!("push_output was given {values_len} values"));
        } else {
            // SAFETY: the plugin passes `values_len` values valid for the callback; the
            // length fits a slice (checked above).
            unsafe { std::slice::from_raw_parts(values, values_len) }
        };
        // SAFETY: the plugin passes a valid number or null.
        let cost = unsafe { cost.as_ref() }.copied();
        c.push_output(raw, cost)
    })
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

    /// `push_output` of `values`, with `cost` if any.
    ///
    /// # Safety
    /// `sink` must be live.
    unsafe fn push(sink: &ImtOutputSink, values: &[ImtValue], cost: Option<f64>) -> Status {
        let cost = cost.as_ref().map_or(std::ptr::null(), |c| c as *const f64);
        // SAFETY: per the contract; the values and the cost outlive the call.
        unsafe { (sink.push_output)(sink.host, values.as_ptr(), values.len(), cost) }
    }

    #[test]
    fn a_next_call_collects_one_output_and_stops_at_garbage() {
        let mut c = OutputCollector::for_next(1);
        let sink = c.sink();
        // SAFETY: `c` outlives the calls and is not moved meanwhile.
        unsafe {
            assert_eq!(push(&sink, &[number(&1.5)], None), abi::STATUS_OK);
        }
        assert_eq!(c.take_output(), Ok(StreamOutput::one(Value::Number(1.5))));

        let mut c = OutputCollector::for_next(1);
        let sink = c.sink();
        // SAFETY: as above.
        unsafe {
            assert_eq!(
                push(&sink, &[number(&f64::NAN)], None),
                abi::STATUS_BAD_INPUT
            );
        }
        assert_eq!(
            c.take_output().unwrap_err(),
            "output value 0: entry 0 of a number value is NaN, not a finite number"
        );

        // A second output, a wrong width, a bad cost and a null pointer are refused too.
        let refused = |write: &dyn Fn(&ImtOutputSink)| {
            let mut c = OutputCollector::for_next(1);
            let sink = c.sink();
            write(&sink);
            c.take_output().unwrap_err()
        };
        // SAFETY: each collector outlives the calls made on its sink.
        unsafe {
            assert_eq!(
                refused(&|s| {
                    push(s, &[number(&1.0)], None);
                    push(s, &[number(&2.0)], None);
                }),
                "next wrote more than one output"
            );
            assert_eq!(
                refused(&|s| {
                    push(s, &[number(&1.0), number(&2.0)], None);
                }),
                "2 values where the stream has 1 outputs"
            );
            assert_eq!(
                refused(&|s| {
                    push(s, &[number(&1.0)], Some(-1.0));
                }),
                "cost -1 is not a finite non-negative number"
            );
            assert_eq!(
                refused(&|s| {
                    (s.push_output)(s.host, std::ptr::null(), 1, std::ptr::null());
                }),
                "push_output was given 1 values at a null pointer"
            );
        }
        // A test that holds may write nothing.
        let mut c = OutputCollector::for_next(0);
        assert_eq!(c.take_output(), Ok(StreamOutput::default()));
    }

    #[test]
    fn a_batch_keeps_each_tuple_apart() {
        let mut c = OutputCollector::for_batch(7, 1, 1);
        let sink = c.sink();
        let message = "no grasp fits";
        let ok = |sink: &ImtOutputSink| {
            // SAFETY: the collector is live.
            unsafe { (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY) }
        };
        // SAFETY: as above.
        unsafe {
            push(&sink, &[number(&1.0)], None);
            ok(&sink);
            (sink.end_tuple)(sink.host, abi::STATUS_FAILED, ImtStr::new(message));
            push(&sink, &[number(&2.0)], None);
            push(&sink, &[number(&3.0)], None);
            ok(&sink);
            // What a refused tuple wrote does not leak into the next.
            push(&sink, &[number(&4.0)], None);
            ok(&sink);
            push(&sink, &[number(&5.0), number(&6.0)], None);
            ok(&sink);
            let short_pose = [0.0; 3];
            let pose = ImtValue {
                kind: abi::VALUE_POSE,
                len: 3,
                data: short_pose.as_ptr(),
                ..number(&0.0)
            };
            push(&sink, &[pose], None);
            ok(&sink);
            push(&sink, &[number(&7.0)], Some(0.5));
            ok(&sink);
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
                TupleOutcome::Malformed("2 values where the stream has 1 outputs".into()),
                TupleOutcome::Malformed("output value 0: a pose needs 7 numbers, got 3".into()),
                TupleOutcome::Outputs(vec![StreamOutput {
                    values: vec![Value::Number(7.0)],
                    cost: Some(0.5),
                }]),
            ]
        );
        // Taking the tuples empties the collector.
        assert_eq!(c.take_tuples(), vec![]);
    }

    #[test]
    fn a_batch_checks_outputs_against_the_kind() {
        // A function asked for up to 4 outputs still gives one per tuple.
        let mut c = OutputCollector::for_batch(2, 4, 1).of_kind(StreamKind::Function);
        let sink = c.sink();
        // SAFETY: `c` outlives the calls and is not moved meanwhile.
        unsafe {
            push(&sink, &[number(&1.0)], None);
            push(&sink, &[number(&2.0)], None);
            push(&sink, &[number(&3.0)], None);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
            push(&sink, &[number(&4.0)], None);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
        }
        assert_eq!(
            c.take_tuples(),
            vec![
                TupleOutcome::Malformed("a function gave 3 outputs for one input tuple".into()),
                TupleOutcome::Outputs(vec![StreamOutput::one(Value::Number(4.0))]),
            ]
        );

        // A cost stream's output needs its cost.
        let mut c = OutputCollector::for_batch(2, 1, 0).of_kind(StreamKind::Cost);
        let sink = c.sink();
        // SAFETY: as above.
        unsafe {
            push(&sink, &[], None);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
            push(&sink, &[], Some(2.0));
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
        }
        assert_eq!(
            c.take_tuples(),
            vec![
                TupleOutcome::Malformed(NO_COST.into()),
                TupleOutcome::Outputs(vec![StreamOutput::cost(2.0)]),
            ]
        );

        // A sampler may give several.
        let mut c = OutputCollector::for_batch(1, 4, 1).of_kind(StreamKind::Sampler);
        let sink = c.sink();
        // SAFETY: as above.
        unsafe {
            push(&sink, &[number(&1.0)], None);
            push(&sink, &[number(&2.0)], None);
            (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY);
        }
        assert_eq!(
            c.take_first(),
            Some(TupleOutcome::Outputs(vec![
                StreamOutput::one(Value::Number(1.0)),
                StreamOutput::one(Value::Number(2.0)),
            ]))
        );
    }
}
