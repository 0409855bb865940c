//! When two plans of a top-K enumeration count as the same plan.
//!
//! A task with observations (actions whose outcome the executor will report, such as a
//! camera capture) gives many plans that differ only in the order of the actions between two
//! observations: "move A, move B, look" and "move B, move A, look" are two plans, but one
//! observation strategy. Asked for K plans, an enumeration that tells them apart fills K
//! with reorderings of the cheapest strategy, and never reaches "move A, move B, move C,
//! then look" when three removals are needed. [`PlanIdentity::BetweenObservations`] counts
//! such plans once: two plans are the same when they observe the same things in the same
//! order, each observation preceded by the same actions (in any order), and end with the same
//! actions after the last one. The first plan found stands for the others.

use std::sync::Arc;

/// How a top-K enumeration tells plans apart.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum PlanIdentity {
    /// Two plans are different when their action sequences differ.
    #[default]
    Sequence,
    /// Plans that differ only in the order of the actions between two observations are one
    /// plan; `observing[a]` says whether ground action `a` observes. Where no plan can
    /// observe (no observing action lies on the bounded graph the plans are enumerated
    /// from, say once the target is located), plans are told apart by
    /// [`PlanIdentity::Sequence`]: their order is then all that differs, and refinement may
    /// need another one.
    BetweenObservations(Arc<[bool]>),
}

impl PlanIdentity {
    /// The observation flags when they change anything: some action observes.
    pub(crate) fn observing(&self) -> Option<&[bool]> {
        match self {
            PlanIdentity::Sequence => None,
            PlanIdentity::BetweenObservations(flags) => {
                flags.iter().any(|&o| o).then_some(&flags[..])
            }
        }
    }
}

/// The identity of a plan prefix under [`PlanIdentity::BetweenObservations`], kept
/// incrementally: an order-sensitive digest of the segments closed by observations so far and
/// an order-free digest of the actions since the last one.
///
/// Two prefixes that reach the same state with equal keys have the same completions, and
/// every completion gets the same key from either, so the enumeration keeps only the first.
/// Digests are 64-bit hashes; two different segment sequences agreeing on both (about one
/// chance in 2^128 per pair) would be counted as one plan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) struct SegmentKey {
    closed: u64,
    open: u64,
}

impl SegmentKey {
    /// The key after appending action `label`, an observation when `observes`.
    pub(crate) fn then(self, label: u32, observes: bool) -> SegmentKey {
        let h = mix(u64::from(label) ^ 0x9e37_79b9_7f4a_7c15);
        if observes {
            SegmentKey {
                closed: mix(self.closed.rotate_left(23)
                    ^ mix(self.open ^ 0x51af_d7ed_558c_cd1f)
                    ^ h),
                open: 0,
            }
        } else {
            // A sum is the same whatever the order of its terms.
            SegmentKey {
                closed: self.closed,
                open: self.open.wrapping_add(h),
            }
        }
    }
}

/// SplitMix64's finaliser: a bijective 64-bit mix.
fn mix(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(actions: &[(u32, bool)]) -> SegmentKey {
        actions
            .iter()
            .fold(SegmentKey::default(), |k, &(a, o)| k.then(a, o))
    }

    #[test]
    fn reorderings_between_observations_share_a_key() {
        let look = (9, true);
        assert_eq!(
            key(&[(1, false), (2, false), look, (3, false), (4, false)]),
            key(&[(2, false), (1, false), look, (4, false), (3, false)])
        );
    }

    #[test]
    fn moving_an_action_across_an_observation_changes_the_key() {
        let look = (9, true);
        assert_ne!(
            key(&[(1, false), look, (2, false)]),
            key(&[(1, false), (2, false), look])
        );
        assert_ne!(key(&[look, (1, false)]), key(&[(1, false), look]));
    }

    #[test]
    fn the_order_of_observations_counts() {
        assert_ne!(
            key(&[(7, true), (1, false), (8, true)]),
            key(&[(8, true), (1, false), (7, true)])
        );
    }

    #[test]
    fn repeated_actions_are_counted_not_merged() {
        assert_ne!(key(&[(1, false), (1, false)]), key(&[(1, false)]));
    }

    #[test]
    fn a_task_without_observations_keeps_sequence_identity() {
        let none = PlanIdentity::BetweenObservations(Arc::from(vec![false, false]));
        assert!(none.observing().is_none());
        let some = PlanIdentity::BetweenObservations(Arc::from(vec![false, true]));
        assert_eq!(some.observing(), Some(&[false, true][..]));
    }
}
