//! Reading PDDL: S-expressions with spans, typed lowering of domain, problem and stream files,
//! and diagnostics that name `file:line:col`.

pub mod ast;
pub mod diagnostic;
pub mod load;
pub mod lower;
pub mod sexpr;
pub mod source;
pub mod stream_file;
pub mod types;

pub use diagnostic::{Diagnostic, Diagnostics, Severity};
pub use load::{FileKind, LoadError, detect_kind, read_source};
pub use lower::{check_problem, lower_domain, lower_problem};
pub use source::{Location, SourceFile, Span};
pub use stream_file::{
    check_streams, check_streams_with_problem, declare_implicit_predicates, lower_stream,
};
pub use types::{TypeTable, Universe};
