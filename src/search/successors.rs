//! Successor generation: actions indexed by one positive precondition atom, so a state only
//! looks at actions whose index atom it contains.

use super::axioms::AxiomEvaluator;
use crate::task::{ActionId, GroundAction, GroundTask, StateBits};

/// Finds the actions applicable in a state without scanning every action.
#[derive(Debug, Clone)]
pub struct SuccessorGenerator {
    /// `bucket_start[a]..bucket_start[a + 1]` indexes `bucket_actions` for atom `a`.
    bucket_start: Vec<u32>,
    bucket_actions: Vec<ActionId>,
    /// Actions without a positive precondition: checked in every state.
    unconditional: Vec<ActionId>,
    /// `mask_start[a]..mask_start[a + 1]` indexes `masks` for action `a`.
    mask_start: Vec<u32>,
    /// Preconditions as `(word, bits that must be set, bits that must be clear)`: one
    /// test per state word instead of one per literal.
    masks: Vec<(u32, u64, u64)>,
}

impl SuccessorGenerator {
    /// Indexes the actions of `task` (atoms must be in range; see `validate`).
    pub fn new(task: &GroundTask) -> Self {
        let n = task.atoms.len();
        // Index each action under its precondition atom that occurs in the fewest
        // preconditions: specific atoms (`on a b`) are rarely true, shared ones
        // (`handempty`) usually are.
        let mut occurrences = vec![0u32; n];
        for action in &task.actions {
            for a in &action.precondition.pos {
                occurrences[a.index()] += 1;
            }
        }
        let mut key: Vec<Option<usize>> = Vec::with_capacity(task.actions.len());
        let mut counts = vec![0u32; n + 1];
        let mut unconditional = Vec::new();
        for (i, action) in task.actions.iter().enumerate() {
            let k = action
                .precondition
                .pos
                .iter()
                .map(|a| a.index())
                .min_by_key(|&a| (occurrences[a], a));
            match k {
                Some(a) => counts[a + 1] += 1,
                None => unconditional.push(ActionId(i as u32)),
            }
            key.push(k);
        }
        for a in 0..n {
            counts[a + 1] += counts[a];
        }
        let bucket_start = counts.clone();
        let mut fill = counts;
        let mut bucket_actions = vec![ActionId(0); bucket_start[n] as usize];
        for (i, k) in key.iter().enumerate() {
            if let Some(a) = *k {
                bucket_actions[fill[a] as usize] = ActionId(i as u32);
                fill[a] += 1;
            }
        }
        let mut mask_start = Vec::with_capacity(task.actions.len() + 1);
        let mut masks: Vec<(u32, u64, u64)> = Vec::new();
        mask_start.push(0);
        for action in &task.actions {
            let first = masks.len();
            let mut add = |atom: usize, clear: bool| {
                let word = (atom / 64) as u32;
                let bit = 1u64 << (atom % 64);
                let slot = match masks[first..].iter().position(|m| m.0 == word) {
                    Some(p) => first + p,
                    None => {
                        masks.push((word, 0, 0));
                        masks.len() - 1
                    }
                };
                if clear {
                    masks[slot].2 |= bit;
                } else {
                    masks[slot].1 |= bit;
                }
            };
            for a in &action.precondition.pos {
                add(a.index(), false);
            }
            for a in &action.precondition.neg {
                add(a.index(), true);
            }
            mask_start.push(masks.len() as u32);
        }
        SuccessorGenerator {
            bucket_start,
            bucket_actions,
            unconditional,
            mask_start,
            masks,
        }
    }

    /// True when action `id`'s precondition holds in `words`.
    #[inline]
    fn holds(&self, id: ActionId, words: &[u64]) -> bool {
        let i = id.index();
        let (Some(&lo), Some(&hi)) = (self.mask_start.get(i), self.mask_start.get(i + 1)) else {
            return false;
        };
        self.masks[lo as usize..hi as usize]
            .iter()
            .all(|&(w, set, clear)| {
                words
                    .get(w as usize)
                    .is_some_and(|&x| x & set == set && x & clear == 0)
            })
    }

    /// Appends the actions applicable in `state` (derived atoms completed) to `out`, in
    /// ascending action order. `task` must be the task the generator was built for.
    pub fn applicable(&self, _task: &GroundTask, state: &StateBits, out: &mut Vec<ActionId>) {
        let start = out.len();
        let words = state.words();
        for atom in state.iter() {
            let (Some(&lo), Some(&hi)) =
                (self.bucket_start.get(atom), self.bucket_start.get(atom + 1))
            else {
                continue;
            };
            for &id in &self.bucket_actions[lo as usize..hi as usize] {
                if self.holds(id, words) {
                    out.push(id);
                }
            }
        }
        for &id in &self.unconditional {
            if self.holds(id, words) {
                out.push(id);
            }
        }
        out[start..].sort_unstable();
    }
}

/// Writes the successor of `state` under `action` into `next` (same width), derived atoms
/// completed by `axioms`. Equivalent to [`GroundTask::apply`] without allocating.
pub fn apply_into(
    axioms: &mut AxiomEvaluator,
    action: &GroundAction,
    state: &StateBits,
    next: &mut StateBits,
) {
    next.words_mut().copy_from_slice(state.words());
    // Conditions are read in the old state; every delete happens before any add.
    for e in &action.effects {
        if e.condition.holds(state) {
            for a in &e.del {
                next.remove(a.index());
            }
        }
    }
    for e in &action.effects {
        if e.condition.holds(state) {
            for a in &e.add {
                next.insert(a.index());
            }
        }
    }
    axioms.complete(next);
}

/// The cost search charges for `action`: its cost in a task with costs, 1 otherwise.
#[inline]
pub fn action_cost(task: &GroundTask, action: &GroundAction) -> f64 {
    if task.has_costs { action.cost } else { 1.0 }
}
