//! What each declared stream is bound to: a built-in or a plugin library.

use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

use super::builtin;
use super::kind::StreamArity;
use super::stream::Stream;

/// The implementation a declared name is bound to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Binding {
    /// A stream compiled into imagine-tamp (`builtin:NAME`).
    Builtin(String),
    /// A stream exported by a plugin library.
    Plugin {
        /// Path of the shared library.
        library: PathBuf,
        /// The stream's name inside the library.
        stream: String,
    },
}

impl Binding {
    /// Parses `builtin:NAME`.
    pub fn parse_builtin(text: &str) -> Option<Binding> {
        let name = text.strip_prefix("builtin:")?.trim();
        (!name.is_empty()).then(|| Binding::Builtin(name.to_ascii_lowercase()))
    }
}

impl fmt::Display for Binding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Binding::Builtin(name) => write!(f, "builtin:{name}"),
            Binding::Plugin { library, stream } => {
                write!(f, "plugin {} (stream `{stream}`)", library.display())
            }
        }
    }
}

/// Explicit bindings from a run config, by declared name. Declared names without an entry
/// bind to the built-in of the same name, if there is one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BindingTable {
    entries: BTreeMap<String, Binding>,
}

impl BindingTable {
    /// No explicit bindings.
    pub fn new() -> Self {
        Self::default()
    }

    /// Binds `declared` to `binding`, replacing any earlier entry.
    pub fn insert(&mut self, declared: impl Into<String>, binding: Binding) {
        self.entries
            .insert(declared.into().to_ascii_lowercase(), binding);
    }

    /// The explicit binding of `declared`.
    pub fn get(&self, declared: &str) -> Option<&Binding> {
        self.entries.get(declared)
    }

    /// Explicit entries, by name.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Binding)> {
        self.entries.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// The binding `declared` gets: its explicit entry, else the built-in of that name.
    pub fn binding_of(&self, declared: &str) -> Option<Binding> {
        self.get(declared).cloned().or_else(|| {
            builtin::is_builtin(declared).then(|| Binding::Builtin(declared.to_string()))
        })
    }
}

/// Why a declared stream could not be bound.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BindError {
    /// Neither the config nor the built-ins provide it.
    #[error(
        "{location}: stream `{stream}` is declared but not bound: no built-in has that name; \
         bind it in the run config's [streams] table (built-ins: {builtins})"
    )]
    Unbound {
        /// The declared name.
        stream: String,
        /// `file:line:col` of the declaration.
        location: String,
        /// Names of the built-ins, comma-separated.
        builtins: String,
    },
    /// `builtin:NAME` names no built-in.
    #[error("stream `{stream}`: there is no built-in `{name}` (built-ins: {builtins})")]
    UnknownBuiltin {
        /// The declared name.
        stream: String,
        /// The requested built-in.
        name: String,
        /// Names of the built-ins, comma-separated.
        builtins: String,
    },
    /// The implementation is a different kind of stream.
    #[error(
        "{location}: stream `{stream}` is declared as a {declared} but {binding} is a {actual}"
    )]
    KindMismatch {
        /// The declared name.
        stream: String,
        /// `file:line:col` of the declaration.
        location: String,
        /// The binding.
        binding: String,
        /// The declaration's kind.
        declared: &'static str,
        /// The implementation's kind.
        actual: &'static str,
    },
    /// Input or output counts differ.
    #[error(
        "{location}: stream `{stream}` declares {declared_in} inputs and {declared_out} outputs \
         but {binding} takes {actual_in} inputs and gives {actual_out} outputs"
    )]
    ArityMismatch {
        /// The declared name.
        stream: String,
        /// `file:line:col` of the declaration.
        location: String,
        /// The binding.
        binding: String,
        /// Declared inputs.
        declared_in: usize,
        /// Declared outputs.
        declared_out: usize,
        /// Implementation's inputs.
        actual_in: usize,
        /// Implementation's outputs.
        actual_out: usize,
    },
    /// A plugin could not be loaded or does not provide the stream.
    #[error("plugin {library}: stream `{stream}`: {reason}")]
    Plugin {
        /// The library path.
        library: String,
        /// The stream inside it.
        stream: String,
        /// What went wrong.
        reason: String,
    },
    /// An explicit binding names a stream the stream file does not declare.
    #[error(
        "the run config binds `{stream}`, which the stream file does not declare (declared: {declared})"
    )]
    NotDeclared {
        /// The name in the config.
        stream: String,
        /// The declared names, comma-separated.
        declared: String,
    },
}

/// Turns a binding into an implementation.
pub trait StreamResolver {
    /// The implementation `binding` names, for the declaration `declared`.
    fn resolve(&self, declared: &str, binding: &Binding) -> Result<Arc<dyn Stream>, BindError>;
}

/// Resolves built-ins only; plugin bindings are refused with a clear error.
#[derive(Debug, Clone, Copy, Default)]
pub struct BuiltinResolver;

impl StreamResolver for BuiltinResolver {
    fn resolve(&self, declared: &str, binding: &Binding) -> Result<Arc<dyn Stream>, BindError> {
        match binding {
            Binding::Builtin(name) => {
                builtin::create(name).ok_or_else(|| BindError::UnknownBuiltin {
                    stream: declared.to_string(),
                    name: name.clone(),
                    builtins: builtin::names().join(", "),
                })
            }
            Binding::Plugin { library, stream } => Err(BindError::Plugin {
                library: library.display().to_string(),
                stream: stream.clone(),
                reason: "plugin loading is not available in this resolver".into(),
            }),
        }
    }
}

/// Checks that `implementation` (bound as `binding`) fits a declaration of `kind` and `arity`.
pub(crate) fn check_fit(
    declared: &super::declaration::StreamDeclaration,
    binding: &Binding,
    implementation: &dyn Stream,
) -> Result<(), BindError> {
    let location = declared.location.describe();
    let kind = implementation.kind();
    if !declared.accepts(kind) {
        return Err(BindError::KindMismatch {
            stream: declared.name.clone(),
            location,
            binding: binding.to_string(),
            declared: declared.kind.name(),
            actual: kind.name(),
        });
    }
    let StreamArity { inputs, outputs } = implementation.arity();
    if inputs != declared.arity.inputs || outputs != declared.arity.outputs {
        return Err(BindError::ArityMismatch {
            stream: declared.name.clone(),
            location,
            binding: binding.to_string(),
            declared_in: declared.arity.inputs,
            declared_out: declared.arity.outputs,
            actual_in: inputs,
            actual_out: outputs,
        });
    }
    Ok(())
}
