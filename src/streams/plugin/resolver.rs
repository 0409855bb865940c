//! Resolving bindings to built-ins and plugin streams, loading each library once.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use crate::config::RunConfig;

use super::super::binding::{BindError, Binding, BuiltinResolver, StreamResolver};
use super::super::stream::Stream;
use super::adapter::PluginStream;
use super::error::PluginLoadError;
use super::library::PluginLibrary;
use super::timeout::{CallLimiter, WorkerPool};

/// The time limit of a plugin binding that does not set its own `timeout_s`.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(10);

/// How plugin streams are called.
#[derive(Debug, Clone, PartialEq)]
pub struct PluginOptions {
    /// Longest a single plugin call (instantiate + next, a batch, a destroy) may run before
    /// it is abandoned with [`crate::streams::StreamError::TimedOut`], for streams without an
    /// entry in [`PluginOptions::timeouts`]. `None` runs calls directly on the caller's
    /// thread: cheapest, but a hung plugin then hangs the planner.
    pub timeout: Option<Duration>,
    /// Time limits of single bindings, keyed by the declared stream name (a binding's
    /// `timeout_s` in the run config); they take the place of [`PluginOptions::timeout`].
    pub timeouts: BTreeMap<String, Duration>,
    /// How many abandoned calls of one stream may still be running before the stream refuses
    /// further calls until one of them returns (each holds a thread).
    pub max_hung_calls: usize,
    /// Folder that relative library paths are relative to (the run config's folder); the
    /// working directory when `None`.
    pub base_dir: Option<PathBuf>,
}

impl Default for PluginOptions {
    fn default() -> Self {
        PluginOptions {
            timeout: Some(DEFAULT_TIMEOUT),
            timeouts: BTreeMap::new(),
            max_hung_calls: 2,
            base_dir: None,
        }
    }
}

impl PluginOptions {
    /// The options a run config asks for: each plugin binding limited to its own
    /// `timeout_s` ([`DEFAULT_TIMEOUT`] when it sets none), relative library paths taken
    /// from the config's folder.
    pub fn for_config(config: &RunConfig) -> PluginOptions {
        PluginOptions {
            timeouts: config
                .stream_timeouts
                .iter()
                .filter_map(|(name, &seconds)| {
                    // The config checked it is positive and finite; refuse anything else
                    // quietly rather than panic on a hand-built config.
                    Duration::try_from_secs_f64(seconds)
                        .ok()
                        .map(|limit| (name.clone(), limit))
                })
                .collect(),
            // A run config's plugin paths are already resolved against its folder; joining
            // them to it again doubled a relative folder (`my-run/my-run/../lib.so`).
            base_dir: None,
            ..PluginOptions::default()
        }
    }

    /// The time limit of calls to the stream declared as `declared`.
    pub fn timeout_for(&self, declared: &str) -> Option<Duration> {
        self.timeouts.get(declared).copied().or(self.timeout)
    }
}

/// A [`StreamResolver`] for built-ins and plugin streams.
///
/// Each library is loaded once (keyed by its canonical path) and shared by every stream
/// bound to it; it is unloaded when the resolver and every stream from it are dropped.
#[derive(Debug, Default)]
pub struct PluginResolver {
    options: PluginOptions,
    libraries: Mutex<HashMap<PathBuf, Arc<PluginLibrary>>>,
    pool: Arc<WorkerPool>,
}

impl PluginResolver {
    /// A resolver calling plugins as `options` says.
    pub fn new(options: PluginOptions) -> PluginResolver {
        PluginResolver {
            options,
            libraries: Mutex::default(),
            pool: Arc::new(WorkerPool::new()),
        }
    }

    /// Its options.
    pub fn options(&self) -> &PluginOptions {
        &self.options
    }

    /// Where a library path given in a binding points.
    pub fn locate(&self, library: &Path) -> PathBuf {
        match &self.options.base_dir {
            Some(base) if library.is_relative() => base.join(library),
            _ => library.to_path_buf(),
        }
    }

    /// The library at `path` (relative to the base folder), loaded on first use.
    pub fn library(&self, path: &Path) -> Result<Arc<PluginLibrary>, PluginLoadError> {
        let located = self.locate(path);
        let key = std::fs::canonicalize(&located).map_err(|_| PluginLoadError::NotFound {
            path: located.clone(),
        })?;
        let mut libraries = self
            .libraries
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        if let Some(library) = libraries.get(&key) {
            return Ok(Arc::clone(library));
        }
        let library = PluginLibrary::load(&located)?;
        libraries.insert(key, Arc::clone(&library));
        Ok(library)
    }

    /// Every library loaded so far.
    pub fn loaded(&self) -> Vec<Arc<PluginLibrary>> {
        let libraries = self
            .libraries
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        let mut all: Vec<_> = libraries.values().cloned().collect();
        all.sort_by(|a, b| a.path().cmp(b.path()));
        all
    }

    /// The stream `stream` of the library at `path`, bound as `declared`, its calls limited
    /// to [`PluginOptions::timeout_for`] `declared`.
    pub fn plugin_stream(
        &self,
        declared: &str,
        path: &Path,
        stream: &str,
    ) -> Result<PluginStream, PluginLoadError> {
        let library = self.library(path)?;
        let limiter = match self.options.timeout_for(declared) {
            Some(limit) => {
                CallLimiter::limited(limit, Arc::clone(&self.pool), self.options.max_hung_calls)
            }
            None => CallLimiter::direct(),
        };
        PluginStream::new(library, stream, declared, limiter)
    }
}

impl StreamResolver for PluginResolver {
    fn resolve(&self, declared: &str, binding: &Binding) -> Result<Arc<dyn Stream>, BindError> {
        match binding {
            Binding::Builtin(_) => BuiltinResolver.resolve(declared, binding),
            Binding::Plugin { library, stream } => self
                .plugin_stream(declared, library, stream)
                .map(|s| Arc::new(s) as Arc<dyn Stream>)
                .map_err(|e| BindError::Plugin {
                    library: e.path().display().to_string(),
                    stream: stream.clone(),
                    reason: e.reason(),
                }),
        }
    }
}
