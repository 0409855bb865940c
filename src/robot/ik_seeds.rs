//! A library of restart seeds for IK: configurations spread over a chain's joint ranges,
//! each stored with the tip pose it reaches, so that a restart can begin where the tip
//! already stands near the target instead of at a uniform draw.
//!
//! In the first `mc` decision on the generated 15-occluder shelf, a third of the IK solves
//! needed more than the attempt from the current configuration, and those restarts (uniform
//! draws, 20 iterations each at most while pricing) took 85 % of the iterations. Starting
//! the next four attempts from library seeds whose tips stand near the target halves the
//! IK iterations of the whole decision (11 % of its instructions), with the same tuples
//! solved.
//!
//! Of the seeds near the target, those nearest the first attempt's start in joint space go
//! first: the evaluator's effort term is the joint distance to the nearest solution, and
//! restarts that begin near the start end near it. Ranked by tip nearness alone, the seeds
//! priced three pick-after-detect actions of that decision at 0.30, 0.33 and 0.29; ranked
//! this way at 0.14, 0.17 and 0.18 (uniform restarts: 0.15, 0.19 and 0.18).
//!
//! The library is a pure function of the chain (its joints, limits and tip), drawn from a
//! fixed generator, so every solver of the same chain shares one copy, built on first use.

use std::sync::{Arc, Mutex, PoisonError};

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::chain::KinematicChain;
use super::model::sample_in;

/// Seeds in a library: enough that the nearest tips lie within a few centimetres and tens
/// of degrees of a reachable target, few enough that a scan of them costs about two IK
/// iterations.
pub const LIBRARY_SIZE: usize = 512;

/// Metres that one radian of orientation difference weighs like, when ranking seeds by how
/// near their tip is to a target. Orientation errors take damped least squares longest to
/// remove, so they count heavily.
const METRES_PER_RADIAN: f64 = 1.0;

/// The generator's fixed seed: the library never depends on a run's seed.
const LIBRARY_SEED: u64 = 0x0069_6b5f_7365_6564;

/// Configurations of one chain with the tip poses they reach.
#[derive(Debug)]
pub struct IkSeedLibrary {
    dof: usize,
    configurations: Vec<f64>,
    positions: Vec<Vector3<f64>>,
    rotations: Vec<UnitQuaternion<f64>>,
}

impl IkSeedLibrary {
    /// `size` configurations drawn uniformly within `chain`'s limits from a fixed generator.
    pub fn of_chain(chain: &KinematicChain, size: usize) -> IkSeedLibrary {
        let mut rng = ChaCha8Rng::seed_from_u64(LIBRARY_SEED);
        let dof = chain.dof();
        let mut configurations = Vec::with_capacity(size * dof);
        let mut positions = Vec::with_capacity(size);
        let mut rotations = Vec::with_capacity(size);
        let mut q = vec![0.0; dof];
        for _ in 0..size {
            for (v, &(lo, hi)) in q.iter_mut().zip(chain.limits()) {
                *v = sample_in(&mut rng, lo, hi);
            }
            let tip = chain.pose_unchecked(&q);
            configurations.extend_from_slice(&q);
            positions.push(tip.translation.vector);
            rotations.push(tip.rotation);
        }
        IkSeedLibrary {
            dof,
            configurations,
            positions,
            rotations,
        }
    }

    /// The library of `chain` with [`LIBRARY_SIZE`] seeds, shared by every caller asking
    /// for the same chain (built by the first).
    pub fn shared(chain: &KinematicChain) -> Arc<IkSeedLibrary> {
        static LIBRARIES: Mutex<Vec<(KinematicChain, Arc<IkSeedLibrary>)>> = Mutex::new(Vec::new());
        let mut libraries = LIBRARIES.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((_, library)) = libraries.iter().find(|(c, _)| c == chain) {
            return Arc::clone(library);
        }
        let library = Arc::new(IkSeedLibrary::of_chain(chain, LIBRARY_SIZE));
        libraries.push((chain.clone(), Arc::clone(&library)));
        library
    }

    /// Number of seeds.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the library has no seeds.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Seed `index`'s chain configuration.
    pub fn configuration(&self, index: usize) -> Option<&[f64]> {
        self.configurations
            .get(index * self.dof..(index + 1) * self.dof)
    }

    /// The tip pose seed `index` reaches.
    pub fn tip(&self, index: usize) -> Option<Isometry3<f64>> {
        let position = self.positions.get(index)?;
        let rotation = self.rotations.get(index)?;
        Some(Isometry3::from_parts((*position).into(), *rotation))
    }

    /// The indices of the `count` seeds whose tips are nearest `target`, nearest first
    /// (ties by index). Nearness is the squared position distance plus the squared
    /// orientation angle weighted by [`METRES_PER_RADIAN`]; the angle enters through the
    /// quaternions' dot product, 4·(1 − |⟨a, b⟩|) ≈ θ²/2 for small θ, which keeps the scan
    /// free of trigonometry.
    pub fn nearest(&self, target: &Isometry3<f64>, count: usize) -> Vec<usize> {
        if count == 0 {
            return Vec::new();
        }
        let mut best: Vec<(f64, usize)> = Vec::with_capacity(count + 1);
        let p = target.translation.vector;
        let r = target.rotation.coords;
        let weight = 4.0 * METRES_PER_RADIAN * METRES_PER_RADIAN;
        for (i, (position, rotation)) in self.positions.iter().zip(&self.rotations).enumerate() {
            let dot = rotation.coords.dot(&r).abs().min(1.0);
            let score = (position - p).norm_squared() + weight * (1.0 - dot);
            if best.len() == count && best.last().is_some_and(|&(worst, _)| score >= worst) {
                continue;
            }
            let at = best.partition_point(|&(s, _)| s <= score);
            best.insert(at, (score, i));
            best.truncate(count);
        }
        best.into_iter().map(|(_, i)| i).collect()
    }

    /// The `count` seeds restarts for `target` begin from, in order: of the `2·count` whose
    /// tips stand [nearest](IkSeedLibrary::nearest) it, the `count` nearest `start` in joint
    /// space (each joint's difference divided by its range in `limits`), nearest first.
    pub fn restarts(
        &self,
        target: &Isometry3<f64>,
        start: &[f64],
        limits: &[(f64, f64)],
        count: usize,
    ) -> Vec<usize> {
        let mut keyed: Vec<(f64, usize)> = self
            .nearest(target, 2 * count)
            .into_iter()
            .map(|i| {
                let d = self
                    .configuration(i)
                    .map_or(f64::INFINITY, |c| range_distance_squared(c, start, limits));
                (d, i)
            })
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        keyed.truncate(count);
        keyed.into_iter().map(|(_, i)| i).collect()
    }
}

/// The squared joint-space distance [`IkSeedLibrary::restarts`] ranks by: each joint's
/// difference divided by its range (a degenerate range counts as `f64::EPSILON`).
fn range_distance_squared(a: &[f64], b: &[f64], limits: &[(f64, f64)]) -> f64 {
    a.iter()
        .zip(b)
        .zip(limits)
        .map(|((x, y), (lo, hi))| ((x - y) / (hi - lo).max(f64::EPSILON)).powi(2))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::RobotModel;
    use crate::robot::panda::PANDA_TCP_LINK;

    fn panda_chain() -> KinematicChain {
        let model = RobotModel::panda();
        let tcp = model.require_link(PANDA_TCP_LINK).unwrap();
        model.chain_to(tcp).unwrap()
    }

    #[test]
    fn every_seed_lies_within_the_limits_and_reaches_its_stored_tip() {
        let chain = panda_chain();
        let library = IkSeedLibrary::of_chain(&chain, 64);
        assert_eq!(library.len(), 64);
        for i in 0..library.len() {
            let q = library.configuration(i).unwrap();
            for (v, &(lo, hi)) in q.iter().zip(chain.limits()) {
                assert!((lo..=hi).contains(v));
            }
            let tip = library.tip(i).unwrap();
            let fk = chain.pose(q).unwrap();
            assert!((tip.translation.vector - fk.translation.vector).norm() < 1e-12);
            assert!(tip.rotation.angle_to(&fk.rotation) < 1e-9);
        }
        assert!(library.configuration(64).is_none());
    }

    #[test]
    fn nearest_ranks_exactly_as_a_full_sort_by_the_documented_score() {
        let chain = panda_chain();
        let library = IkSeedLibrary::of_chain(&chain, 200);
        let target = library.tip(17).unwrap();
        let nearest = library.nearest(&target, 5);
        assert_eq!(
            nearest.first(),
            Some(&17),
            "a seed's own tip is nearest to it"
        );
        let score = |i: usize| {
            let tip = library.tip(i).unwrap();
            let dot = tip
                .rotation
                .coords
                .dot(&target.rotation.coords)
                .abs()
                .min(1.0);
            (tip.translation.vector - target.translation.vector).norm_squared()
                + 4.0 * METRES_PER_RADIAN * METRES_PER_RADIAN * (1.0 - dot)
        };
        let mut all: Vec<usize> = (0..library.len()).collect();
        all.sort_by(|&a, &b| score(a).total_cmp(&score(b)).then(a.cmp(&b)));
        assert_eq!(nearest, all[..5].to_vec());
        assert!(library.nearest(&target, 0).is_empty());
        assert_eq!(library.nearest(&target, 1000).len(), library.len());
    }

    #[test]
    fn restarts_take_the_seeds_nearest_the_start_among_those_near_the_target() {
        let chain = panda_chain();
        let library = IkSeedLibrary::of_chain(&chain, 200);
        let target = library.tip(42).unwrap();
        let near = library.nearest(&target, 6);
        // Started exactly at the fourth-nearest seed, that seed goes first.
        let start = library.configuration(near[3]).unwrap().to_vec();
        let restarts = library.restarts(&target, &start, chain.limits(), 3);
        assert_eq!(restarts.len(), 3);
        assert_eq!(restarts[0], near[3]);
        assert!(restarts.iter().all(|i| near.contains(i)));
        let distance = |i: usize| {
            range_distance_squared(library.configuration(i).unwrap(), &start, chain.limits())
        };
        assert!(distance(restarts[1]) <= distance(restarts[2]));
        for i in near.iter().filter(|i| !restarts.contains(i)) {
            assert!(distance(*i) >= distance(restarts[2]));
        }
    }

    #[test]
    fn the_ranking_distance_divides_each_joint_by_its_range() {
        let limits = [(-1.0, 1.0), (0.0, 4.0), (2.0, 2.0)];
        // (0.5 / 2)² + (1 / 4)² + 0 (equal values on a degenerate range).
        let d = range_distance_squared(&[0.5, 3.0, 2.0], &[0.0, 2.0, 2.0], &limits);
        assert!((d - 0.125).abs() < 1e-15, "{d}");
        assert_eq!(
            range_distance_squared(&[0.3, 1.0], &[0.3, 1.0], &limits[..2]),
            0.0
        );
    }

    #[test]
    fn the_same_chain_shares_one_library_drawn_the_same_way_every_time() {
        let chain = panda_chain();
        let a = IkSeedLibrary::shared(&chain);
        let b = IkSeedLibrary::shared(&chain.clone());
        assert!(Arc::ptr_eq(&a, &b));
        let fresh = IkSeedLibrary::of_chain(&chain, LIBRARY_SIZE);
        assert_eq!(fresh.configurations, a.configurations);
    }
}
