//! The stream runtime: what turns optimistic skeletons into concrete values.
//!
//! A stream file declares samplers, functions, tests and cost functions by name; a
//! [`StreamSet`] binds each declaration to an implementation of the [`Stream`] trait — a
//! built-in ([`builtin`]) or a plugin library — checks that it fits (kind, arity), and calls
//! it through one guarded boundary that validates inputs and outputs, contains panics and
//! keeps per-stream statistics ([`StreamStats`]). Calls receive their geometry through a
//! typed [`StreamContext`]; values travel as [`Value`]s keyed by object name in a
//! [`ValueTable`].

pub mod binding;
pub mod builtin;
pub mod context;
pub mod declaration;
pub mod error;
pub mod kind;
pub mod output;
pub mod plugin;
pub mod set;
pub mod stats;
pub mod stream;
pub mod value;

pub use binding::{BindError, Binding, BindingTable, BuiltinResolver, StreamResolver};
pub use context::{FluentFact, RobotContext, StreamContext, StreamParams, ViewpointOrder};
pub use declaration::{StreamDeclaration, declarations};
pub use error::StreamError;
pub use kind::{StreamArity, StreamKind};
pub use output::StreamOutput;
pub use set::{BoundStream, StreamId, StreamSet};
pub use stats::{NamedStreamStats, StreamCounters, StreamStats};
pub use stream::{OneShotStream, Stream, StreamInstance};
pub use value::{Grasp, GraspKind, Value, ValueTable, ViewpointValue};
