//! Reading PDDL files from disk and telling domain, problem and stream files apart by their
//! content.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::diagnostic::Diagnostic;
use super::lower::common::{Lowerer, describe};
use super::sexpr::{self, Sexpr};
use super::source::{SourceFile, Span};

/// Files larger than this are refused: no PDDL file is that big, and reading one whole
/// would only exhaust memory.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// Why a file could not be read as PDDL text.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be opened or read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("{}: file is larger than {} MiB; refusing to read it as PDDL", path.display(), MAX_FILE_BYTES / (1024 * 1024))]
    TooLarge {
        /// The file.
        path: PathBuf,
    },
    /// The bytes are not UTF-8 text (the diagnostic says where).
    #[error("{0}")]
    NotText(Box<Diagnostic>),
}

/// Reads `path` as a PDDL source file (named by the path as given).
pub fn read_source(path: &Path) -> Result<Arc<SourceFile>, LoadError> {
    let io = |source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    };
    crate::bounded_read::require_regular_file(path).map_err(io)?;
    let file = std::fs::File::open(path).map_err(io)?;
    if file.metadata().map_err(io)?.len() > MAX_FILE_BYTES {
        return Err(LoadError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    // Metadata can lie (pipes, /proc files): cap the read itself too.
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(LoadError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    sexpr::source_from_bytes(&path.display().to_string(), bytes)
        .map_err(|d| LoadError::NotText(Box::new(d)))
}

/// What a PDDL file defines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// `(define (domain NAME) ...)`
    Domain,
    /// `(define (problem NAME) ...)`
    Problem,
    /// `(define (stream NAME) ...)` (PDDLStream stream declarations)
    Stream,
}

impl FileKind {
    /// `domain`, `problem` or `stream`.
    pub fn word(self) -> &'static str {
        match self {
            FileKind::Domain => "domain",
            FileKind::Problem => "problem",
            FileKind::Stream => "stream",
        }
    }
}

/// Detects the kind of `file` from its `(define (KIND NAME) ...)` header. Errors name the
/// position: unbalanced parentheses, an empty file, a missing `define` or an unknown kind.
pub fn detect_kind(file: &Arc<SourceFile>) -> Result<FileKind, Diagnostic> {
    let top = sexpr::parse(file)?;
    let lw = Lowerer::new(file);
    let shape = "`(define (domain NAME) ...)`, `(define (problem NAME) ...)` or `(define (stream NAME) ...)`";
    let Some(first) = top.first() else {
        return Err(lw.error(Span::new(0, 0), format!("empty file: expected {shape}")));
    };
    let items = match first.as_list() {
        Some(items) if items.first().is_some_and(|h| h.is_atom("define")) => items,
        _ => {
            return Err(lw.error(
                first.span,
                format!(
                    "missing `(define`: expected {shape}, found {}",
                    describe(first)
                ),
            ));
        }
    };
    let header = items.get(1);
    match header.and_then(Sexpr::head) {
        Some("domain") => Ok(FileKind::Domain),
        Some("problem") => Ok(FileKind::Problem),
        Some("stream") => Ok(FileKind::Stream),
        _ => {
            let (span, found) = match header {
                Some(h) => (h.span, describe(h)),
                None => (first.span, "nothing".to_string()),
            };
            Err(lw.error(
                span,
                format!("unknown file kind: expected `(domain NAME)`, `(problem NAME)` or `(stream NAME)` after `define`, found {found}"),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind(text: &str) -> Result<FileKind, Diagnostic> {
        detect_kind(&SourceFile::new("k.pddl", text))
    }

    #[test]
    fn kinds_are_detected_by_header() {
        assert_eq!(kind("(define (domain d))").unwrap(), FileKind::Domain);
        assert_eq!(
            kind("; c\n(DEFINE (Problem p) (:domain d))").unwrap(),
            FileKind::Problem
        );
        assert_eq!(kind("(define (stream s))").unwrap(), FileKind::Stream);
    }

    #[test]
    fn bad_headers_are_positioned() {
        let err = kind("\n\n(define (plan x))").unwrap_err();
        assert_eq!(err.line_col(), (3, 9));
        assert!(
            err.message.starts_with("unknown file kind"),
            "{}",
            err.message
        );
        let err = kind("").unwrap_err();
        assert!(err.message.starts_with("empty file"));
        let err = kind("(domain x)").unwrap_err();
        assert!(err.message.starts_with("missing `(define`"));
    }

    #[test]
    fn read_source_names_the_path_and_refuses_binary() {
        let err = read_source(Path::new("/nonexistent/x.pddl")).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/x.pddl"), "{err}");
        let dir = std::env::temp_dir().join(format!("imagine-tamp-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bin.pddl");
        std::fs::write(&path, [b'(', 0xfe, 0xff]).unwrap();
        let err = read_source(&path).unwrap_err();
        assert!(matches!(err, LoadError::NotText(_)), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
