//! Stream files in PDDLStream's syntax: lowering to a [`StreamFile`] and cross-checks against
//! the [`Domain`](super::ast::Domain) the streams serve.
//!
//! ```text
//! (define (stream NAME)
//!   (:stream N :inputs (?a) :domain (and (P ?a)) :fluents (F) :outputs (?b) :certified (Q ?a ?b))
//!   (:function (Cost ?a ?b) (and (P ?a) (P ?b)))
//!   (:predicate (Collides ?a ?b) (and (P ?a) (P ?b)))
//!   (:rule :inputs (?a ?b) :domain (Q ?a ?b) :certified (P ?b)))
//! ```
//!
//! Lowering checks everything that needs only the stream file: the shape of each declaration,
//! keys (in any order, each at most once, missing ones empty), that `:domain` and
//! `:certified` are conjunctions of atoms, that every variable is bound where PDDLStream
//! needs it bound, and duplicate names. [`check_streams`] then checks the file against a
//! domain: predicates, arities and cost functions. PDDLStream's `(:optimizer ...)` blocks are
//! rejected: this planner has no optimizer interface.

mod check;
mod implicit;

use std::collections::HashMap;
use std::sync::Arc;

use super::ast::{Atom, FunctionTerm, Name, Rule, StreamDecl, StreamFile, StreamFunction};
use super::ast::{StreamPredicate, Term};
use super::diagnostic::{Diagnostic, Diagnostics};
use super::lower::common::{
    KeyValue, Lowered, Lowerer, describe, expect_list, expect_symbol, expect_variable,
    expected_at_end, key_values, lower_atom, lower_define, one_of,
};
use super::sexpr::{self, Sexpr};
use super::source::{SourceFile, Span};

pub(crate) use check::cost_uses;
pub use check::{check_streams, check_streams_with_problem};
pub use implicit::declare_implicit_predicates;

/// The keys of a `(:stream ...)` declaration, in the order PDDLStream documents them.
const STREAM_KEYS: [&str; 5] = [":inputs", ":domain", ":fluents", ":outputs", ":certified"];
/// The keys of a `(:rule ...)` declaration.
const RULE_KEYS: [&str; 3] = [":inputs", ":domain", ":certified"];
/// What may appear inside `(define (stream NAME) ...)`.
const DECLARATIONS: [&str; 4] = [
    "(:stream ...)",
    "(:function ...)",
    "(:predicate ...)",
    "(:rule ...)",
];

/// Reads and lowers a stream file.
///
/// On success returns the lowered file and its warnings (e.g. an output that no certified
/// fact mentions). On failure returns every error found (and the warnings), sorted by
/// position, each with its `file:line:col`. A malformed declaration stops at its first
/// error; the other declarations are still checked.
pub fn lower_stream(file: &Arc<SourceFile>) -> Result<(StreamFile, Vec<Diagnostic>), Diagnostics> {
    let exprs = sexpr::parse(file).map_err(|d| Diagnostics(vec![d]))?;
    let mut lw = Lowerer::new(file);
    let streams = match lower_body(&mut lw, &exprs) {
        Ok(streams) => Some(streams),
        Err(d) => {
            lw.report(d);
            None
        }
    };
    match (lw.finish(), streams) {
        (Ok(warnings), Some(streams)) => Ok((streams, warnings)),
        (Ok(diagnostics) | Err(diagnostics), _) => Err(Diagnostics(diagnostics)),
    }
}

/// Which part of a declaration a conjunction came from (for messages).
#[derive(Clone, Copy)]
enum Section {
    Domain,
    Certified,
}

impl Section {
    fn key(self) -> &'static str {
        match self {
            Section::Domain => ":domain",
            Section::Certified => ":certified",
        }
    }
}

fn lower_body(lw: &mut Lowerer, exprs: &[Sexpr]) -> Lowered<StreamFile> {
    let (name, items) = lower_define(lw, exprs, "stream")?;
    let mut streams = StreamFile {
        file: Arc::clone(&lw.file),
        name,
        streams: Vec::new(),
        functions: Vec::new(),
        predicates: Vec::new(),
        rules: Vec::new(),
    };
    for item in items {
        if let Err(d) = declaration(lw, item, &mut streams) {
            lw.report(d);
        }
    }
    check_duplicates(lw, &streams);
    Ok(streams)
}

fn declaration(lw: &mut Lowerer, item: &Sexpr, out: &mut StreamFile) -> Lowered<()> {
    let keyword = item.head().filter(|h| h.starts_with(':'));
    let Some(keyword) = keyword else {
        return Err(lw
            .error(
                item.span,
                format!("expected a declaration, found {}", describe(item)),
            )
            .with_note(format!("expected {}", one_of(&DECLARATIONS))));
    };
    let items = item.as_list().unwrap_or(&[]);
    let keyword_span = Span::new(
        item.span.start as usize,
        items.first().map_or(item.span.end, |k| k.span.end) as usize,
    );
    match keyword {
        ":stream" => out.streams.push(stream(lw, item, items)?),
        ":function" => out.functions.push(function(lw, item, items)?),
        ":predicate" => out.predicates.push(predicate(lw, item, items)?),
        ":rule" => out.rules.push(rule(lw, item, items)?),
        ":optimizer" => {
            return Err(lw
                .error(
                    keyword_span,
                    "unsupported stream construct :optimizer (PDDLStream optimizers are not supported)",
                )
                .with_note(
                    "express it with `(:stream ...)` samplers, test streams and `(:function ...)` costs",
                ));
        }
        other => {
            return Err(lw
                .error(
                    keyword_span,
                    format!("unknown stream-file declaration `{other}`"),
                )
                .with_note(format!("expected {}", one_of(&DECLARATIONS))));
        }
    }
    Ok(())
}

/// The value of `key` among `values`, if given.
fn value<'s>(values: &[KeyValue<'s>], key: &str) -> Option<&'s Sexpr> {
    values
        .iter()
        .find(|kv| kv.key.text == key)
        .map(|kv| kv.value)
}

/// `(:stream NAME :key value ...)`.
fn stream(lw: &mut Lowerer, whole: &Sexpr, items: &[Sexpr]) -> Lowered<StreamDecl> {
    let Some(name) = items.get(1) else {
        return Err(expected_at_end(lw, whole.span, "a stream name"));
    };
    let name = expect_symbol(lw, name, "a stream name")?;
    let values = key_values(
        lw,
        items.get(2..).unwrap_or(&[]),
        whole.span,
        &STREAM_KEYS,
        "stream key",
    )?;
    let decl = StreamDecl {
        name,
        inputs: variable_list(lw, value(&values, ":inputs"), ":inputs")?,
        domain: conjunction(lw, value(&values, ":domain"), Section::Domain)?,
        fluents: fluent_list(lw, value(&values, ":fluents"))?,
        outputs: variable_list(lw, value(&values, ":outputs"), ":outputs")?,
        certified: conjunction(lw, value(&values, ":certified"), Section::Certified)?,
        span: whole.span,
    };
    check_stream_variables(lw, &decl);
    Ok(decl)
}

/// `(:rule :inputs (...) :domain ... :certified ...)`.
fn rule(lw: &mut Lowerer, whole: &Sexpr, items: &[Sexpr]) -> Lowered<Rule> {
    let values = key_values(
        lw,
        items.get(1..).unwrap_or(&[]),
        whole.span,
        &RULE_KEYS,
        "rule key",
    )?;
    let rule = Rule {
        inputs: variable_list(lw, value(&values, ":inputs"), ":inputs")?,
        domain: conjunction(lw, value(&values, ":domain"), Section::Domain)?,
        certified: conjunction(lw, value(&values, ":certified"), Section::Certified)?,
        span: whole.span,
    };
    let what = format!("the rule at {}", lw.position(whole.span));
    require_bound_by_domain(lw, &rule.inputs, &rule.domain, &what);
    require_declared(
        lw,
        &rule.domain,
        &rule.inputs,
        &what,
        Section::Domain,
        "an input",
    );
    require_declared(
        lw,
        &rule.certified,
        &rule.inputs,
        &what,
        Section::Certified,
        "an input",
    );
    Ok(rule)
}

/// `(:function (F ?a ...) DOMAIN)`, the domain optional.
fn function(lw: &mut Lowerer, whole: &Sexpr, items: &[Sexpr]) -> Lowered<StreamFunction> {
    let (head, domain) = head_and_domain(lw, whole, items, ":function", "(F ?a ...)")?;
    let function = StreamFunction {
        head: FunctionTerm {
            name: head.predicate,
            args: head.args,
            span: head.span,
        },
        domain,
        span: whole.span,
    };
    let vars = variables_of(&function.head.args);
    let what = format!("cost function `{}`", function.head.name.text);
    require_bound_by_domain(lw, &vars, &function.domain, &what);
    require_declared(
        lw,
        &function.domain,
        &vars,
        &what,
        Section::Domain,
        "a parameter",
    );
    Ok(function)
}

/// `(:predicate (P ?a ...) DOMAIN)`, the domain optional.
fn predicate(lw: &mut Lowerer, whole: &Sexpr, items: &[Sexpr]) -> Lowered<StreamPredicate> {
    let (head, domain) = head_and_domain(lw, whole, items, ":predicate", "(P ?a ...)")?;
    let decl = StreamPredicate {
        head,
        domain,
        span: whole.span,
    };
    let vars = variables_of(&decl.head.args);
    let what = format!("test predicate `{}`", decl.head.predicate.text);
    require_bound_by_domain(lw, &vars, &decl.domain, &what);
    require_declared(
        lw,
        &decl.domain,
        &vars,
        &what,
        Section::Domain,
        "a parameter",
    );
    Ok(decl)
}

/// The `(NAME ?a ...)` head and optional domain shared by `:function` and `:predicate`.
fn head_and_domain(
    lw: &mut Lowerer,
    whole: &Sexpr,
    items: &[Sexpr],
    keyword: &str,
    shape: &str,
) -> Lowered<(Atom, Vec<Atom>)> {
    let expected_shape = format!("expected `({keyword} {shape} (and ...domain facts))`");
    let Some(head_sx) = items.get(1) else {
        return Err(
            expected_at_end(lw, whole.span, &format!("a head `{shape}`")).with_note(expected_shape),
        );
    };
    let head = lower_atom(lw, head_sx, &format!("a head `{shape}`"))?;
    let mut seen: Vec<&Name> = Vec::new();
    for arg in &head.args {
        let Term::Variable(v) = arg else {
            return Err(lw
                .error(
                    arg.name().span,
                    format!(
                        "expected a parameter variable `?x`, found `{}`",
                        arg.name().text
                    ),
                )
                .with_note(format!(
                    "the head of `({keyword} ...)` lists variables only"
                )));
        };
        if let Some(first) = seen.iter().find(|n| n.text == v.text) {
            return Err(lw
                .error(v.span, format!("duplicate parameter `{}`", v.text))
                .with_note(format!("first declared at {}", lw.position(first.span))));
        }
        seen.push(v);
    }
    let domain = match items.get(2) {
        None => Vec::new(),
        Some(d) => conjunction_expr(lw, d, Section::Domain)?,
    };
    if let Some(extra) = items.get(3) {
        return Err(lw
            .error(
                extra.span,
                format!(
                    "unexpected {} after the domain of `({keyword} ...)`",
                    describe(extra)
                ),
            )
            .with_note(expected_shape));
    }
    Ok((head, domain))
}

/// `(?a ?b ...)` for `:inputs` and `:outputs`; missing means empty.
fn variable_list(lw: &Lowerer, value: Option<&Sexpr>, key: &str) -> Lowered<Vec<Name>> {
    let Some(value) = value else {
        return Ok(Vec::new());
    };
    let what = format!("a list of variables `{key} (?a ?b ...)`");
    let items = expect_list(lw, value, &what)?;
    let mut vars: Vec<Name> = Vec::new();
    for item in items {
        let var = expect_variable(lw, item, &format!("a variable `?x` in `{key}`"))?;
        if let Some(first) = vars.iter().find(|n| n.text == var.text) {
            return Err(lw
                .error(
                    var.span,
                    format!("variable `{}` is listed twice in `{key}`", var.text),
                )
                .with_note(format!("first listed at {}", lw.position(first.span))));
        }
        vars.push(var);
    }
    Ok(vars)
}

/// `:fluents (P Q ...)`: predicate names.
fn fluent_list(lw: &Lowerer, value: Option<&Sexpr>) -> Lowered<Vec<Name>> {
    let Some(value) = value else {
        return Ok(Vec::new());
    };
    let items = expect_list(
        lw,
        value,
        "a list of predicate names `:fluents (AtPose ...)`",
    )?;
    items
        .iter()
        .map(|item| expect_symbol(lw, item, "a predicate name in `:fluents`"))
        .collect()
}

/// A `:domain` or `:certified` value; missing means empty.
fn conjunction(lw: &Lowerer, value: Option<&Sexpr>, section: Section) -> Lowered<Vec<Atom>> {
    match value {
        None => Ok(Vec::new()),
        Some(v) => conjunction_expr(lw, v, section),
    }
}

/// An atom, `(and ...)` of atoms (nested `and`s flattened, in order) or `()`.
fn conjunction_expr(lw: &Lowerer, expr: &Sexpr, section: Section) -> Lowered<Vec<Atom>> {
    let key = section.key();
    let what = format!("a fact `(PREDICATE ?x ...)` or `(and ...)` in `{key}`");
    let mut atoms = Vec::new();
    // Explicit stack: a hostile file may nest `and` deeply.
    let mut stack = vec![expr];
    while let Some(e) = stack.pop() {
        let items = expect_list(lw, e, &what)?;
        match e.head() {
            Some("and") => stack.extend(items[1..].iter().rev()),
            None if items.is_empty() => {}
            Some(word @ ("not" | "or" | "imply" | "exists" | "forall" | "when" | "=")) => {
                return Err(lw
                    .error(items[0].span, format!("`{word}` is not allowed in `{key}`"))
                    .with_note(format!(
                        "`{key}` is a conjunction of facts `(and (P ?x) ...)`: streams require and certify plain facts"
                    )));
            }
            _ => atoms.push(lower_atom(lw, e, &what)?),
        }
    }
    Ok(atoms)
}

/// The variable rules of PDDLStream for one stream.
fn check_stream_variables(lw: &mut Lowerer, s: &StreamDecl) {
    let what = format!("stream `{}`", s.name.text);
    for out in &s.outputs {
        if let Some(input) = s.inputs.iter().find(|i| i.text == out.text) {
            let d = lw
                .error(
                    out.span,
                    format!("output `{}` of {what} is also an input", out.text),
                )
                .with_note(format!(
                    "the input is declared at {}",
                    lw.position(input.span)
                ));
            lw.report(d);
        }
    }
    require_bound_by_domain(lw, &s.inputs, &s.domain, &what);
    require_declared(lw, &s.domain, &s.inputs, &what, Section::Domain, "an input");
    let mut visible = s.inputs.clone();
    visible.extend(s.outputs.iter().cloned());
    require_declared(
        lw,
        &s.certified,
        &visible,
        &what,
        Section::Certified,
        "an input or output",
    );
    for out in &s.outputs {
        let used = s.certified.iter().any(|a| mentions(a, out));
        if !used {
            let d = Diagnostic::warning(
                &lw.file,
                out.span,
                format!(
                    "output `{}` of {what} appears in no certified fact",
                    out.text
                ),
            )
            .with_note("the planner can only use an output through the facts certified about it");
            lw.report(d);
        }
    }
}

/// True if `atom` has the variable `var` among its arguments.
fn mentions(atom: &Atom, var: &Name) -> bool {
    atom.args
        .iter()
        .any(|t| matches!(t, Term::Variable(v) if v.text == var.text))
}

/// Every variable in `atoms` must be one of `allowed`.
fn require_declared(
    lw: &mut Lowerer,
    atoms: &[Atom],
    allowed: &[Name],
    what: &str,
    section: Section,
    kind: &str,
) {
    for atom in atoms {
        for arg in &atom.args {
            let Term::Variable(v) = arg else { continue };
            if allowed.iter().any(|a| a.text == v.text) {
                continue;
            }
            let listed = if allowed.is_empty() {
                "none".to_string()
            } else {
                allowed
                    .iter()
                    .map(Name::as_str)
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let key = section.key();
            let d = lw
                .error(
                    v.span,
                    format!(
                        "variable `{}` in the `{key}` of {what} is not {kind}",
                        v.text
                    ),
                )
                .with_note(format!("declared: {listed}"));
            lw.report(d);
        }
    }
}

/// Every input must occur in some domain fact: PDDLStream applies a stream only to objects
/// that satisfy its domain, so an unconstrained input would range over everything.
fn require_bound_by_domain(lw: &mut Lowerer, inputs: &[Name], domain: &[Atom], what: &str) {
    for input in inputs {
        if !domain.iter().any(|a| mentions(a, input)) {
            let d = lw
                .error(input.span, format!("`{}` of {what} appears in no `:domain` fact", input.text))
                .with_note("every input must be bound by a domain fact such as `(Conf ?q)`, so that the stream only applies to objects that satisfy it");
            lw.report(d);
        }
    }
}

/// Stream names, function names and test-predicate names must each be unique.
fn check_duplicates(lw: &mut Lowerer, streams: &StreamFile) {
    let groups: [(Vec<&Name>, &str); 3] = [
        (streams.streams.iter().map(|s| &s.name).collect(), "stream"),
        (
            streams.functions.iter().map(|f| &f.head.name).collect(),
            "cost function",
        ),
        (
            streams
                .predicates
                .iter()
                .map(|p| &p.head.predicate)
                .collect(),
            "test predicate",
        ),
    ];
    for (names, kind) in groups {
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for name in names {
            if let Some(&first) = seen.get(name.as_str()) {
                let d = lw
                    .error(name.span, format!("duplicate {kind} `{}`", name.text))
                    .with_note(format!("first declared at {}", lw.position(first)));
                lw.report(d);
            } else {
                seen.insert(name.as_str(), name.span);
            }
        }
    }
}

/// The variables among `terms`.
fn variables_of(terms: &[Term]) -> Vec<Name> {
    terms
        .iter()
        .filter_map(|t| match t {
            Term::Variable(v) => Some(v.clone()),
            Term::Constant(_) => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lower(text: &str) -> Result<(StreamFile, Vec<Diagnostic>), Diagnostics> {
        lower_stream(&SourceFile::new("s.pddl", text))
    }

    fn first_error(text: &str) -> Diagnostic {
        match lower(text) {
            Ok(_) => panic!("expected an error for {text}"),
            Err(d) => d.first_error().cloned().expect("an error"),
        }
    }

    #[test]
    fn keys_in_any_order_and_defaults() {
        let (s, warnings) = lower(
            "(define (stream t)\n (:stream s :certified (and (Q ?a ?b)) :outputs (?b)\n   :domain (P ?a) :inputs (?a))\n (:stream t2 :outputs (?x) :certified (R ?x)))",
        )
        .unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(s.name.text, "t");
        let a = &s.streams[0];
        assert_eq!(a.inputs.len(), 1);
        assert_eq!(a.domain[0].predicate.text, "p");
        assert_eq!(a.certified[0].args.len(), 2);
        assert!(s.streams[1].inputs.is_empty() && s.streams[1].domain.is_empty());
    }

    #[test]
    fn nested_and_is_flattened_in_order() {
        let (s, _) = lower(
            "(define (stream t) (:stream s :inputs (?a) :domain (and (P ?a) (and (Q ?a) (R ?a)))))",
        )
        .unwrap();
        let names: Vec<_> = s.streams[0]
            .domain
            .iter()
            .map(|a| a.predicate.text.as_str())
            .collect();
        assert_eq!(names, ["p", "q", "r"]);
    }

    #[test]
    fn optimizer_is_rejected_at_its_position() {
        let d = first_error("(define (stream t)\n  (:optimizer gurobi (:variables (?x))))");
        assert_eq!(d.line_col(), (2, 3));
        assert_eq!(
            d.message,
            "unsupported stream construct :optimizer (PDDLStream optimizers are not supported)"
        );
    }

    #[test]
    fn function_without_domain_is_accepted() {
        let (s, _) = lower("(define (stream t) (:function (MoveCost)))").unwrap();
        assert_eq!(s.functions[0].head.name.text, "movecost");
        assert!(s.functions[0].domain.is_empty());
    }

    #[test]
    fn unbound_input_is_rejected() {
        let d = first_error("(define (stream t) (:stream s :inputs (?a ?b) :domain (P ?a)))");
        assert!(
            d.message
                .contains("`?b` of stream `s` appears in no `:domain` fact"),
            "{d}"
        );
    }

    #[test]
    fn domain_file_is_recognised() {
        let d = first_error("(define (domain d) (:predicates (p)))");
        assert!(d.message.contains("found a domain file"), "{d}");
    }
}
