//! The host's side of [`ImtOutputSink`]: callbacks that copy a plugin's outputs into owned
//! [`StreamOutput`]s, refusing malformed and non-finite values as they arrive.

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
    values: Vec<Value>,
    cost: Option<f64>,
    wrote_something: bool,
    /// The first problem with the current tuple (batch) or output (`next`).
    error: Option<String>,
    outputs: Vec<StreamOutput>,
    tuples: Vec<TupleOutcome>,
    max_outputs: usize,
    batch: bool,
}

impl OutputCollector {
    /// A collector for one `next` call of a stream with `outputs` output values.
    pub fn for_next(outputs: usize) -> OutputCollector {
        OutputCollector {
            values: Vec::with_capacity(outputs),
            ..OutputCollector::default()
        }
    }

    /// A collector for a batch of at most `max_outputs` outputs per tuple.
    pub fn for_batch(tuples: usize, max_outputs: usize) -> OutputCollector {
        OutputCollector {
            tuples: Vec::with_capacity(tuples),
            max_outputs,
            batch: true,
            ..OutputCollector::default()
        }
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

    /// After `next` returned OK: the output it wrote, or why it was refused.
    pub fn into_output(self) -> Result<StreamOutput, String> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(StreamOutput {
                values: self.values,
                cost: self.cost,
            }),
        }
    }

    /// Whether the plugin wrote anything (for `next` returning EXHAUSTED, which must not).
    pub fn wrote_something(&self) -> bool {
        self.wrote_something
    }

    /// After `evaluate_batch` returned OK: each tuple's outcome, in order.
    pub fn into_tuples(self) -> Vec<TupleOutcome> {
        self.tuples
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
        // SAFETY: the plugin's value is valid for the duration of this callback.
        match unsafe { codec::decode(raw) } {
            Ok(value) => {
                self.values.push(value);
                abi::STATUS_OK
            }
            Err(reason) => {
                let index = self.values.len();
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
        let output = StreamOutput {
            values: std::mem::take(&mut self.values),
            cost: self.cost.take(),
        };
        self.outputs.push(output);
        if self.outputs.len() > self.max_outputs && self.error.is_none() {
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
        let outputs = std::mem::take(&mut self.outputs);
        let leftover = !self.values.is_empty() || self.cost.is_some();
        self.values.clear();
        self.cost = None;
        let outcome = match self.error.take() {
            Some(e) => TupleOutcome::Malformed(e),
            None if status != abi::STATUS_OK => {
                // SAFETY: the plugin's message is valid for the duration of this callback.
                let text = String::from_utf8_lossy(unsafe { message.as_bytes() }).into_owned();
                TupleOutcome::Status(status, text)
            }
            None if leftover => TupleOutcome::Malformed(
                "wrote output values without closing the output (end_output)".into(),
            ),
            None => TupleOutcome::Outputs(outputs),
        };
        self.tuples.push(outcome);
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
            c.into_output().unwrap_err(),
            "output value 1: entry 0 of a number value is NaN, not a finite number"
        );
    }

    #[test]
    fn a_batch_keeps_each_tuple_apart() {
        let mut c = OutputCollector::for_batch(3, 1);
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
        }
        let tuples = c.into_tuples();
        assert_eq!(
            tuples,
            vec![
                TupleOutcome::Outputs(vec![StreamOutput::one(Value::Number(1.0))]),
                TupleOutcome::Status(abi::STATUS_FAILED, message.into()),
                TupleOutcome::Malformed("gave more than the 1 outputs asked for".into()),
            ]
        );
    }
}
