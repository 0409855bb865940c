//! The bindable declarations of a stream file: streams, test predicates and cost functions.

use crate::pddl::ast::StreamFile;
use crate::pddl::source::Location;

use super::kind::{StreamArity, StreamKind};

/// What a stream file says about one bindable name.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamDeclaration {
    /// The declared name (lower case).
    pub name: String,
    /// What kinds of implementation fit: `Sampler`/`Function` for streams with outputs (see
    /// [`StreamKind::fits_outputs`]), `Test` for streams without and for `:predicate`, `Cost`
    /// for `:function`.
    pub kind: StreamKind,
    /// Input and output counts.
    pub arity: StreamArity,
    /// Input variable names, for listings.
    pub inputs: Vec<String>,
    /// Output variable names, for listings.
    pub outputs: Vec<String>,
    /// Fluent predicates it reads.
    pub fluents: Vec<String>,
    /// Where it is declared.
    pub location: Location,
}

impl StreamDeclaration {
    /// Whether an implementation of `kind` fits this declaration.
    pub fn accepts(&self, kind: StreamKind) -> bool {
        match self.kind {
            StreamKind::Sampler | StreamKind::Function => {
                matches!(kind, StreamKind::Sampler | StreamKind::Function)
            }
            declared => declared == kind,
        }
    }
}

/// Every bindable declaration of `file`, in file order: `(:stream ...)`, then
/// `(:predicate ...)`, then `(:function ...)`. Rules need no implementation.
pub fn declarations(file: &StreamFile) -> Vec<StreamDeclaration> {
    let at = |span| Location {
        file: file.file.clone(),
        span,
    };
    let mut out = Vec::new();
    for s in &file.streams {
        let kind = if s.outputs.is_empty() {
            StreamKind::Test
        } else {
            StreamKind::Sampler
        };
        out.push(StreamDeclaration {
            name: s.name.text.clone(),
            kind,
            arity: StreamArity::new(s.inputs.len(), s.outputs.len()),
            inputs: s.inputs.iter().map(|n| n.text.clone()).collect(),
            outputs: s.outputs.iter().map(|n| n.text.clone()).collect(),
            fluents: s.fluents.iter().map(|n| n.text.clone()).collect(),
            location: at(s.name.span),
        });
    }
    for p in &file.predicates {
        out.push(StreamDeclaration {
            name: p.head.predicate.text.clone(),
            kind: StreamKind::Test,
            arity: StreamArity::new(p.head.args.len(), 0),
            inputs: p.head.args.iter().map(|t| t.name().text.clone()).collect(),
            outputs: Vec::new(),
            fluents: Vec::new(),
            location: at(p.head.predicate.span),
        });
    }
    for f in &file.functions {
        out.push(StreamDeclaration {
            name: f.head.name.text.clone(),
            kind: StreamKind::Cost,
            arity: StreamArity::new(f.head.args.len(), 0),
            inputs: f.head.args.iter().map(|t| t.name().text.clone()).collect(),
            outputs: Vec::new(),
            fluents: Vec::new(),
            location: at(f.head.name.span),
        });
    }
    out
}
