//! Stratification of derived predicates: the layer of each derived predicate such that
//! negated derived atoms in an axiom body come from strictly lower layers and positive ones
//! from the same or lower layers (the semantics of [`super::GroundTask::complete_derived`]).

use std::collections::VecDeque;

use crate::pddl::source::Location;

use super::error::GroundError;
use super::normalize::{NormalTask, PredKind};

/// The stratum of every predicate (0 for non-derived ones), numbered densely from 0.
pub(crate) fn stratify(task: &NormalTask) -> Result<Vec<u32>, GroundError> {
    let n = task.preds.len();
    let derived = |p: u32| task.pred_kind(p) == PredKind::Derived;
    let n_derived = task
        .preds
        .iter()
        .filter(|p| p.kind == PredKind::Derived)
        .count() as u32;
    // (head, dependency, strict) edges: head's stratum >= dependency's (+1 when strict).
    let mut edges: Vec<(u32, u32, bool)> = Vec::new();
    for rule in &task.axioms {
        for a in rule.body.pos.iter().filter(|a| derived(a.pred)) {
            edges.push((rule.head.pred, a.pred, false));
        }
        for a in rule.body.neg.iter().filter(|a| derived(a.pred)) {
            edges.push((rule.head.pred, a.pred, true));
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let mut stratum = vec![0u32; n];
    loop {
        let mut changed = false;
        for &(head, dep, strict) in &edges {
            let need = stratum.get(dep as usize).copied().unwrap_or(0) + u32::from(strict);
            if let Some(s) = stratum.get_mut(head as usize) {
                if *s < need {
                    *s = need;
                    changed = true;
                    if need > n_derived {
                        return Err(unstratifiable(task, head, &edges));
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
    // Dense numbering keeps the layer list free of empty layers.
    let mut used: Vec<u32> = (0..n as u32)
        .filter(|&p| derived(p))
        .filter_map(|p| stratum.get(p as usize).copied())
        .collect();
    used.sort_unstable();
    used.dedup();
    for s in stratum.iter_mut() {
        *s = used.binary_search(s).unwrap_or(0) as u32;
    }
    Ok(stratum)
}

/// The error for a negative cycle through `pred`: names a user predicate on the cycle.
fn unstratifiable(task: &NormalTask, pred: u32, edges: &[(u32, u32, bool)]) -> GroundError {
    let n = task.preds.len();
    let reach = |forward: bool| {
        let mut seen = vec![false; n];
        let mut queue = VecDeque::from([pred]);
        while let Some(p) = queue.pop_front() {
            for &(h, d, _) in edges {
                let (from, to) = if forward { (h, d) } else { (d, h) };
                if from == p && !seen.get(to as usize).copied().unwrap_or(true) {
                    if let Some(s) = seen.get_mut(to as usize) {
                        *s = true;
                    }
                    queue.push_back(to);
                }
            }
        }
        seen
    };
    let (down, up) = (reach(true), reach(false));
    let cycle: Vec<u32> = (0..n as u32)
        .filter(|&p| down.get(p as usize) == Some(&true) && up.get(p as usize) == Some(&true))
        .collect();
    let user_name = |p: u32| {
        task.preds.get(p as usize).map_or_else(String::new, |info| {
            info.owner.clone().unwrap_or_else(|| info.name.clone())
        })
    };
    let culprit = cycle
        .iter()
        .copied()
        .find(|&p| {
            task.preds
                .get(p as usize)
                .is_some_and(|i| i.origin.is_none())
        })
        .unwrap_or(pred);
    let mut names: Vec<String> = cycle.iter().map(|&p| user_name(p)).collect();
    names.sort();
    names.dedup();
    let span = task
        .axioms
        .iter()
        .find(|r| r.head.pred == culprit)
        .map(|r| r.head.span)
        .unwrap_or_default();
    GroundError::Unstratifiable {
        predicate: user_name(culprit),
        cycle: names
            .iter()
            .map(|s| format!("`{s}`"))
            .collect::<Vec<_>>()
            .join(", "),
        location: Location {
            file: task.domain_file.clone(),
            span,
        },
    }
}
