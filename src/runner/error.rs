//! Why a run could not go on.

use thiserror::Error;

/// An error that stops a trial (a failed plan or detection is not one: those are outcomes).
#[derive(Debug, Error)]
pub enum RunError {
    /// The run config or task files are unusable.
    #[error("{0}")]
    Setup(String),
    /// A scene object's name is not a PDDL identifier.
    #[error(
        "scene object `{0}` cannot be a PDDL object: use lower-case letters, digits, `_` and `-`, starting with a letter"
    )]
    BadObjectName(String),
    /// The scene hypothesis lacks the ghost target.
    #[error("the planning scene has no ghost target `{0}`")]
    NoGhost(String),
    /// The generated problem did not lower (a domain that does not fit object search).
    #[error("the planning problem does not fit the domain: {0}")]
    Problem(String),
    /// The belief rejected an update.
    #[error("belief: {0}")]
    Belief(#[from] crate::belief::BeliefError),
    /// The executor failed.
    #[error("executor: {0}")]
    Exec(#[from] crate::exec::ExecError),
    /// The scene hypothesis could not be built.
    #[error("imagination: {0}")]
    Imagine(String),
    /// The engine could not plan (a domain or stream file that does not fit).
    #[error(transparent)]
    Engine(#[from] crate::tamp::TampError),
    /// The run log could not be written.
    #[error("run log: {0}")]
    Record(String),
}
