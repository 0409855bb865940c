//! TOML documents read with positions: key paths such as `objects[3].size.radius`, the
//! `line:column` of a key, and deserialisation whose errors name both.
//!
//! Scene files and run configs share it, so every bad value a user writes is reported as
//! `file:line:col: key: message`.

use std::fmt;
use std::ops::Range;

use serde::de::DeserializeOwned;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

#[derive(Clone, Debug)]
pub(crate) enum Segment {
    Key(String),
    Index(usize),
}

/// A path of keys and array indices, displayed as `objects[3].size.radius`.
#[derive(Clone, Debug, Default)]
pub(crate) struct KeyPath(pub(crate) Vec<Segment>);

impl KeyPath {
    pub(crate) fn key(&self, key: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Segment::Key(key.to_owned()));
        p
    }
    pub(crate) fn index(&self, index: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Segment::Index(index));
        p
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, segment) in self.0.iter().enumerate() {
            match segment {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A validation failure before it is given a position.
pub(crate) struct Invalid {
    pub(crate) path: KeyPath,
    pub(crate) message: String,
}

pub(crate) type Check<T> = Result<T, Invalid>;

pub(crate) fn invalid(path: &KeyPath, message: impl Into<String>) -> Invalid {
    Invalid {
        path: path.clone(),
        message: message.into(),
    }
}

/// Byte offset → 1-based `(line, column)` (column in characters).
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A child of a TOML value: its path segment, its key's span (tables only) and the value.
pub(crate) type Child<'a, 'i> = (Segment, Option<Range<usize>>, &'a Spanned<DeValue<'i>>);

pub(crate) fn children<'a, 'i>(value: &'a DeValue<'i>) -> Vec<Child<'a, 'i>> {
    match value {
        DeValue::Table(table) => table
            .iter()
            .map(|(k, v)| (Segment::Key(k.get_ref().to_string()), Some(k.span()), v))
            .collect(),
        DeValue::Array(array) => array
            .iter()
            .enumerate()
            .map(|(i, v)| (Segment::Index(i), None, v))
            .collect(),
        _ => Vec::new(),
    }
}

/// The deepest key path whose key or value covers `offset`.
pub(crate) fn path_at(root: &DeValue<'_>, offset: usize) -> KeyPath {
    fn covers(range: &Range<usize>, offset: usize) -> bool {
        range.start <= offset && offset < range.end.max(range.start + 1)
    }
    fn walk(value: &DeValue<'_>, offset: usize, path: &mut Vec<Segment>) -> bool {
        for (segment, key_span, child) in children(value) {
            path.push(segment);
            // Array-of-table items may not span their keys, so look inside them regardless.
            if walk(child.get_ref(), offset, path)
                || key_span.as_ref().is_some_and(|s| covers(s, offset))
                || covers(&child.span(), offset)
            {
                return true;
            }
            path.pop();
        }
        false
    }
    let mut path = Vec::new();
    walk(root, offset, &mut path);
    KeyPath(path)
}

/// The span of the deepest existing prefix of `path`.
pub(crate) fn span_of(root: &Spanned<DeTable<'_>>, path: &KeyPath) -> Range<usize> {
    let mut span = root.span();
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    let mut array: Option<&[Spanned<DeValue<'_>>]> = None;
    for segment in &path.0 {
        let next = match (segment, table, array) {
            (Segment::Key(k), Some(t), _) => t.get(k.as_str()),
            (Segment::Index(i), _, Some(a)) => a.get(*i),
            _ => None,
        };
        let Some(next) = next else { break };
        span = next.span();
        table = next.get_ref().as_table();
        array = next.get_ref().as_array().map(|a| &a[..]);
    }
    span
}

/// Why a TOML document could not be read into its structure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum TomlProblem {
    /// Not TOML, or an error with no key to name.
    Syntax {
        /// `file:line:col` or the file alone.
        location: String,
        /// The parser's message.
        message: String,
    },
    /// A value of the wrong type or an unknown key.
    Invalid {
        /// `file:line:col`.
        location: String,
        /// The key path.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// A parsed document: its table with spans, and a way to position key paths in it.
pub(crate) struct TomlDocument<'t> {
    text: &'t str,
    origin: String,
    table: Spanned<DeTable<'t>>,
}

impl<'t> TomlDocument<'t> {
    /// Parses `text`, which came from `origin` (a file name, for messages).
    pub(crate) fn parse(text: &'t str, origin: &str) -> Result<Self, TomlProblem> {
        let table = DeTable::parse(text).map_err(|e| TomlProblem::Syntax {
            location: locate(text, origin, e.span().map(|s| s.start)),
            message: e.message().trim().to_owned(),
        })?;
        Ok(TomlDocument {
            text,
            origin: origin.to_owned(),
            table,
        })
    }

    /// Deserialises the whole document into `T`, positioning serde's errors by key path.
    pub(crate) fn deserialize<T: DeserializeOwned>(&self) -> Result<T, TomlProblem> {
        let root_value = DeValue::Table(self.table.get_ref().clone());
        T::deserialize(toml::de::Deserializer::from(self.table.clone())).map_err(|e| {
            let offset = e.span().map(|s| s.start);
            let key = offset.map(|o| path_at(&root_value, o)).unwrap_or_default();
            let message = e.message().trim().to_owned();
            if key.0.is_empty() {
                TomlProblem::Syntax {
                    location: self.located(offset),
                    message,
                }
            } else {
                TomlProblem::Invalid {
                    location: self.located(offset),
                    key: key.to_string(),
                    message,
                }
            }
        })
    }

    /// A validation failure at `invalid.path`, positioned at the deepest existing prefix.
    pub(crate) fn problem(&self, invalid: Invalid) -> TomlProblem {
        let span = span_of(&self.table, &invalid.path);
        TomlProblem::Invalid {
            location: self.located(Some(span.start)),
            key: invalid.path.to_string(),
            message: invalid.message,
        }
    }

    /// `file:line:col` of the key at `path` (of its deepest existing prefix).
    pub(crate) fn location_of(&self, path: &KeyPath) -> String {
        self.located(Some(span_of(&self.table, path).start))
    }

    fn located(&self, offset: Option<usize>) -> String {
        locate(self.text, &self.origin, offset)
    }
}

fn locate(text: &str, origin: &str, offset: Option<usize>) -> String {
    match offset {
        Some(o) => {
            let (line, column) = line_column(text, o);
            format!("{origin}:{line}:{column}")
        }
        None => origin.to_owned(),
    }
}
