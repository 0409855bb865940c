//! Where the outputs of [`crate::Stream::evaluate_batch`] go: tuple by tuple, in input
//! order, straight to the host's sink as they are produced (or into memory, for a plugin's
//! own tests).

use std::iter::Peekable;

use crate::abi::{self, ImtOutputSink, ImtStr};
use crate::export::write_output;
use crate::stream::{StreamError, StreamOutput};

/// The outputs of a batch, written one input tuple at a time: [`BatchOutputs::output`] for
/// each output of the current tuple, then [`BatchOutputs::end_tuple`] with how it went.
///
/// ```
/// use imagine_tamp_plugin_sdk::{BatchOutputs, StreamError, StreamOutput};
/// let mut out = BatchOutputs::in_memory();
/// out.output(StreamOutput::cost(1.0))?;
/// out.end_tuple(Ok(()))?;
/// out.end_tuple(Err(StreamError::failed("no solution")))?;
/// let results = out.into_results();
/// assert_eq!(results[0], Ok(vec![StreamOutput::cost(1.0)]));
/// assert!(results[1].is_err());
/// # Ok::<(), StreamError>(())
/// ```
pub struct BatchOutputs<'a> {
    target: Target<'a>,
    ended: usize,
}

enum Target<'a> {
    Sink(SinkTarget<'a>),
    Memory {
        results: Vec<Result<Vec<StreamOutput>, StreamError>>,
        open: Vec<StreamOutput>,
    },
}

/// The host's sink, and where in the host's order of tuples the batch is.
struct SinkTarget<'a> {
    sink: &'a ImtOutputSink,
    /// Tuples the SDK could not decode, answered at their place in the host's order.
    refused: Peekable<std::vec::IntoIter<(usize, StreamError)>>,
    /// The host's index of the current tuple.
    position: usize,
}

impl<'a> SinkTarget<'a> {
    /// The sink, once the refused tuples due before the current one are closed.
    fn due(&mut self) -> Result<&'a ImtOutputSink, StreamError> {
        while let Some((_, error)) = self.refused.next_if(|(at, _)| *at == self.position) {
            self.position += 1;
            end_tuple(self.sink, Err(error))?;
        }
        Ok(self.sink)
    }
}

impl BatchOutputs<'static> {
    /// Outputs kept in memory: what a plugin's unit tests give its `evaluate_batch`.
    pub fn in_memory() -> Self {
        BatchOutputs {
            target: Target::Memory {
                results: Vec::new(),
                open: Vec::new(),
            },
            ended: 0,
        }
    }
}

impl<'a> BatchOutputs<'a> {
    /// Outputs written to `sink`; `refused` (ascending host indices) are the tuples that did
    /// not decode, answered with their errors in their places.
    pub(crate) fn to_sink(sink: &'a ImtOutputSink, refused: Vec<(usize, StreamError)>) -> Self {
        BatchOutputs {
            target: Target::Sink(SinkTarget {
                sink,
                refused: refused.into_iter().peekable(),
                position: 0,
            }),
            ended: 0,
        }
    }

    /// Adds `output` to the current tuple.
    pub fn output(&mut self, output: StreamOutput) -> Result<(), StreamError> {
        match &mut self.target {
            Target::Memory { open, .. } => {
                open.push(output);
                Ok(())
            }
            Target::Sink(target) => write_closed(target.due()?, &output),
        }
    }

    /// Closes the current tuple: `Ok` keeps its outputs, an error replaces them.
    pub fn end_tuple(&mut self, result: Result<(), StreamError>) -> Result<(), StreamError> {
        self.ended += 1;
        match &mut self.target {
            Target::Memory { results, open } => {
                let outputs = std::mem::take(open);
                results.push(result.map(|()| outputs));
                Ok(())
            }
            Target::Sink(target) => {
                let sink = target.due()?;
                target.position += 1;
                end_tuple(sink, result)
            }
        }
    }

    /// How many tuples [`BatchOutputs::end_tuple`] closed.
    pub fn ended(&self) -> usize {
        self.ended
    }

    /// Every closed tuple's result, in order (in memory; empty for the host's sink, which
    /// has them already).
    pub fn into_results(self) -> Vec<Result<Vec<StreamOutput>, StreamError>> {
        match self.target {
            Target::Memory { results, .. } => results,
            Target::Sink(_) => Vec::new(),
        }
    }

    /// Answers the refused tuples after the last one the stream closed, and checks that it
    /// closed `expected`.
    pub(crate) fn finish(mut self, expected: usize) -> Result<(), StreamError> {
        if self.ended != expected {
            return Err(StreamError::Internal(format!(
                "evaluate_batch ended {} of its {expected} input tuples",
                self.ended
            )));
        }
        if let Target::Sink(target) = &mut self.target {
            for (_, error) in &mut target.refused {
                end_tuple(target.sink, Err(error))?;
            }
        }
        Ok(())
    }
}

/// Writes `output` to `sink` and closes it.
pub(crate) fn write_closed(sink: &ImtOutputSink, output: &StreamOutput) -> Result<(), StreamError> {
    write_output(sink, output)?;
    // SAFETY: the host's callback, valid for the call.
    let s = unsafe { (sink.end_output)(sink.host) };
    if s != abi::STATUS_OK {
        return Err(StreamError::Internal(format!(
            "the host refused an output (status {s})"
        )));
    }
    Ok(())
}

/// Closes the current input tuple on `sink` with the status of `result` and, unless OK, its
/// message.
pub(crate) fn end_tuple(
    sink: &ImtOutputSink,
    result: Result<(), StreamError>,
) -> Result<(), StreamError> {
    let (status, message) = match result {
        Ok(()) => (abi::STATUS_OK, String::new()),
        Err(e) => (e.status(), e.to_string()),
    };
    // SAFETY: the host's callback, valid for the call; `message` outlives it.
    let s = unsafe { (sink.end_tuple)(sink.host, status, ImtStr::new(&message)) };
    if s != abi::STATUS_OK {
        return Err(StreamError::Internal(format!(
            "the host refused a tuple's end (status {s})"
        )));
    }
    Ok(())
}
