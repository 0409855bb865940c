//! Streams from plugin libraries: shared objects built against `imagine-tamp-plugin-sdk`
//! (or its C header) and bound in a run config as
//! `name = { plugin = "path/to/lib.so", stream = "…" }`.
//!
//! - [`PluginLibrary`]: loads a library with libloading, looks up the versioned entry symbol
//!   (`imagine_tamp_plugin_v2`) and checks the descriptor's `abi_version` and `struct_size`
//!   before reading anything else.
//! - [`PluginStream`]: one of its streams as a host [`crate::streams::Stream`], converting
//!   values both ways ([`codec`], [`context_view`]): inputs go out as views (borrowing the
//!   caller's values when the call runs on its thread), outputs are decoded into host values
//!   by the sink's callbacks as the plugin writes them ([`sink`]).
//! - [`CallLimiter`] / [`WorkerPool`]: an optional time limit per call, set per binding
//!   ([`PluginOptions::timeout_for`]: a run config binding's `timeout_s`, 10 s by default).
//!   A call past it is abandoned on its worker thread (threads cannot be killed safely) and
//!   reported as [`crate::streams::StreamError::TimedOut`]; calls in quick succession are
//!   handed over without waking a sleeping thread.
//! - [`PluginResolver`]: a [`crate::streams::StreamResolver`] for built-ins and plugins that
//!   loads each library once.
//!
//! Every failure — no file, not a library, no entry symbol, another ABI version, a short
//! descriptor, a stream the library does not export, a kind or arity that does not fit the
//! declaration, a panic, an error status, a NaN, a hang — is an error naming the plugin's
//! file and the stream; none of them takes the planner down.

pub mod adapter;
pub mod calls;
pub mod codec;
pub mod context_view;
pub mod error;
pub mod library;
pub mod resolver;
pub mod sink;
pub mod timeout;

pub use adapter::PluginStream;
pub use error::PluginLoadError;
pub use library::{PluginLibrary, PluginStreamInfo};
pub use resolver::{DEFAULT_TIMEOUT, PluginOptions, PluginResolver};
pub use timeout::{CallLimiter, WorkerPool};
