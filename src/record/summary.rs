//! What a finished recording holds.

use std::collections::BTreeMap;
use std::path::PathBuf;

/// Returned by [`crate::record::Recorder::finish`]: where the log went and what it holds.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RecordSummary {
    /// The file written; `None` for a recorder that writes nothing.
    pub path: Option<PathBuf>,
    /// Messages written per topic (topics with no message are absent).
    pub messages: BTreeMap<String, u64>,
    /// Size of the finished file in bytes (0 when nothing was written).
    pub bytes: u64,
}

impl RecordSummary {
    /// Messages written over all topics.
    pub fn total_messages(&self) -> u64 {
        self.messages.values().sum()
    }

    /// Messages written on `topic` (0 for a topic never used).
    pub fn count(&self, topic: &str) -> u64 {
        self.messages.get(topic).copied().unwrap_or(0)
    }
}
