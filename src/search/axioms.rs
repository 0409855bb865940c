//! Derived atoms by counting: each axiom waits for its same-layer positive body atoms, so a
//! layer is evaluated in time linear in its rules instead of by repeated sweeps.
//! Produces exactly [`GroundTask::complete_derived`]'s result.

use crate::task::{GroundTask, StateBits};

const DISABLED: u32 = u32::MAX;

#[derive(Clone, Debug)]
struct Rule {
    head: u32,
    /// Literals over fluents and lower layers: fixed while the rule's layer is evaluated.
    fixed_pos: Vec<u32>,
    fixed_neg: Vec<u32>,
    /// Positive body atoms derived in the rule's own layer.
    waiting_on: u32,
}

#[derive(Clone, Debug)]
struct Layer {
    rules: std::ops::Range<usize>,
    /// `watch_start[i]..watch_start[i + 1]` indexes `watch` for the `i`-th head atom of the
    /// layer (`head_index` maps atoms to `i`).
    watch_start: Vec<u32>,
    watch: Vec<u32>,
}

/// Evaluates a task's axioms into a state in place.
#[derive(Clone, Debug)]
pub struct AxiomEvaluator {
    derived_mask: Vec<u64>,
    rules: Vec<Rule>,
    layers: Vec<Layer>,
    /// For each atom derived in some layer, its index among that layer's heads.
    head_index: Vec<u32>,
    counters: Vec<u32>,
    queue: Vec<u32>,
}

impl AxiomEvaluator {
    /// Compiles the axioms of `task` (atoms must be in range).
    pub fn new(task: &GroundTask) -> Self {
        let n = task.atoms.len();
        let mut derived_mask = vec![0u64; n.div_ceil(64)];
        for (i, a) in task.atoms.iter().enumerate() {
            if a.derived {
                derived_mask[i / 64] |= 1 << (i % 64);
            }
        }
        let mut layer_of = vec![u32::MAX; n];
        for (l, layer) in task.axiom_layers.iter().enumerate() {
            for ax in layer {
                let h = ax.head.index();
                if layer_of[h] == u32::MAX {
                    layer_of[h] = l as u32;
                }
            }
        }
        let mut head_index = vec![u32::MAX; n];
        let mut rules = Vec::new();
        let mut layers = Vec::new();
        for (l, layer) in task.axiom_layers.iter().enumerate() {
            let mut heads = 0u32;
            for ax in layer {
                let h = ax.head.index();
                if layer_of[h] == l as u32 && head_index[h] == u32::MAX {
                    head_index[h] = heads;
                    heads += 1;
                }
            }
            let first = rules.len();
            let mut watched: Vec<(u32, u32)> = Vec::new();
            for ax in layer {
                let mut same: Vec<u32> = ax
                    .body
                    .pos
                    .iter()
                    .filter(|a| layer_of[a.index()] == l as u32)
                    .map(|a| a.0)
                    .collect();
                same.sort_unstable();
                same.dedup();
                let r = rules.len() as u32;
                for &a in &same {
                    watched.push((head_index[a as usize], r));
                }
                rules.push(Rule {
                    head: ax.head.0,
                    fixed_pos: ax
                        .body
                        .pos
                        .iter()
                        .filter(|a| layer_of[a.index()] != l as u32)
                        .map(|a| a.0)
                        .collect(),
                    fixed_neg: ax.body.neg.iter().map(|a| a.0).collect(),
                    waiting_on: same.len() as u32,
                });
            }
            let mut watch_start = vec![0u32; heads as usize + 1];
            for &(h, _) in &watched {
                watch_start[h as usize + 1] += 1;
            }
            for i in 0..heads as usize {
                watch_start[i + 1] += watch_start[i];
            }
            let mut fill = watch_start.clone();
            let mut watch = vec![0u32; watched.len()];
            for &(h, r) in &watched {
                watch[fill[h as usize] as usize] = r;
                fill[h as usize] += 1;
            }
            layers.push(Layer {
                rules: first..rules.len(),
                watch_start,
                watch,
            });
        }
        AxiomEvaluator {
            derived_mask,
            counters: vec![0; rules.len()],
            rules,
            layers,
            head_index,
            queue: Vec::new(),
        }
    }

    /// True when the task has axioms to evaluate.
    pub fn is_empty(&self) -> bool {
        self.rules.is_empty()
    }

    /// Recomputes the derived atoms of `state` from its fluents.
    pub fn complete(&mut self, state: &mut StateBits) {
        if self.rules.is_empty() {
            return;
        }
        for (w, m) in state.words_mut().iter_mut().zip(&self.derived_mask) {
            *w &= !m;
        }
        for layer in &self.layers {
            self.queue.clear();
            for r in layer.rules.clone() {
                let rule = &self.rules[r];
                let fixed = rule.fixed_pos.iter().all(|&a| state.contains(a as usize))
                    && rule.fixed_neg.iter().all(|&a| !state.contains(a as usize));
                if !fixed {
                    self.counters[r] = DISABLED;
                } else {
                    self.counters[r] = rule.waiting_on;
                    if rule.waiting_on == 0 && !state.contains(rule.head as usize) {
                        state.insert(rule.head as usize);
                        self.queue.push(rule.head);
                    }
                }
            }
            while let Some(h) = self.queue.pop() {
                let i = self.head_index[h as usize] as usize;
                let (Some(&lo), Some(&hi)) =
                    (layer.watch_start.get(i), layer.watch_start.get(i + 1))
                else {
                    continue;
                };
                for &r in &layer.watch[lo as usize..hi as usize] {
                    let c = &mut self.counters[r as usize];
                    if *c == DISABLED || *c == 0 {
                        continue;
                    }
                    *c -= 1;
                    if *c == 0 {
                        let head = self.rules[r as usize].head as usize;
                        if !state.contains(head) {
                            state.insert(head);
                            self.queue.push(head as u32);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::search::test_tasks::TaskBuilder;
    use crate::task::Conjunction;

    #[test]
    fn matches_naive_evaluation_on_random_stratified_axioms() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let mut b = TaskBuilder::new();
            let fluents: Vec<_> = (0..6).map(|i| b.atom(&format!("f{i}"))).collect();
            let layer0: Vec<_> = (0..4).map(|i| b.derived(&format!("d{i}"))).collect();
            let layer1: Vec<_> = (0..3).map(|i| b.derived(&format!("e{i}"))).collect();
            for _ in 0..10 {
                // Layer 0: positive fluents, negated fluents, positive layer-0 atoms.
                let head = layer0[rng.random_range(0..4)];
                let pos = vec![
                    fluents[rng.random_range(0..6)],
                    layer0[rng.random_range(0..4)],
                ];
                let neg = vec![fluents[rng.random_range(0..6)]];
                b.axiom(0, head, Conjunction { pos, neg });
            }
            for _ in 0..6 {
                // Layer 1 may negate layer-0 atoms and chain on layer-1 atoms.
                let head = layer1[rng.random_range(0..3)];
                let pos = vec![layer1[rng.random_range(0..3)]];
                let neg = vec![layer0[rng.random_range(0..4)]];
                b.axiom(1, head, Conjunction { pos, neg });
                b.axiom(
                    1,
                    head,
                    Conjunction {
                        pos: vec![fluents[rng.random_range(0..6)]],
                        neg: vec![],
                    },
                );
            }
            let task = b.build();
            let mut eval = AxiomEvaluator::new(&task);
            for _ in 0..8 {
                let mut s = StateBits::new(task.atoms.len());
                for i in 0..task.atoms.len() {
                    if rng.random_bool(0.5) {
                        s.insert(i);
                    }
                }
                let mut naive = s.clone();
                task.complete_derived(&mut naive);
                eval.complete(&mut s);
                assert_eq!(s, naive);
            }
        }
    }
}
