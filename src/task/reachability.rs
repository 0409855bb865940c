//! Relaxed reachability: which facts, ground actions and axioms can ever matter.
//!
//! Deletes are ignored and negative conditions are assumed satisfiable, so the reachable
//! facts grow monotonically to a fixpoint. The rules (one per action, one per conditional
//! effect, one per axiom) are evaluated semi-naively from a queue of new facts, like a
//! Datalog engine: a fact taken from the queue is matched against every body atom of its
//! predicate and the rest of the body is joined against the facts processed so far (indexed
//! by predicate and by argument), so each combination is found once, when its last fact
//! arrives. Variables no body atom binds are enumerated over their typed objects.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;

// Faster hashing than std's SipHash; iteration order is never observed (records are
// sorted, facts keep insertion order in `keys`).
use hashbrown::{HashMap, HashSet};

use super::normalize::{Arg, LiftedAtom, ObjectSet};

/// Marks a rule variable without a value yet.
pub(crate) const UNBOUND: u32 = u32::MAX;

/// The most facts or recorded instances an exploration may produce.
pub(crate) const FACT_LIMIT: usize = 20_000_000;

/// The memory an exploration may take by its own estimate (facts, indexes, records and
/// the bindings of the join under way), bytes.
pub(crate) const MEMORY_BUDGET: usize = 1 << 30;

/// Estimated bytes of one fact: its key twice (list and map), the map entry and the
/// predicate and argument index entries, for the arities of typical domains.
const BYTES_PER_FACT: usize = 160;
/// Estimated bytes of one recorded instance.
const BYTES_PER_RECORD: usize = 64;
/// How many bindings pass between two looks at the clock.
const CLOCK_EVERY: usize = 1 << 16;

/// Bounds an exploration checks while it works.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ExploreLimits {
    /// Most facts, and most recorded instances.
    pub max_facts: usize,
    /// Most bytes by the exploration's estimate.
    pub memory: usize,
    /// When to give up.
    pub deadline: Option<Instant>,
}

impl Default for ExploreLimits {
    fn default() -> Self {
        ExploreLimits {
            max_facts: FACT_LIMIT,
            memory: MEMORY_BUDGET,
            deadline: None,
        }
    }
}

/// A Datalog rule: when the body holds for a binding of `vars`, the heads are reachable.
#[derive(Clone, Debug)]
pub(crate) struct Rule {
    /// The objects each variable ranges over.
    pub vars: Vec<Arc<ObjectSet>>,
    /// Positive body atoms.
    pub body: Vec<LiftedAtom>,
    /// Equalities.
    pub eq: Vec<(Arg, Arg)>,
    /// Inequalities.
    pub neq: Vec<(Arg, Arg)>,
    /// Negated static atoms: a binding making one of them true (in the initial state, hence
    /// forever) is rejected, which keeps the relaxation tight without losing anything.
    pub forbidden: Vec<LiftedAtom>,
    /// Atoms made reachable.
    pub heads: Vec<LiftedAtom>,
    /// When set, the bindings of the first `n` variables are recorded (ground actions,
    /// ground axioms).
    pub record: Option<usize>,
}

/// Facts as `[predicate, args...]` keys, with indexes over the processed ones.
#[derive(Debug, Default)]
pub(crate) struct FactTable {
    keys: Vec<Box<[u32]>>,
    ids: HashMap<Box<[u32]>, u32>,
    by_pred: Vec<Vec<u32>>,
    by_arg: HashMap<(u32, u32, u32), Vec<u32>>,
}

impl FactTable {
    /// True if the key `[pred, args...]` is a known fact.
    pub fn contains_key(&self, key: &[u32]) -> bool {
        self.ids.contains_key(key)
    }

    /// Every known fact as `[pred, args...]`.
    pub fn keys(&self) -> &[Box<[u32]>] {
        &self.keys
    }

    /// Number of processed facts of `pred`.
    pub fn count_of(&self, pred: u32) -> usize {
        self.by_pred.get(pred as usize).map_or(0, Vec::len)
    }

    /// Adds a fact; returns its id if it is new.
    fn insert(&mut self, key: &[u32]) -> Option<u32> {
        if self.ids.contains_key(key) {
            return None;
        }
        let id = self.keys.len() as u32;
        let boxed: Box<[u32]> = key.into();
        self.keys.push(boxed.clone());
        self.ids.insert(boxed, id);
        Some(id)
    }

    /// Makes fact `id` visible to joins.
    fn process(&mut self, id: u32) {
        let Some(key) = self.keys.get(id as usize) else {
            return;
        };
        let Some((&pred, args)) = key.split_first() else {
            return;
        };
        let p = pred as usize;
        if self.by_pred.len() <= p {
            self.by_pred.resize_with(p + 1, Vec::new);
        }
        if let Some(list) = self.by_pred.get_mut(p) {
            list.push(id);
        }
        for (pos, &o) in args.iter().enumerate() {
            self.by_arg
                .entry((pred, pos as u32, o))
                .or_default()
                .push(id);
        }
    }

    fn args_of(&self, id: u32) -> &[u32] {
        self.keys
            .get(id as usize)
            .and_then(|k| k.get(1..))
            .unwrap_or(&[])
    }
}

/// The result of exploring: the reachable facts and the recorded rule instances.
#[derive(Debug)]
pub(crate) struct Exploration {
    /// Every reachable fact (all processed).
    pub facts: FactTable,
    /// For each rule, the recorded bindings (sorted; empty for rules without `record`).
    pub records: Vec<Vec<Box<[u32]>>>,
}

/// Why exploration stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LimitExceeded {
    /// More facts or instances than [`ExploreLimits::max_facts`].
    Instances,
    /// More memory than [`ExploreLimits::memory`].
    Memory,
    /// The deadline passed.
    Time,
}

/// The bindings one join produced, flat (`stride` values each), and whether it was cut.
struct Fired {
    values: Vec<u32>,
    stride: usize,
    count: usize,
    cut: Option<LimitExceeded>,
}

impl Fired {
    /// Keeps `binding` unless a limit is reached (`false`: stop the join).
    fn push(&mut self, binding: &[u32], limits: &ExploreLimits, used: usize) -> bool {
        if self.count >= limits.max_facts {
            self.cut = Some(LimitExceeded::Instances);
            return false;
        }
        let needed = self.values.len() + binding.len();
        if needed > self.values.capacity() {
            // Growing doubles the buffer, and both live while it is copied: the budget must
            // allow the old and the doubled one together.
            let grown = needed.max(2 * self.values.capacity());
            if used + 4 * (grown + self.values.capacity()) > limits.memory {
                self.cut = Some(LimitExceeded::Memory);
                return false;
            }
            self.values.reserve_exact(grown - self.values.len());
        }
        if self.count % CLOCK_EVERY == CLOCK_EVERY - 1
            && limits.deadline.is_some_and(|d| Instant::now() >= d)
        {
            self.cut = Some(LimitExceeded::Time);
            return false;
        }
        self.values.extend_from_slice(binding);
        self.count += 1;
        true
    }
}

/// The state of one exploration.
struct Explorer<'e> {
    rules: &'e [Rule],
    limits: &'e ExploreLimits,
    facts: FactTable,
    queue: VecDeque<u32>,
    /// Per rule, its recorded bindings.
    recorded: Vec<HashSet<Box<[u32]>>>,
    n_records: usize,
    fired: Fired,
}

impl Explorer<'_> {
    /// Memory taken so far, by estimate.
    fn used(&self) -> usize {
        self.facts.keys.len() * BYTES_PER_FACT + self.n_records * BYTES_PER_RECORD
    }

    /// Joins rule `r`'s remaining body atoms from `binding` and fires every binding found:
    /// its instance recorded, its heads made facts; stops at the first limit reached.
    fn join_and_fire(
        &mut self,
        r: usize,
        binding: &mut [u32],
        remaining: &mut Vec<usize>,
    ) -> Result<(), LimitExceeded> {
        let Some(rule) = self.rules.get(r) else {
            return Ok(());
        };
        self.fired.stride = rule.vars.len();
        let budget = self.used();
        let (limits, fired) = (self.limits, &mut self.fired);
        join(&self.facts, rule, binding, remaining, &mut |b| {
            fired.push(b, limits, budget)
        });
        // A join cut short by a limit: give up.
        if let Some(cut) = self.fired.cut {
            return Err(cut);
        }
        // By count, not by chunks: a rule without variables fires empty bindings.
        let stride = self.fired.stride;
        for k in 0..self.fired.count {
            let Some(binding) = self.fired.values.get(k * stride..(k + 1) * stride) else {
                continue;
            };
            if let (Some(n), Some(set)) = (rule.record, self.recorded.get_mut(r)) {
                let key: Box<[u32]> = binding.get(..n).unwrap_or(binding).into();
                if set.insert(key) {
                    self.n_records += 1;
                }
            }
            for head in &rule.heads {
                let key = ground_key(head, binding);
                if let Some(id) = self.facts.insert(&key) {
                    self.queue.push_back(id);
                }
            }
        }
        self.fired.values.clear();
        self.fired.count = 0;
        if self.facts.keys.len() > self.limits.max_facts || self.n_records > self.limits.max_facts {
            return Err(LimitExceeded::Instances);
        }
        if self.used() > self.limits.memory {
            return Err(LimitExceeded::Memory);
        }
        if self.limits.deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(LimitExceeded::Time);
        }
        Ok(())
    }
}

/// Runs the rules from `init` (keys `[pred, args...]`) to the fixpoint, or stops as soon as
/// a limit is reached: every join stops at the binding that reaches one.
pub(crate) fn explore_within(
    rules: &[Rule],
    init: impl IntoIterator<Item = Vec<u32>>,
    limits: &ExploreLimits,
) -> Result<Exploration, LimitExceeded> {
    let mut facts = FactTable::default();
    let mut queue = VecDeque::new();
    for key in init {
        if let Some(id) = facts.insert(&key) {
            queue.push_back(id);
        }
    }
    let mut triggers: HashMap<u32, Vec<(usize, usize)>> = HashMap::new();
    for (r, rule) in rules.iter().enumerate() {
        for (i, atom) in rule.body.iter().enumerate() {
            triggers.entry(atom.pred).or_default().push((r, i));
        }
    }
    let mut explorer = Explorer {
        rules,
        limits,
        facts,
        queue,
        recorded: vec![HashSet::new(); rules.len()],
        n_records: 0,
        fired: Fired {
            values: Vec::new(),
            stride: 0,
            count: 0,
            cut: None,
        },
    };
    for (r, rule) in rules.iter().enumerate() {
        if rule.body.is_empty() {
            let mut binding = vec![UNBOUND; rule.vars.len()];
            explorer.join_and_fire(r, &mut binding, &mut Vec::new())?;
        }
    }

    let mut binding: Vec<u32> = Vec::new();
    let mut undo: Vec<u32> = Vec::new();
    let mut remaining: Vec<usize> = Vec::new();
    while let Some(id) = explorer.queue.pop_front() {
        explorer.facts.process(id);
        let Some(&pred) = explorer.facts.keys.get(id as usize).and_then(|k| k.first()) else {
            continue;
        };
        let Some(list) = triggers.get(&pred) else {
            continue;
        };
        for &(r, i) in list {
            let Some(rule) = rules.get(r) else { continue };
            let Some(atom) = rule.body.get(i) else {
                continue;
            };
            binding.clear();
            binding.resize(rule.vars.len(), UNBOUND);
            undo.clear();
            if !unify(
                rule,
                atom,
                explorer.facts.args_of(id),
                &mut binding,
                &mut undo,
            ) || !constraints_ok(rule, &binding)
            {
                continue;
            }
            remaining.clear();
            remaining.extend((0..rule.body.len()).filter(|&j| j != i));
            explorer.join_and_fire(r, &mut binding, &mut remaining)?;
        }
    }

    let Explorer {
        facts, recorded, ..
    } = explorer;
    let records = recorded
        .into_iter()
        .map(|set| {
            let mut v: Vec<Box<[u32]>> = set.into_iter().collect();
            v.sort_unstable();
            v
        })
        .collect();
    Ok(Exploration { facts, records })
}

/// `[pred, args...]` of `atom` under a complete binding.
pub(crate) fn ground_key(atom: &LiftedAtom, binding: &[u32]) -> Vec<u32> {
    let mut key = Vec::with_capacity(atom.args.len() + 1);
    key.push(atom.pred);
    key.extend(atom.args.iter().map(|a| resolve(*a, binding)));
    key
}

/// True when `atom` under a complete binding is a known fact (no allocation for atoms of
/// up to 15 arguments).
#[inline]
fn holds_ground(facts: &FactTable, atom: &LiftedAtom, binding: &[u32]) -> bool {
    let mut buf = [0u32; 16];
    let n = atom.args.len() + 1;
    if n > buf.len() {
        return facts.contains_key(&ground_key(atom, binding));
    }
    buf[0] = atom.pred;
    for (slot, a) in buf[1..n].iter_mut().zip(&atom.args) {
        *slot = resolve(*a, binding);
    }
    facts.contains_key(&buf[..n])
}

/// The object an argument stands for under `binding` ([`UNBOUND`] if not yet bound).
#[inline]
pub(crate) fn resolve(a: Arg, binding: &[u32]) -> u32 {
    match a {
        Arg::Obj(o) => o,
        Arg::Var(v) => binding.get(v as usize).copied().unwrap_or(UNBOUND),
    }
}

/// Binds the variables of `atom` to `args`; false (with the binding restored) on a clash.
fn unify(
    rule: &Rule,
    atom: &LiftedAtom,
    args: &[u32],
    binding: &mut [u32],
    undo: &mut Vec<u32>,
) -> bool {
    let start = undo.len();
    if atom.args.len() != args.len() {
        return false;
    }
    for (a, &o) in atom.args.iter().zip(args) {
        let ok = match *a {
            Arg::Obj(c) => c == o,
            Arg::Var(v) => match binding.get(v as usize).copied() {
                Some(UNBOUND) => {
                    let allowed = rule.vars.get(v as usize).is_some_and(|set| set.contains(o));
                    if allowed {
                        if let Some(slot) = binding.get_mut(v as usize) {
                            *slot = o;
                        }
                        undo.push(v);
                    }
                    allowed
                }
                Some(b) => b == o,
                None => false,
            },
        };
        if !ok {
            for v in undo.drain(start..) {
                if let Some(slot) = binding.get_mut(v as usize) {
                    *slot = UNBOUND;
                }
            }
            return false;
        }
    }
    true
}

/// False if some (in)equality with both sides bound is violated.
fn constraints_ok(rule: &Rule, binding: &[u32]) -> bool {
    let check = |pairs: &[(Arg, Arg)], want_equal: bool| {
        pairs.iter().all(|&(a, b)| {
            let (x, y) = (resolve(a, binding), resolve(b, binding));
            x == UNBOUND || y == UNBOUND || (x == y) == want_equal
        })
    };
    check(&rule.eq, true) && check(&rule.neq, false)
}

/// An argument index key: (argument position, object).
type ArgKey = (u32, u32);

/// Calls `emit` with every complete binding extending `binding` that satisfies the body
/// atoms listed in `remaining` (against processed facts), the constraints and the types,
/// until `emit` returns `false`.
pub(crate) fn join(
    facts: &FactTable,
    rule: &Rule,
    binding: &mut [u32],
    remaining: &mut Vec<usize>,
    emit: &mut dyn FnMut(&[u32]) -> bool,
) {
    join_with(facts, rule, binding, remaining, emit, true);
}

/// Like [`join`], but without enumerating the variables no listed atom binds: `emit` sees
/// partial bindings (with [`UNBOUND`] slots). Used to ask whether atoms can match at all.
pub(crate) fn join_atoms(
    facts: &FactTable,
    rule: &Rule,
    binding: &mut [u32],
    remaining: &mut Vec<usize>,
    emit: &mut dyn FnMut(&[u32]) -> bool,
) {
    join_with(facts, rule, binding, remaining, emit, false);
}

/// The join; `false` once `emit` asked to stop.
fn join_with(
    facts: &FactTable,
    rule: &Rule,
    binding: &mut [u32],
    remaining: &mut Vec<usize>,
    emit: &mut dyn FnMut(&[u32]) -> bool,
    enumerate: bool,
) -> bool {
    if remaining.is_empty() {
        return if enumerate {
            enumerate_free(facts, rule, binding, 0, emit)
        } else {
            emit(binding)
        };
    }
    // The most constrained atom next: most bound arguments, then fewest candidates.
    // (slot in `remaining`, candidate count, index key (position, object) to scan).
    let mut best: Option<(usize, usize, Option<ArgKey>)> = None;
    let mut best_bound = 0usize;
    for (slot, &i) in remaining.iter().enumerate() {
        let Some(atom) = rule.body.get(i) else {
            continue;
        };
        let mut bound = 0;
        let mut smallest: Option<(usize, (u32, u32))> = None;
        for (pos, a) in atom.args.iter().enumerate() {
            let o = resolve(*a, binding);
            if o != UNBOUND {
                bound += 1;
                let len = facts
                    .by_arg
                    .get(&(atom.pred, pos as u32, o))
                    .map_or(0, Vec::len);
                if smallest.is_none_or(|(l, _)| len < l) {
                    smallest = Some((len, (pos as u32, o)));
                }
            }
        }
        let candidates = smallest.map_or_else(|| facts.count_of(atom.pred), |(l, _)| l);
        if candidates == 0 {
            return true;
        }
        let better = match best {
            None => true,
            Some((_, c, _)) => {
                bound == atom.args.len()
                    || (bound > best_bound)
                    || (bound == best_bound && candidates < c)
            }
        };
        if better {
            best = Some((slot, candidates, smallest.map(|(_, k)| k)));
            best_bound = bound;
            if bound == atom.args.len() {
                break;
            }
        }
    }
    let Some((slot, _, key)) = best else {
        return true;
    };
    let i = remaining.swap_remove(slot);
    let mut go_on = true;
    if let Some(atom) = rule.body.get(i) {
        let all_bound = atom.args.iter().all(|a| resolve(*a, binding) != UNBOUND);
        if all_bound {
            if holds_ground(facts, atom, binding) {
                go_on = join_with(facts, rule, binding, remaining, emit, enumerate);
            }
        } else {
            let list: &[u32] = match key {
                Some((pos, o)) => facts
                    .by_arg
                    .get(&(atom.pred, pos, o))
                    .map_or(&[], Vec::as_slice),
                None => facts
                    .by_pred
                    .get(atom.pred as usize)
                    .map_or(&[], Vec::as_slice),
            };
            let mut undo = Vec::new();
            for &id in list {
                undo.clear();
                if unify(rule, atom, facts.args_of(id), binding, &mut undo) {
                    if constraints_ok(rule, binding) {
                        go_on = join_with(facts, rule, binding, remaining, emit, enumerate);
                    }
                    for &v in &undo {
                        if let Some(slot) = binding.get_mut(v as usize) {
                            *slot = UNBOUND;
                        }
                    }
                    if !go_on {
                        break;
                    }
                }
            }
        }
    }
    // Restore the order-insensitive list for the caller's next candidate.
    remaining.push(i);
    let last = remaining.len() - 1;
    remaining.swap(slot, last);
    go_on
}

/// Enumerates the still-unbound variables from index `from` over their objects; `false`
/// once `emit` asked to stop.
fn enumerate_free(
    facts: &FactTable,
    rule: &Rule,
    binding: &mut [u32],
    from: usize,
    emit: &mut dyn FnMut(&[u32]) -> bool,
) -> bool {
    let next = (from..binding.len()).find(|&v| binding.get(v) == Some(&UNBOUND));
    let Some(v) = next else {
        let allowed = rule
            .forbidden
            .iter()
            .all(|a| !holds_ground(facts, a, binding));
        if allowed && constraints_ok(rule, binding) {
            return emit(binding);
        }
        return true;
    };
    let Some(domain) = rule.vars.get(v) else {
        return true;
    };
    let mut go_on = true;
    for &o in &domain.list {
        if let Some(slot) = binding.get_mut(v) {
            *slot = o;
        }
        if constraints_ok(rule, binding) && !enumerate_free(facts, rule, binding, v + 1, emit) {
            go_on = false;
            break;
        }
    }
    if let Some(slot) = binding.get_mut(v) {
        *slot = UNBOUND;
    }
    go_on
}
