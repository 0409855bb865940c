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

/// Collects what a plugin writes during one `next` or `evaluate_batch` call.
#[derive(Debug, Default)]
pub struct OutputCollector {
    /// Values of the open output.
    open: Vec<Value>,
    /// The open output's cost.
    cost: Option<f64>,
    /// Closed outputs of the open tuple (batch).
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
    /// Values per output, the size of each output's vector.
    width: usize,
    batch: bool,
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

    /// How many input tuples the plugin has closed.
    pub fn tuples_ended(&self) -> usize {
        usize::from(self.first.is_some()) + self.rest.len()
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
        Ok(StreamOutput {
            values: std::mem::take(&mut self.open),
            cost: self.cost.take(),
        })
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

    fn push(&mut self, raw: &ImtValue) -> Status {
        self.wrote_something = true;
        if self.error.is_some() {
            // The output is refused already; what follows is not kept.
            return self.refuse(String::new());
        }
        // SAFETY: the plugin's value is valid for the duration of this callback.
        match unsafe { codec::decode(raw) } {
            Ok(value) => {
                if self.open.capacity() == 0 {
                    // Allocated at its final size at once: growing an empty vector takes
                    // the slow path.
                    self.open = Vec::with_capacity(self.width.max(1));
                }
                self.open.push(value);
                abi::STATUS_OK
            }
            Err(reason) => {
                let index = self.open.len();
                self.refuse(format!("output value {index}: {reason}"))
            }
        }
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
        if self.error.is_none() {
            if self.outputs.len() == self.max_outputs {
                self.error = Some(format!(
                    "gave more than the {} outputs asked for",
                    self.max_outputs
                ));
            } else {
                if self.outputs.capacity() == 0 {
                    // A function, test or cost gives one output; a sampler grows as it goes.
                    self.outputs = Vec::with_capacity(self.max_outputs.clamp(1, 8));
                }
                self.outputs.push(StreamOutput {
                    values: std::mem::take(&mut self.open),
                    cost: self.cost.take(),
                });
            }
        }
        self.open.clear();
        self.cost = None;
        abi::STATUS_OK
    }

    fn end_tuple(&mut self, status: Status, message: ImtStr) -> Status {
        if !self.batch {
            return abi::STATUS_OK;
        }
        let leftover = !self.open.is_empty() || self.cost.is_some();
        // Values written without closing their output belong to no output.
        self.open.clear();
        self.cost = None;
        let end = match self.error.take() {
            Some(e) => TupleOutcome::Malformed(e),
            None if status != abi::STATUS_OK => {
                // SAFETY: the plugin's message is valid for the duration of this callback.
                let bytes = unsafe { message.as_bytes() };
                TupleOutcome::Status(status, String::from_utf8_lossy(bytes).into_owned())
            }
            None if leftover => TupleOutcome::Malformed(
                "wrote output values without closing the output (end_output)".into(),
            ),
            None => TupleOutcome::Outputs(std::mem::take(&mut self.outputs)),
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
        let mut c = OutputCollector::for_next(1);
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
        let mut c = OutputCollector::for_batch(7, 1, 1);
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
        // Taking the tuples empties the collector.
        assert_eq!(c.take_tuples(), vec![]);
    }
}
