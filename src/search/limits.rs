//! Budgets that cut a search short.

use std::fmt;
use std::time::{Duration, Instant};

/// Limits on one search. A cut search reports the plans it proved so far and says it was
/// cut; it never claims that no plan exists.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchLimits {
    /// Most distinct states to store.
    pub max_states: Option<usize>,
    /// Wall-clock budget.
    pub time_limit: Option<Duration>,
    /// Most plan prefixes the top-K enumeration may hold (bounds its memory).
    pub max_prefixes: Option<usize>,
    /// Most bytes the stored states, their bookkeeping and the open list may take, by the
    /// search's own count of what it allocated.
    pub max_memory: Option<usize>,
}

impl Default for SearchLimits {
    fn default() -> Self {
        SearchLimits {
            max_states: None,
            time_limit: None,
            // About 1 GiB of prefix nodes and queue entries.
            max_prefixes: Some(20_000_000),
            // A search that would grow past this would take the machine down with it.
            max_memory: Some(8 << 30),
        }
    }
}

/// Which budget ran out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimitReached {
    /// `max_states` distinct states were stored.
    States(usize),
    /// The time limit passed.
    Time(Duration),
    /// The enumeration held `max_prefixes` prefixes.
    Prefixes(usize),
    /// The search's memory reached `max_memory` bytes.
    Memory(usize),
}

impl fmt::Display for LimitReached {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LimitReached::States(n) => write!(f, "the state limit ({n} states) was reached"),
            LimitReached::Time(d) => {
                write!(f, "the time limit ({:.3} s) was reached", d.as_secs_f64())
            }
            LimitReached::Prefixes(n) => {
                write!(f, "the enumeration limit ({n} plan prefixes) was reached")
            }
            LimitReached::Memory(n) => write!(
                f,
                "the memory limit ({} MiB) was reached",
                n.div_ceil(1024 * 1024)
            ),
        }
    }
}

/// Checks the budgets against a start time.
#[derive(Clone, Debug)]
pub(crate) struct Budget {
    limits: SearchLimits,
    start: Instant,
}

impl Budget {
    pub(crate) fn new(limits: SearchLimits) -> Self {
        Budget {
            limits,
            start: Instant::now(),
        }
    }

    pub(crate) fn elapsed(&self) -> Duration {
        self.start.elapsed()
    }

    pub(crate) fn check_states(&self, states: usize) -> Result<(), LimitReached> {
        match self.limits.max_states {
            Some(max) if states > max => Err(LimitReached::States(max)),
            _ => Ok(()),
        }
    }

    pub(crate) fn check_memory(&self, bytes: usize) -> Result<(), LimitReached> {
        match self.limits.max_memory {
            Some(max) if bytes > max => Err(LimitReached::Memory(max)),
            _ => Ok(()),
        }
    }

    pub(crate) fn check_prefixes(&self, prefixes: usize) -> Result<(), LimitReached> {
        match self.limits.max_prefixes {
            Some(max) if prefixes > max => Err(LimitReached::Prefixes(max)),
            _ => Ok(()),
        }
    }

    pub(crate) fn check_time(&self) -> Result<(), LimitReached> {
        match self.limits.time_limit {
            Some(limit) if self.start.elapsed() > limit => Err(LimitReached::Time(limit)),
            _ => Ok(()),
        }
    }
}
