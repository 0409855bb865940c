//! Hash-consed states: every distinct state is stored once, in one word arena, and named by
//! a [`StateId`].

use hashbrown::HashTable;

/// Index of a state in a [`StateRegistry`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StateId(pub u32);

impl StateId {
    /// The index as `usize`.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Interned states of fixed width. States are stored completed (derived atoms included), so
/// two states are equal exactly when their fluents are.
#[derive(Debug)]
pub struct StateRegistry {
    words_per_state: usize,
    arena: Vec<u64>,
    table: HashTable<u32>,
}

/// A fast hash of a state's words (multiply-rotate per word, then a final mix so that the
/// table's control bits, taken from the top, see every word).
#[inline]
fn hash_words(words: &[u64]) -> u64 {
    const K: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut h: u64 = words.len() as u64;
    for &w in words {
        h = (h.rotate_left(23) ^ w).wrapping_mul(K);
    }
    h ^= h >> 31;
    h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h ^ (h >> 29)
}

impl StateRegistry {
    /// An empty registry for states of `words_per_state` words.
    pub fn new(words_per_state: usize) -> Self {
        StateRegistry {
            words_per_state,
            arena: Vec::new(),
            table: HashTable::new(),
        }
    }

    /// Bytes allocated: the state words and the table's slots (an id and a control byte).
    pub fn memory_bytes(&self) -> usize {
        self.arena.capacity() * 8 + self.table.capacity() * 5
    }

    /// Number of distinct states stored.
    pub fn len(&self) -> usize {
        self.table.len()
    }

    /// True when no state is stored.
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }

    /// The words of state `id`.
    #[inline]
    pub fn words(&self, id: StateId) -> &[u64] {
        let start = id.index() * self.words_per_state;
        &self.arena[start..start + self.words_per_state]
    }

    /// The id of `words`, inserting it if new; the flag is true when it was new.
    pub fn insert(&mut self, words: &[u64]) -> (StateId, bool) {
        debug_assert_eq!(words.len(), self.words_per_state);
        let hash = hash_words(words);
        let w = self.words_per_state;
        let arena = &self.arena;
        if let Some(&id) = self.table.find(hash, |&id| {
            let start = id as usize * w;
            // A plain loop: states are a few words, too short for a `memcmp` call to pay.
            arena[start..start + w]
                .iter()
                .zip(words)
                .all(|(a, b)| a == b)
        }) {
            return (StateId(id), false);
        }
        let id = self.table.len() as u32;
        self.arena.extend_from_slice(words);
        let arena = &self.arena;
        self.table.insert_unique(hash, id, |&id| {
            let start = id as usize * w;
            hash_words(&arena[start..start + w])
        });
        (StateId(id), true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_states_share_an_id() {
        let mut reg = StateRegistry::new(2);
        let (a, new_a) = reg.insert(&[1, 2]);
        let (b, new_b) = reg.insert(&[3, 4]);
        let (c, new_c) = reg.insert(&[1, 2]);
        assert!(new_a && new_b && !new_c);
        assert_eq!(a, c);
        assert_ne!(a, b);
        assert_eq!(reg.words(b), &[3, 4]);
        assert_eq!(reg.len(), 2);
    }

    #[test]
    fn many_states_survive_rehashing() {
        let mut reg = StateRegistry::new(1);
        for i in 0..10_000u64 {
            reg.insert(&[i * 7919]);
        }
        for i in 0..10_000u64 {
            let (id, new) = reg.insert(&[i * 7919]);
            assert!(!new);
            assert_eq!(id.0 as u64, i);
        }
    }
}
