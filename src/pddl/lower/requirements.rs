//! `(:requirements ...)`: supported flags, their expansion, the unsupported PDDL 2.1/3/+
//! flags, and warnings for features used without declaring them.

use crate::pddl::ast::Requirement;
use crate::pddl::sexpr::Sexpr;
use crate::pddl::source::Span;

use super::common::{Lowered, Lowerer, expected};

/// Requirement flags of PDDL 2.1, 3.0, 3.1 and PDDL+ that this reader recognises but does
/// not support: a file declaring one is rejected at the keyword.
pub(crate) const UNSUPPORTED: [&str; 11] = [
    ":fluents",
    ":numeric-fluents",
    ":object-fluents",
    ":durative-actions",
    ":duration-inequalities",
    ":continuous-effects",
    ":timed-initial-literals",
    ":preferences",
    ":constraints",
    ":time",
    ":expression-evaluation",
];

/// The note listing what is supported.
pub(crate) fn supported_note() -> String {
    let words: Vec<&str> = Requirement::ALL.iter().map(|(_, k)| *k).collect();
    format!("supported requirements: {}", words.join(" "))
}

/// The requirements a file declares.
#[derive(Default)]
pub(crate) struct Declared {
    /// Supported flags, expanded (`:adl` adds its parts with the `:adl` span).
    pub(crate) list: Vec<(Requirement, Span)>,
    /// `:fluents` / `:numeric-fluents`: accepted only if numbers are used for costs alone,
    /// which is known once the whole file has been read.
    pub(crate) numeric: Option<(Span, String)>,
}

impl Declared {
    /// True if `requirement` is declared (directly or through `:adl` /
    /// `:quantified-preconditions`).
    pub(crate) fn covers(&self, requirement: Requirement) -> bool {
        requirement == Requirement::Strips || self.list.iter().any(|(r, _)| *r == requirement)
    }

    fn push(&mut self, requirement: Requirement, span: Span) {
        if !self.covers_exactly(requirement) {
            self.list.push((requirement, span));
        }
    }

    fn covers_exactly(&self, requirement: Requirement) -> bool {
        self.list.iter().any(|(r, _)| *r == requirement)
    }
}

/// What `:adl` stands for.
const ADL: [Requirement; 7] = [
    Requirement::Strips,
    Requirement::Typing,
    Requirement::NegativePreconditions,
    Requirement::DisjunctivePreconditions,
    Requirement::Equality,
    Requirement::QuantifiedPreconditions,
    Requirement::ConditionalEffects,
];

/// Lowers the flags of one `(:requirements ...)` section into `declared`. Unsupported and
/// unknown flags are reported (each on its own, they cannot cascade); lowering continues.
pub(crate) fn lower_requirements(
    lw: &mut Lowerer,
    items: &[Sexpr],
    declared: &mut Declared,
) -> Lowered<()> {
    for item in items {
        let Some(word) = item.as_atom().filter(|w| w.starts_with(':')) else {
            return Err(expected(
                lw,
                item,
                "a requirement keyword such as `:strips`",
            ));
        };
        if let Some(requirement) = Requirement::from_keyword(word) {
            declared.push(requirement, item.span);
            let implied: &[Requirement] = match requirement {
                Requirement::Adl => &ADL,
                Requirement::QuantifiedPreconditions => &[
                    Requirement::ExistentialPreconditions,
                    Requirement::UniversalPreconditions,
                ],
                _ => &[],
            };
            for &r in implied {
                declared.push(r, item.span);
                if r == Requirement::QuantifiedPreconditions {
                    declared.push(Requirement::ExistentialPreconditions, item.span);
                    declared.push(Requirement::UniversalPreconditions, item.span);
                }
            }
        } else if matches!(word, ":fluents" | ":numeric-fluents") {
            if declared.numeric.is_none() {
                declared.numeric = Some((item.span, word.to_string()));
            }
        } else if UNSUPPORTED.contains(&word) {
            let d = lw.unsupported(item.span, word);
            lw.report(d);
        } else {
            let d = lw
                .error(item.span, format!("unknown requirement {word}"))
                .with_note(supported_note());
            lw.report(d);
        }
    }
    Ok(())
}

/// End-of-file requirement checks: a declared `:numeric-fluents` is an error if numbers were
/// used beyond action costs, else a warning; features used without their flag are warnings.
pub(crate) fn finish_requirements(lw: &mut Lowerer, declared: &Declared) {
    if let Some((span, word)) = &declared.numeric {
        if lw.numeric_fluent_uses > 0 {
            let d = lw
                .error(*span, format!("unsupported requirement {word}"))
                .with_note(supported_note());
            lw.report(d);
        } else {
            lw.warn(
                *span,
                format!("{word} is declared, but functions are only used as action costs; read as :action-costs"),
            );
        }
    }
    let features = std::mem::take(&mut lw.features);
    for (requirement, span, construct) in &features {
        let numeric_covers_costs =
            *requirement == Requirement::ActionCosts && declared.numeric.is_some();
        if !declared.covers(*requirement) && !numeric_covers_costs {
            lw.warn(
                *span,
                format!(
                    "{construct} used without declaring `{}` in `(:requirements ...)`",
                    requirement.keyword()
                ),
            );
        }
    }
    lw.features = features;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::sexpr::parse;
    use crate::pddl::source::SourceFile;

    fn lower(text: &str) -> (Lowerer, Declared) {
        let file = SourceFile::new("r.pddl", text);
        let sx = parse(&file).unwrap();
        let mut lw = Lowerer::new(&file);
        let mut declared = Declared::default();
        lower_requirements(&mut lw, sx[0].as_list().unwrap(), &mut declared).unwrap();
        (lw, declared)
    }

    #[test]
    fn adl_expands_to_its_parts_and_quantifiers() {
        let (lw, d) = lower("(:adl)");
        assert!(lw.diagnostics.is_empty());
        for r in [
            Requirement::Typing,
            Requirement::Equality,
            Requirement::ConditionalEffects,
            Requirement::ExistentialPreconditions,
            Requirement::UniversalPreconditions,
        ] {
            assert!(d.covers(r), "{r:?}");
        }
        assert!(!d.covers(Requirement::DerivedPredicates));
    }

    #[test]
    fn unsupported_and_unknown_flags_are_errors() {
        let (lw, _) = lower("(:durative-actions :typing :frobnicate)");
        assert_eq!(lw.diagnostics.len(), 2);
        assert_eq!(
            lw.diagnostics[0].message,
            "unsupported requirement :durative-actions"
        );
        assert_eq!(lw.diagnostics[1].message, "unknown requirement :frobnicate");
    }

    #[test]
    fn numeric_fluents_for_costs_only_are_a_warning() {
        let (mut lw, d) = lower("(:numeric-fluents)");
        finish_requirements(&mut lw, &d);
        assert!(!lw.has_errors());
        let (mut lw, d) = lower("(:fluents)");
        lw.numeric_fluent_uses = 1;
        finish_requirements(&mut lw, &d);
        assert_eq!(
            lw.diagnostics[0].message,
            "unsupported requirement :fluents"
        );
    }
}
