//! A min-priority queue of facts keyed by integer cost, for Dijkstra-style relaxed
//! explorations: buckets when costs are small (unit-cost tasks), a binary heap otherwise.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Largest operator cost for which buckets are used: beyond it the bucket array would
/// mostly be empty.
pub(crate) const MAX_BUCKET_COST: u64 = 100;

/// Facts by cost. Pushes may come in any order; pops return the smallest cost first.
#[derive(Debug)]
pub(crate) enum CostQueue {
    /// `buckets[c]` holds the facts pushed at cost `c`; `current` is at or below the
    /// smallest non-empty bucket.
    Buckets {
        /// One list per cost.
        buckets: Vec<Vec<u32>>,
        /// Lower bound on the smallest non-empty bucket.
        current: usize,
        /// Entries held.
        len: usize,
    },
    /// (cost, fact), smallest first.
    Heap(BinaryHeap<Reverse<(u64, u32)>>),
}

impl CostQueue {
    /// A queue suited to operator costs of at most `max_op_cost`.
    pub(crate) fn for_max_cost(max_op_cost: u64) -> Self {
        if max_op_cost <= MAX_BUCKET_COST {
            CostQueue::Buckets {
                buckets: Vec::new(),
                current: 0,
                len: 0,
            }
        } else {
            CostQueue::Heap(BinaryHeap::new())
        }
    }

    /// Removes every entry.
    #[inline]
    pub(crate) fn clear(&mut self) {
        match self {
            CostQueue::Buckets {
                buckets,
                current,
                len,
            } => {
                if *len > 0 {
                    for b in buckets.iter_mut().skip(*current) {
                        b.clear();
                    }
                }
                *current = 0;
                *len = 0;
            }
            CostQueue::Heap(h) => h.clear(),
        }
    }

    /// Adds `fact` at `cost`.
    #[inline]
    pub(crate) fn push(&mut self, cost: u64, fact: u32) {
        match self {
            CostQueue::Buckets {
                buckets,
                current,
                len,
            } => {
                let c = cost as usize;
                if c >= buckets.len() {
                    buckets.resize_with(c + 1, Vec::new);
                }
                buckets[c].push(fact);
                if c < *current {
                    *current = c;
                }
                *len += 1;
            }
            CostQueue::Heap(h) => h.push(Reverse((cost, fact))),
        }
    }

    /// The entry of smallest cost.
    #[inline]
    pub(crate) fn pop(&mut self) -> Option<(u64, u32)> {
        match self {
            CostQueue::Buckets {
                buckets,
                current,
                len,
            } => {
                if *len == 0 {
                    return None;
                }
                while let Some(b) = buckets.get_mut(*current) {
                    if let Some(f) = b.pop() {
                        *len -= 1;
                        return Some((*current as u64, f));
                    }
                    *current += 1;
                }
                *len = 0;
                None
            }
            CostQueue::Heap(h) => h.pop().map(|Reverse(e)| e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drain(q: &mut CostQueue) -> Vec<u64> {
        std::iter::from_fn(|| q.pop().map(|(c, _)| c)).collect()
    }

    #[test]
    fn both_kinds_pop_in_cost_order() {
        for max in [1, 1000] {
            let mut q = CostQueue::for_max_cost(max);
            for (c, f) in [(5, 0), (2, 1), (9, 2), (2, 3), (0, 4)] {
                q.push(c, f);
            }
            assert_eq!(q.pop(), Some((0, 4)));
            // A push below the last pop (incremental seeding) is still found first.
            q.push(1, 5);
            assert_eq!(drain(&mut q), vec![1, 2, 2, 5, 9]);
            q.push(3, 0);
            q.clear();
            assert_eq!(q.pop(), None);
        }
    }
}
