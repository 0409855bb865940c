//! Errors of run configs.

/// Why a run config could not be used. Every variant names the file position or the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        message: String,
    },
    /// Not TOML.
    #[error("{location}: {message}")]
    Syntax {
        /// `file:line:col`.
        location: String,
        /// The parser's message.
        message: String,
    },
    /// A key with a bad or unknown value.
    #[error("{location}: `{key}`: {message}")]
    Invalid {
        /// `file:line:col`.
        location: String,
        /// The key path.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A command-line override with a bad key or value.
    #[error("command-line override `{key}`: {message}")]
    Override {
        /// The key path.
        key: String,
        /// What is wrong.
        message: String,
    },
}
