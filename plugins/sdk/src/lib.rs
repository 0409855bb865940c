//! Write stream plugins for imagine-tamp.
//!
//! A plugin is a shared library (`crate-type = ["cdylib"]`) that provides samplers,
//! functions, tests or cost functions which a run config binds to names declared in a stream
//! file:
//!
//! ```toml
//! [streams]
//! region-prior = { plugin = "target/release/libregion_prior.so", stream = "region-prior" }
//! ```
//!
//! The author implements [`Stream`] (and [`StreamInstance`], or returns a [`Once`]) on this
//! crate's plain value types, then exports the streams with one macro:
//!
//! ```
//! use imagine_tamp_plugin_sdk::{
//!     Context, Inputs, Once, Stream, StreamArity, StreamError, StreamInstance, StreamKind,
//!     StreamOutput, Value, export_plugin,
//! };
//!
//! /// Joint-space distance between two configurations.
//! struct ConfDistance;
//!
//! impl Stream for ConfDistance {
//!     fn name(&self) -> &str { "conf-distance" }
//!     fn kind(&self) -> StreamKind { StreamKind::Cost }
//!     fn arity(&self) -> StreamArity { StreamArity::new(2, 0) }
//!     fn instantiate<'s>(
//!         &'s self,
//!         inputs: &[Value],
//!         _ctx: &Context<'_>,
//!     ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
//!         let (a, b) = (inputs.conf(0)?, inputs.conf(1)?);
//!         let d = a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum();
//!         Ok(Once::boxed(Some(StreamOutput::cost(d))))
//!     }
//! }
//!
//! export_plugin!("my-streams", [ConfDistance]);
//! ```
//!
//! Under the hood this is the versioned C ABI of [`abi`] (also `include/imagine_tamp_plugin.h`
//! for C and C++ plugins): the macro defines the entry symbol [`abi::ENTRY_SYMBOL`], every
//! entry point catches panics and reports them as errors, and values cross as
//! `(kind, numbers, name)` triples the host copies. The crate has no dependencies, so a
//! plugin builds in seconds and is not tied to the host's geometry crates.

pub mod abi;
pub mod batch;
pub mod context;
pub mod export;
pub mod stream;
pub mod value;

pub use batch::BatchOutputs;
pub use context::{Context, Fluent, OwnedContext, Region, SceneObject, Shape};
pub use stream::{
    Inputs, Once, Stream, StreamArity, StreamError, StreamInstance, StreamKind, StreamOutput,
};
pub use value::{DecodeError, Grasp, GraspKind, Pose, Trajectory, Value, Viewpoint};

/// Exports streams from a plugin library: `export_plugin!("plugin-name", [stream, …]);`.
///
/// Each `stream` is an expression whose type implements [`Stream`]; it is evaluated once,
/// when the host loads the library. The macro defines the `extern "C"` entry symbol
/// `imagine_tamp_plugin_v2` (one per library, so use the macro once), with the crate's
/// version from `CARGO_PKG_VERSION` as the plugin's version.
#[macro_export]
macro_rules! export_plugin {
    ($name:expr, [$($stream:expr),+ $(,)?] $(,)?) => {
        /// The plugin's entry point, looked up by imagine-tamp when it loads the library.
        #[unsafe(no_mangle)]
        pub extern "C" fn imagine_tamp_plugin_v2() -> *const $crate::abi::ImtPluginDescriptor {
            $crate::export::entry($name, env!("CARGO_PKG_VERSION"), || {
                ::std::vec![
                    $(::std::boxed::Box::new($stream) as ::std::boxed::Box<dyn $crate::Stream>),+
                ]
            })
        }
    };
}
