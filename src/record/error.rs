//! Errors of the run log.

use std::path::PathBuf;

use crate::robot::KinematicsError;

/// Why recording failed. Every variant names the file being written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created (missing directory, no permission, …).
    #[error("cannot create run log `{path}`: {source}")]
    Create {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The MCAP writer failed (writing, flushing or closing the file).
    #[error("cannot write run log `{path}`: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The writer's reason.
        source: foxglove::FoxgloveError,
    },
    /// The finished file could not be flushed to disk or measured.
    #[error("cannot finish run log `{path}`: {source}")]
    Flush {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A message could not be encoded.
    #[error("cannot encode a message for topic `{topic}` of run log `{path}`: {reason}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The encoder's reason.
        reason: String,
    },
    /// A time stamp was negative, not finite, or beyond the representable range.
    #[error(
        "time {time} s on topic `{topic}` of run log `{path}` is not a finite, non-negative run time"
    )]
    InvalidTime {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The offending time in seconds.
        time: f64,
    },
    /// A topic name the caller chose is not a valid topic.
    #[error("invalid topic `{topic}` for run log `{path}`: {reason}")]
    InvalidTopic {
        /// The file.
        path: PathBuf,
        /// The topic as given.
        topic: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A topic was first used for one message type and now for another.
    #[error(
        "topic `{topic}` of run log `{path}` carries `{existing}` messages, cannot log `{requested}` on it"
    )]
    SchemaConflict {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The schema the topic was created with.
        existing: String,
        /// The schema of the rejected message.
        requested: String,
    },
    /// A robot configuration or trajectory did not fit the robot model.
    #[error("cannot record the robot in run log `{path}`: {source}")]
    Kinematics {
        /// The file.
        path: PathBuf,
        /// What did not fit.
        source: KinematicsError,
    },
    /// The recorder was used after [`crate::record::Recorder::finish`].
    #[error("run log `{path}` is already finished")]
    Finished {
        /// The file.
        path: PathBuf,
    },
}
