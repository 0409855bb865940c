//! Loading a plugin library and checking its descriptor against this host's ABI.
//!
//! Loading runs the library's initialisers, so only load libraries you trust as much as the
//! planner itself; what this module guards against is mistakes (a library built for another
//! ABI version, a foreign header, a missing stream), not malice.

use std::ffi::c_void;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use imagine_tamp_plugin_sdk::abi::{
    self, DestroyInstanceFn, DestroyPluginFn, EntryFn, EvaluateBatchFn, ImtPluginDescriptor,
    ImtStr, ImtStreamInfo, InstantiateFn, LastErrorFn, NextFn,
};

use super::super::kind::{StreamArity, StreamKind};
use super::error::PluginLoadError;

/// What a plugin says about one of its streams.
#[derive(Debug, Clone, PartialEq)]
pub struct PluginStreamInfo {
    /// Its position in the descriptor (what the ABI calls take).
    pub index: u32,
    /// Its name.
    pub name: String,
    /// Its one-line description.
    pub description: String,
    /// What it produces.
    pub kind: StreamKind,
    /// Inputs and outputs.
    pub arity: StreamArity,
    /// Whether it answers `evaluate_batch`.
    pub has_batch: bool,
}

/// The plugin's functions, checked non-null where the ABI requires them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PluginFns {
    pub plugin: *mut c_void,
    pub instantiate: InstantiateFn,
    pub next: NextFn,
    pub destroy_instance: DestroyInstanceFn,
    pub evaluate_batch: Option<EvaluateBatchFn>,
    pub last_error: LastErrorFn,
    pub destroy_plugin: Option<DestroyPluginFn>,
}

// SAFETY: the ABI requires a plugin's functions to be callable from any thread, and its state
// pointer is only ever passed back to them.
unsafe impl Send for PluginFns {}
// SAFETY: as above; the functions may be called concurrently (never twice on one instance).
unsafe impl Sync for PluginFns {}

/// A loaded plugin library. Dropping the last reference destroys the plugin and unloads the
/// library, so every instance holds one.
pub struct PluginLibrary {
    path: PathBuf,
    name: String,
    version: String,
    streams: Vec<PluginStreamInfo>,
    fns: PluginFns,
    // Last: dropped (unloaded) after `Drop::drop` destroyed the plugin.
    _library: libloading::Library,
}

impl std::fmt::Debug for PluginLibrary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginLibrary")
            .field("path", &self.path)
            .field("name", &self.name)
            .field("version", &self.version)
            .field("streams", &self.streams)
            .finish_non_exhaustive()
    }
}

impl Drop for PluginLibrary {
    fn drop(&mut self) {
        if let Some(destroy) = self.fns.destroy_plugin {
            // SAFETY: every instance holds an `Arc` of this library, so none is left; the
            // plugin pointer is the descriptor's own.
            unsafe { destroy(self.fns.plugin) };
        }
    }
}

/// The loader's error with its causes (libloading's top-level message is just "dlopen
/// failed").
fn loader_message(e: &libloading::Error) -> String {
    let mut message = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        message.push_str(": ");
        message.push_str(&s.to_string());
        source = s.source();
    }
    message
}

/// # Safety
/// `s` must point to `len` bytes valid for the duration of the call.
unsafe fn owned_text(s: ImtStr, what: &str) -> Result<String, String> {
    // SAFETY: per the contract.
    let bytes = unsafe { s.as_bytes() };
    std::str::from_utf8(bytes)
        .map(str::to_string)
        .map_err(|e| format!("{what} is not UTF-8: {e}"))
}

impl PluginLibrary {
    /// Loads the library at `path` and checks its descriptor.
    pub fn load(path: &Path) -> Result<Arc<PluginLibrary>, PluginLoadError> {
        // The loader searches system folders for a bare file name, so always give it an
        // absolute path.
        let absolute = std::fs::canonicalize(path).map_err(|_| PluginLoadError::NotFound {
            path: path.to_path_buf(),
        })?;
        let at = || path.to_path_buf();
        // SAFETY: loading runs the library's initialisers; plugins are trusted code (see the
        // module documentation).
        let library = unsafe { libloading::Library::new(&absolute) }.map_err(|e| {
            PluginLoadError::NotALibrary {
                path: at(),
                reason: loader_message(&e),
            }
        })?;
        // SAFETY: the symbol's type is the ABI's entry signature.
        let entry = unsafe { library.get::<EntryFn>(abi::ENTRY_SYMBOL) }.map(|s| *s);
        let Ok(entry) = entry else {
            return Err(PluginLoadError::MissingEntry {
                path: at(),
                symbol: abi::ENTRY_SYMBOL,
                found_version: other_entry_version(&library),
            });
        };
        // SAFETY: calling the plugin's entry point as the ABI defines it.
        let descriptor = unsafe { entry() };
        if descriptor.is_null() {
            return Err(PluginLoadError::NullDescriptor {
                path: at(),
                symbol: abi::ENTRY_SYMBOL,
            });
        }
        // Only the two leading fields are common to every version: read them alone first.
        // SAFETY: every ABI version starts with `abi_version` and `struct_size`.
        let (found, size) = unsafe {
            let head = descriptor.cast::<u32>();
            (head.read_unaligned(), head.add(1).read_unaligned())
        };
        if found != abi::ABI_VERSION {
            return Err(PluginLoadError::AbiVersion {
                path: at(),
                found,
                expected: abi::ABI_VERSION,
            });
        }
        let needed = std::mem::size_of::<ImtPluginDescriptor>();
        if (size as usize) < needed {
            return Err(PluginLoadError::StructSize {
                path: at(),
                found: size,
                expected: needed,
                version: abi::ABI_VERSION,
            });
        }
        // SAFETY: version and size checked: this is a version-1 descriptor, valid until
        // `destroy_plugin`.
        let d = unsafe { &*descriptor };
        let malformed = |reason: String| PluginLoadError::Malformed { path: at(), reason };
        let required = |name: &str| malformed(format!("its `{name}` function is null"));
        let fns = PluginFns {
            plugin: d.plugin,
            instantiate: d.instantiate.ok_or_else(|| required("instantiate"))?,
            next: d.next.ok_or_else(|| required("next"))?,
            destroy_instance: d
                .destroy_instance
                .ok_or_else(|| required("destroy_instance"))?,
            evaluate_batch: d.evaluate_batch,
            last_error: d.last_error.ok_or_else(|| required("last_error"))?,
            destroy_plugin: d.destroy_plugin,
        };
        // SAFETY: strings of a live descriptor.
        let name = unsafe { owned_text(d.plugin_name, "the plugin's name") }.map_err(malformed)?;
        // SAFETY: as above.
        let version =
            unsafe { owned_text(d.plugin_version, "the plugin's version") }.map_err(malformed)?;
        let infos: &[ImtStreamInfo] = if d.stream_count == 0 || d.streams.is_null() {
            &[]
        } else {
            // SAFETY: the descriptor promises `stream_count` entries.
            unsafe { std::slice::from_raw_parts(d.streams, d.stream_count) }
        };
        let mut streams: Vec<PluginStreamInfo> = Vec::with_capacity(infos.len());
        for (i, info) in infos.iter().enumerate() {
            let index = u32::try_from(i).map_err(|_| malformed("too many streams".into()))?;
            // SAFETY: strings of a live descriptor.
            let stream_name = unsafe { owned_text(info.name, &format!("stream {i}'s name")) }
                .map_err(malformed)?;
            if stream_name.is_empty() {
                return Err(malformed(format!("stream {i} has an empty name")));
            }
            if streams.iter().any(|s| s.name == stream_name) {
                return Err(malformed(format!("two streams are called `{stream_name}`")));
            }
            // SAFETY: as above.
            let description = unsafe {
                owned_text(
                    info.description,
                    &format!("stream `{stream_name}`'s description"),
                )
            }
            .map_err(malformed)?;
            let kind = match info.kind {
                abi::KIND_SAMPLER => StreamKind::Sampler,
                abi::KIND_FUNCTION => StreamKind::Function,
                abi::KIND_TEST => StreamKind::Test,
                abi::KIND_COST => StreamKind::Cost,
                k => {
                    return Err(malformed(format!(
                        "stream `{stream_name}` has unknown kind code {k}"
                    )));
                }
            };
            let arity = StreamArity::new(info.inputs as usize, info.outputs as usize);
            if !kind.fits_outputs(arity.outputs) {
                return Err(malformed(format!(
                    "stream `{stream_name}` is a {} with {} outputs",
                    kind.name(),
                    arity.outputs
                )));
            }
            let has_batch = info.flags & abi::STREAM_HAS_BATCH != 0;
            if has_batch && fns.evaluate_batch.is_none() {
                return Err(malformed(format!(
                    "stream `{stream_name}` says it has a batch entry but `evaluate_batch` is null"
                )));
            }
            streams.push(PluginStreamInfo {
                index,
                name: stream_name,
                description,
                kind,
                arity,
                has_batch,
            });
        }
        Ok(Arc::new(PluginLibrary {
            path: path.to_path_buf(),
            name,
            version,
            streams,
            fns,
            _library: library,
        }))
    }

    /// The path it was loaded from, as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The plugin's version.
    pub fn version(&self) -> &str {
        &self.version
    }

    /// Every stream it exports, in its order.
    pub fn streams(&self) -> &[PluginStreamInfo] {
        &self.streams
    }

    /// The stream called `name`.
    pub fn stream(&self, name: &str) -> Result<&PluginStreamInfo, PluginLoadError> {
        self.streams.iter().find(|s| s.name == name).ok_or_else(|| {
            PluginLoadError::StreamNotExported {
                path: self.path.clone(),
                stream: name.to_string(),
                available: if self.streams.is_empty() {
                    "nothing".into()
                } else {
                    self.streams
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                },
            }
        })
    }

    pub(crate) fn fns(&self) -> &PluginFns {
        &self.fns
    }
}

/// The major version of another entry symbol the library exports, for the error message.
fn other_entry_version(library: &libloading::Library) -> Option<u32> {
    (0..=16).filter(|&v| v != abi::ABI_VERSION).find(|v| {
        let symbol = format!("{}{v}", abi::ENTRY_SYMBOL_PREFIX);
        // SAFETY: only looked up, never called.
        unsafe { library.get::<*const c_void>(symbol) }.is_ok()
    })
}
