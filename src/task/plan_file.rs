//! IPC plan files: one `(action arg ...)` per line, `;` comments (such as the
//! `; cost = 42 (general cost)` trailer planners write), blank lines. Names are
//! case-insensitive and lower-cased.

use std::fmt;
use std::sync::Arc;

use crate::pddl::{Diagnostic, SourceFile, Span};

/// One step of a plan: an action name and its arguments, lower-cased.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlanStep {
    /// The action schema's name.
    pub action: String,
    /// The argument objects.
    pub args: Vec<String>,
    /// Where the step is written in its plan file (empty for steps built in code).
    pub span: Span,
}

impl PlanStep {
    /// A step built in code (e.g. from a search result).
    pub fn new(
        action: impl Into<String>,
        args: impl IntoIterator<Item = impl Into<String>>,
    ) -> Self {
        PlanStep {
            action: action.into().to_lowercase(),
            args: args.into_iter().map(|a| a.into().to_lowercase()).collect(),
            span: Span::default(),
        }
    }
}

impl fmt::Display for PlanStep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.action)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")
    }
}

/// A sequential plan.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The file the plan was read from, if any (for diagnostics pointing at a step).
    pub file: Option<Arc<SourceFile>>,
    /// The steps in order.
    pub steps: Vec<PlanStep>,
}

impl Plan {
    /// A plan built in code.
    pub fn from_steps(steps: Vec<PlanStep>) -> Self {
        Plan { file: None, steps }
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// True for the empty plan.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }
}

/// A malformed plan file line.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{file}:{line}:{col}: {message}")]
pub struct PlanFileError {
    /// The plan file's name.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub col: usize,
    /// What is wrong.
    pub message: String,
    /// The offending bytes, for [`PlanFileError::to_diagnostic`].
    pub span: Span,
    source_file: Arc<SourceFile>,
}

impl PlanFileError {
    /// The error as a diagnostic with the offending line and a caret.
    pub fn to_diagnostic(&self) -> Diagnostic {
        Diagnostic::error(&self.source_file, self.span, self.message.clone())
    }
}

/// Parses the text of a plan file.
///
/// # Errors
/// The first malformed line, with its `line:col`: text outside parentheses, a missing `)`,
/// nested parentheses, an empty `()`, or two steps on one line.
pub fn parse_plan(file: &Arc<SourceFile>) -> Result<Plan, PlanFileError> {
    let text = file.text();
    let mut steps = Vec::new();
    let mut offset = 0usize;
    for raw in text.split_inclusive('\n') {
        let line_start = offset;
        offset += raw.len();
        let line = raw.trim_end_matches(['\n', '\r']);
        let code = line.find(';').map_or(line, |i| &line[..i]);
        let error = |at: usize, len: usize, message: String| {
            let span = Span::new(line_start + at, line_start + at + len.max(1));
            let lc = file.line_col(span.start);
            PlanFileError {
                file: file.name().to_string(),
                line: lc.line,
                col: lc.col,
                message,
                span,
                source_file: Arc::clone(file),
            }
        };
        let trimmed_start = code.len() - code.trim_start().len();
        let rest = code.trim();
        if rest.is_empty() {
            continue;
        }
        if !rest.starts_with('(') {
            let word_len = rest.find(char::is_whitespace).unwrap_or(rest.len());
            return Err(error(
                trimmed_start,
                word_len,
                format!(
                    "expected a step `(action arg ...)`, found `{}`",
                    &rest[..word_len]
                ),
            ));
        }
        let open = trimmed_start;
        let Some(close_rel) = rest.find(')') else {
            return Err(error(
                open,
                rest.len(),
                "this step has no closing `)` on its line".to_string(),
            ));
        };
        let inner = &rest[1..close_rel];
        if let Some(nested) = inner.find('(') {
            return Err(error(
                open + 1 + nested,
                1,
                "nested parentheses: a step is `(action arg ...)` with plain names".to_string(),
            ));
        }
        let after = rest[close_rel + 1..].trim();
        if !after.is_empty() {
            let at = open
                + close_rel
                + 1
                + (rest[close_rel + 1..].len() - rest[close_rel + 1..].trim_start().len());
            return Err(error(
                at,
                after.len(),
                format!("unexpected `{after}` after the step; write one step per line"),
            ));
        }
        let mut words = inner.split_whitespace().map(str::to_lowercase);
        let Some(action) = words.next() else {
            return Err(error(
                open,
                close_rel + 1,
                "empty step `()`: expected an action name".to_string(),
            ));
        };
        steps.push(PlanStep {
            action,
            args: words.collect(),
            span: Span::new(line_start + open, line_start + open + close_rel + 1),
        });
    }
    Ok(Plan {
        file: Some(Arc::clone(file)),
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_steps_comments_and_blank_lines_case_insensitively() {
        let f = SourceFile::new(
            "p.plan",
            "; a comment\n(Pick-Up A)\n\n  (stack a B) ; trailing\n; cost = 2 (unit cost)\n",
        );
        let plan = parse_plan(&f).unwrap();
        assert_eq!(
            plan.steps
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>(),
            ["(pick-up a)", "(stack a b)"]
        );
        assert_eq!(f.slice(plan.steps[1].span), "(stack a B)");
    }

    #[test]
    fn errors_name_line_and_column() {
        let cases = [
            ("(a b)\n  pick-up a\n", 2, 3, "expected a step"),
            ("(a b\n", 1, 1, "no closing"),
            ("(a (b))\n", 1, 4, "nested"),
            ("\n(a b) (c d)\n", 2, 7, "one step per line"),
            ("  ()\n", 1, 3, "empty step"),
        ];
        for (text, line, col, what) in cases {
            let err = parse_plan(&SourceFile::new("x.plan", text)).unwrap_err();
            assert_eq!((err.line, err.col), (line, col), "{text:?}: {err}");
            assert!(err.message.contains(what), "{text:?}: {err}");
            assert!(
                err.to_string()
                    .starts_with(&format!("x.plan:{line}:{col}: "))
            );
        }
    }

    #[test]
    fn empty_file_is_the_empty_plan() {
        let plan = parse_plan(&SourceFile::new("e.plan", "; nothing\n\n")).unwrap();
        assert!(plan.is_empty());
    }
}
