//! Why a plugin library could not be loaded or does not provide a stream.

use std::path::PathBuf;

/// A plugin library that cannot be used, with its path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PluginLoadError {
    /// There is no file at the path.
    #[error("plugin {}: no such file (paths in a run config are relative to the config's folder)", path.display())]
    NotFound {
        /// The path given.
        path: PathBuf,
    },
    /// The dynamic loader refused the file.
    #[error("plugin {}: not a loadable shared library: {reason}", path.display())]
    NotALibrary {
        /// The path given.
        path: PathBuf,
        /// The loader's message.
        reason: String,
    },
    /// The library does not export the entry symbol of this ABI version.
    #[error("plugin {}: the library exports no `{symbol}`{}", path.display(), other_version_hint(*found_version))]
    MissingEntry {
        /// The path given.
        path: PathBuf,
        /// The symbol looked for.
        symbol: &'static str,
        /// The major version of another entry symbol it does export, if any.
        found_version: Option<u32>,
    },
    /// The entry function returned no descriptor.
    #[error("plugin {}: `{symbol}` returned no descriptor (the plugin failed to initialise; its stderr may say why)", path.display())]
    NullDescriptor {
        /// The path given.
        path: PathBuf,
        /// The entry symbol.
        symbol: &'static str,
    },
    /// The descriptor is of another ABI version.
    #[error("plugin {}: ABI version mismatch: the library was built for plugin ABI version {found}, this imagine-tamp speaks version {expected}; rebuild it against the matching imagine-tamp-plugin-sdk or header", path.display())]
    AbiVersion {
        /// The path given.
        path: PathBuf,
        /// The descriptor's `abi_version`.
        found: u32,
        /// The host's.
        expected: u32,
    },
    /// The descriptor is smaller than this ABI version's.
    #[error("plugin {}: struct_size mismatch: the descriptor says it is {found} bytes but plugin ABI version {version} needs at least {expected}; the library was built with a broken or foreign header", path.display())]
    StructSize {
        /// The path given.
        path: PathBuf,
        /// The descriptor's `struct_size`.
        found: u32,
        /// The host's `size_of::<ImtPluginDescriptor>()`.
        expected: usize,
        /// The ABI version.
        version: u32,
    },
    /// The descriptor breaks a rule of the ABI.
    #[error("plugin {}: malformed descriptor: {reason}", path.display())]
    Malformed {
        /// The path given.
        path: PathBuf,
        /// Which rule.
        reason: String,
    },
    /// The library loaded but has no stream of that name.
    #[error("plugin {}: exports no stream `{stream}` (it exports: {available})", path.display())]
    StreamNotExported {
        /// The path given.
        path: PathBuf,
        /// The name asked for.
        stream: String,
        /// The names it exports, comma-separated.
        available: String,
    },
}

fn other_version_hint(found: Option<u32>) -> String {
    use imagine_tamp_plugin_sdk::abi::{ABI_VERSION, ENTRY_SYMBOL_PREFIX};
    match found {
        Some(v) if v < ABI_VERSION => format!(
            "; it exports `{ENTRY_SYMBOL_PREFIX}{v}`, so it was built for plugin ABI version \
             {v}, older than the version {ABI_VERSION} this imagine-tamp speaks: rebuild it \
             against the current imagine-tamp-plugin-sdk (or imagine_tamp_plugin.h)"
        ),
        Some(v) => format!(
            "; it exports `{ENTRY_SYMBOL_PREFIX}{v}`, so it was built for plugin ABI version \
             {v} while this imagine-tamp speaks version {ABI_VERSION}"
        ),
        None => "; it is not an imagine-tamp plugin (plugins define it with \
                 `imagine_tamp_plugin_sdk::export_plugin!`)"
            .into(),
    }
}

impl PluginLoadError {
    /// The library's path.
    pub fn path(&self) -> &std::path::Path {
        match self {
            PluginLoadError::NotFound { path }
            | PluginLoadError::NotALibrary { path, .. }
            | PluginLoadError::MissingEntry { path, .. }
            | PluginLoadError::NullDescriptor { path, .. }
            | PluginLoadError::AbiVersion { path, .. }
            | PluginLoadError::StructSize { path, .. }
            | PluginLoadError::Malformed { path, .. }
            | PluginLoadError::StreamNotExported { path, .. } => path,
        }
    }

    /// The message without the leading `plugin PATH: `, for errors that name the plugin
    /// themselves (such as [`crate::streams::BindError::Plugin`]).
    pub fn reason(&self) -> String {
        let full = self.to_string();
        let prefix = format!("plugin {}: ", self.path().display());
        full.strip_prefix(&prefix)
            .map_or(full.clone(), str::to_string)
    }
}
