//! The symbolic half of recent planning rounds, kept for the iterations that pose the same
//! problem again.
//!
//! A round's optimistic instantiation, grounding and top-K skeleton search read the problem's
//! PDDL text, the domain, the stream file, K, the level, and the answers of the tests that
//! instantiation evaluated at once on the problem's values; poses, grasps and the robot's
//! state enter only when skeletons are priced. When the loop replans without changing a fact
//! (in object search: a detection fails from a new viewpoint and the ghost stays behind the
//! same occluders) the text is the same byte for byte; where the eager tests also answer as
//! they did, so is everything this memo returns. Over the decisions of five 15-occluder
//! object-search solves, 23 of 57 posed a problem one of the four before it had posed.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use crate::evaluate::Skeleton;
use crate::task::GroundTask;
use crate::task::optimistic::OptimisticProblem;

/// How many distinct problems a memo keeps (a replanning loop tends to alternate between a
/// few).
pub const SYMBOLIC_MEMO_CAPACITY: usize = 4;

/// A test that instantiation evaluated on the problem's values, and its answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EagerAnswer {
    /// The test stream.
    pub stream: String,
    /// Its inputs, problem objects.
    pub inputs: Vec<String>,
    /// Whether it held.
    pub holds: bool,
}

/// What a round derives from its problem text and its eager tests' answers.
#[derive(Debug, Clone)]
pub struct SymbolicPlan {
    /// The optimistic instantiation.
    pub optimistic: OptimisticProblem,
    /// The grounded task.
    pub task: GroundTask,
    /// The K skeletons, in search order.
    pub skeletons: Vec<Skeleton>,
    /// The tests evaluated at once, in the order instantiation asked them.
    pub eager: Vec<EagerAnswer>,
}

/// Identifies a round's symbolic input apart from its eager tests.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoKey {
    /// The problem's PDDL text.
    pub text: String,
    /// K of the search.
    pub k: usize,
    /// The deepest placeholder level.
    pub level: usize,
}

/// The [`SymbolicPlan`]s of the last few distinct problems.
///
/// A memo belongs to one run: its entries are valid only with the domain, stream file and
/// planner parameters they were computed with, which a run never changes.
#[derive(Debug, Default)]
pub struct SymbolicMemo {
    // Most recent last; a handful of entries, so a linear scan beats hashing the text.
    entries: Mutex<VecDeque<(MemoKey, Arc<SymbolicPlan>)>>,
}

impl SymbolicMemo {
    /// An empty memo.
    pub fn new() -> Self {
        SymbolicMemo::default()
    }

    /// The plan kept for `key` whose eager tests all answer as `answer` does now.
    pub fn get(
        &self,
        key: &MemoKey,
        answer: impl Fn(&EagerAnswer) -> bool,
    ) -> Option<Arc<SymbolicPlan>> {
        let plan = {
            let entries = self.entries.lock().ok()?;
            entries
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, plan)| Arc::clone(plan))?
        };
        plan.eager
            .iter()
            .all(|e| answer(e) == e.holds)
            .then_some(plan)
    }

    /// Keeps `plan` for `key`, in place of what was kept for it, forgetting the oldest entry
    /// beyond [`SYMBOLIC_MEMO_CAPACITY`].
    pub fn insert(&self, key: MemoKey, plan: Arc<SymbolicPlan>) {
        let Ok(mut entries) = self.entries.lock() else {
            return;
        };
        entries.retain(|(k, _)| *k != key);
        if entries.len() == SYMBOLIC_MEMO_CAPACITY {
            entries.pop_front();
        }
        entries.push_back((key, plan));
    }

    /// How many problems are kept.
    pub fn len(&self) -> usize {
        self.entries.lock().map_or(0, |e| e.len())
    }

    /// Whether no problem is kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
