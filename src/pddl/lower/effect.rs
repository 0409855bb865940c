//! Action effects: add/delete atoms, `and`, `forall`, `when`, and the action-cost increment
//! `(increase (total-cost) X)`. Any other numeric effect needs `:numeric-fluents`.

use std::collections::HashSet;

use crate::pddl::ast::{CostExpr, Effect, EffectKind, FunctionTerm, Name, Requirement};
use crate::pddl::sexpr::Sexpr;

use super::common::{
    Env, Lowered, Lowerer, Scope, check_atom, check_condition, check_function_term,
    check_parameter_types, describe, expected, lower_atom, lower_condition, lower_function_term,
    lower_parameters, parse_number,
};
use super::condition::is_temporal;

/// The name of the cost accumulator.
pub(crate) const TOTAL_COST: &str = "total-cost";

/// Lowers an effect. `()` and `(and)` are the empty effect.
pub(crate) fn lower_effect(lw: &mut Lowerer, sx: &Sexpr) -> Lowered<Effect> {
    let what = "an effect `(PREDICATE ...)`, `(not ...)`, `(and ...)`, ...";
    let Some(items) = sx.as_list() else {
        return Err(expected(lw, sx, what));
    };
    let span = sx.span;
    let Some(head) = items.first() else {
        return Ok(Effect {
            kind: EffectKind::And(Vec::new()),
            span,
        });
    };
    let Some(word) = head.as_atom() else {
        return Err(expected(
            lw,
            head,
            "a predicate name or `and`, `not`, `forall`, `when`",
        ));
    };
    let args = &items[1..];
    let kind = match word {
        "and" => EffectKind::And(
            args.iter()
                .map(|a| lower_effect(lw, a))
                .collect::<Lowered<Vec<_>>>()?,
        ),
        "not" => {
            let [inner] = operands::<1>(lw, sx, "`(not ATOM)`", args)?;
            EffectKind::Delete(lower_atom(
                lw,
                inner,
                "an atom `(PREDICATE ...)` after `not`",
            )?)
        }
        "forall" => {
            let [params, body] = operands::<2>(lw, sx, "`(forall (VARIABLES) EFFECT)`", args)?;
            lw.use_feature(
                Requirement::ConditionalEffects,
                head.span,
                "`forall` in an effect",
            );
            let params = lower_parameters(
                lw,
                params,
                "a variable list `(?x - TYPE ...)` after `forall`",
            )?;
            EffectKind::Forall(params, Box::new(lower_effect(lw, body)?))
        }
        "when" => {
            let [condition, body] = operands::<2>(lw, sx, "`(when CONDITION EFFECT)`", args)?;
            lw.use_feature(Requirement::ConditionalEffects, head.span, "`when`");
            let condition = lower_condition(lw, condition)?;
            EffectKind::When(condition, Box::new(lower_effect(lw, body)?))
        }
        "increase" => {
            let [target, amount] = operands::<2>(lw, sx, "`(increase (total-cost) AMOUNT)`", args)?;
            let is_total_cost = target
                .as_list()
                .is_some_and(|t| t.len() == 1 && t.first().is_some_and(|h| h.is_atom(TOTAL_COST)));
            if !is_total_cost {
                return Err(lw.unsupported(head.span, "numeric-fluents"));
            }
            lw.use_feature(
                Requirement::ActionCosts,
                head.span,
                "`(increase (total-cost) ...)`",
            );
            EffectKind::IncreaseCost(lower_cost(lw, amount)?)
        }
        "decrease" | "assign" | "scale-up" | "scale-down" => {
            return Err(lw.unsupported(head.span, "numeric-fluents"));
        }
        _ if is_temporal(items) => return Err(lw.unsupported(head.span, "durative-actions")),
        _ => EffectKind::Add(lower_atom(lw, sx, what)?),
    };
    Ok(Effect { kind, span })
}

/// The amount of a cost increment: a non-negative number or a function application.
fn lower_cost(lw: &mut Lowerer, sx: &Sexpr) -> Lowered<CostExpr> {
    if let Some(text) = sx.as_atom() {
        return match parse_number(text) {
            Some(v) if v >= 0.0 => Ok(CostExpr::Number(v, sx.span)),
            Some(_) => Err(lw.error(
                sx.span,
                format!("action cost must be a non-negative number, found `{text}`"),
            )),
            None => Err(expected(
                lw,
                sx,
                "a number or a function `(F ...)` as the cost",
            )),
        };
    }
    let is_arithmetic = sx
        .head()
        .is_some_and(|h| matches!(h, "+" | "-" | "*" | "/"));
    if is_arithmetic {
        let at = sx
            .as_list()
            .and_then(|l| l.first())
            .map_or(sx.span, |h| h.span);
        return Err(lw.unsupported(at, "numeric-fluents"));
    }
    let term = lower_function_term(lw, sx, "a number or a function `(F ...)` as the cost")?;
    if term.name.text == TOTAL_COST {
        return Err(lw.unsupported(term.span, "numeric-fluents"));
    }
    Ok(CostExpr::Function(term))
}

/// The `N` operands of an effect construct, or "`when` expects 2 operands, found 1".
fn operands<'s, const N: usize>(
    lw: &Lowerer,
    sx: &Sexpr,
    shape: &str,
    args: &'s [Sexpr],
) -> Lowered<&'s [Sexpr; N]> {
    args.try_into().map_err(|_| {
        let word = sx.head().unwrap_or("");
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

/// What effect checking learns besides errors.
#[derive(Default)]
pub(crate) struct EffectFindings {
    /// Cost functions used but not declared (first use of each name).
    pub(crate) undeclared_functions: Vec<FunctionTerm>,
}

/// Checks names, arities and types in an effect; derived predicates may not be effects.
pub(crate) fn check_effect<'a>(
    lw: &mut Lowerer,
    env: &Env<'_>,
    derived: &HashSet<&str>,
    scope: &mut Scope<'a>,
    effect: &'a Effect,
    deferred: &mut Vec<Name>,
    findings: &mut EffectFindings,
) {
    match &effect.kind {
        EffectKind::And(parts) => {
            for part in parts {
                check_effect(lw, env, derived, scope, part, deferred, findings);
            }
        }
        EffectKind::Add(atom) | EffectKind::Delete(atom) => {
            if derived.contains(atom.predicate.as_str()) {
                let d = lw
                    .error(
                        atom.predicate.span,
                        format!(
                            "derived predicate `{}` cannot be changed by an effect",
                            atom.predicate.text
                        ),
                    )
                    .with_note("derived predicates are defined by `(:derived ...)` rules only");
                lw.report(d);
            }
            check_atom(lw, env, scope, atom, deferred);
        }
        EffectKind::Forall(params, body) => {
            check_parameter_types(lw, env.types, params);
            let depth = scope.bind(params);
            check_effect(lw, env, derived, scope, body, deferred, findings);
            scope.restore(depth);
        }
        EffectKind::When(condition, body) => {
            check_condition(lw, env, scope, condition, deferred);
            check_effect(lw, env, derived, scope, body, deferred, findings);
        }
        EffectKind::IncreaseCost(CostExpr::Number(..)) => {}
        EffectKind::IncreaseCost(CostExpr::Function(term)) => {
            if !check_function_term(lw, env, scope, term, deferred) {
                // Still check that its arguments are bound: only the declaration is missing.
                for arg in &term.args {
                    super::common::check_term(lw, env, scope, arg, None, deferred);
                }
                if !findings
                    .undeclared_functions
                    .iter()
                    .any(|f| f.name.text == term.name.text)
                {
                    findings.undeclared_functions.push(term.clone());
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::sexpr::parse;
    use crate::pddl::source::SourceFile;

    fn lower(text: &str) -> (Lowerer, Lowered<Effect>) {
        let file = SourceFile::new("e.pddl", text);
        let sx = parse(&file).unwrap();
        let mut lw = Lowerer::new(&file);
        let e = lower_effect(&mut lw, &sx[0]);
        (lw, e)
    }

    #[test]
    fn costs_are_numbers_or_function_terms() {
        let (_, e) = lower("(and (p) (not (q)) (increase (total-cost) 3))");
        let EffectKind::And(parts) = e.unwrap().kind else {
            panic!("not an and")
        };
        assert!(
            matches!(parts[2].kind, EffectKind::IncreaseCost(CostExpr::Number(v, _)) if v == 3.0)
        );
        let (_, e) = lower("(increase (total-cost) (dist ?a ?b))");
        assert!(matches!(
            e.unwrap().kind,
            EffectKind::IncreaseCost(CostExpr::Function(_))
        ));
    }

    #[test]
    fn numeric_effects_and_negative_costs_are_rejected() {
        let (_, e) = lower("(increase (total-cost) -1)");
        assert_eq!(
            e.unwrap_err().message,
            "action cost must be a non-negative number, found `-1`"
        );
        for text in [
            "(decrease (fuel ?a) 1)",
            "(increase (fuel ?a) 1)",
            "(increase (total-cost) (+ 1 2))",
        ] {
            let (_, e) = lower(text);
            assert_eq!(
                e.unwrap_err().message,
                "unsupported requirement :numeric-fluents",
                "{text}"
            );
        }
    }
}
