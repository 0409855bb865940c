//! Conditions (preconditions, goals, derived-predicate bodies, `when` conditions): syntax
//! and semantic checks.
//!
//! Recursion follows the nesting of the S-expression, which the reader bounds by
//! [`crate::pddl::sexpr::MAX_DEPTH`], so the stack cannot overflow.

use crate::pddl::ast::{Condition, ConditionKind, Name, Requirement};
use crate::pddl::sexpr::Sexpr;

use super::common::{
    Env, Lowered, Lowerer, Scope, check_atom, check_parameter_types, check_term, describe,
    expected, lower_atom, lower_parameters, lower_term,
};

/// `(at start ...)`, `(at end ...)`, `(over all ...)`: temporal annotations. A plain atom
/// `(at obj loc)` never has a list as its last argument, which tells them apart.
pub(crate) fn is_temporal(items: &[Sexpr]) -> bool {
    let timed = matches!(
        (
            items.first().and_then(Sexpr::as_atom),
            items.get(1).and_then(Sexpr::as_atom),
        ),
        (Some("at"), Some("start" | "end")) | (Some("over"), Some("all"))
    );
    timed && items.len() == 3 && items.get(2).is_some_and(|x| x.as_list().is_some())
}

/// Lowers a condition. `()` and `(and)` are `True`.
pub(crate) fn lower_condition(lw: &mut Lowerer, sx: &Sexpr) -> Lowered<Condition> {
    let what = "a condition `(PREDICATE ...)`, `(and ...)`, `(not ...)`, ...";
    let Some(items) = sx.as_list() else {
        return Err(expected(lw, sx, what));
    };
    let span = sx.span;
    let Some(head) = items.first() else {
        return Ok(Condition {
            kind: ConditionKind::True,
            span,
        });
    };
    let Some(word) = head.as_atom() else {
        return Err(expected(lw, head, "a predicate name or connective"));
    };
    let args = &items[1..];
    let kind = match word {
        "and" => {
            let parts = args
                .iter()
                .map(|a| lower_condition(lw, a))
                .collect::<Lowered<Vec<_>>>()?;
            if parts.is_empty() {
                ConditionKind::True
            } else {
                ConditionKind::And(parts)
            }
        }
        "or" => {
            lw.use_feature(Requirement::DisjunctivePreconditions, head.span, "`or`");
            let parts = args
                .iter()
                .map(|a| lower_condition(lw, a))
                .collect::<Lowered<Vec<_>>>()?;
            ConditionKind::Or(parts)
        }
        "not" => {
            let [inner] = exactly::<1>(lw, sx, word, args)?;
            let lowered = lower_condition(lw, inner)?;
            match &lowered.kind {
                ConditionKind::Atom(_) => {
                    lw.use_feature(Requirement::NegativePreconditions, head.span, "`not`");
                }
                ConditionKind::Equal(..) => {}
                _ => lw.use_feature(
                    Requirement::DisjunctivePreconditions,
                    head.span,
                    "`not` of a compound condition",
                ),
            }
            ConditionKind::Not(Box::new(lowered))
        }
        "imply" => {
            lw.use_feature(Requirement::DisjunctivePreconditions, head.span, "`imply`");
            let [a, b] = exactly::<2>(lw, sx, word, args)?;
            let a = lower_condition(lw, a)?;
            let b = lower_condition(lw, b)?;
            ConditionKind::Imply(Box::new(a), Box::new(b))
        }
        "exists" | "forall" => {
            let [params, body] = exactly::<2>(lw, sx, word, args)?;
            let params = lower_parameters(
                lw,
                params,
                &format!("a variable list `(?x - TYPE ...)` after `{word}`"),
            )?;
            let body = lower_condition(lw, body)?;
            if word == "exists" {
                lw.use_feature(Requirement::ExistentialPreconditions, head.span, "`exists`");
                ConditionKind::Exists(params, Box::new(body))
            } else {
                lw.use_feature(Requirement::UniversalPreconditions, head.span, "`forall`");
                ConditionKind::Forall(params, Box::new(body))
            }
        }
        "=" => {
            let [a, b] = exactly::<2>(lw, sx, word, args)?;
            if a.as_list().is_some() || b.as_list().is_some() {
                // `(= (f ?x) 3)` compares a numeric fluent; `(= (f ?x) ?y)` an object fluent.
                let numeric = [a, b].iter().any(|t| {
                    t.as_list().is_some_and(|l| {
                        l.first()
                            .is_some_and(|h| matches!(h.as_atom(), Some("+" | "-" | "*" | "/")))
                    })
                }) || [a, b]
                    .iter()
                    .any(|t| t.as_atom().and_then(super::common::parse_number).is_some())
                    || (a.as_list().is_some() && b.as_list().is_some());
                let requirement = if numeric {
                    "numeric-fluents"
                } else {
                    "object-fluents"
                };
                return Err(lw.unsupported(head.span, requirement));
            }
            lw.use_feature(Requirement::Equality, head.span, "`=`");
            ConditionKind::Equal(lower_term(lw, a)?, lower_term(lw, b)?)
        }
        "<" | ">" | "<=" | ">=" => return Err(lw.unsupported(head.span, "numeric-fluents")),
        "preference" => return Err(lw.unsupported(head.span, "preferences")),
        "always" | "sometime" | "within" | "at-most-once" | "sometime-after"
        | "sometime-before" | "always-within" | "hold-during" | "hold-after" => {
            return Err(lw.unsupported(head.span, "constraints"));
        }
        _ if is_temporal(items) => return Err(lw.unsupported(head.span, "durative-actions")),
        _ => ConditionKind::Atom(lower_atom(lw, sx, what)?),
    };
    Ok(Condition { kind, span })
}

/// The `N` operands of a connective, or "`not` expects 1 condition, found 2".
fn exactly<'s, const N: usize>(
    lw: &Lowerer,
    sx: &Sexpr,
    word: &str,
    args: &'s [Sexpr],
) -> Lowered<&'s [Sexpr; N]> {
    args.try_into().map_err(|_| {
        let shape = match word {
            "not" => "`(not CONDITION)`",
            "imply" => "`(imply CONDITION CONDITION)`",
            "exists" => "`(exists (VARIABLES) CONDITION)`",
            "forall" => "`(forall (VARIABLES) CONDITION)`",
            "=" => "`(= TERM TERM)`",
            _ => "",
        };
        let operands = if N == 1 { "operand" } else { "operands" };
        let found = args
            .get(N)
            .map_or(String::new(), |x| format!("; unexpected {}", describe(x)));
        lw.error(
            sx.span,
            format!(
                "`{word}` expects {N} {operands}, found {}{found}",
                args.len()
            ),
        )
        .with_note(format!("expected {shape}"))
    })
}

/// Checks the names, arities and types used in `condition`. Constants that `env` does not
/// know are recorded in `deferred` or reported, as `env.unknown_constants` says.
pub(crate) fn check_condition<'a>(
    lw: &mut Lowerer,
    env: &Env<'_>,
    scope: &mut Scope<'a>,
    condition: &'a Condition,
    deferred: &mut Vec<Name>,
) {
    match &condition.kind {
        ConditionKind::True => {}
        ConditionKind::Atom(atom) => check_atom(lw, env, scope, atom, deferred),
        ConditionKind::Equal(a, b) => {
            check_term(lw, env, scope, a, None, deferred);
            check_term(lw, env, scope, b, None, deferred);
        }
        ConditionKind::Not(inner) => check_condition(lw, env, scope, inner, deferred),
        ConditionKind::And(parts) | ConditionKind::Or(parts) => {
            for part in parts {
                check_condition(lw, env, scope, part, deferred);
            }
        }
        ConditionKind::Imply(a, b) => {
            check_condition(lw, env, scope, a, deferred);
            check_condition(lw, env, scope, b, deferred);
        }
        ConditionKind::Exists(params, body) | ConditionKind::Forall(params, body) => {
            check_parameter_types(lw, env.types, params);
            let depth = scope.bind(params);
            check_condition(lw, env, scope, body, deferred);
            scope.restore(depth);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::sexpr::parse;
    use crate::pddl::source::SourceFile;

    fn lower(text: &str) -> (Lowerer, Lowered<Condition>) {
        let file = SourceFile::new("c.pddl", text);
        let sx = parse(&file).unwrap();
        let mut lw = Lowerer::new(&file);
        let c = lower_condition(&mut lw, &sx[0]);
        (lw, c)
    }

    #[test]
    fn empty_and_is_true_and_connectives_nest() {
        let (_, c) = lower("(and)");
        assert_eq!(c.unwrap().kind, ConditionKind::True);
        let (lw, c) = lower("(and (on ?x ?y) (not (= ?x ?y)) (exists (?z - b) (or (p ?z) (q))))");
        let ConditionKind::And(parts) = c.unwrap().kind else {
            panic!("not an and")
        };
        assert_eq!(parts.len(), 3);
        let used: Vec<Requirement> = lw.features.iter().map(|f| f.0).collect();
        assert!(used.contains(&Requirement::Equality));
        assert!(used.contains(&Requirement::ExistentialPreconditions));
        assert!(used.contains(&Requirement::DisjunctivePreconditions));
        assert!(!used.contains(&Requirement::NegativePreconditions));
    }

    #[test]
    fn numeric_comparisons_are_unsupported() {
        let (lw, c) = lower("(and (> (fuel ?a) 0))");
        let err = c.unwrap_err();
        assert_eq!(err.message, "unsupported requirement :numeric-fluents");
        assert_eq!(err.line_col(), (1, 7));
        assert_eq!(lw.numeric_fluent_uses, 1);
        let (_, c) = lower("(= (loc ?a) ?b)");
        assert_eq!(
            c.unwrap_err().message,
            "unsupported requirement :object-fluents"
        );
    }

    #[test]
    fn temporal_annotations_differ_from_an_at_predicate() {
        let (_, c) = lower("(at start (p))");
        assert_eq!(
            c.unwrap_err().message,
            "unsupported requirement :durative-actions"
        );
        let (_, c) = lower("(at start end)");
        assert!(matches!(c.unwrap().kind, ConditionKind::Atom(_)));
    }

    #[test]
    fn wrong_operand_counts_say_what_was_expected() {
        let (_, c) = lower("(not (p) (q))");
        let err = c.unwrap_err();
        assert_eq!(
            err.message,
            "`not` expects 1 operand, found 2; unexpected `(q)`"
        );
        assert_eq!(err.notes, ["expected `(not CONDITION)`"]);
    }
}
