//! Why grounding a domain and problem failed.

use crate::pddl::{Diagnostic, Location};

/// An error raised while grounding a lowered domain and problem.
///
/// Every variant that stems from a place in a file carries its [`Location`], so the
/// command line can render it as a `file:line:col` diagnostic ([`GroundError::to_diagnostic`]).
#[derive(Debug, thiserror::Error)]
pub enum GroundError {
    /// A constant used in a formula is neither a domain constant nor a problem object.
    #[error("{}: unknown object `{name}`", .location.describe())]
    UnknownObject {
        /// The object's name.
        name: String,
        /// Where it was used.
        location: Location,
    },
    /// A variable is used outside the parameters and quantifiers that bind it.
    #[error("{}: variable `{name}` is not bound by a parameter or quantifier", .location.describe())]
    UnboundVariable {
        /// The variable, with its `?`.
        name: String,
        /// Where it was used.
        location: Location,
    },
    /// An effect adds or deletes an atom of a derived predicate.
    #[error("{}: derived predicate `{predicate}` cannot appear in an effect", .location.describe())]
    DerivedInEffect {
        /// The derived predicate.
        predicate: String,
        /// The effect.
        location: Location,
    },
    /// The initial state lists an atom of a derived predicate.
    #[error("{}: derived predicate `{predicate}` cannot appear in the initial state", .location.describe())]
    DerivedInInit {
        /// The derived predicate.
        predicate: String,
        /// The init atom.
        location: Location,
    },
    /// The derived predicates depend on their own negation, so no stratification exists.
    #[error(
        "{}: derived predicate `{predicate}` depends on its own negation (through {cycle}); \
         the axioms cannot be stratified",
        .location.describe()
    )]
    Unstratifiable {
        /// The derived predicate whose rules close a negative cycle.
        predicate: String,
        /// The predicates on the cycle, as written by the user where possible.
        cycle: String,
        /// Its declaration or rule.
        location: Location,
    },
    /// An action's cost refers to a function value the problem's `:init` does not give.
    #[error(
        "{}: cost of action {action} needs {function}, which the problem's :init does not define \
         (PDDL leaves it undefined)",
        .location.describe()
    )]
    MissingCostValue {
        /// The ground function term, e.g. `(road-length a b)`.
        function: String,
        /// The ground action, e.g. `(drive t1 a b)`.
        action: String,
        /// The cost expression in the domain.
        location: Location,
    },
    /// An action's cost evaluates to a negative number or not a number.
    #[error("{}: cost of action {action} is {value}; action costs must be non-negative", .location.describe())]
    NegativeCost {
        /// The ground action.
        action: String,
        /// The computed cost.
        value: f64,
        /// The cost expression in the domain.
        location: Location,
    },
    /// `(increase (total-cost) ...)` under `when` or `forall`: the ground task has one cost
    /// per action.
    #[error(
        "{}: a cost increase inside `when` or `forall` is not supported; \
         move it to the action's top-level effect",
        .location.describe()
    )]
    ConditionalCost {
        /// The cost effect.
        location: Location,
    },
    /// Grounding would produce more instances than the configured bound.
    #[error("{}: grounding {what} exceeds the limit of {limit} instances", .location.describe())]
    TooManyInstances {
        /// What was being instantiated (e.g. "the quantifier", "reachable facts").
        what: String,
        /// The bound.
        limit: usize,
        /// The construct that blew up.
        location: Location,
    },
    /// Grounding would take more memory than its budget.
    #[error(
        "{}: grounding the reachable facts and actions would take more than {} MiB",
        .location.describe(),
        .bytes >> 20
    )]
    MemoryBudget {
        /// The budget, bytes.
        bytes: usize,
        /// The problem.
        location: Location,
    },
    /// The time limit passed while grounding.
    #[error("{}: the time limit was reached while grounding", .location.describe())]
    TimeLimit {
        /// The problem.
        location: Location,
    },
}

impl GroundError {
    /// Where the error happened.
    pub fn location(&self) -> &Location {
        match self {
            GroundError::UnknownObject { location, .. }
            | GroundError::UnboundVariable { location, .. }
            | GroundError::DerivedInEffect { location, .. }
            | GroundError::DerivedInInit { location, .. }
            | GroundError::Unstratifiable { location, .. }
            | GroundError::MissingCostValue { location, .. }
            | GroundError::NegativeCost { location, .. }
            | GroundError::ConditionalCost { location, .. }
            | GroundError::TooManyInstances { location, .. }
            | GroundError::MemoryBudget { location, .. }
            | GroundError::TimeLimit { location, .. } => location,
        }
    }

    /// The error as a diagnostic with the offending line and a caret (the message without
    /// the leading `file:line:col`, which the diagnostic prints itself).
    pub fn to_diagnostic(&self) -> Diagnostic {
        let location = self.location();
        let full = self.to_string();
        let prefix = format!("{}: ", location.describe());
        let message = full.strip_prefix(&prefix).unwrap_or(&full).to_string();
        Diagnostic::error(&location.file, location.span, message)
    }
}
