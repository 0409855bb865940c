//! Search-node priority keys over `f64` costs (costs are finite and non-negative, compared with
//! `total_cmp`).

use std::cmp::Ordering;

/// Tolerance for comparing accumulated costs against a bound: costs are sums of action
/// costs, so a bound equal to a plan's cost must admit the plan despite rounding.
pub(crate) const COST_EPSILON: f64 = 1e-9;

/// True when `value` does not exceed `bound` (up to [`COST_EPSILON`], relative for large costs).
#[inline]
pub(crate) fn within(value: f64, bound: f64) -> bool {
    value <= bound + COST_EPSILON * bound.abs().max(1.0)
}

/// A search-node entry popped smallest `f` first, then largest `g` (deeper nodes first, which
/// finishes plans before widening), then smallest `id` (determinism).
#[derive(Clone, Copy, Debug)]
pub(crate) struct NodeEntry {
    /// Priority: cost so far plus estimate.
    pub f: f64,
    /// Cost so far.
    pub g: f64,
    /// The node (a state or a prefix).
    pub id: u32,
}

impl PartialEq for NodeEntry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for NodeEntry {}

impl PartialOrd for NodeEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for NodeEntry {
    // BinaryHeap is a max-heap: "greater" pops first.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&other.g))
            .then_with(|| other.id.cmp(&self.id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BinaryHeap;

    #[test]
    fn node_entries_pop_lowest_f_then_deepest() {
        let mut heap = BinaryHeap::new();
        heap.push(NodeEntry {
            f: 3.0,
            g: 1.0,
            id: 0,
        });
        heap.push(NodeEntry {
            f: 2.0,
            g: 0.0,
            id: 1,
        });
        heap.push(NodeEntry {
            f: 2.0,
            g: 2.0,
            id: 2,
        });
        heap.push(NodeEntry {
            f: 2.0,
            g: 2.0,
            id: 3,
        });
        let order: Vec<u32> = std::iter::from_fn(|| heap.pop().map(|e| e.id)).collect();
        assert_eq!(order, vec![2, 3, 1, 0]);
    }

    #[test]
    fn bound_admits_rounding_noise_only() {
        assert!(within(0.1 + 0.2, 0.3));
        assert!(!within(0.31, 0.3));
        assert!(within(169009.0, 169009.0));
    }
}
