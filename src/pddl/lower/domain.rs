//! Domain files: `(define (domain NAME) (:requirements ...) (:types ...) (:constants ...)
//! (:predicates ...) (:functions ...) (:action ...) (:derived ...))`.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use crate::pddl::ast::{
    Action, Condition, ConditionKind, Domain, Effect, EffectKind, FunctionDecl, Name, ObjectDecl,
    Parameter, PredicateDecl, Requirement, TypeDecl, TypeRef,
};
use crate::pddl::diagnostic::{Diagnostic, Diagnostics};
use crate::pddl::sexpr::{self, Sexpr};
use crate::pddl::source::SourceFile;
use crate::pddl::types::{OBJECT, TypeTable, type_names};

use super::common::{
    Env, KeyValue, ListOf, Lowered, Lowerer, Scope, UnknownConstants, check_condition,
    check_parameter_types, check_type_declared, expect_list, expect_symbol, expected, key_values,
    lower_condition, lower_define, lower_parameter_list, lower_parameters, lower_typed_list,
    one_of, section, split_glued_variables,
};
use super::effect::{EffectFindings, TOTAL_COST, check_effect, lower_effect};
use super::requirements::{Declared, finish_requirements, lower_requirements};

/// The sections a domain may have.
const DOMAIN_SECTIONS: [&str; 7] = [
    ":requirements",
    ":types",
    ":constants",
    ":predicates",
    ":functions",
    ":action",
    ":derived",
];

/// The parts of an action.
const ACTION_PARTS: [&str; 3] = [":parameters", ":precondition", ":effect"];

/// Reads and checks a domain file. `Ok` carries the warnings.
pub fn lower_domain(file: &Arc<SourceFile>) -> Result<(Domain, Vec<Diagnostic>), Diagnostics> {
    let mut top = sexpr::parse(file).map_err(|d| Diagnostics(vec![d]))?;
    let mut lw = Lowerer::new(file);
    split_glued_variables(&mut lw, &mut top);
    let mut domain = match lower_syntax(&mut lw, &top) {
        Ok(d) => d,
        Err(d) => {
            lw.report(d);
            return Err(Diagnostics(lw.finish().err().unwrap_or_default()));
        }
    };
    if !lw.has_errors() {
        check_domain(&mut lw, &mut domain);
    }
    match lw.finish() {
        Ok(warnings) => Ok((domain, warnings)),
        Err(all) => Err(Diagnostics(all)),
    }
}

/// The syntactic pass. A malformed section is reported and skipped; the frame errors
/// (missing `define`, name) stop everything.
fn lower_syntax(lw: &mut Lowerer, top: &[Sexpr]) -> Lowered<Domain> {
    let (name, sections) = lower_define(lw, top, "domain")?;
    let mut domain = Domain {
        file: Arc::clone(&lw.file),
        name,
        requirements: Vec::new(),
        types: Vec::new(),
        constants: Vec::new(),
        predicates: Vec::new(),
        functions: Vec::new(),
        actions: Vec::new(),
        derived: Vec::new(),
        undeclared_constants: Vec::new(),
        undeclared_functions: Vec::new(),
    };
    let mut declared = Declared::default();
    let mut seen_sections: Vec<Name> = Vec::new();
    let mut index = Index::default();
    for sx in sections {
        if let Err(d) = lower_section(
            lw,
            sx,
            &mut domain,
            &mut declared,
            &mut seen_sections,
            &mut index,
        ) {
            lw.report(d);
        }
    }
    finish_requirements(lw, &declared);
    domain.requirements = declared.list;
    Ok(domain)
}

/// Positions of declarations by name, so duplicate checks stay linear in big domains.
#[derive(Default)]
struct Index {
    types: HashMap<String, usize>,
    constants: HashMap<String, usize>,
    predicates: HashMap<String, usize>,
    functions: HashMap<String, usize>,
    actions: HashMap<String, usize>,
}

fn lower_section(
    lw: &mut Lowerer,
    sx: &Sexpr,
    domain: &mut Domain,
    declared: &mut Declared,
    seen: &mut Vec<Name>,
    index: &mut Index,
) -> Lowered<()> {
    let (keyword, items) = section(lw, sx, "domain")?;
    let once = [
        ":requirements",
        ":types",
        ":constants",
        ":predicates",
        ":functions",
    ];
    if once.contains(&keyword.as_str()) {
        if let Some(first) = seen.iter().find(|k| k.text == keyword.text) {
            let note = format!("first given at {}", lw.position(first.span));
            return Err(lw
                .error(
                    keyword.span,
                    format!("duplicate section `{}`", keyword.text),
                )
                .with_note(note));
        }
        seen.push(keyword.clone());
    }
    match keyword.as_str() {
        ":requirements" => lower_requirements(lw, items, declared),
        ":types" => lower_types(lw, items, domain, index),
        ":constants" => {
            for (name, ty) in lower_typed_list(lw, items, ListOf::Names)? {
                if let Some(first) = index
                    .constants
                    .get(&name.text)
                    .map(|&i| &domain.constants[i])
                {
                    let first = first.name.clone();
                    lw.duplicate("constant", &name, &first);
                } else {
                    index
                        .constants
                        .insert(name.text.clone(), domain.constants.len());
                    domain.constants.push(ObjectDecl { name, ty });
                }
            }
            Ok(())
        }
        ":predicates" => lower_predicates(lw, items, domain, index),
        ":functions" => lower_functions(lw, items, domain, index),
        ":action" => {
            let action = lower_action(lw, sx, items)?;
            if let Some(first) = index
                .actions
                .get(&action.name.text)
                .map(|&i| &domain.actions[i])
            {
                let first = first.name.clone();
                lw.duplicate("action", &action.name, &first);
            } else {
                index
                    .actions
                    .insert(action.name.text.clone(), domain.actions.len());
                domain.actions.push(action);
            }
            Ok(())
        }
        ":derived" => {
            lw.use_feature(
                Requirement::DerivedPredicates,
                keyword.span,
                "`(:derived ...)`",
            );
            lower_derived(lw, sx, items, domain)
        }
        ":durative-action" => Err(lw.unsupported(keyword.span, "durative-actions")),
        ":process" | ":event" => Err(lw.unsupported(keyword.span, "time")),
        ":constraints" => Err(lw.unsupported(keyword.span, "constraints")),
        _ => Err(lw
            .error(
                keyword.span,
                format!("unknown domain section `{}`", keyword.text),
            )
            .with_note(format!("expected one of {}", one_of(&DOMAIN_SECTIONS)))),
    }
}

fn lower_types(
    lw: &mut Lowerer,
    items: &[Sexpr],
    domain: &mut Domain,
    index: &mut Index,
) -> Lowered<()> {
    for (name, parent) in lower_typed_list(lw, items, ListOf::Names)? {
        if name.text == OBJECT {
            if parent != TypeRef::Object {
                let d = lw.error(name.span, "the root type `object` cannot have a parent");
                lw.report(d);
            }
            continue;
        }
        if let Some(&i) = index.types.get(&name.text) {
            let first = &domain.types[i];
            if same_type(&first.parent, &parent) {
                let first = first.name.clone();
                lw.duplicate("type", &name, &first);
            } else {
                // Real domains refine a type in a later group (`area - object` ...
                // `area - surface`): the type gets every parent named, `object` aside.
                let note = format!("first declared at {}", lw.position(first.name.span));
                let merged = merge_parents(&first.parent, &parent);
                let d = Diagnostic::warning(
                    &lw.file,
                    name.span,
                    format!(
                        "type `{}` is declared again with another parent; it gets both",
                        name.text
                    ),
                )
                .with_note(note);
                lw.report(d);
                domain.types[i].parent = merged;
            }
            continue;
        }
        index.types.insert(name.text.clone(), domain.types.len());
        domain.types.push(TypeDecl { name, parent });
    }
    Ok(())
}

/// Two type references name the same types (spans aside).
fn same_type(a: &TypeRef, b: &TypeRef) -> bool {
    type_names(a) == type_names(b)
}

/// The union of two parent lists, without `object` (implied) and without repeats.
fn merge_parents(a: &TypeRef, b: &TypeRef) -> TypeRef {
    let mut names: Vec<Name> = Vec::new();
    for ty in [a, b] {
        let list: &[Name] = match ty {
            TypeRef::Object => &[],
            TypeRef::Named(n) => std::slice::from_ref(n),
            TypeRef::Either(ns) => ns,
        };
        for n in list {
            if !names.iter().any(|m| m.text == n.text) {
                names.push(n.clone());
            }
        }
    }
    match names.len() {
        0 => TypeRef::Object,
        1 => names.pop().map_or(TypeRef::Object, TypeRef::Named),
        _ => TypeRef::Either(names),
    }
}

fn lower_predicates(
    lw: &mut Lowerer,
    items: &[Sexpr],
    domain: &mut Domain,
    index: &mut Index,
) -> Lowered<()> {
    for sx in items {
        let list = expect_list(lw, sx, "a predicate declaration `(NAME ?x - TYPE ...)`")?;
        let Some(head) = list.first() else {
            return Err(expected(
                lw,
                sx,
                "a predicate declaration `(NAME ?x - TYPE ...)`",
            ));
        };
        let name = expect_symbol(lw, head, "a predicate name")?;
        let typed = lower_typed_list(lw, &list[1..], ListOf::Variables)?;
        let mut params: Vec<Parameter> = Vec::with_capacity(typed.len());
        for (var, ty) in typed {
            // Seen in real domains (`(connected ?x ?x)`); harmless for a declaration.
            if params.iter().any(|p| p.var.text == var.text) {
                lw.warn(
                    var.span,
                    format!(
                        "variable `{}` appears twice in the declaration of `{}`",
                        var.text, name.text
                    ),
                );
            }
            params.push(Parameter { var, ty });
        }
        if let Some(first) = index
            .predicates
            .get(&name.text)
            .map(|&i| &domain.predicates[i])
        {
            let same = first.params.len() == params.len()
                && first
                    .params
                    .iter()
                    .zip(&params)
                    .all(|(a, b)| same_type(&a.ty, &b.ty));
            let first = first.name.clone();
            if same {
                // An exact repeat (seen in PDDLStream examples) changes nothing.
                let note = format!("first declared at {}", lw.position(first.span));
                let d = Diagnostic::warning(
                    &lw.file,
                    name.span,
                    format!("predicate `{}` is declared twice", name.text),
                )
                .with_note(note);
                lw.report(d);
            } else {
                lw.duplicate("predicate", &name, &first);
            }
            continue;
        }
        index
            .predicates
            .insert(name.text.clone(), domain.predicates.len());
        domain.predicates.push(PredicateDecl {
            name,
            params,
            span: sx.span,
            implicit_at: None,
        });
    }
    Ok(())
}

/// `(:functions (f ?x - t) (g) - number ...)`: function skeletons, optionally typed
/// `- number`; any other result type is an object fluent.
fn lower_functions(
    lw: &mut Lowerer,
    items: &[Sexpr],
    domain: &mut Domain,
    index: &mut Index,
) -> Lowered<()> {
    let mut i = 0;
    while i < items.len() {
        let sx = &items[i];
        if sx.is_atom("-") {
            let Some(ty) = items.get(i + 1) else {
                return Err(lw.error(sx.span, "expected a type after `-`, found end of list"));
            };
            if !ty.is_atom("number") {
                return Err(lw.unsupported(ty.span, "object-fluents"));
            }
            i += 2;
            continue;
        }
        let what = "a function declaration `(NAME ?x - TYPE ...)`";
        let list = expect_list(lw, sx, what)?;
        let Some(head) = list.first() else {
            return Err(expected(lw, sx, what));
        };
        let name = expect_symbol(lw, head, "a function name")?;
        let params = lower_parameter_list(lw, &list[1..])?;
        if let Some(first) = index
            .functions
            .get(&name.text)
            .map(|&i| &domain.functions[i])
        {
            let first = first.name.clone();
            lw.duplicate("function", &name, &first);
        } else {
            index
                .functions
                .insert(name.text.clone(), domain.functions.len());
            domain.functions.push(FunctionDecl {
                name,
                params,
                span: sx.span,
            });
        }
        i += 1;
    }
    Ok(())
}

fn lower_action(lw: &mut Lowerer, sx: &Sexpr, items: &[Sexpr]) -> Lowered<Action> {
    let Some(name_sx) = items.first() else {
        return Err(super::common::expected_at_end(
            lw,
            sx.span,
            "an action name",
        ));
    };
    let name = expect_symbol(lw, name_sx, "an action name")?;
    let parts = key_values(lw, &items[1..], sx.span, &ACTION_PARTS, "action part")?;
    let mut action = Action {
        name,
        params: Vec::new(),
        precondition: Condition {
            kind: ConditionKind::True,
            span: sx.span,
        },
        effect: Effect {
            kind: EffectKind::And(Vec::new()),
            span: sx.span,
        },
        span: sx.span,
    };
    for KeyValue { key, value } in parts {
        match key.as_str() {
            ":parameters" => {
                action.params = lower_parameters(lw, value, "a parameter list `(?x - TYPE ...)`")?;
            }
            ":precondition" => action.precondition = lower_condition(lw, value)?,
            _ => action.effect = lower_effect(lw, value)?,
        }
    }
    Ok(action)
}

fn lower_derived(
    lw: &mut Lowerer,
    sx: &Sexpr,
    items: &[Sexpr],
    domain: &mut Domain,
) -> Lowered<()> {
    let shape = "`(:derived (PREDICATE ?x ...) CONDITION)`";
    let [head, body] = items else {
        return Err(lw
            .error(
                sx.span,
                format!(
                    "`:derived` expects a head and a body, found {} item(s)",
                    items.len()
                ),
            )
            .with_note(format!("expected {shape}")));
    };
    let head_items = expect_list(lw, head, "a derived predicate head `(PREDICATE ?x ...)`")?;
    let Some(pred) = head_items.first() else {
        return Err(expected(
            lw,
            head,
            "a derived predicate head `(PREDICATE ?x ...)`",
        ));
    };
    let predicate = expect_symbol(lw, pred, "a predicate name")?;
    let params = lower_parameter_list(lw, &head_items[1..])?;
    let body = lower_condition(lw, body)?;
    domain.derived.push(crate::pddl::ast::DerivedPredicate {
        predicate,
        params,
        body,
        span: sx.span,
    });
    Ok(())
}

/// The semantic pass: declarations, then every action and rule.
fn check_domain(lw: &mut Lowerer, domain: &mut Domain) {
    // Some domains (PDDLStream examples) define a derived predicate by its rule alone.
    for rule in &domain.derived {
        if !domain
            .predicates
            .iter()
            .any(|p| p.name.text == rule.predicate.text)
        {
            lw.warn(
                rule.predicate.span,
                format!(
                    "derived predicate `{}` is not declared in `(:predicates ...)`; declared by its rule",
                    rule.predicate.text
                ),
            );
            domain.predicates.push(PredicateDecl {
                name: rule.predicate.clone(),
                params: rule.params.clone(),
                span: rule.span,
                implicit_at: None,
            });
        }
    }
    let types = TypeTable::new(domain);
    check_type_hierarchy(lw, domain, &types);
    for c in &domain.constants {
        check_type_declared(lw, &types, &c.ty);
    }
    for p in &domain.predicates {
        check_parameter_types(lw, &types, &p.params);
    }
    for f in &domain.functions {
        check_parameter_types(lw, &types, &f.params);
    }
    // Derived heads take their types from the predicate declaration.
    for rule in &mut domain.derived {
        let Some(decl) = domain
            .predicates
            .iter()
            .find(|p| p.name.text == rule.predicate.text)
        else {
            continue;
        };
        if decl.params.len() == rule.params.len() {
            for (param, declared) in rule.params.iter_mut().zip(&decl.params) {
                if param.ty == TypeRef::Object {
                    param.ty = declared.ty.clone();
                }
            }
        }
    }
    for rule in &mut domain.derived {
        close_derived_body(lw, rule);
    }
    let mut env = Env::new(
        &types,
        &domain.predicates,
        &domain.functions,
        &domain.constants,
        &domain.file,
    );
    env.unknown_constants = UnknownConstants::Defer;
    let derived: HashSet<&str> = domain
        .derived
        .iter()
        .map(|d| d.predicate.as_str())
        .collect();
    let mut deferred: Vec<Name> = Vec::new();
    let mut findings = EffectFindings::default();
    for action in &domain.actions {
        check_action(lw, &env, &derived, action, &mut deferred, &mut findings);
    }
    for rule in &domain.derived {
        check_derived(lw, &env, rule, &mut deferred);
    }
    for c in &deferred {
        lw.warn(
            c.span,
            format!("`{}` is used as a constant but not declared in `(:constants ...)`; the problem must declare it", c.text),
        );
    }
    for f in &findings.undeclared_functions {
        if f.name.text != TOTAL_COST {
            lw.warn(
                f.name.span,
                format!(
                    "cost function `{}` is not declared in `(:functions ...)`; the problem's `:init` or a stream file must supply it",
                    f.name.text
                ),
            );
        }
    }
    domain.undeclared_constants = deferred;
    domain.undeclared_functions = findings
        .undeclared_functions
        .into_iter()
        .filter(|f| f.name.text != TOTAL_COST)
        .collect();
}

/// Variables free in a rule body but absent from its head are read as existentially
/// quantified, as Fast Downward does (PDDLStream examples rely on it); the body is wrapped in
/// an explicit `exists` so that later stages see only bound variables.
fn close_derived_body(lw: &mut Lowerer, rule: &mut crate::pddl::ast::DerivedPredicate) {
    let mut bound: Vec<&str> = rule.params.iter().map(|p| p.var.as_str()).collect();
    let mut free: Vec<Name> = Vec::new();
    free_variables(&rule.body, &mut bound, &mut free);
    if free.is_empty() {
        return;
    }
    for v in &free {
        lw.warn(
            v.span,
            format!(
                "variable `{}` is bound neither by the head of `{}` nor by a quantifier; read as existentially quantified",
                v.text, rule.predicate.text
            ),
        );
    }
    let span = rule.body.span;
    let params = free
        .into_iter()
        .map(|var| Parameter {
            var,
            ty: TypeRef::Object,
        })
        .collect();
    let body = std::mem::replace(
        &mut rule.body,
        Condition {
            kind: ConditionKind::True,
            span,
        },
    );
    rule.body = Condition {
        kind: ConditionKind::Exists(params, Box::new(body)),
        span,
    };
}

/// Collects the variables of `condition` not in `bound` (first occurrence of each).
fn free_variables<'a>(condition: &'a Condition, bound: &mut Vec<&'a str>, out: &mut Vec<Name>) {
    let term = |t: &crate::pddl::ast::Term, bound: &Vec<&'a str>, out: &mut Vec<Name>| {
        if let crate::pddl::ast::Term::Variable(v) = t
            && !bound.contains(&v.as_str())
            && !out.iter().any(|o| o.text == v.text)
        {
            out.push(v.clone());
        }
    };
    match &condition.kind {
        ConditionKind::True => {}
        ConditionKind::Atom(atom) => {
            for a in &atom.args {
                term(a, bound, out);
            }
        }
        ConditionKind::Equal(a, b) => {
            term(a, bound, out);
            term(b, bound, out);
        }
        ConditionKind::Not(inner) => free_variables(inner, bound, out),
        ConditionKind::And(parts) | ConditionKind::Or(parts) => {
            for part in parts {
                free_variables(part, bound, out);
            }
        }
        ConditionKind::Imply(a, b) => {
            free_variables(a, bound, out);
            free_variables(b, bound, out);
        }
        ConditionKind::Exists(params, body) | ConditionKind::Forall(params, body) => {
            let depth = bound.len();
            bound.extend(params.iter().map(|p| p.var.as_str()));
            free_variables(body, bound, out);
            bound.truncate(depth);
        }
    }
}

/// Undeclared parents are accepted as children of `object` (with a warning); cycles are
/// errors.
fn check_type_hierarchy(lw: &mut Lowerer, domain: &Domain, types: &TypeTable) {
    let declared: HashSet<&str> = domain.types.iter().map(|t| t.name.as_str()).collect();
    let mut warned: HashSet<&str> = HashSet::new();
    for decl in &domain.types {
        let parents: &[Name] = match &decl.parent {
            TypeRef::Object => &[],
            TypeRef::Named(n) => std::slice::from_ref(n),
            TypeRef::Either(ns) => ns,
        };
        for p in parents {
            if !declared.contains(p.as_str()) && warned.insert(p.as_str()) {
                lw.warn(
                    p.span,
                    format!("type `{}` is used as a parent but not declared; read as a subtype of `object`", p.text),
                );
            }
        }
        let in_cycle = type_names(&decl.parent)
            .into_iter()
            .any(|p| p != OBJECT && types.is_subtype(p, decl.name.as_str()));
        if in_cycle {
            let d = lw.error(
                decl.name.span,
                format!(
                    "type `{}` is its own ancestor (cycle in `(:types ...)`)",
                    decl.name.text
                ),
            );
            lw.report(d);
        }
    }
}

/// Checks one action; shared with problem binding, which re-checks actions once the problem
/// has declared the constants the domain left open.
pub(crate) fn check_action(
    lw: &mut Lowerer,
    env: &Env<'_>,
    derived: &HashSet<&str>,
    action: &Action,
    deferred: &mut Vec<Name>,
    findings: &mut EffectFindings,
) {
    check_parameter_types(lw, env.types, &action.params);
    let mut scope = Scope::new();
    scope.bind(&action.params);
    check_condition(lw, env, &mut scope, &action.precondition, deferred);
    check_effect(
        lw,
        env,
        derived,
        &mut scope,
        &action.effect,
        deferred,
        findings,
    );
}

/// Checks one derived-predicate rule: its head against the declaration, then its body.
pub(crate) fn check_derived(
    lw: &mut Lowerer,
    env: &Env<'_>,
    rule: &crate::pddl::ast::DerivedPredicate,
    deferred: &mut Vec<Name>,
) {
    let Some(decl) = env.predicates.get(rule.predicate.as_str()) else {
        let d = lw
            .error(
                rule.predicate.span,
                format!("undeclared predicate `{}`", rule.predicate.text),
            )
            .with_note("derived predicates must also be declared in `(:predicates ...)`");
        lw.report(d);
        return;
    };
    let args: Vec<crate::pddl::ast::Term> = rule
        .params
        .iter()
        .map(|p| crate::pddl::ast::Term::Variable(p.var.clone()))
        .collect();
    if !super::common::check_arity(
        lw,
        &rule.predicate,
        rule.predicate.span,
        &args,
        &decl.params,
        decl.declared_at(&env.declaring_file),
    ) {
        return;
    }
    check_parameter_types(lw, env.types, &rule.params);
    let mut scope = Scope::new();
    scope.bind(&rule.params);
    check_condition(lw, env, &mut scope, &rule.body, deferred);
}
