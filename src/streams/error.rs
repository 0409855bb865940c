//! Errors of the stream runtime.

/// Why a stream call or a binding failed.
///
/// A [`StreamError::Failed`] is an ordinary outcome (no IK solution, no free placement);
/// every other variant means the stream or its binding misbehaved. The planner treats all of
/// them as a failure of that stream instance and goes on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StreamError {
    /// The stream ran and found nothing (not a bug).
    #[error("stream `{stream}` failed: {reason}")]
    Failed {
        /// The stream.
        stream: String,
        /// What it reported.
        reason: String,
    },
    /// An input value has the wrong kind or content.
    #[error("stream `{stream}`: input {index} {reason}")]
    BadInput {
        /// The stream.
        stream: String,
        /// Position among the inputs.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The stream returned something its declaration does not allow.
    #[error("stream `{stream}` returned an invalid output: {reason}")]
    BadOutput {
        /// The stream.
        stream: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The implementation panicked (contained at the boundary).
    #[error("stream `{stream}` panicked: {message}")]
    Panicked {
        /// The stream.
        stream: String,
        /// The panic message.
        message: String,
    },
    /// The call ran past its time limit.
    #[error("stream `{stream}` timed out after {seconds} s")]
    TimedOut {
        /// The stream.
        stream: String,
        /// The limit.
        seconds: f64,
    },
    /// A plugin-level problem (loading, ABI, status code), with the plugin file.
    #[error("plugin {plugin}: stream `{stream}`: {reason}")]
    Plugin {
        /// The plugin library's path.
        plugin: String,
        /// The stream.
        stream: String,
        /// What went wrong.
        reason: String,
    },
    /// The name is not bound to any implementation.
    #[error("stream `{0}` is not bound to an implementation")]
    Unbound(String),
    /// The stream needs context the caller did not give (e.g. no scene).
    #[error("stream `{stream}` needs {what} in its context")]
    MissingContext {
        /// The stream.
        stream: String,
        /// What is missing.
        what: &'static str,
    },
}

impl StreamError {
    /// A [`StreamError::Failed`].
    pub fn failed(stream: impl Into<String>, reason: impl Into<String>) -> Self {
        StreamError::Failed {
            stream: stream.into(),
            reason: reason.into(),
        }
    }

    /// A [`StreamError::BadInput`].
    pub fn bad_input(stream: impl Into<String>, index: usize, reason: impl Into<String>) -> Self {
        StreamError::BadInput {
            stream: stream.into(),
            index,
            reason: reason.into(),
        }
    }

    /// True for an ordinary failure, false when the stream misbehaved.
    pub fn is_ordinary_failure(&self) -> bool {
        matches!(self, StreamError::Failed { .. })
    }
}
