//! Why a study could not be set up, run to completion or merged. A trial that fails or
//! errors is not one of these: it is recorded as a failed trial.

use std::path::PathBuf;

use thiserror::Error;

/// An error of the study harness.
#[derive(Debug, Error)]
pub enum StudyError {
    /// A method name that is not `uc`, `effort` or `mc`.
    #[error("unknown method `{0}`; expected uc, effort or mc (comma-separated, e.g. uc,mc)")]
    UnknownMethod(String),
    /// A method named twice.
    #[error("method `{0}` is listed twice")]
    DuplicateMethod(String),
    /// No method at all.
    #[error("--methods names no method")]
    NoMethods,
    /// Zero trials.
    #[error("--trials must be at least 1")]
    ZeroTrials,
    /// Zero problems (`bench tamp`).
    #[error("--problems must be at least 1")]
    ZeroProblems,
    /// A `--shard` that is not `I/N` with `1 ≤ I ≤ N`.
    #[error("--shard expects I/N with 1 ≤ I ≤ N (e.g. 2/4), got `{0}`")]
    BadShard(String),
    /// A level list (occluder counts, λ_vis weights) that cannot be used.
    #[error("{what}: {message}")]
    BadLevels {
        /// The option.
        what: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A `--semantic` value that is not a scorer.
    #[error(
        "--semantic: `{0}` is not a scorer (expected simulated:ACCURACY with ACCURACY in [0, 1], or openai)"
    )]
    BadScorer(String),
    /// A `--set` that is not `KEY=VALUE`, or that the run config rejects.
    #[error("--set: {0}")]
    BadOverride(String),
    /// A job count of zero, or a thread pool that could not start.
    #[error("--jobs: {0}")]
    Jobs(String),
    /// A file or folder could not be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A results file that is not a study's output.
    #[error("{}: not a study's results.json: {message}", path.display())]
    BadResults {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Shard outputs of different studies, or overlapping shards.
    #[error("cannot merge: {0}")]
    Merge(String),
}

impl StudyError {
    /// An I/O error at `path`.
    pub fn io(path: impl Into<PathBuf>, error: impl std::fmt::Display) -> StudyError {
        StudyError::Io {
            path: path.into(),
            message: error.to_string(),
        }
    }
}
