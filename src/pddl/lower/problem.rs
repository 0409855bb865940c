//! Problem files: `(define (problem NAME) (:domain NAME) (:requirements ...) (:objects ...)
//! (:init ...) (:goal ...) (:metric minimize (total-cost)))`, and their check against a domain.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use crate::pddl::ast::{
    Condition, ConditionKind, Domain, InitValue, Metric, Name, ObjectDecl, Problem, Term,
};
use crate::pddl::diagnostic::{Diagnostic, Diagnostics, Severity};
use crate::pddl::sexpr::{self, Sexpr};
use crate::pddl::source::{SourceFile, Span};
use crate::pddl::types::TypeTable;

use super::common::{
    Env, ListOf, Lowered, Lowerer, Scope, UnknownConstants, check_atom, check_condition,
    check_function_term, check_type_declared, describe, expect_symbol, expected, expected_at_end,
    lower_atom, lower_condition, lower_define, lower_function_term, lower_typed_list, one_of,
    parse_number, section, split_glued_variables,
};
use super::condition::is_temporal;
use super::domain::{check_action, check_derived};
use super::effect::{EffectFindings, TOTAL_COST};
use super::requirements::{Declared, finish_requirements, lower_requirements};

/// The sections a problem may have.
const PROBLEM_SECTIONS: [&str; 6] = [
    ":domain",
    ":requirements",
    ":objects",
    ":init",
    ":goal",
    ":metric",
];

/// Reads a problem file and checks what it can without its domain: syntax, duplicate
/// objects, ground initial facts, numbers. `Ok` carries the warnings.
pub fn lower_problem(file: &Arc<SourceFile>) -> Result<(Problem, Vec<Diagnostic>), Diagnostics> {
    let mut top = sexpr::parse(file).map_err(|d| Diagnostics(vec![d]))?;
    let mut lw = Lowerer::new(file);
    split_glued_variables(&mut lw, &mut top);
    match lower_syntax(&mut lw, &top) {
        Ok(problem) => match lw.finish() {
            Ok(warnings) => Ok((problem, warnings)),
            Err(all) => Err(Diagnostics(all)),
        },
        Err(d) => {
            lw.report(d);
            Err(Diagnostics(lw.finish().err().unwrap_or_default()))
        }
    }
}

/// Sections found so far; `Problem` needs a domain name and a goal, known only at the end.
#[derive(Default)]
struct Parts {
    domain_name: Option<Name>,
    objects: Vec<ObjectDecl>,
    object_index: HashMap<String, usize>,
    init: Vec<crate::pddl::ast::Atom>,
    init_values: Vec<InitValue>,
    goal: Option<Condition>,
    metric: Option<Metric>,
    seen: Vec<Name>,
}

fn lower_syntax(lw: &mut Lowerer, top: &[Sexpr]) -> Lowered<Problem> {
    let (name, sections) = lower_define(lw, top, "problem")?;
    let frame = top.first().map_or(Span::default(), |t| t.span);
    let mut parts = Parts::default();
    let mut declared = Declared::default();
    for sx in sections {
        if let Err(d) = lower_section(lw, sx, &mut parts, &mut declared) {
            lw.report(d);
        }
    }
    // Problems rarely repeat the domain's requirements; features are judged in the domain.
    lw.features.clear();
    finish_requirements(lw, &declared);
    let header = frame.head();
    let domain_name = match parts.domain_name {
        Some(n) => n,
        None => {
            if !lw.has_errors() {
                let d = lw
                    .error(
                        header,
                        "missing `(:domain NAME)`: the problem does not name its domain",
                    )
                    .with_note("expected `(:domain NAME)` after `(problem NAME)`");
                lw.report(d);
            }
            Name::new("", header)
        }
    };
    let goal = match parts.goal {
        Some(g) => g,
        None => {
            if !lw.has_errors() {
                let d = lw.error(header, "missing `(:goal CONDITION)`");
                lw.report(d);
            }
            Condition {
                kind: ConditionKind::True,
                span: header,
            }
        }
    };
    Ok(Problem {
        file: Arc::clone(&lw.file),
        name,
        domain_name,
        requirements: declared.list,
        objects: parts.objects,
        init: parts.init,
        init_values: parts.init_values,
        goal,
        metric: parts.metric,
    })
}

fn lower_section(
    lw: &mut Lowerer,
    sx: &Sexpr,
    parts: &mut Parts,
    declared: &mut Declared,
) -> Lowered<()> {
    let (keyword, items) = section(lw, sx, "problem")?;
    if PROBLEM_SECTIONS.contains(&keyword.as_str()) {
        if let Some(first) = parts.seen.iter().find(|k| k.text == keyword.text) {
            let note = format!("first given at {}", lw.position(first.span));
            return Err(lw
                .error(
                    keyword.span,
                    format!("duplicate section `{}`", keyword.text),
                )
                .with_note(note));
        }
        parts.seen.push(keyword.clone());
    }
    match keyword.as_str() {
        ":domain" => {
            let [name] = items else {
                return Err(match items.get(1) {
                    Some(extra) => expected(lw, extra, "`)` after the domain name"),
                    None => expected_at_end(lw, sx.span, "the domain name"),
                });
            };
            parts.domain_name = Some(expect_symbol(lw, name, "a domain name")?);
            Ok(())
        }
        ":requirements" => lower_requirements(lw, items, declared),
        ":objects" => {
            for (name, ty) in lower_typed_list(lw, items, ListOf::Names)? {
                if let Some(first) = parts
                    .object_index
                    .get(&name.text)
                    .map(|&i| &parts.objects[i])
                {
                    let first = first.name.clone();
                    lw.duplicate("object", &name, &first);
                } else {
                    parts
                        .object_index
                        .insert(name.text.clone(), parts.objects.len());
                    parts.objects.push(ObjectDecl { name, ty });
                }
            }
            Ok(())
        }
        ":init" => {
            for item in items {
                if let Err(d) = lower_init_item(lw, item, parts) {
                    lw.report(d);
                }
            }
            Ok(())
        }
        ":goal" => {
            let [goal] = items else {
                return Err(match items.get(1) {
                    Some(extra) => expected(
                        lw,
                        extra,
                        "a single goal condition (combine several with `and`)",
                    ),
                    None => expected_at_end(lw, sx.span, "a goal condition"),
                });
            };
            parts.goal = Some(lower_condition(lw, goal)?);
            Ok(())
        }
        ":metric" => {
            parts.metric = Some(lower_metric(lw, sx, items)?);
            Ok(())
        }
        ":constraints" => Err(lw.unsupported(keyword.span, "constraints")),
        _ => Err(lw
            .error(
                keyword.span,
                format!("unknown problem section `{}`", keyword.text),
            )
            .with_note(format!("expected one of {}", one_of(&PROBLEM_SECTIONS)))),
    }
}

/// One item of `:init`: a ground atom, `(= (f objs) NUMBER)`, or a redundant negation.
fn lower_init_item(lw: &mut Lowerer, item: &Sexpr, parts: &mut Parts) -> Lowered<()> {
    let what = "an initial fact `(PREDICATE OBJECT ...)` or value `(= (FUNCTION ...) NUMBER)`";
    let Some(list) = item.as_list() else {
        return Err(expected(lw, item, what));
    };
    match item.head() {
        Some("=") => {
            let [_, function, value] = list else {
                return Err(lw
                    .error(
                        item.span,
                        format!(
                            "`=` expects 2 operands, found {}",
                            list.len().saturating_sub(1)
                        ),
                    )
                    .with_note("expected `(= (FUNCTION OBJECT ...) NUMBER)`"));
            };
            if function.as_list().is_none() {
                return Err(expected(
                    lw,
                    function,
                    "a function application `(FUNCTION OBJECT ...)`",
                ));
            }
            let function = lower_function_term(lw, function, "a function application")?;
            ground(lw, &function.args)?;
            let number = match value.as_atom() {
                Some(text) => match parse_number(text) {
                    Some(v) => v,
                    // `1.5.2` or `-x` was meant as a number; a name would be an object fluent.
                    None if text.starts_with(|c: char| {
                        c.is_ascii_digit() || matches!(c, '-' | '+' | '.')
                    }) =>
                    {
                        return Err(expected(lw, value, "a number"));
                    }
                    None => return Err(lw.unsupported(value.span, "object-fluents")),
                },
                None => return Err(expected(lw, value, "a number")),
            };
            if number < 0.0 {
                return Err(lw.error(
                    value.span,
                    format!(
                        "initial value must be a non-negative number, found `{}`",
                        lw.file.slice(value.span)
                    ),
                ));
            }
            parts.init_values.push(InitValue {
                function,
                value: number,
                span: item.span,
            });
        }
        Some("not") => {
            let [_, inner] = list else {
                return Err(expected(lw, item, "`(not ATOM)`"));
            };
            let atom = lower_atom(lw, inner, "an atom after `not`")?;
            ground(lw, &atom.args)?;
            lw.warn(
                item.span,
                "negative initial fact ignored: facts not listed in `:init` are false anyway",
            );
        }
        Some("at")
            if list.len() == 3
                && list
                    .get(1)
                    .and_then(Sexpr::as_atom)
                    .and_then(parse_number)
                    .is_some() =>
        {
            return Err(lw.unsupported(item.span.head(), "timed-initial-literals"));
        }
        _ if is_temporal(list) => return Err(lw.unsupported(item.span.head(), "durative-actions")),
        _ => {
            let atom = lower_atom(lw, item, what)?;
            ground(lw, &atom.args)?;
            parts.init.push(atom);
        }
    }
    Ok(())
}

/// Initial facts are ground: no variables.
fn ground(lw: &Lowerer, args: &[Term]) -> Lowered<()> {
    match args.iter().find(|t| matches!(t, Term::Variable(_))) {
        Some(v) => Err(lw.error(
            v.name().span,
            format!(
                "variable `{}` in `:init`: initial facts must be ground",
                v.name().text
            ),
        )),
        None => Ok(()),
    }
}

/// Only `(:metric minimize (total-cost))` is supported.
fn lower_metric(lw: &mut Lowerer, sx: &Sexpr, items: &[Sexpr]) -> Lowered<Metric> {
    let [direction, expression] = items else {
        return Err(lw
            .error(
                sx.span,
                format!(
                    "`:metric` expects a direction and an expression, found {} item(s)",
                    items.len()
                ),
            )
            .with_note("expected `(:metric minimize (total-cost))`"));
    };
    let mentions_violation = |sx: &Sexpr| {
        sx.as_list()
            .is_some_and(|l| l.iter().any(|x| x.head() == Some("is-violated")))
            || sx.head() == Some("is-violated")
    };
    match direction.as_atom() {
        Some("minimize") => {}
        Some("maximize") => return Err(lw.unsupported(direction.span, "numeric-fluents")),
        _ => return Err(expected(lw, direction, "`minimize`")),
    }
    let is_total_cost = expression
        .as_list()
        .is_some_and(|l| l.len() == 1 && l.first().is_some_and(|h| h.is_atom(TOTAL_COST)));
    if is_total_cost {
        return Ok(Metric::MinimizeTotalCost(sx.span));
    }
    if mentions_violation(expression) {
        return Err(lw.unsupported(expression.span, "preferences"));
    }
    if expression.as_list().is_some() {
        Err(lw.unsupported(expression.span, "numeric-fluents"))
    } else {
        Err(
            expected(lw, expression, "`(total-cost)`").with_note(format!(
                "the only supported metric is `(:metric minimize (total-cost))`, found {}",
                describe(expression)
            )),
        )
    }
}

/// Checks a problem against its domain: names, arities and types of objects, initial facts,
/// initial values and the goal; and the constants the domain left to the problem. A domain
/// name mismatch is a warning. `Ok` carries the warnings.
pub fn check_problem(domain: &Domain, problem: &Problem) -> Result<Vec<Diagnostic>, Diagnostics> {
    let mut lw = Lowerer::new(&problem.file);
    if problem.domain_name.text != domain.name.text {
        lw.warn(
            problem.domain_name.span,
            format!(
                "problem is for domain `{}`, but the domain is `{}`",
                problem.domain_name.text, domain.name.text
            ),
        );
    }
    let types = TypeTable::new(domain);
    let constants: HashMap<&str, &ObjectDecl> = domain
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c))
        .collect();
    for object in &problem.objects {
        check_type_declared(&mut lw, &types, &object.ty);
        if let Some(constant) = constants.get(object.name.as_str()) {
            let first = format!(
                "{}:{}",
                domain.file.name(),
                domain.file.line_col(constant.name.span.start)
            );
            lw.warn(
                object.name.span,
                format!(
                    "`{}` is already a domain constant; its first declaration is kept",
                    object.name.text
                ),
            );
            if let Some(last) = lw.diagnostics.pop() {
                lw.report(last.with_note(format!("declared at {first}")));
            }
        }
    }
    let mut env = Env::new(
        &types,
        &domain.predicates,
        &domain.functions,
        domain.constants.iter().chain(&problem.objects),
        &domain.file,
    );
    env.unknown_constants = UnknownConstants::Error;
    env.object_word = "object";
    let mut unused: Vec<Name> = Vec::new();
    let scope = Scope::new();
    for atom in &problem.init {
        check_atom(&mut lw, &env, &scope, atom, &mut unused);
    }
    let supplied: HashSet<&str> = domain
        .undeclared_functions
        .iter()
        .map(|f| f.name.as_str())
        .collect();
    for value in &problem.init_values {
        let name = &value.function.name;
        if name.text == TOTAL_COST && value.function.args.is_empty() {
            continue;
        }
        if !check_function_term(&mut lw, &env, &scope, &value.function, &mut unused) {
            if supplied.contains(name.as_str()) {
                // The domain left this cost function open; the problem supplies its values.
                for arg in &value.function.args {
                    super::common::check_term(&mut lw, &env, &scope, arg, None, &mut unused);
                }
            } else {
                let d = lw
                    .error(name.span, format!("undeclared function `{}`", name.text))
                    .with_note("functions must be declared in the domain's `(:functions ...)`");
                lw.report(d);
            }
        }
    }
    let mut scope = Scope::new();
    check_condition(&mut lw, &env, &mut scope, &problem.goal, &mut unused);
    let mut all = lw.diagnostics;
    all.sort_by_key(|d| d.location.span.start);
    if !domain.undeclared_constants.is_empty() {
        // The domain's open constants are now resolved against the problem's objects;
        // re-checking the domain reports the ones still missing where they are used.
        all.extend(recheck_domain(domain, problem, &types));
    }
    if all.iter().any(|d| d.severity == Severity::Error) {
        Err(Diagnostics(all))
    } else {
        Ok(all)
    }
}

/// Errors in the domain file about constants neither the domain nor the problem declares.
fn recheck_domain(domain: &Domain, problem: &Problem, types: &TypeTable) -> Vec<Diagnostic> {
    let mut env = Env::new(
        types,
        &domain.predicates,
        &domain.functions,
        domain.constants.iter().chain(&problem.objects),
        &domain.file,
    );
    env.unknown_constants = UnknownConstants::Error;
    env.object_word = "constant";
    let mut dl = Lowerer::new(&domain.file);
    let derived: HashSet<&str> = domain
        .derived
        .iter()
        .map(|d| d.predicate.as_str())
        .collect();
    let mut unused: Vec<Name> = Vec::new();
    let mut findings = EffectFindings::default();
    for action in &domain.actions {
        check_action(&mut dl, &env, &derived, action, &mut unused, &mut findings);
    }
    for rule in &domain.derived {
        check_derived(&mut dl, &env, rule, &mut unused);
    }
    let note = format!(
        "the domain uses it as a constant, but neither the domain's `(:constants ...)` nor the `(:objects ...)` of {} declares it",
        problem.file.name()
    );
    let mut out: Vec<Diagnostic> = dl
        .diagnostics
        .into_iter()
        .map(|d| {
            if d.message.starts_with("undeclared constant") {
                d.with_note(note.clone())
            } else {
                d
            }
        })
        .collect();
    out.sort_by_key(|d| d.location.span.start);
    out
}
