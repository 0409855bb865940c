//! Grounding: from a lifted domain and problem to a [`GroundTask`] over numbered atoms.

pub mod ground_task;
pub mod state;

pub use ground_task::{
    ActionId, AtomId, Axiom, CondEffect, Conjunction, GroundAction, GroundAtom, GroundTask,
};
pub use state::StateBits;
