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
//!
//! [`PlanIdentity::BeforeFirstObservation`] goes further, to what a replanning loop that
//! stops at the first observation executes: two plans are the same when they do the same
//! actions (in any order) before their first observation and make the same one; what they
//! would do after it is replanned from what it reveals. Where the target's grasp needs five
//! removals, "look, then remove A, B, C, D, E" and "look, then remove A, B, C, D, F" are one
//! strategy, which leaves room among K for "remove A, then look".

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
    /// Plans that do the same actions (in any order) before their first observation and make
    /// the same first observation are one plan; `observing` as for
    /// [`PlanIdentity::BetweenObservations`], and like it, plans are told apart by their
    /// sequences where none can observe.
    BeforeFirstObservation(Arc<[bool]>),
}

/// The observation flags an enumeration keys plans by, and whether only the first
/// observation's segment counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Observing<'a> {
    /// Per ground action: whether it observes.
    pub(crate) flags: &'a [bool],
    /// Whether the key stops changing after the first observation.
    pub(crate) first_only: bool,
}

impl PlanIdentity {
    /// The observation flags when they change anything: some action observes.
    pub(crate) fn observing(&self) -> Option<Observing<'_>> {
        let (flags, first_only) = match self {
            PlanIdentity::Sequence => return None,
            PlanIdentity::BetweenObservations(flags) => (flags, false),
            PlanIdentity::BeforeFirstObservation(flags) => (flags, true),
        };
        flags.iter().any(|&o| o).then_some(Observing {
            flags: &flags[..],
            first_only,
        })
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
    /// Set once an observation closed a segment under `first_only`: nothing after it counts.
    frozen: bool,
}

impl SegmentKey {
    /// The key after appending action `label`, an observation when `observes`; with
    /// `first_only`, the key after the first observation stays as it is.
    pub(crate) fn then(self, label: u32, observes: bool, first_only: bool) -> SegmentKey {
        if self.frozen {
            return self;
        }
        let h = mix(u64::from(label) ^ 0x9e37_79b9_7f4a_7c15);
        if observes {
            SegmentKey {
                closed: mix(self.closed.rotate_left(23)
                    ^ mix(self.open ^ 0x51af_d7ed_558c_cd1f)
                    ^ h),
                open: 0,
                frozen: first_only,
            }
        } else {
            // A sum is the same whatever the order of its terms.
            SegmentKey {
                closed: self.closed,
                open: self.open.wrapping_add(h),
                frozen: false,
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
            .fold(SegmentKey::default(), |k, &(a, o)| k.then(a, o, false))
    }

    fn first_key(actions: &[(u32, bool)]) -> SegmentKey {
        actions
            .iter()
            .fold(SegmentKey::default(), |k, &(a, o)| k.then(a, o, true))
    }

    #[test]
    fn only_what_comes_before_the_first_observation_counts_under_first_only() {
        let look = (9, true);
        assert_eq!(
            first_key(&[(1, false), (2, false), look, (3, false), (4, false)]),
            first_key(&[(2, false), (1, false), look, (5, false), (8, true)])
        );
        assert_ne!(
            first_key(&[(1, false), look, (2, false)]),
            first_key(&[look, (1, false), (2, false)])
        );
        assert_ne!(first_key(&[(7, true)]), first_key(&[(8, true)]));
        // Without first_only the tail still counts.
        assert_ne!(
            key(&[(1, false), look, (3, false)]),
            key(&[(1, false), look, (5, false)])
        );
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
        assert_eq!(
            some.observing(),
            Some(Observing {
                flags: &[false, true],
                first_only: false
            })
        );
        let first = PlanIdentity::BeforeFirstObservation(Arc::from(vec![true]));
        assert!(first.observing().is_some_and(|o| o.first_only));
        let none = PlanIdentity::BeforeFirstObservation(Arc::from(vec![false]));
        assert!(none.observing().is_none());
    }
}
