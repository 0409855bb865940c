//! Reading PDDL: S-expressions with spans, typed lowering of domain, problem and stream files,
//! and diagnostics that name `file:line:col`.

pub mod ast;
pub mod diagnostic;
pub mod sexpr;
pub mod source;

pub use diagnostic::{Diagnostic, Diagnostics, Severity};
pub use source::{Location, SourceFile, Span};
