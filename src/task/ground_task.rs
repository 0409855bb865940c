//! The grounded planning task: what grounding produces and search, validation and
//! explanation consume.
//!
//! Atoms are numbered; fluent atoms live in the state bits, derived atoms are recomputed from
//! the fluents by the axioms, layer by layer (negation-as-failure, stratified). Every
//! condition is a conjunction of literals: grounding compiles disjunctions, quantifiers and
//! negated complex formulas into derived atoms, so search never sees anything richer.

use std::fmt;

use super::state::StateBits;

/// Index of a ground atom in [`GroundTask::atoms`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct AtomId(pub u32);

impl AtomId {
    /// The index as `usize`.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Index of a ground action in [`GroundTask::actions`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ActionId(pub u32);

impl ActionId {
    /// The index as `usize`.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A ground atom such as `(on a b)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct GroundAtom {
    /// Predicate name (lower case). Atoms introduced by normalisation start with `@`.
    pub predicate: String,
    /// Object names.
    pub args: Vec<String>,
    /// True for atoms computed by axioms rather than stored in the state.
    pub derived: bool,
}

impl fmt::Display for GroundAtom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.predicate)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")
    }
}

/// A conjunction of literals.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct Conjunction {
    /// Atoms that must hold.
    pub pos: Vec<AtomId>,
    /// Atoms that must not hold.
    pub neg: Vec<AtomId>,
}

impl Conjunction {
    /// True when every literal holds in `state` (fluents and derived atoms together).
    #[inline]
    pub fn holds(&self, state: &StateBits) -> bool {
        self.pos.iter().all(|a| state.contains(a.index()))
            && self.neg.iter().all(|a| !state.contains(a.index()))
    }

    /// True for the empty conjunction.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty() && self.neg.is_empty()
    }
}

/// One (possibly conditional) effect: if `condition` holds before the action, delete `del`
/// and add `add` (adds win over deletes, as in PDDL).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CondEffect {
    /// Evaluated in the state before the action; empty for unconditional effects.
    pub condition: Conjunction,
    /// Fluent atoms made true.
    pub add: Vec<AtomId>,
    /// Fluent atoms made false.
    pub del: Vec<AtomId>,
}

/// A ground action.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundAction {
    /// Schema name (lower case).
    pub schema: String,
    /// Object names bound to the schema's parameters, in order.
    pub args: Vec<String>,
    /// Precondition over fluent and derived atoms.
    pub precondition: Conjunction,
    /// Effects, unconditional ones first.
    pub effects: Vec<CondEffect>,
    /// Action cost (1 in unit-cost tasks).
    pub cost: f64,
}

impl GroundAction {
    /// The action in PDDL syntax, e.g. `(pick-up a)`.
    pub fn pddl(&self) -> String {
        let mut s = format!("({}", self.schema);
        for a in &self.args {
            s.push(' ');
            s.push_str(a);
        }
        s.push(')');
        s
    }
}

/// A derivation rule `head <- body` for a derived atom.
#[derive(Clone, Debug, PartialEq)]
pub struct Axiom {
    /// The derived atom.
    pub head: AtomId,
    /// Literals over fluents and derived atoms of lower layers (negated ones) or of the same
    /// or lower layers (positive ones).
    pub body: Conjunction,
}

/// A grounded task.
#[derive(Clone, Debug, Default)]
pub struct GroundTask {
    /// Every atom: fluents and derived atoms share one numbering.
    pub atoms: Vec<GroundAtom>,
    /// The initial state (fluent atoms only; derived atoms are computed).
    pub init: StateBits,
    /// The goal, as a conjunction (complex goals are compiled into derived atoms).
    pub goal: Conjunction,
    /// Ground actions, in a deterministic order.
    pub actions: Vec<GroundAction>,
    /// Axioms grouped by stratum: layer `i` may use negated atoms derived in layers `< i`.
    pub axiom_layers: Vec<Vec<Axiom>>,
    /// True when the problem minimises total-cost (otherwise all costs are 1).
    pub has_costs: bool,
}

impl GroundTask {
    /// True when the task has derived atoms.
    pub fn has_axioms(&self) -> bool {
        self.axiom_layers.iter().any(|l| !l.is_empty())
    }

    /// Adds the derived atoms implied by the fluents in `state` (clearing stale ones first).
    pub fn complete_derived(&self, state: &mut StateBits) {
        if !self.has_axioms() {
            return;
        }
        for (i, atom) in self.atoms.iter().enumerate() {
            if atom.derived {
                state.remove(i);
            }
        }
        for layer in &self.axiom_layers {
            // Fixpoint within the layer: positive dependencies only, so iteration terminates.
            loop {
                let mut changed = false;
                for ax in layer {
                    if !state.contains(ax.head.index()) && ax.body.holds(state) {
                        state.insert(ax.head.index());
                        changed = true;
                    }
                }
                if !changed {
                    break;
                }
            }
        }
    }

    /// The initial state with its derived atoms.
    pub fn initial_state(&self) -> StateBits {
        let mut s = self.init.clone();
        self.complete_derived(&mut s);
        s
    }

    /// True if `action` is applicable in `state` (a state with derived atoms completed).
    pub fn applicable(&self, action: &GroundAction, state: &StateBits) -> bool {
        action.precondition.holds(state)
    }

    /// The successor of `state` under `action` (which must be applicable), derived atoms
    /// completed.
    pub fn apply(&self, action: &GroundAction, state: &StateBits) -> StateBits {
        let mut next = state.clone();
        // All conditions are read in the old state; deletes first, then adds win.
        let fired: Vec<&CondEffect> = action
            .effects
            .iter()
            .filter(|e| e.condition.holds(state))
            .collect();
        for e in &fired {
            for a in &e.del {
                next.remove(a.index());
            }
        }
        for e in &fired {
            for a in &e.add {
                next.insert(a.index());
            }
        }
        self.complete_derived(&mut next);
        next
    }

    /// True if the goal holds in `state` (derived atoms completed).
    pub fn is_goal(&self, state: &StateBits) -> bool {
        self.goal.holds(state)
    }
}
