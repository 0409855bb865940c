//! Errors of the TAMP engine.

use crate::exec::ExecError;

/// Why a TAMP solve could not run (a solve that runs and fails is a record, not an error).
#[derive(Debug, thiserror::Error)]
pub enum TampError {
    /// The user's files or config do not fit together (exit 2); the message names
    /// `file:line:col` or the config key.
    #[error("{0}")]
    BadInput(String),
    /// The executor failed in a way that ends the run (a lost robot link).
    #[error(transparent)]
    Exec(#[from] ExecError),
    /// The time limit passed during this phase (planning reports it as an outcome).
    #[error("the time limit was reached while {0}")]
    TimeLimit(String),
    /// Something the engine needs could not be computed.
    #[error("{0}")]
    Engine(String),
}
