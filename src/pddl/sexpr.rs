//! The first stage of the reader: text to S-expressions with byte spans.
//!
//! PDDL is case-insensitive, so atoms are stored lower-cased; the original spelling stays
//! reachable through the span. The parser is iterative, so deeply nested or enormous input
//! cannot overflow the stack; nesting beyond [`MAX_DEPTH`] is reported as an error.

use std::sync::Arc;

use super::diagnostic::Diagnostic;
use super::source::{SourceFile, Span};

/// Nesting deeper than this is rejected: no PDDL file needs it, and later recursive stages
/// stay safely within the stack.
pub const MAX_DEPTH: usize = 256;

/// One S-expression: an atom or a parenthesised list.
#[derive(Clone, Debug, PartialEq)]
pub struct Sexpr {
    /// What it is.
    pub kind: SexprKind,
    /// Where it is, from the first to the last byte (both parentheses for a list).
    pub span: Span,
}

/// The two shapes of an S-expression.
#[derive(Clone, Debug, PartialEq)]
pub enum SexprKind {
    /// A symbol, variable (`?x`), keyword (`:action`) or number, lower-cased.
    Atom(String),
    /// `( ... )`.
    List(Vec<Sexpr>),
}

impl Sexpr {
    /// The atom's text, if this is an atom.
    pub fn as_atom(&self) -> Option<&str> {
        match &self.kind {
            SexprKind::Atom(a) => Some(a),
            SexprKind::List(_) => None,
        }
    }

    /// The list's items, if this is a list.
    pub fn as_list(&self) -> Option<&[Sexpr]> {
        match &self.kind {
            SexprKind::List(items) => Some(items),
            SexprKind::Atom(_) => None,
        }
    }

    /// True if this is the atom `word` (already lower-case).
    pub fn is_atom(&self, word: &str) -> bool {
        self.as_atom() == Some(word)
    }

    /// The head atom of a list such as `(and ...)`, if it has one.
    pub fn head(&self) -> Option<&str> {
        self.as_list()?.first()?.as_atom()
    }
}

/// Reads every top-level S-expression of `file`.
///
/// Errors: an unclosed `(` (reported at the opener), a stray `)`, nesting beyond
/// [`MAX_DEPTH`].
pub fn parse(file: &Arc<SourceFile>) -> Result<Vec<Sexpr>, Diagnostic> {
    let text = file.text();
    let bytes = text.as_bytes();
    let mut top = Vec::new();
    // Open lists: the byte offset of each `(` and the items read so far.
    let mut stack: Vec<(usize, Vec<Sexpr>)> = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        match b {
            b';' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'(' => {
                if stack.len() >= MAX_DEPTH {
                    return Err(Diagnostic::error(
                        file,
                        Span::new(i, i + 1),
                        format!("parentheses nested deeper than {MAX_DEPTH} levels"),
                    ));
                }
                stack.push((i, Vec::new()));
                i += 1;
            }
            b')' => {
                let Some((open, items)) = stack.pop() else {
                    return Err(Diagnostic::error(
                        file,
                        Span::new(i, i + 1),
                        "unbalanced parenthesis: this `)` closes nothing",
                    ));
                };
                let list = Sexpr {
                    kind: SexprKind::List(items),
                    span: Span::new(open, i + 1),
                };
                match stack.last_mut() {
                    Some((_, parent)) => parent.push(list),
                    None => top.push(list),
                }
                i += 1;
            }
            _ if b.is_ascii_whitespace() => i += 1,
            _ => {
                let start = i;
                while i < bytes.len()
                    && !bytes[i].is_ascii_whitespace()
                    && !matches!(bytes[i], b'(' | b')' | b';')
                {
                    i += 1;
                }
                // `i` only stops on ASCII bytes, so both ends are char boundaries.
                let atom = Sexpr {
                    kind: SexprKind::Atom(text[start..i].to_lowercase()),
                    span: Span::new(start, i),
                };
                match stack.last_mut() {
                    Some((_, parent)) => parent.push(atom),
                    None => top.push(atom),
                }
            }
        }
    }
    if let Some(&(open, _)) = stack.last() {
        // The innermost unclosed opener is the most precise place to point at.
        return Err(Diagnostic::error(
            file,
            Span::new(open, open + 1),
            "unbalanced parenthesis: this `(` is never closed",
        )
        .with_note(format!("{} list(s) still open at end of file", stack.len())));
    }
    Ok(top)
}

/// Reads a file's bytes as text, rejecting input that is not UTF-8 with its position.
pub fn source_from_bytes(name: &str, bytes: Vec<u8>) -> Result<Arc<SourceFile>, Diagnostic> {
    match String::from_utf8(bytes) {
        Ok(text) => Ok(SourceFile::new(name, text)),
        Err(err) => {
            let valid = err.utf8_error().valid_up_to();
            let bytes = err.into_bytes();
            let prefix = String::from_utf8_lossy(&bytes[..valid]).into_owned();
            let file = SourceFile::new(name, prefix);
            Err(Diagnostic::error(
                &file,
                Span::new(valid, valid + 1),
                format!("not a text file: invalid UTF-8 at byte {valid}"),
            )
            .with_note("PDDL files must be plain UTF-8 (or ASCII) text"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<Sexpr>, Diagnostic> {
        parse(&SourceFile::new("t.pddl", text))
    }

    #[test]
    fn atoms_are_lower_cased_with_spans() {
        let e = read("(Define (DOMAIN Blocks)) ; comment ( here\n").unwrap();
        assert_eq!(e.len(), 1);
        let items = e[0].as_list().unwrap();
        assert!(items[0].is_atom("define"));
        assert_eq!(items[1].head(), Some("domain"));
        assert_eq!(items[1].as_list().unwrap()[1].span, Span::new(16, 22));
        assert_eq!(e[0].span, Span::new(0, 24));
    }

    #[test]
    fn unclosed_paren_points_at_the_opener() {
        let err = read("(define (domain x)\n  (:predicates (on ?x)").unwrap_err();
        assert_eq!(err.line_col(), (2, 3));
        assert!(err.message.contains("never closed"));
    }

    #[test]
    fn stray_close_paren_is_reported_where_it_is() {
        let err = read("(a)\n  )").unwrap_err();
        assert_eq!(err.line_col(), (2, 3));
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let text = "(".repeat(100_000);
        let err = read(&text).unwrap_err();
        assert!(err.message.contains("nested deeper"));
    }

    #[test]
    fn binary_input_is_rejected_with_position() {
        let err = source_from_bytes("b.pddl", vec![b'(', b'a', 0xff, b')']).unwrap_err();
        assert!(err.message.contains("invalid UTF-8 at byte 2"));
        assert_eq!(err.line_col(), (1, 3));
    }

    #[test]
    fn empty_input_reads_as_nothing() {
        assert!(read("").unwrap().is_empty());
        assert!(read("  ; only a comment").unwrap().is_empty());
    }
}
