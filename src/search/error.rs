//! Errors raised before or during search.

use thiserror::Error;

/// Why a search could not be run on a task.
#[derive(Debug, Error, PartialEq)]
pub enum SearchError {
    /// `k` must be at least 1.
    #[error("the number of plans requested must be at least 1 (got {0})")]
    ZeroPlansRequested(usize),
    /// An action's cost is negative, NaN or infinite.
    #[error("action `{action}` has cost {cost}; costs must be finite and non-negative")]
    InvalidActionCost {
        /// The action in PDDL syntax.
        action: String,
        /// The offending cost.
        cost: f64,
    },
    /// A condition or effect names an atom the task does not have.
    #[error("{context} refers to atom #{atom}, but the task has only {atoms} atoms")]
    AtomOutOfRange {
        /// Where the reference was found (an action, an axiom, the goal).
        context: String,
        /// The atom index.
        atom: u32,
        /// Number of atoms in the task.
        atoms: usize,
    },
    /// The initial state holds more bits than the task has atoms.
    #[error("the initial state has {words} words, but {atoms} atoms need {expected}")]
    InitialStateSize {
        /// Words in the initial state.
        words: usize,
        /// Words needed.
        expected: usize,
        /// Number of atoms.
        atoms: usize,
    },
}
