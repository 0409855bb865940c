//! PDDLStream's habit of leaving static facts undeclared: a predicate that a stream file or
//! the problem uses but the domain does not declare (`Graspable`, `Conf`, `Region`...) comes
//! from the problem's initial state and the streams' certified facts, so it is declared
//! implicitly, untyped, with the arity of its first use.
//!
//! Only files bound to a stream file get this: a plain PDDL problem that uses an undeclared
//! predicate is far more likely to hold a typo, and stays an error there.

use std::collections::HashMap;
use std::sync::Arc;

use crate::pddl::ast::{
    Atom, Domain, Name, Parameter, PredicateDecl, Problem, StreamFile, TypeRef,
};
use crate::pddl::diagnostic::{Diagnostic, Diagnostics};
use crate::pddl::source::SourceFile;

/// The first use of an undeclared predicate.
struct FirstUse<'a> {
    atom: &'a Atom,
    file: &'a Arc<SourceFile>,
}

/// Declares in `domain` every predicate that `streams` or `problem`'s initial state use but
/// the domain does not declare, untyped, with the arity of its first use (stream files in
/// order, then the problem). Returns one warning per implicit declaration, at its first use.
///
/// Errors: a later use with another arity than the first (both positions named). Predicates
/// the domain declares are left to the usual checks, so calling this twice is harmless.
pub fn declare_implicit_predicates(
    domain: &mut Domain,
    streams: &[&StreamFile],
    problem: Option<&Problem>,
) -> Result<Vec<Diagnostic>, Diagnostics> {
    let mut uses: Vec<(&Atom, &Arc<SourceFile>)> = Vec::new();
    for file in streams {
        uses.extend(stream_atoms(file).into_iter().map(|a| (a, &file.file)));
    }
    if let Some(problem) = problem {
        uses.extend(problem.init.iter().map(|a| (a, &problem.file)));
    }
    let declared: std::collections::HashSet<&str> =
        domain.predicates.iter().map(|p| p.name.as_str()).collect();
    let mut first: HashMap<&str, FirstUse<'_>> = HashMap::new();
    let mut order: Vec<&str> = Vec::new();
    let mut errors = Vec::new();
    for (atom, file) in uses {
        let name = atom.predicate.as_str();
        if declared.contains(name) {
            continue;
        }
        match first.get(name) {
            None => {
                first.insert(name, FirstUse { atom, file });
                order.push(name);
            }
            Some(seen) if seen.atom.args.len() != atom.args.len() => {
                let mut d = Diagnostic::error(
                    file,
                    atom.span,
                    format!(
                        "wrong number of arguments for `{}`: expected {}, found {}",
                        atom.predicate.text,
                        arguments(seen.atom.args.len()),
                        atom.args.len()
                    ),
                );
                d.notes.push(format!(
                    "`{}` is not declared in domain `{}`; its first use, at {}, declared it implicitly",
                    atom.predicate.text,
                    domain.name.text,
                    position(seen.file, seen.atom)
                ));
                errors.push(d);
            }
            Some(_) => {}
        }
    }
    if !errors.is_empty() {
        return Err(Diagnostics(errors));
    }
    let mut warnings = Vec::new();
    for name in order {
        let seen = &first[name];
        let atom = seen.atom;
        let mut d = Diagnostic::warning(
            seen.file,
            atom.predicate.span,
            format!(
                "predicate `{}` is not declared in domain `{}`: declared implicitly, untyped, with {}",
                atom.predicate.text,
                domain.name.text,
                arguments(atom.args.len())
            ),
        );
        d.notes.push(
            "PDDLStream takes static facts from the problem and the streams' certified facts; \
             declare it in the domain's `(:predicates ...)` to check its argument types"
                .into(),
        );
        warnings.push(d);
        let params = (1..=atom.args.len())
            .map(|i| Parameter {
                var: Name::new(format!("?x{i}"), atom.span),
                ty: TypeRef::Object,
            })
            .collect();
        domain.predicates.push(PredicateDecl {
            name: Name::new(name, atom.predicate.span),
            params,
            span: atom.span,
            implicit_at: Some(position(seen.file, atom)),
        });
    }
    Ok(warnings)
}

/// Every atom of a stream file, test predicates' heads included, in the file's order.
fn stream_atoms(file: &StreamFile) -> Vec<&Atom> {
    let mut atoms = super::check::fact_atoms(file);
    atoms.extend(file.predicates.iter().map(|p| &p.head));
    atoms.sort_by_key(|a| a.span.start);
    atoms
}

fn position(file: &SourceFile, atom: &Atom) -> String {
    format!("{}:{}", file.name(), file.line_col(atom.span.start))
}

fn arguments(n: usize) -> String {
    if n == 1 {
        "1 argument".into()
    } else {
        format!("{n} arguments")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::{lower_domain, lower_problem, lower_stream};

    const DOMAIN: &str = "(define (domain d) (:requirements :strips)
  (:predicates (at ?o ?p) (holding ?o))
  (:action pick :parameters (?o ?p) :precondition (at ?o ?p) :effect (holding ?o)))";

    fn domain() -> Domain {
        lower_domain(&SourceFile::new("d.pddl", DOMAIN)).unwrap().0
    }

    fn streams(text: &str) -> StreamFile {
        lower_stream(&SourceFile::new("s.pddl", text)).unwrap().0
    }

    #[test]
    fn undeclared_stream_facts_are_declared_at_their_first_use() {
        let mut d = domain();
        let s = streams(
            "(define (stream s)
  (:stream sample-pose :inputs (?o) :domain (Graspable ?o) :outputs (?p)
   :certified (and (Pose ?o ?p) (at ?o ?p))))",
        );
        let warnings = declare_implicit_predicates(&mut d, &[&s], None).unwrap();
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert_eq!(warnings[0].line_col(), (2, 46));
        assert!(
            warnings[0].message.contains("`graspable`"),
            "{}",
            warnings[0]
        );
        let pose = d.predicates.iter().find(|p| p.name.text == "pose").unwrap();
        assert_eq!(pose.params.len(), 2);
        assert_eq!(pose.implicit_at.as_deref(), Some("s.pddl:3:20"));
        assert!(crate::pddl::check_streams(&d, &s).is_ok());
        // Declared ones are left alone: a second call declares nothing more.
        assert!(
            declare_implicit_predicates(&mut d, &[&s], None)
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn problem_facts_are_declared_after_the_stream_files() {
        let mut d = domain();
        let s = streams(
            "(define (stream s) (:stream st :inputs (?o) :domain (Block ?o) :outputs (?p) :certified (at ?o ?p)))",
        );
        let p = lower_problem(&SourceFile::new(
            "p.pddl",
            "(define (problem p) (:domain d) (:objects b) (:init (Block b) (Region b)) (:goal (holding b)))",
        ))
        .unwrap()
        .0;
        let warnings = declare_implicit_predicates(&mut d, &[&s], Some(&p)).unwrap();
        let names: Vec<_> = warnings
            .iter()
            .map(|w| w.location.file.name().to_string())
            .collect();
        assert_eq!(names, ["s.pddl", "p.pddl"]);
        assert!(crate::pddl::check_problem(&d, &p).is_ok());
    }

    #[test]
    fn conflicting_arities_of_an_undeclared_predicate_name_both_uses() {
        let mut d = domain();
        let s = streams(
            "(define (stream s)
  (:stream a :inputs (?o) :domain (Conf ?o) :outputs (?p) :certified (Conf ?o ?p)))",
        );
        let err = declare_implicit_predicates(&mut d, &[&s], None).unwrap_err();
        assert_eq!(err.0.len(), 1);
        assert_eq!(err.0[0].line_col(), (2, 70));
        assert!(
            err.0[0].message.contains("expected 1 argument, found 2"),
            "{}",
            err.0[0]
        );
        assert!(
            err.0[0].notes[0].contains("s.pddl:2:35"),
            "{:?}",
            err.0[0].notes
        );
    }

    #[test]
    fn a_use_that_misfits_the_domain_declaration_is_still_an_error() {
        let mut d = domain();
        let s = streams(
            "(define (stream s) (:stream a :inputs (?o) :domain (holding ?o ?o) :outputs (?p) :certified (at ?o ?p)))",
        );
        assert!(
            declare_implicit_predicates(&mut d, &[&s], None)
                .unwrap()
                .is_empty()
        );
        assert!(crate::pddl::check_streams(&d, &s).is_err());
    }
}
