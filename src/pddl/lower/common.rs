//! Building blocks shared by the lowering of domain, problem and stream files: the
//! diagnostic collector, "expected …" errors, names, numbers, typed lists, terms, atoms,
//! keyword/value bodies, the `(define (KIND NAME) ...)` frame, and the name/arity/type checks
//! of atoms against declarations.
//!
//! Lowering happens in two passes. The syntactic pass turns S-expressions into the AST and
//! stops at the first malformed construct of each top-level section (so one typo does not
//! produce a cascade). The semantic pass only runs on a syntactically clean file and may
//! report several independent errors.
//!
//! Stream-file lowering reuses this module; conditions are re-exported from here so that one
//! import suffices.

use std::collections::HashMap;
use std::sync::Arc;

use crate::pddl::ast::{
    Atom, FunctionDecl, FunctionTerm, Name, ObjectDecl, Parameter, PredicateDecl, Requirement,
    Term, TypeRef,
};
use crate::pddl::diagnostic::{Diagnostic, Severity};
use crate::pddl::sexpr::{Sexpr, SexprKind};
use crate::pddl::source::{SourceFile, Span};
use crate::pddl::types::{TypeTable, type_names};

pub(crate) use super::condition::{check_condition, lower_condition};

/// The result of lowering one construct: the value, or the error that stops this construct.
pub(crate) type Lowered<T> = Result<T, Diagnostic>;

/// Collects the diagnostics of one file and the requirement-gated features it uses.
pub(crate) struct Lowerer {
    /// The file being lowered.
    pub(crate) file: Arc<SourceFile>,
    /// Errors and warnings in the order they were found (sorted by position at the end).
    pub(crate) diagnostics: Vec<Diagnostic>,
    /// First use of each requirement-gated feature: requirement, place, construct text.
    pub(crate) features: Vec<(Requirement, Span, &'static str)>,
    /// How many numeric-fluent constructs were rejected (decides whether a declared
    /// `:numeric-fluents` is only there for action costs).
    pub(crate) numeric_fluent_uses: usize,
}

impl Lowerer {
    /// A collector for `file`.
    pub(crate) fn new(file: &Arc<SourceFile>) -> Self {
        Lowerer {
            file: Arc::clone(file),
            diagnostics: Vec::new(),
            features: Vec::new(),
            numeric_fluent_uses: 0,
        }
    }

    /// An error at `span` (not yet recorded: return it or pass it to [`Lowerer::report`]).
    pub(crate) fn error(&self, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::error(&self.file, span, message)
    }

    /// Records a diagnostic.
    pub(crate) fn report(&mut self, diagnostic: Diagnostic) {
        self.diagnostics.push(diagnostic);
    }

    /// Reports `duplicate WHAT `name`` at `name`, noting where `first` declared it.
    pub(crate) fn duplicate(&mut self, what: &str, name: &Name, first: &Name) {
        let note = format!("first declared at {}", self.position(first.span));
        let d = self
            .error(name.span, format!("duplicate {what} `{}`", name.text))
            .with_note(note);
        self.report(d);
    }

    /// Records a warning at `span`.
    pub(crate) fn warn(&mut self, span: Span, message: impl Into<String>) {
        let warning = Diagnostic::warning(&self.file, span, message);
        self.diagnostics.push(warning);
    }

    /// True once an error has been recorded.
    pub(crate) fn has_errors(&self) -> bool {
        self.diagnostics
            .iter()
            .any(|d| d.severity == Severity::Error)
    }

    /// `unsupported requirement :KEYWORD` at `span` (the keyword without its colon is
    /// accepted too). Counts numeric-fluent uses.
    pub(crate) fn unsupported(&mut self, span: Span, requirement: &str) -> Diagnostic {
        let keyword = requirement.trim_start_matches(':');
        if keyword == "numeric-fluents" {
            self.numeric_fluent_uses += 1;
        }
        self.error(span, format!("unsupported requirement :{keyword}"))
            .with_note(super::requirements::supported_note())
    }

    /// Remembers that `construct` (e.g. "`exists`") at `span` needs `requirement`; a
    /// warning is emitted later if the file does not declare it.
    pub(crate) fn use_feature(
        &mut self,
        requirement: Requirement,
        span: Span,
        construct: &'static str,
    ) {
        if !self.features.iter().any(|(r, _, _)| *r == requirement) {
            self.features.push((requirement, span, construct));
        }
    }

    /// `file:line:col` of `span`, for notes pointing at a related place.
    pub(crate) fn position(&self, span: Span) -> String {
        format!("{}:{}", self.file.name(), self.file.line_col(span.start))
    }

    /// Splits the collected diagnostics: `Ok(warnings)` when there is no error, else all of
    /// them sorted by position (the first error is the first one in the text).
    pub(crate) fn finish(mut self) -> Result<Vec<Diagnostic>, Vec<Diagnostic>> {
        self.diagnostics.sort_by_key(|d| d.location.span.start);
        if self.has_errors() {
            Err(self.diagnostics)
        } else {
            Ok(self.diagnostics)
        }
    }
}

/// Splits atoms with a variable glued to them (`(aircraft?a)`, seen in IPC files) into
/// separate atoms, as other PDDL readers do, with a warning for each. Recurses through the
/// whole tree (bounded by the reader's nesting limit).
pub(crate) fn split_glued_variables(lw: &mut Lowerer, items: &mut Vec<Sexpr>) {
    let glued = |sx: &Sexpr| {
        sx.as_atom()
            .is_some_and(|a| a.bytes().skip(1).any(|b| b == b'?') && !is_keyword(a))
    };
    if items.iter().any(glued) {
        let mut out = Vec::with_capacity(items.len() + 1);
        for sx in std::mem::take(items) {
            let Some(text) = sx.as_atom().filter(|_| glued(&sx)) else {
                out.push(sx);
                continue;
            };
            let start = sx.span.start as usize;
            let mut pieces: Vec<(usize, &str)> = Vec::new();
            let mut from = 0;
            for (i, _) in text.match_indices('?') {
                if i > from {
                    pieces.push((from, &text[from..i]));
                }
                from = i;
            }
            pieces.push((from, &text[from..]));
            let shown: Vec<&str> = pieces.iter().map(|(_, p)| *p).collect();
            let message = format!("`{text}` read as `{}`", shown.join(" "));
            lw.warn(sx.span, message);
            for (offset, piece) in pieces {
                out.push(Sexpr {
                    kind: SexprKind::Atom(piece.to_string()),
                    span: Span::new(start + offset, start + offset + piece.len()),
                });
            }
        }
        *items = out;
    }
    for sx in items.iter_mut() {
        if let SexprKind::List(children) = &mut sx.kind {
            split_glued_variables(lw, children);
        }
    }
}

/// How an S-expression reads in a message: "`foo`", "`(and ...)`" or "`()`".
pub(crate) fn describe(sx: &Sexpr) -> String {
    match &sx.kind {
        SexprKind::Atom(a) => format!("`{}`", shorten(a)),
        SexprKind::List(items) => match items.first() {
            None => "`()`".to_string(),
            Some(first) => match first.as_atom() {
                Some(head) if items.len() == 1 => format!("`({})`", shorten(head)),
                Some(head) => format!("`({} ...)`", shorten(head)),
                None => "a nested list `((...) ...)`".to_string(),
            },
        },
    }
}

/// Atoms in messages are cut to a readable length.
fn shorten(text: &str) -> String {
    const MAX: usize = 40;
    if text.chars().count() <= MAX {
        text.to_string()
    } else {
        let cut: String = text.chars().take(MAX).collect();
        format!("{cut}...")
    }
}

/// "expected WHAT, found `x`" at `sx`.
pub(crate) fn expected(lw: &Lowerer, sx: &Sexpr, what: &str) -> Diagnostic {
    lw.error(sx.span, format!("expected {what}, found {}", describe(sx)))
}

/// "expected WHAT, found end of list" just before the closing `)` of `parent`.
pub(crate) fn expected_at_end(lw: &Lowerer, parent: Span, what: &str) -> Diagnostic {
    let at = parent.end.saturating_sub(1);
    lw.error(
        Span {
            start: at,
            end: parent.end,
        },
        format!("expected {what}, found end of list"),
    )
}

/// The items of a list, or "expected WHAT, found …".
pub(crate) fn expect_list<'s>(lw: &Lowerer, sx: &'s Sexpr, what: &str) -> Lowered<&'s [Sexpr]> {
    sx.as_list().ok_or_else(|| expected(lw, sx, what))
}

/// True if `text` is a variable (`?x`).
pub(crate) fn is_variable(text: &str) -> bool {
    text.starts_with('?')
}

/// True if `text` is a keyword (`:action`).
pub(crate) fn is_keyword(text: &str) -> bool {
    text.starts_with(':')
}

/// A symbol (predicate, type, object, action name): an atom that is not a variable, keyword,
/// or the type separator `-`.
pub(crate) fn expect_symbol(lw: &Lowerer, sx: &Sexpr, what: &str) -> Lowered<Name> {
    match sx.as_atom() {
        Some(a) if !is_variable(a) && !is_keyword(a) && a != "-" => Ok(Name::new(a, sx.span)),
        _ => Err(expected(lw, sx, what)),
    }
}

/// A variable `?x` (with something after the `?`).
pub(crate) fn expect_variable(lw: &Lowerer, sx: &Sexpr, what: &str) -> Lowered<Name> {
    match sx.as_atom() {
        Some(a) if is_variable(a) && a.len() > 1 => Ok(Name::new(a, sx.span)),
        _ => Err(expected(lw, sx, what)),
    }
}

/// Parses a PDDL number (`3`, `-2`, `0.5`): digits with an optional sign and point. Rejects
/// Rust-only spellings such as `inf`, `nan` or `1e999`.
pub(crate) fn parse_number(text: &str) -> Option<f64> {
    let body = text.strip_prefix(['-', '+']).unwrap_or(text);
    let well_formed = !body.is_empty()
        && body.chars().any(|c| c.is_ascii_digit())
        && body
            .chars()
            .all(|c| c.is_ascii_digit() || c == '.' || c == 'e' || c == '-' || c == '+')
        && body.starts_with(|c: char| c.is_ascii_digit() || c == '.');
    if !well_formed {
        return None;
    }
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// What a typed list declares: variables (`?x - t`) or names (`a b - t`).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum ListOf {
    /// Parameters: every element must be a variable.
    Variables,
    /// Types, constants or objects: every element must be a symbol.
    Names,
}

/// A type after `-`: a name or `(either t1 t2 ...)`.
pub(crate) fn lower_type_ref(lw: &mut Lowerer, sx: &Sexpr) -> Lowered<TypeRef> {
    match &sx.kind {
        SexprKind::Atom(_) => {
            let name = expect_symbol(lw, sx, "a type name")?;
            Ok(if name.text == crate::pddl::types::OBJECT {
                TypeRef::Object
            } else {
                TypeRef::Named(name)
            })
        }
        SexprKind::List(items) => {
            let Some(head) = items.first() else {
                return Err(expected(lw, sx, "a type name or `(either TYPE ...)`"));
            };
            if !head.is_atom("either") {
                return Err(expected(
                    lw,
                    head,
                    "`either` (a type list reads `(either TYPE ...)`)",
                ));
            }
            let mut names: Vec<Name> = Vec::new();
            for item in &items[1..] {
                let name = expect_symbol(lw, item, "a type name inside `either`")?;
                if !names.iter().any(|n| n.text == name.text) {
                    names.push(name);
                }
            }
            match names.len() {
                0 => Err(expected_at_end(
                    lw,
                    sx.span,
                    "at least one type inside `either`",
                )),
                1 => Ok(names.pop().map_or(TypeRef::Object, |n| {
                    if n.text == crate::pddl::types::OBJECT {
                        TypeRef::Object
                    } else {
                        TypeRef::Named(n)
                    }
                })),
                _ => Ok(TypeRef::Either(names)),
            }
        }
    }
}

/// A typed list `a b - t c - (either u v) d`: elements without `- TYPE` are of type
/// `object`. Any use of `- TYPE` is recorded as needing `:typing`.
pub(crate) fn lower_typed_list(
    lw: &mut Lowerer,
    items: &[Sexpr],
    of: ListOf,
) -> Lowered<Vec<(Name, TypeRef)>> {
    let mut out: Vec<(Name, TypeRef)> = Vec::new();
    let mut pending = 0usize;
    let mut i = 0;
    while i < items.len() {
        let item = &items[i];
        if item.is_atom("-") {
            if pending == 0 {
                let what = match of {
                    ListOf::Variables => "a variable before `-`",
                    ListOf::Names => "a name before `-`",
                };
                return Err(lw.error(item.span, format!("expected {what}, found `-`")));
            }
            let Some(ty_sx) = items.get(i + 1) else {
                return Err(lw.error(item.span, "expected a type after `-`, found end of list"));
            };
            let ty = lower_type_ref(lw, ty_sx)?;
            lw.use_feature(Requirement::Typing, item.span, "`- TYPE`");
            let start = out.len() - pending;
            for entry in &mut out[start..] {
                entry.1 = ty.clone();
            }
            pending = 0;
            i += 2;
            continue;
        }
        let name = match of {
            ListOf::Variables => expect_variable(lw, item, "a variable `?name`")?,
            ListOf::Names => expect_symbol(lw, item, "a name")?,
        };
        out.push((name, TypeRef::Object));
        pending += 1;
        i += 1;
    }
    Ok(out)
}

/// A parameter list `(?x - t ?y)`: a list of typed variables, without duplicates.
pub(crate) fn lower_parameters(
    lw: &mut Lowerer,
    sx: &Sexpr,
    what: &str,
) -> Lowered<Vec<Parameter>> {
    let items = expect_list(lw, sx, what)?;
    lower_parameter_list(lw, items)
}

/// The items of a parameter list (`?x - t ?y`, without the parentheses), without duplicates.
pub(crate) fn lower_parameter_list(lw: &mut Lowerer, items: &[Sexpr]) -> Lowered<Vec<Parameter>> {
    let typed = lower_typed_list(lw, items, ListOf::Variables)?;
    let mut params: Vec<Parameter> = Vec::with_capacity(typed.len());
    for (var, ty) in typed {
        if let Some(first) = params.iter().find(|p| p.var.text == var.text) {
            let note = format!("first declared at {}", lw.position(first.var.span));
            return Err(lw
                .error(var.span, format!("duplicate parameter `{}`", var.text))
                .with_note(note));
        }
        params.push(Parameter { var, ty });
    }
    Ok(params)
}

/// A term: a variable `?x` or a constant/object name.
pub(crate) fn lower_term(lw: &Lowerer, sx: &Sexpr) -> Lowered<Term> {
    match sx.as_atom() {
        Some(a) if is_variable(a) => {
            expect_variable(lw, sx, "a variable or constant").map(Term::Variable)
        }
        Some(_) => expect_symbol(lw, sx, "a variable or constant").map(Term::Constant),
        None => Err(expected(lw, sx, "a variable or constant")),
    }
}

/// `(pred t1 ... tn)`: the syntax only (declarations are checked by [`check_atom`]).
/// `what` names the context for the "expected" message, e.g. "an atom `(PREDICATE ...)`".
pub(crate) fn lower_atom(lw: &Lowerer, sx: &Sexpr, what: &str) -> Lowered<Atom> {
    let items = expect_list(lw, sx, what)?;
    let Some(head) = items.first() else {
        return Err(expected(lw, sx, what));
    };
    let predicate = expect_symbol(lw, head, "a predicate name")?;
    let args = items[1..]
        .iter()
        .map(|a| lower_term(lw, a))
        .collect::<Lowered<Vec<_>>>()?;
    Ok(Atom {
        predicate,
        args,
        span: sx.span,
    })
}

/// `(f t1 ... tn)`: a function application (syntax only).
pub(crate) fn lower_function_term(lw: &Lowerer, sx: &Sexpr, what: &str) -> Lowered<FunctionTerm> {
    let atom = lower_atom(lw, sx, what)?;
    Ok(FunctionTerm {
        name: atom.predicate,
        args: atom.args,
        span: atom.span,
    })
}

/// The frame `(define (KIND NAME) SECTION ...)` of a whole file: checks for an empty file, a
/// missing `define`, a missing name and trailing content; returns the name and the sections.
/// `kind` is `domain`, `problem` or `stream`.
pub(crate) fn lower_define<'s>(
    lw: &Lowerer,
    top: &'s [Sexpr],
    kind: &str,
) -> Lowered<(Name, &'s [Sexpr])> {
    let shape = format!("`(define ({kind} NAME) ...)`");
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
    if let Some(extra) = top.get(1) {
        return Err(lw
            .error(
                extra.span,
                format!(
                    "unexpected content after the `(define ...)`: {}",
                    describe(extra)
                ),
            )
            .with_note("a file holds exactly one `(define ...)`"));
    }
    let Some(header) = items.get(1) else {
        return Err(
            expected_at_end(lw, first.span, &format!("the {kind} name `({kind} NAME)`"))
                .with_message(format!(
                    "missing {kind} name: expected `({kind} NAME)` after `define`"
                )),
        );
    };
    let header_items = match header.as_list() {
        Some(h)
            if h.first()
                .is_some_and(|w| w.as_atom().is_some_and(|a| !is_keyword(a))) =>
        {
            h
        }
        _ => {
            return Err(lw.error(
                header.span,
                format!(
                    "missing {kind} name: expected `({kind} NAME)`, found {}",
                    describe(header)
                ),
            ));
        }
    };
    let word = header_items.first().and_then(Sexpr::as_atom).unwrap_or("");
    if word != kind {
        let found = if matches!(word, "domain" | "problem" | "stream") {
            format!("a {word} file")
        } else {
            format!("`({word} ...)`")
        };
        return Err(lw.error(
            header.span,
            format!("expected a {kind} file `({kind} NAME)`, found {found}"),
        ));
    }
    let Some(name_sx) = header_items.get(1) else {
        return Err(lw.error(
            header.span,
            format!("missing {kind} name: expected `({kind} NAME)`"),
        ));
    };
    let name = expect_symbol(lw, name_sx, &format!("a {kind} name"))?;
    if let Some(extra) = header_items.get(2) {
        return Err(expected(lw, extra, &format!("`)` after the {kind} name")));
    }
    Ok((name, &items[2..]))
}

/// A section `(:KEYWORD ...)`: its keyword (lower-cased, with the colon) and the items after
/// it, or "expected a section `(:KEYWORD ...)`".
pub(crate) fn section<'s>(
    lw: &Lowerer,
    sx: &'s Sexpr,
    in_what: &str,
) -> Lowered<(Name, &'s [Sexpr])> {
    let what = format!("a {in_what} section `(:KEYWORD ...)`");
    let items = expect_list(lw, sx, &what)?;
    match items.first().and_then(Sexpr::as_atom) {
        Some(k) if is_keyword(k) => Ok((Name::new(k, items[0].span), &items[1..])),
        _ => Err(expected(lw, sx, &what)),
    }
}

/// One `:key value` pair of a keyword body (`:parameters (...) :effect (...)`).
#[derive(Debug)]
pub(crate) struct KeyValue<'s> {
    /// The keyword with its colon.
    pub(crate) key: Name,
    /// The value after it.
    pub(crate) value: &'s Sexpr,
}

/// Splits `:key value :key value ...` (any order). Unknown keys, repeated keys and keys
/// without a value are errors; `what` names the construct ("action part").
pub(crate) fn key_values<'s>(
    lw: &Lowerer,
    items: &'s [Sexpr],
    parent: Span,
    allowed: &[&str],
    what: &str,
) -> Lowered<Vec<KeyValue<'s>>> {
    let mut out: Vec<KeyValue<'s>> = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let item = &items[i];
        let key = match item.as_atom() {
            Some(k) if is_keyword(k) => Name::new(k, item.span),
            _ => {
                return Err(expected(
                    lw,
                    item,
                    &format!("a keyword ({})", one_of(allowed)),
                ));
            }
        };
        if !allowed.contains(&key.as_str()) {
            return Err(lw
                .error(key.span, format!("unknown {what} `{}`", key.text))
                .with_note(format!("expected {}", one_of(allowed))));
        }
        if let Some(first) = out.iter().find(|kv| kv.key.text == key.text) {
            return Err(lw
                .error(key.span, format!("duplicate `{}`", key.text))
                .with_note(format!("first given at {}", lw.position(first.key.span))));
        }
        let value = match items.get(i + 1) {
            Some(v) if !v.as_atom().is_some_and(is_keyword) => v,
            Some(v) => {
                return Err(lw.error(
                    v.span,
                    format!(
                        "expected a value after `{}`, found {}",
                        key.text,
                        describe(v)
                    ),
                ));
            }
            None => {
                return Err(expected_at_end(
                    lw,
                    parent,
                    &format!("a value after `{}`", key.text),
                ));
            }
        };
        out.push(KeyValue { key, value });
        i += 2;
    }
    Ok(out)
}

/// "`a`, `b` or `c`" for a note.
pub(crate) fn one_of(words: &[&str]) -> String {
    let quoted: Vec<String> = words.iter().map(|w| format!("`{w}`")).collect();
    match quoted.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

/// Replaces a diagnostic's message (keeps position and notes).
pub(crate) trait WithMessage {
    /// The same diagnostic with `message`.
    fn with_message(self, message: String) -> Self;
}

impl WithMessage for Diagnostic {
    fn with_message(mut self, message: String) -> Self {
        self.message = message;
        self
    }
}

/// "expected 1 argument" / "expected 2 arguments".
pub(crate) fn arguments(n: usize) -> String {
    if n == 1 {
        "1 argument".to_string()
    } else {
        format!("{n} arguments")
    }
}

/// How a type reads in a message: `object`, `block`, `(either a b)`.
pub(crate) fn type_text(ty: &TypeRef) -> String {
    match ty {
        TypeRef::Either(names) => {
            let parts: Vec<&str> = names.iter().map(Name::as_str).collect();
            format!("(either {})", parts.join(" "))
        }
        other => type_names(other).join(""),
    }
}

/// What unknown constants mean where they are met.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum UnknownConstants {
    /// An error: every object must be declared (problems).
    Error,
    /// Recorded for later (a domain alone: the problem may declare them).
    Defer,
}

/// The declarations names are checked against.
pub(crate) struct Env<'a> {
    /// The type hierarchy.
    pub(crate) types: &'a TypeTable,
    /// Predicates by name.
    pub(crate) predicates: HashMap<&'a str, &'a PredicateDecl>,
    /// Functions by name.
    pub(crate) functions: HashMap<&'a str, &'a FunctionDecl>,
    /// Constants and (for problems) objects by name, first declaration kept.
    pub(crate) objects: HashMap<&'a str, &'a ObjectDecl>,
    /// What a name that is not in `objects` means.
    pub(crate) unknown_constants: UnknownConstants,
    /// The file that declares predicates and functions (notes point there).
    pub(crate) declaring_file: Arc<SourceFile>,
    /// Word for objects in messages: "constant" (domain) or "object" (problem).
    pub(crate) object_word: &'static str,
}

impl<'a> Env<'a> {
    /// An environment of `predicates`, `functions` and `objects` (first of each name kept).
    pub(crate) fn new(
        types: &'a TypeTable,
        predicates: &'a [PredicateDecl],
        functions: &'a [FunctionDecl],
        objects: impl IntoIterator<Item = &'a ObjectDecl>,
        declaring_file: &Arc<SourceFile>,
    ) -> Self {
        let mut env = Env {
            types,
            predicates: HashMap::new(),
            functions: HashMap::new(),
            objects: HashMap::new(),
            unknown_constants: UnknownConstants::Error,
            declaring_file: Arc::clone(declaring_file),
            object_word: "constant",
        };
        for p in predicates {
            env.predicates.entry(p.name.as_str()).or_insert(p);
        }
        for f in functions {
            env.functions.entry(f.name.as_str()).or_insert(f);
        }
        for o in objects {
            env.objects.entry(o.name.as_str()).or_insert(o);
        }
        env
    }

    /// `file:line:col` of a declaration in the declaring file.
    pub(crate) fn declared_at(&self, span: Span) -> String {
        format!(
            "{}:{}",
            self.declaring_file.name(),
            self.declaring_file.line_col(span.start)
        )
    }
}

/// Variables in scope (action parameters, quantifiers, stream inputs) with their types;
/// inner bindings shadow outer ones.
#[derive(Default)]
pub(crate) struct Scope<'a> {
    vars: Vec<(&'a str, &'a TypeRef)>,
}

impl<'a> Scope<'a> {
    /// An empty scope.
    pub(crate) fn new() -> Self {
        Scope { vars: Vec::new() }
    }

    /// Binds `params`; returns the depth to [`Scope::restore`] afterwards.
    pub(crate) fn bind(&mut self, params: &'a [Parameter]) -> usize {
        let depth = self.vars.len();
        self.vars
            .extend(params.iter().map(|p| (p.var.as_str(), &p.ty)));
        depth
    }

    /// Binds one variable with a type; returns the depth to restore.
    pub(crate) fn bind_one(&mut self, var: &'a str, ty: &'a TypeRef) -> usize {
        let depth = self.vars.len();
        self.vars.push((var, ty));
        depth
    }

    /// Unbinds everything bound since `depth`.
    pub(crate) fn restore(&mut self, depth: usize) {
        self.vars.truncate(depth);
    }

    /// The type of a bound variable.
    pub(crate) fn lookup(&self, var: &str) -> Option<&'a TypeRef> {
        self.vars
            .iter()
            .rev()
            .find(|(v, _)| *v == var)
            .map(|(_, t)| *t)
    }
}

/// Checks one term against its expected type. Unknown constants are errors or are recorded
/// in `deferred` (first use of each name), according to `env.unknown_constants`.
pub(crate) fn check_term(
    lw: &mut Lowerer,
    env: &Env<'_>,
    scope: &Scope<'_>,
    term: &Term,
    expected_ty: Option<&TypeRef>,
    deferred: &mut Vec<Name>,
) {
    match term {
        Term::Variable(v) => {
            let Some(ty) = scope.lookup(v.as_str()) else {
                let d = lw.error(
                    v.span,
                    format!(
                        "variable `{}` is not bound by a parameter or quantifier",
                        v.text
                    ),
                );
                lw.report(d);
                return;
            };
            // A variable whose type merely overlaps the expected one is fine (the atom is
            // false for the objects outside the intersection); only disjoint types can never
            // match and are certainly a mistake.
            if let Some(want) = expected_ty
                && known_type(env, ty)
                && known_type(env, want)
                && !env.types.overlaps(ty, want)
            {
                let d = lw.error(
                    v.span,
                    format!(
                        "type mismatch: `{}` has type `{}`, expected `{}`",
                        v.text,
                        type_text(ty),
                        type_text(want)
                    ),
                );
                lw.report(d);
            }
        }
        Term::Constant(c) => {
            let Some(decl) = env.objects.get(c.as_str()) else {
                match env.unknown_constants {
                    UnknownConstants::Defer => {
                        if !deferred.iter().any(|n| n.text == c.text) {
                            deferred.push(c.clone());
                        }
                    }
                    UnknownConstants::Error => {
                        let d = lw.error(
                            c.span,
                            format!("undeclared {} `{}`", env.object_word, c.text),
                        );
                        lw.report(d);
                    }
                }
                return;
            };
            if let Some(want) = expected_ty
                && known_type(env, &decl.ty)
                && known_type(env, want)
                && !object_fits(env.types, &decl.ty, want)
            {
                let d = lw.error(
                    c.span,
                    format!(
                        "type mismatch: `{}` has type `{}`, expected `{}`",
                        c.text,
                        type_text(&decl.ty),
                        type_text(want)
                    ),
                );
                lw.report(d);
            }
        }
    }
}

/// Reports every type named in `ty` that the domain does not declare ("undeclared type").
/// Returns true if all are declared.
pub(crate) fn check_type_declared(lw: &mut Lowerer, types: &TypeTable, ty: &TypeRef) -> bool {
    let names: &[Name] = match ty {
        TypeRef::Object => &[],
        TypeRef::Named(n) => std::slice::from_ref(n),
        TypeRef::Either(ns) => ns,
    };
    let mut ok = true;
    for n in names {
        if !types.contains(n.as_str()) {
            ok = false;
            let d = lw
                .error(n.span, format!("undeclared type `{}`", n.text))
                .with_note("types must be declared in the domain's `(:types ...)`");
            lw.report(d);
        }
    }
    ok
}

/// Checks the types of a parameter list (action, quantifier, derived head).
pub(crate) fn check_parameter_types(lw: &mut Lowerer, types: &TypeTable, params: &[Parameter]) {
    for p in params {
        check_type_declared(lw, types, &p.ty);
    }
}

/// An object declared `decl` fits `want` when one of its declared types is a subtype of one
/// of the wanted types (an `(either a b)` object belongs to both `a` and `b`).
pub(crate) fn object_fits(types: &TypeTable, decl: &TypeRef, want: &TypeRef) -> bool {
    let wanted = type_names(want);
    type_names(decl)
        .into_iter()
        .any(|d| wanted.iter().any(|w| types.is_subtype(d, w)))
}

/// Undeclared types were reported where they were declared; do not cascade type errors.
fn known_type(env: &Env<'_>, ty: &TypeRef) -> bool {
    type_names(ty).into_iter().all(|t| env.types.contains(t))
}

/// Checks an atom against the predicate declarations: declared, right arity, argument types.
pub(crate) fn check_atom(
    lw: &mut Lowerer,
    env: &Env<'_>,
    scope: &Scope<'_>,
    atom: &Atom,
    deferred: &mut Vec<Name>,
) {
    let Some(decl) = env.predicates.get(atom.predicate.as_str()) else {
        let d = lw
            .error(
                atom.predicate.span,
                format!("undeclared predicate `{}`", atom.predicate.text),
            )
            .with_note("predicates must be declared in the domain's `(:predicates ...)`");
        lw.report(d);
        return;
    };
    if !check_arity(
        lw,
        &atom.predicate,
        atom.span,
        &atom.args,
        &decl.params,
        decl.declared_at(&env.declaring_file),
    ) {
        return;
    }
    for (arg, param) in atom.args.iter().zip(&decl.params) {
        check_term(lw, env, scope, arg, Some(&param.ty), deferred);
    }
}

/// Checks a function application against the function declarations. Returns false if the
/// function is not declared (the caller decides whether that is an error).
pub(crate) fn check_function_term(
    lw: &mut Lowerer,
    env: &Env<'_>,
    scope: &Scope<'_>,
    term: &FunctionTerm,
    deferred: &mut Vec<Name>,
) -> bool {
    let Some(decl) = env.functions.get(term.name.as_str()) else {
        return false;
    };
    if check_arity(
        lw,
        &term.name,
        term.span,
        &term.args,
        &decl.params,
        env.declared_at(decl.span),
    ) {
        for (arg, param) in term.args.iter().zip(&decl.params) {
            check_term(lw, env, scope, arg, Some(&param.ty), deferred);
        }
    }
    true
}

/// "wrong number of arguments for `p`: expected N arguments, found M" with a note where `p`
/// is declared. Returns true when the arity is right.
pub(crate) fn check_arity(
    lw: &mut Lowerer,
    name: &Name,
    use_span: Span,
    args: &[Term],
    params: &[Parameter],
    declared_at: String,
) -> bool {
    if args.len() == params.len() {
        return true;
    }
    let d = lw
        .error(
            use_span,
            format!(
                "wrong number of arguments for `{}`: expected {}, found {}",
                name.text,
                arguments(params.len()),
                args.len()
            ),
        )
        .with_note(format!("`{}` is declared at {declared_at}", name.text));
    lw.report(d);
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::sexpr::parse;

    fn items(text: &str) -> (Lowerer, Vec<Sexpr>) {
        let file = SourceFile::new("t.pddl", text);
        let sx = parse(&file).unwrap();
        (Lowerer::new(&file), sx)
    }

    #[test]
    fn numbers_accept_pddl_spellings_only() {
        assert_eq!(parse_number("3"), Some(3.0));
        assert_eq!(parse_number("-2.5"), Some(-2.5));
        assert_eq!(parse_number(".5"), Some(0.5));
        for bad in ["inf", "nan", "infinity", "1e999", "x1", "-", "", "1..2"] {
            assert_eq!(parse_number(bad), None, "{bad}");
        }
    }

    #[test]
    fn typed_list_assigns_types_to_preceding_names() {
        let (mut lw, sx) = items("(a b - t c - (either u v) d)");
        let list = lower_typed_list(&mut lw, sx[0].as_list().unwrap(), ListOf::Names).unwrap();
        let tys: Vec<String> = list.iter().map(|(_, t)| type_text(t)).collect();
        assert_eq!(tys, ["t", "t", "(either u v)", "object"]);
        assert_eq!(lw.features.len(), 1);
    }

    #[test]
    fn typed_list_errors_point_at_the_culprit() {
        let (mut lw, sx) = items("(?x - )");
        let err =
            lower_typed_list(&mut lw, sx[0].as_list().unwrap(), ListOf::Variables).unwrap_err();
        assert_eq!(err.message, "expected a type after `-`, found end of list");
        let (mut lw, sx) = items("(?x y)");
        let err =
            lower_typed_list(&mut lw, sx[0].as_list().unwrap(), ListOf::Variables).unwrap_err();
        assert_eq!(err.message, "expected a variable `?name`, found `y`");
        assert_eq!(err.line_col(), (1, 5));
    }

    #[test]
    fn duplicate_parameters_note_the_first() {
        let (mut lw, sx) = items("(?x ?y ?x)");
        let err = lower_parameters(&mut lw, &sx[0], "parameters").unwrap_err();
        assert_eq!(err.message, "duplicate parameter `?x`");
        assert_eq!(err.notes, ["first declared at t.pddl:1:2"]);
    }

    #[test]
    fn key_values_reject_unknown_and_repeated_keys() {
        let (lw, sx) = items("(:a 1 :b 2 :a 3)");
        let list = sx[0].as_list().unwrap();
        let err = key_values(&lw, list, sx[0].span, &[":a", ":b"], "part").unwrap_err();
        assert_eq!(err.message, "duplicate `:a`");
        let err = key_values(&lw, list, sx[0].span, &[":a"], "part").unwrap_err();
        assert_eq!(err.message, "unknown part `:b`");
        let (lw, sx) = items("(:a)");
        let err =
            key_values(&lw, sx[0].as_list().unwrap(), sx[0].span, &[":a"], "part").unwrap_err();
        assert_eq!(
            err.message,
            "expected a value after `:a`, found end of list"
        );
    }

    #[test]
    fn one_of_joins_words() {
        assert_eq!(one_of(&["a"]), "`a`");
        assert_eq!(one_of(&["a", "b", "c"]), "`a`, `b` or `c`");
    }
}
