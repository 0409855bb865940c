//! The A* open list: smallest `f` first, then largest `g` (deeper first). Tasks whose
//! action costs are all 0 or 1 (every unit-cost task) have small integer `f` and `g`, so
//! nested buckets replace the binary heap there: pushes and pops in constant time.

use std::collections::BinaryHeap;

use super::queue::NodeEntry;

/// Open nodes, by priority.
#[derive(Debug)]
pub(crate) enum OpenList {
    /// Any costs: ties on `f` and `g` broken by the smaller id.
    Heap(BinaryHeap<NodeEntry>),
    /// 0/1 costs: `layers[f].by_g[g]` holds the ids pushed with that `f` and `g`; ties on
    /// both are broken by the latest push.
    Buckets(Buckets),
}

/// Buckets by integer `f`, then `g`.
#[derive(Debug, Default)]
pub(crate) struct Buckets {
    layers: Vec<Layer>,
    /// No non-empty layer lies below it.
    min_f: usize,
    len: usize,
}

#[derive(Debug, Default)]
struct Layer {
    by_g: Vec<Vec<u32>>,
    /// No non-empty `g` bucket of this layer lies above it.
    max_g: usize,
    len: usize,
}

impl OpenList {
    /// An open list for a task whose action costs are all 0 or 1 when `unit_costs`, and
    /// whose heuristic values are integers then.
    pub(crate) fn new(unit_costs: bool) -> Self {
        if unit_costs {
            OpenList::Buckets(Buckets::default())
        } else {
            OpenList::Heap(BinaryHeap::new())
        }
    }

    /// Bytes allocated for the entries (buckets: their ids and bucket vectors).
    pub(crate) fn memory_bytes(&self) -> usize {
        match self {
            OpenList::Heap(h) => h.capacity() * std::mem::size_of::<NodeEntry>(),
            OpenList::Buckets(b) => b
                .layers
                .iter()
                .map(|l| {
                    l.by_g.capacity() * std::mem::size_of::<Vec<u32>>()
                        + l.by_g.iter().map(|v| v.capacity() * 4).sum::<usize>()
                })
                .sum(),
        }
    }

    /// Adds an entry.
    #[inline]
    pub(crate) fn push(&mut self, entry: NodeEntry) {
        match self {
            OpenList::Heap(h) => h.push(entry),
            OpenList::Buckets(b) => {
                debug_assert!(entry.f.fract() == 0.0 && entry.g.fract() == 0.0);
                let f = entry.f as usize;
                let g = entry.g as usize;
                if f >= b.layers.len() {
                    b.layers.resize_with(f + 1, Layer::default);
                }
                let layer = &mut b.layers[f];
                if g >= layer.by_g.len() {
                    layer.by_g.resize_with(g + 1, Vec::new);
                }
                layer.by_g[g].push(entry.id);
                layer.max_g = layer.max_g.max(g);
                layer.len += 1;
                b.min_f = b.min_f.min(f);
                b.len += 1;
            }
        }
    }

    /// The entry that [`Self::pop`] would return.
    #[inline]
    pub(crate) fn peek(&mut self) -> Option<NodeEntry> {
        match self {
            OpenList::Heap(h) => h.peek().copied(),
            OpenList::Buckets(b) => {
                let (f, g) = b.settle()?;
                let id = *b.layers[f].by_g[g].last()?;
                Some(NodeEntry {
                    f: f as f64,
                    g: g as f64,
                    id,
                })
            }
        }
    }

    /// Removes and returns the entry of smallest `f`, largest `g`.
    #[inline]
    pub(crate) fn pop(&mut self) -> Option<NodeEntry> {
        match self {
            OpenList::Heap(h) => h.pop(),
            OpenList::Buckets(b) => {
                let (f, g) = b.settle()?;
                let layer = &mut b.layers[f];
                let id = layer.by_g[g].pop()?;
                layer.len -= 1;
                b.len -= 1;
                Some(NodeEntry {
                    f: f as f64,
                    g: g as f64,
                    id,
                })
            }
        }
    }
}

impl Buckets {
    /// Moves the cursors to the first non-empty bucket and returns its `(f, g)`.
    #[inline]
    fn settle(&mut self) -> Option<(usize, usize)> {
        if self.len == 0 {
            return None;
        }
        while self.layers.get(self.min_f).is_some_and(|l| l.len == 0) {
            self.min_f += 1;
        }
        let layer = self.layers.get_mut(self.min_f)?;
        while layer.by_g.get(layer.max_g).is_some_and(Vec::is_empty) && layer.max_g > 0 {
            layer.max_g -= 1;
        }
        Some((self.min_f, layer.max_g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(f: f64, g: f64, id: u32) -> NodeEntry {
        NodeEntry { f, g, id }
    }

    #[test]
    fn buckets_pop_in_heap_order_up_to_id_ties() {
        let pushes = [
            entry(3.0, 1.0, 0),
            entry(2.0, 0.0, 1),
            entry(2.0, 2.0, 2),
            entry(5.0, 5.0, 3),
            entry(2.0, 1.0, 4),
        ];
        let mut heap = OpenList::new(false);
        let mut buckets = OpenList::new(true);
        for e in pushes {
            heap.push(e);
            buckets.push(e);
        }
        let key = |e: NodeEntry| (e.f, e.g);
        assert_eq!(buckets.peek().map(key), Some((2.0, 2.0)));
        // Interleave a push below the current minimum (a reopened node).
        assert_eq!(heap.pop().map(key), buckets.pop().map(key));
        heap.push(entry(1.0, 1.0, 5));
        buckets.push(entry(1.0, 1.0, 5));
        let drain = |q: &mut OpenList| std::iter::from_fn(|| q.pop().map(key)).collect::<Vec<_>>();
        let expected = drain(&mut heap);
        assert_eq!(expected, drain(&mut buckets));
        assert_eq!(
            expected,
            vec![(1.0, 1.0), (2.0, 1.0), (2.0, 0.0), (3.0, 1.0), (5.0, 5.0)]
        );
        assert!(buckets.peek().is_none());
    }
}
