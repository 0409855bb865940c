//! Cross-checks of a stream file against the domain it serves.
//!
//! PDDLStream leaves these to run time (a misspelt predicate in `:certified` silently makes a
//! stream useless); here they are errors with the position of both sides.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use crate::pddl::ast::TypeRef;
use crate::pddl::ast::{
    Atom, CostExpr, Domain, Effect, EffectKind, FunctionTerm, PredicateDecl, Problem, StreamFile,
    Term,
};
use crate::pddl::diagnostic::{Diagnostic, Diagnostics, Severity};
use crate::pddl::lower::common::{Env, Lowerer, Scope, UnknownConstants, check_atom};
use crate::pddl::source::{SourceFile, Span};
use crate::pddl::types::TypeTable;

/// Stream variables are untyped: each may stand for any object.
static ANY: TypeRef = TypeRef::Object;

/// The cost accumulator of `:action-costs`; never computed by a stream.
const TOTAL_COST: &str = "total-cost";

/// Checks `streams` against `domain`.
///
/// Errors: a fact (in a stream's `:domain`/`:certified`, a rule, or the domain of a
/// `:function`/`:predicate`) whose predicate the domain does not declare, or declares with
/// another arity; a `:fluents` name that is not a domain predicate; a test predicate that is
/// not declared in the domain or is also derived there; a cost function used by an action
/// that neither the domain's `:functions` nor a stream `(:function ...)` provides (reported
/// at the action's use); a `(:function ...)` whose arity differs from its uses or from the
/// domain's declaration. Warnings: a stream `(:function ...)` no action uses.
///
/// Cost functions whose values come from the problem's `(= (f ...) v)` are accepted by
/// [`check_streams_with_problem`] instead.
pub fn check_streams(
    domain: &Domain,
    streams: &StreamFile,
) -> Result<Vec<Diagnostic>, Diagnostics> {
    check_streams_with_problem(domain, None, streams)
}

/// [`check_streams`], also accepting action cost functions that `problem` gives initial
/// values, and rejecting constants in stream facts that are neither domain constants nor
/// problem objects.
pub fn check_streams_with_problem(
    domain: &Domain,
    problem: Option<&Problem>,
    streams: &StreamFile,
) -> Result<Vec<Diagnostic>, Diagnostics> {
    let mut checker = Checker {
        domain,
        streams,
        predicates: domain
            .predicates
            .iter()
            .map(|p| (p.name.as_str(), p))
            .collect(),
        diagnostics: Vec::new(),
    };
    checker.facts(problem);
    checker.fluents();
    checker.test_predicates();
    checker.cost_functions(problem);
    let diagnostics = checker.diagnostics;
    if diagnostics.iter().any(|d| d.severity == Severity::Error) {
        Err(Diagnostics(diagnostics))
    } else {
        Ok(diagnostics)
    }
}

struct Checker<'a> {
    domain: &'a Domain,
    streams: &'a StreamFile,
    predicates: HashMap<&'a str, &'a PredicateDecl>,
    diagnostics: Vec<Diagnostic>,
}

impl<'a> Checker<'a> {
    fn error_in(
        &mut self,
        file: &Arc<SourceFile>,
        span: Span,
        message: String,
        notes: Vec<String>,
    ) {
        let mut d = Diagnostic::error(file, span, message);
        d.notes = notes;
        self.diagnostics.push(d);
    }

    fn at_domain(&self, span: Span) -> String {
        at(&self.domain.file, span)
    }

    fn at_streams(&self, span: Span) -> String {
        at(&self.streams.file, span)
    }

    /// Declared predicate, arity and constant types of every fact, with the checks domain
    /// lowering applies to atoms. Without a problem, unknown constants are left for the
    /// problem to declare.
    fn facts(&mut self, problem: Option<&Problem>) {
        let types = TypeTable::new(self.domain);
        let objects = self
            .domain
            .constants
            .iter()
            .chain(problem.map(|p| p.objects.as_slice()).unwrap_or(&[]));
        let mut env = Env::new(
            &types,
            &self.domain.predicates,
            &self.domain.functions,
            objects,
            &self.domain.file,
        );
        env.object_word = "object";
        env.unknown_constants = if problem.is_some() {
            UnknownConstants::Error
        } else {
            UnknownConstants::Defer
        };
        let mut lw = Lowerer::new(&self.streams.file);
        let mut deferred = Vec::new();
        for atom in fact_atoms(self.streams) {
            let mut scope = Scope::new();
            for arg in &atom.args {
                if let Term::Variable(v) = arg {
                    scope.bind_one(v.as_str(), &ANY);
                }
            }
            check_atom(&mut lw, &env, &scope, atom, &mut deferred);
        }
        match lw.finish() {
            Ok(d) | Err(d) => self.diagnostics.extend(d),
        }
    }

    fn fluents(&mut self) {
        let file = Arc::clone(&self.streams.file);
        for decl in &self.streams.streams {
            for fluent in &decl.fluents {
                if !self.predicates.contains_key(fluent.as_str()) {
                    let notes = vec![format!(
                        "`:fluents` names predicates of domain `{}` whose current state the stream reads",
                        self.domain.name.text
                    )];
                    self.error_in(
                        &file,
                        fluent.span,
                        format!(
                            "undeclared predicate `{}` in `:fluents` of stream `{}`",
                            fluent.text, decl.name.text
                        ),
                        notes,
                    );
                }
            }
        }
    }

    fn test_predicates(&mut self) {
        let file = Arc::clone(&self.streams.file);
        for p in &self.streams.predicates {
            let head = &p.head;
            if !self.predicates.contains_key(head.predicate.as_str()) {
                let notes = vec![format!(
                    "PDDLStream test predicates are declared in the domain's `:predicates` too (domain `{}`)",
                    self.domain.name.text
                )];
                self.error_in(
                    &file,
                    head.predicate.span,
                    format!(
                        "test predicate `{}` is not declared in the domain",
                        head.predicate.text
                    ),
                    notes,
                );
                continue;
            }
            if let Some(decl) = self.predicates.get(head.predicate.as_str()).copied()
                && decl.params.len() != head.args.len()
            {
                let notes = vec![format!(
                    "`{}` is declared at {}",
                    head.predicate.text,
                    decl.declared_at(&self.domain.file)
                )];
                self.error_in(
                    &file,
                    head.span,
                    format!(
                        "wrong number of arguments for `{}`: expected {}, found {}",
                        head.predicate.text,
                        count(decl.params.len(), "argument"),
                        head.args.len()
                    ),
                    notes,
                );
            }
            if let Some(derived) = self
                .domain
                .derived
                .iter()
                .find(|d| d.predicate.text == head.predicate.text)
            {
                let notes = vec![format!(
                    "its `(:derived ...)` rule is at {}",
                    self.at_domain(derived.span)
                )];
                self.error_in(
                    &file,
                    head.predicate.span,
                    format!(
                        "test predicate `{}` is also derived in the domain",
                        head.predicate.text
                    ),
                    notes,
                );
            }
        }
    }

    fn cost_functions(&mut self, problem: Option<&Problem>) {
        let uses = cost_uses(self.domain);
        let stream_fns: HashMap<&str, &FunctionTerm> = self
            .streams
            .functions
            .iter()
            .map(|f| (f.head.name.as_str(), &f.head))
            .collect();
        let valued: HashSet<&str> = problem
            .map(|p| {
                p.init_values
                    .iter()
                    .map(|v| v.function.name.as_str())
                    .collect()
            })
            .unwrap_or_default();
        let domain_file = Arc::clone(&self.domain.file);
        let stream_file = Arc::clone(&self.streams.file);
        let mut used: HashSet<&str> = HashSet::new();
        for (action, term) in &uses {
            let name = term.name.as_str();
            used.insert(name);
            if name == TOTAL_COST || self.domain.functions.iter().any(|f| f.name.text == name) {
                continue;
            }
            if let Some(head) = stream_fns.get(name) {
                if head.args.len() != term.args.len() {
                    let notes = vec![format!(
                        "`{name}` is computed by the stream `(:function ...)` at {} with {}",
                        self.at_streams(head.span),
                        count(head.args.len(), "parameter")
                    )];
                    self.error_in(
                        &domain_file,
                        term.span,
                        format!(
                            "cost function `{name}` takes {} but action `{action}` gives it {}",
                            count(head.args.len(), "argument"),
                            term.args.len()
                        ),
                        notes,
                    );
                }
                continue;
            }
            if valued.contains(name) {
                continue;
            }
            let notes = vec![format!(
                "declare it in the domain's `:functions` (values from the problem) or compute it with `(:function ({name} ...) ...)` in {}",
                self.streams.file.name()
            )];
            self.error_in(
                &domain_file,
                term.span,
                format!(
                    "cost function `{name}` of action `{action}` is neither declared in the domain nor computed by a stream"
                ),
                notes,
            );
        }
        for f in &self.streams.functions {
            let name = f.head.name.as_str();
            if let Some(decl) = self.domain.functions.iter().find(|d| d.name.text == name)
                && decl.params.len() != f.head.args.len()
            {
                let notes = vec![format!(
                    "the domain declares `{name}` with {} at {}",
                    count(decl.params.len(), "parameter"),
                    self.at_domain(decl.span)
                )];
                self.error_in(
                    &stream_file,
                    f.head.span,
                    format!(
                        "cost function `{name}` has {} here but {} in the domain",
                        count(f.head.args.len(), "parameter"),
                        decl.params.len()
                    ),
                    notes,
                );
            }
            if name == TOTAL_COST {
                self.error_in(
                    &stream_file,
                    f.head.name.span,
                    "`total-cost` is the plan's cost accumulator; a stream cannot compute it"
                        .into(),
                    Vec::new(),
                );
            } else if !used.contains(name) {
                let mut d = Diagnostic::warning(
                    &stream_file,
                    f.head.name.span,
                    format!("cost function `{name}` is not used by any action of the domain"),
                );
                d.notes
                    .push("actions use cost functions in `(increase (total-cost) (f ...))`".into());
                self.diagnostics.push(d);
            }
        }
    }
}

/// Every fact of a stream file: streams' `:domain` and `:certified`, rules, and the domains
/// of cost functions and test predicates (not the test predicates' heads).
pub(super) fn fact_atoms(s: &StreamFile) -> Vec<&Atom> {
    let mut atoms: Vec<&Atom> = Vec::new();
    for decl in &s.streams {
        atoms.extend(decl.domain.iter().chain(&decl.certified));
    }
    for rule in &s.rules {
        atoms.extend(rule.domain.iter().chain(&rule.certified));
    }
    for f in &s.functions {
        atoms.extend(&f.domain);
    }
    for p in &s.predicates {
        atoms.extend(&p.domain);
    }
    atoms
}

/// Every `(increase (total-cost) (f ...))` of every action, with the action's name.
pub(crate) fn cost_uses(domain: &Domain) -> Vec<(&str, &FunctionTerm)> {
    let mut uses = Vec::new();
    for action in &domain.actions {
        let mut stack: Vec<&Effect> = vec![&action.effect];
        while let Some(e) = stack.pop() {
            match &e.kind {
                EffectKind::And(parts) => stack.extend(parts.iter().rev()),
                EffectKind::Forall(_, inner) | EffectKind::When(_, inner) => stack.push(inner),
                EffectKind::IncreaseCost(CostExpr::Function(f)) => {
                    uses.push((action.name.as_str(), f));
                }
                EffectKind::IncreaseCost(CostExpr::Number(..))
                | EffectKind::Add(_)
                | EffectKind::Delete(_) => {}
            }
        }
    }
    uses
}

fn at(file: &SourceFile, span: Span) -> String {
    format!("{}:{}", file.name(), file.line_col(span.start))
}

/// "1 parameter", "3 parameters".
fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}
