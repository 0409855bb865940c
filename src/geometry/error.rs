//! Errors of the geometry module: scene files, meshes and scene edits.

use std::path::PathBuf;

use super::object::ObjectId;

/// A mesh file could not be read or has no usable convex hull.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("cannot read mesh file {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The extension is neither `.obj` nor `.stl`.
    #[error("mesh file {} is neither .obj nor .stl", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// A line of the file could not be understood.
    #[error("line {line}: {reason}")]
    Malformed {
        /// 1-based line (0 when the whole file is wrong).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinite {
        /// 0-based vertex index.
        vertex: usize,
    },
    /// The vertices do not span a volume.
    #[error("no convex hull: {reason}")]
    DegenerateHull {
        /// Why.
        reason: String,
    },
    /// An error inside a named file.
    #[error("mesh file {}: {source}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// The error.
        source: Box<MeshError>,
    },
}

/// A scene file is unreadable or invalid, or a scene edit is impossible.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file could not be read.
    #[error("cannot read scene file {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The text is not TOML.
    #[error("{location}: {message}")]
    Syntax {
        /// `origin:line:column`.
        location: String,
        /// The parser's message.
        message: String,
    },
    /// A value is wrong; `key` is its path in the file, e.g. `objects[3].size.radius`.
    #[error("{location}: {key}: {message}")]
    Invalid {
        /// `origin:line:column`, or only `origin` when the key is absent from the file.
        location: String,
        /// Path of the offending key.
        key: String,
        /// What is wrong, with the value found.
        message: String,
    },
    /// No object has this id (removed, or from another scene).
    #[error("no object with id {0}")]
    UnknownObject(ObjectId),
    /// An object of this name is already in the scene.
    #[error("an object named `{0}` is already in the scene")]
    DuplicateName(String),
    /// An object name is empty or contains characters reserved for fixture parts.
    #[error("invalid object name `{0}`: use letters, digits, `_`, `-` or `.`")]
    InvalidName(String),
}
