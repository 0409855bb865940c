//! Parallel IK over many targets, reproducible for a seed whatever the thread count.
//!
//! Each target (and each extra solution slot) gets its own generator, seeded from the
//! base seed and its index, so the result of target `i` never depends on which thread
//! solved it or on what was solved before.

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::ik::{IkError, IkFilter, IkSolution, IkSolver};

/// Mixes a base seed with an index (SplitMix64 finaliser on both), giving independent
/// streams for neighbouring indices.
pub fn derive_seed(base: u64, index: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    mix(base ^ mix(index))
}

/// Summary counts of a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IkBatchStats {
    /// Targets (or slots) attempted.
    pub requested: usize,
    /// Solved within tolerance and accepted by the filter.
    pub solved: usize,
}

impl IkBatchStats {
    /// Counts the successes in a batch result.
    pub fn of(results: &[Result<IkSolution, IkError>]) -> Self {
        IkBatchStats {
            requested: results.len(),
            solved: results.iter().filter(|r| r.is_ok()).count(),
        }
    }
}

impl IkSolver {
    /// Solves every target in parallel; target `i` uses the seed `derive_seed(seed, i)`.
    pub fn solve_batch(
        &self,
        targets: &[Isometry3<f64>],
        seed: u64,
        filter: &dyn IkFilter,
    ) -> Vec<Result<IkSolution, IkError>> {
        targets
            .par_iter()
            .enumerate()
            .map(|(i, target)| {
                let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, i as u64));
                self.solve_with(target, None, filter, &mut rng)
            })
            .collect()
    }

    /// Up to `per_target` independent solutions for each target (one seeded solve per
    /// slot, slot `k` of target `i` seeded with `derive_seed(derive_seed(seed, i), k)`),
    /// keeping the successful ones in slot order. Useful to offer a planner alternative
    /// arm configurations for one grasp.
    pub fn solve_batch_multi(
        &self,
        targets: &[Isometry3<f64>],
        per_target: usize,
        seed: u64,
        filter: &dyn IkFilter,
    ) -> Vec<Vec<IkSolution>> {
        let slots: Vec<(usize, usize)> = (0..targets.len())
            .flat_map(|i| (0..per_target).map(move |k| (i, k)))
            .collect();
        let solved: Vec<Option<IkSolution>> = slots
            .par_iter()
            .map(|&(i, k)| {
                let slot_seed = derive_seed(derive_seed(seed, i as u64), k as u64);
                let mut rng = ChaCha8Rng::seed_from_u64(slot_seed);
                self.solve_with(&targets[i], None, filter, &mut rng).ok()
            })
            .collect();
        let mut out: Vec<Vec<IkSolution>> = vec![Vec::new(); targets.len()];
        for ((i, _), solution) in slots.into_iter().zip(solved) {
            if let Some(solution) = solution {
                out[i].push(solution);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::derive_seed;

    #[test]
    fn derived_seeds_differ_per_index_and_base() {
        let seeds: Vec<u64> = (0..1000).map(|i| derive_seed(7, i)).collect();
        let mut unique = seeds.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), seeds.len());
        assert_ne!(derive_seed(7, 0), derive_seed(8, 0));
        assert_eq!(derive_seed(7, 3), seeds[3]);
    }
}
