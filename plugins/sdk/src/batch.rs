//! Where the outputs of [`crate::Stream::evaluate_batch`] go: tuple by tuple, in input
//! order, straight to the host's sink as they are produced (or into memory, for a plugin's
//! own tests).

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
    refused: std::vec::IntoIter<(usize, StreamError)>,
    /// The host's index of the next refused tuple (`usize::MAX` when none is left), so the
    /// usual case costs one comparison per output.
    next_refused: usize,
    /// The host's index of the current tuple.
    position: usize,
}

impl<'a> SinkTarget<'a> {
    /// The sink, once the refused tuples due before the current one are closed.
    #[inline]
    fn due(&mut self) -> Result<&'a ImtOutputSink, StreamError> {
        if self.next_refused == self.position {
            self.close_refused()?;
        }
        Ok(self.sink)
    }

    /// Closes the refused tuples due at the current position.
    #[cold]
    fn close_refused(&mut self) -> Result<(), StreamError> {
        while self.next_refused == self.position {
            let Some((_, error)) = self.refused.next() else {
                break;
            };
            self.position += 1;
            self.next_refused = self.refused.as_slice().first().map_or(usize::MAX, |r| r.0);
            end_tuple(self.sink, Err(error))?;
        }
        Ok(())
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
                next_refused: refused.first().map_or(usize::MAX, |r| r.0),
                refused: refused.into_iter(),
                position: 0,
            }),
            ended: 0,
        }
    }

    /// Adds `output` to the current tuple.
    // Inlined into the plugin's own crate, where the default `Stream::evaluate_batch` is
    // compiled: it runs once per output of a batch.
    #[inline]
    pub fn output(&mut self, output: StreamOutput) -> Result<(), StreamError> {
        match &mut self.target {
            Target::Memory { open, .. } => {
                open.push(output);
                Ok(())
            }
            Target::Sink(target) => write_output(target.due()?, &output),
        }
    }

    /// Closes the current tuple: `Ok` keeps its outputs, an error replaces them.
    #[inline]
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

/// Closes the current input tuple on `sink` with the status of `result` and, unless OK, its
/// message.
#[inline]
pub(crate) fn end_tuple(
    sink: &ImtOutputSink,
    result: Result<(), StreamError>,
) -> Result<(), StreamError> {
    let s = match result {
        // SAFETY: the host's callback, valid for the call.
        Ok(()) => unsafe { (sink.end_tuple)(sink.host, abi::STATUS_OK, ImtStr::EMPTY) },
        Err(e) => {
            let message = e.to_string();
            // SAFETY: as above; `message` outlives the call.
            unsafe { (sink.end_tuple)(sink.host, e.status(), ImtStr::new(&message)) }
        }
    };
    if s != abi::STATUS_OK {
        return Err(StreamError::Internal(format!(
            "the host refused a tuple's end (status {s})"
        )));
    }
    Ok(())
}
