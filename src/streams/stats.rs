//! Per-stream call statistics, safe to update from parallel callers.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Distinct error messages kept per stream.
pub const KEPT_MESSAGES: usize = 5;
/// Errors looked at for distinct messages: past these, a stream's errors are only counted
/// (formatting every message of a stream that fails thousands of times would cost more than
/// the calls).
const NOTED_ERRORS: u64 = 256;

/// Counters of one bound stream.
#[derive(Debug, Default)]
pub struct StreamCounters {
    calls: AtomicU64,
    successes: AtomicU64,
    failures: AtomicU64,
    errors: AtomicU64,
    nanos: AtomicU64,
    noted: AtomicU64,
    messages: Mutex<Vec<String>>,
}

impl StreamCounters {
    /// Records one call that took `elapsed` and produced at least one output (`success`),
    /// nothing (`!success`, not `misbehaved`), or misbehaved (panic, bad output, timeout).
    pub fn record(&self, elapsed: Duration, success: bool, misbehaved: bool) {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let counter = if success {
            &self.successes
        } else if misbehaved {
            &self.errors
        } else {
            &self.failures
        };
        counter.fetch_add(1, Ordering::Relaxed);
        let nanos = u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX);
        self.nanos.fetch_add(nanos, Ordering::Relaxed);
    }

    /// Keeps the message of a failed call, if it is one of the first [`KEPT_MESSAGES`]
    /// distinct ones; `message` is only formatted while there is room.
    pub fn note(&self, message: impl FnOnce() -> String) {
        if self.noted.fetch_add(1, Ordering::Relaxed) >= NOTED_ERRORS {
            return;
        }
        let Ok(mut kept) = self.messages.lock() else {
            return;
        };
        if kept.len() >= KEPT_MESSAGES {
            return;
        }
        let message = message();
        if !kept.contains(&message) {
            kept.push(message);
        }
    }

    /// The first distinct error messages, oldest first.
    pub fn messages(&self) -> Vec<String> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// A copy of the counters now.
    pub fn snapshot(&self) -> StreamStats {
        StreamStats {
            calls: self.calls.load(Ordering::Relaxed),
            successes: self.successes.load(Ordering::Relaxed),
            failures: self.failures.load(Ordering::Relaxed),
            errors: self.errors.load(Ordering::Relaxed),
            total_time_s: self.nanos.load(Ordering::Relaxed) as f64 * 1e-9,
        }
    }

    /// Sets every counter back to zero.
    pub fn reset(&self) {
        for c in [
            &self.calls,
            &self.successes,
            &self.failures,
            &self.errors,
            &self.nanos,
            &self.noted,
        ] {
            c.store(0, Ordering::Relaxed);
        }
        if let Ok(mut kept) = self.messages.lock() {
            kept.clear();
        }
    }
}

/// Statistics of one stream, as reported.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StreamStats {
    /// Calls (one per instance evaluation or batch entry).
    pub calls: u64,
    /// Calls that produced at least one output (or a test that held).
    pub successes: u64,
    /// Calls that produced nothing.
    pub failures: u64,
    /// Calls in which the stream misbehaved: panicked, timed out, returned garbage.
    pub errors: u64,
    /// Total time inside the stream, seconds.
    pub total_time_s: f64,
}

impl StreamStats {
    /// Mean time per call in seconds (0 when never called).
    pub fn mean_time_s(&self) -> f64 {
        if self.calls == 0 {
            0.0
        } else {
            self.total_time_s / self.calls as f64
        }
    }

    /// The sum of two records.
    pub fn merged(&self, other: &StreamStats) -> StreamStats {
        StreamStats {
            calls: self.calls + other.calls,
            successes: self.successes + other.successes,
            failures: self.failures + other.failures,
            errors: self.errors + other.errors,
            total_time_s: self.total_time_s + other.total_time_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_each_outcome_once() {
        let c = StreamCounters::default();
        c.record(Duration::from_millis(2), true, false);
        c.record(Duration::from_millis(4), false, false);
        c.record(Duration::from_millis(6), false, true);
        let s = c.snapshot();
        assert_eq!((s.calls, s.successes, s.failures, s.errors), (3, 1, 1, 1));
        assert!((s.mean_time_s() - 0.004).abs() < 1e-9);
        c.reset();
        assert_eq!(c.snapshot().calls, 0);
    }
}

/// A stream's statistics with its name, for records.
#[derive(Clone, Debug, serde::Serialize)]
pub struct NamedStreamStats {
    /// The stream.
    pub name: String,
    /// Its counters.
    #[serde(flatten)]
    pub stats: StreamStats,
    /// Its first distinct error messages (at most [`KEPT_MESSAGES`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub first_errors: Vec<String>,
}
