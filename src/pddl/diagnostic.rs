//! Diagnostics: an error at a location, rendered as `file:line:col: error: message` with the
//! offending line and a caret under the span.

use std::fmt;
use std::sync::Arc;

use super::source::{Location, SourceFile, Span};

/// How serious a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The input is rejected.
    Error,
    /// The input is accepted, but probably not what the author meant.
    Warning,
}

/// One message about a place in a source file.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Where it happened.
    pub location: Location,
    /// What is wrong, in one line (e.g. "undeclared predicate `on`").
    pub message: String,
    /// Extra lines: what was expected, where a related thing was declared.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// An error at `span` in `file`.
    pub fn error(file: &Arc<SourceFile>, span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Error,
            location: Location {
                file: Arc::clone(file),
                span,
            },
            message: message.into(),
            notes: Vec::new(),
        }
    }

    /// A warning at `span` in `file`.
    pub fn warning(file: &Arc<SourceFile>, span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(file, span, message)
        }
    }

    /// Adds a note line (e.g. "expected `:parameters`, `:precondition` or `:effect`").
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }

    /// `file:line:col` of the start of the span.
    pub fn position(&self) -> String {
        self.location.describe()
    }

    /// 1-based line and column of the start of the span.
    pub fn line_col(&self) -> (usize, usize) {
        let lc = self.location.file.line_col(self.location.span.start);
        (lc.line, lc.col)
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let file = &self.location.file;
        let span = self.location.span;
        let start = file.line_col(span.start);
        let kind = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        writeln!(f, "{}:{}: {kind}: {}", file.name(), start, self.message)?;
        let line = file.line_text(start.line);
        let gutter = start.line.to_string().len();
        // Very long lines (minified or binary input) are cut around the caret.
        let (shown, caret_col) = window(line, start.col - 1, 100);
        writeln!(f, "{:gutter$} |", "")?;
        writeln!(f, "{} | {}", start.line, printable(shown))?;
        let end = file.line_col(span.end.max(span.start + 1));
        let width = if end.line == start.line {
            end.col.saturating_sub(start.col).max(1)
        } else {
            1
        }
        .min(shown.chars().count().saturating_sub(caret_col).max(1));
        write!(
            f,
            "{:gutter$} | {}{}",
            "",
            " ".repeat(caret_col),
            "^".repeat(width)
        )?;
        for note in &self.notes {
            write!(f, "\n{:gutter$} = {note}", "")?;
        }
        Ok(())
    }
}

/// A window of at most `max` characters of `line` containing character column `col`, and the
/// column of `col` inside the window.
fn window(line: &str, col: usize, max: usize) -> (&str, usize) {
    let chars: Vec<(usize, char)> = line.char_indices().collect();
    if chars.len() <= max {
        return (line, col.min(chars.len()));
    }
    let first = col
        .saturating_sub(max / 2)
        .min(chars.len().saturating_sub(max));
    let last = (first + max).min(chars.len());
    let start_byte = chars[first].0;
    let end_byte = chars.get(last).map_or(line.len(), |c| c.0);
    (&line[start_byte..end_byte], col - first)
}

/// Control characters would garble the terminal; show them as `?`.
fn printable(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() && c != '\t' { '?' } else { c })
        .collect()
}

/// Several diagnostics, as returned by a failed check.
#[derive(Clone, Debug, Default)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// True when at least one diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.0.iter().any(|d| d.severity == Severity::Error)
    }

    /// The first error, if any.
    pub fn first_error(&self) -> Option<&Diagnostic> {
        self.0.iter().find(|d| d.severity == Severity::Error)
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            writeln!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostic {}
impl std::error::Error for Diagnostics {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_position_line_and_caret() {
        let file = SourceFile::new("d.pddl", "(define\n  (:predicates (on ?x)))\n");
        let d = Diagnostic::error(&file, Span::new(24, 26), "undeclared thing")
            .with_note("expected something else");
        let text = d.to_string();
        assert!(
            text.starts_with("d.pddl:2:17: error: undeclared thing\n"),
            "{text}"
        );
        assert!(text.contains("2 |   (:predicates (on ?x)))"), "{text}");
        assert!(text.contains("  |                 ^^"), "{text}");
        assert!(text.ends_with("= expected something else"), "{text}");
    }

    #[test]
    fn long_lines_are_windowed_around_the_caret() {
        let mut line = "x".repeat(5000);
        line.push_str("(oops");
        let file = SourceFile::new("big.pddl", line);
        let d = Diagnostic::error(&file, Span::new(5000, 5001), "here");
        let text = d.to_string();
        assert!(text.starts_with("big.pddl:1:5001: error: here"));
        assert!(text.lines().all(|l| l.chars().count() < 120), "{text}");
        assert!(text.contains("(oops"));
    }
}
