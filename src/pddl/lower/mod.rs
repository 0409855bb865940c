//! Typed lowering: S-expressions to the AST of domain and problem files, with requirement,
//! name, arity and type checks that report `file:line:col` and what was expected.
//!
//! Type checking of arguments: a constant or object must be of the expected type (or a
//! subtype); a variable only needs a type that overlaps the expected one (one is a subtype of
//! the other), since the atom is simply false for objects outside the intersection. Disjoint
//! types can never match and are reported.

pub(crate) mod common;
mod condition;
mod domain;
pub(crate) mod effect;
mod problem;
mod requirements;

pub use domain::lower_domain;
pub use problem::{check_problem, lower_problem};
