//! Fuzz target: any bytes through kind detection and domain, problem and stream lowering,
//! binding what lowers to a fixed domain. Lowering must never panic.
#![no_main]

use std::sync::OnceLock;

use imagine_tamp::pddl::ast::Domain;
use imagine_tamp::pddl::sexpr::source_from_bytes;
use imagine_tamp::pddl::{
    SourceFile, check_problem, check_streams, detect_kind, lower_domain, lower_problem,
    lower_stream,
};
use libfuzzer_sys::fuzz_target;

/// A small typed domain that fuzzed problems and stream files are checked against.
fn domain() -> Option<&'static Domain> {
    static DOMAIN: OnceLock<Option<Domain>> = OnceLock::new();
    DOMAIN
        .get_or_init(|| {
            let text = "(define (domain d) (:requirements :strips :typing :action-costs)
  (:types block place) (:constants table - place)
  (:predicates (on ?x - block ?y - block) (at ?x - block ?p - place) (clear ?x - block))
  (:functions (total-cost) - number (dist ?a ?b - place) - number)
  (:action move :parameters (?x - block ?a ?b - place)
    :precondition (and (at ?x ?a) (clear ?x))
    :effect (and (at ?x ?b) (not (at ?x ?a)) (increase (total-cost) (dist ?a ?b)))))";
            lower_domain(&SourceFile::new("d.pddl", text))
                .ok()
                .map(|(d, _)| d)
        })
        .as_ref()
}

fuzz_target!(|data: &[u8]| {
    let Ok(file) = source_from_bytes("fuzz.pddl", data.to_vec()) else {
        return;
    };
    let _ = detect_kind(&file).map(|k| k.word());
    if let Err(e) = lower_domain(&file) {
        let _ = e.to_string();
    }
    if let Ok((problem, _)) = lower_problem(&file)
        && let Some(d) = domain()
    {
        let _ = check_problem(d, &problem).map_err(|e| e.to_string());
    }
    if let Ok((streams, _)) = lower_stream(&file)
        && let Some(d) = domain()
    {
        let _ = check_streams(d, &streams);
    }
});
