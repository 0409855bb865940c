//! The symbolic half of recent decisions, kept for the iterations that pose the same
//! problem again.
//!
//! A decision's optimistic instantiation, grounding and top-K skeleton search read nothing
//! but the iteration's PDDL text, the domain, the stream file and the planner's parameters;
//! the poses, grasps and the robot's state enter only when skeletons are priced. When the
//! loop replans without changing a fact (a detection fails from a new viewpoint and the
//! ghost stays behind the same occluders) the text is the same byte for byte, and so is
//! everything this memo returns. Over the decisions of five 15-occluder acceptance solves,
//! 23 of 57 posed a problem one of the four before it had posed.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use crate::evaluate::Skeleton;
use crate::runner::Decision;
use crate::task::GroundTask;
use crate::task::optimistic::OptimisticProblem;

/// How many distinct problems a memo keeps (the loop tends to alternate between a few).
pub const SYMBOLIC_MEMO_CAPACITY: usize = 4;

/// What a decision derives from its PDDL text alone.
#[derive(Debug, Clone)]
pub struct SymbolicPlan {
    /// The optimistic instantiation.
    pub optimistic: OptimisticProblem,
    /// The grounded task.
    pub task: GroundTask,
    /// The K skeletons, in search order.
    pub skeletons: Vec<Skeleton>,
}

/// The [`SymbolicPlan`]s of the last few distinct problems, by problem text.
///
/// A memo belongs to one trial: its entries are valid only with the domain, stream file and
/// planner parameters they were computed with, which a trial never changes.
#[derive(Debug, Default)]
pub struct SymbolicMemo {
    // Most recent last; a handful of entries, so a linear scan beats hashing the text.
    entries: Mutex<VecDeque<(String, Arc<SymbolicPlan>)>>,
}

impl SymbolicMemo {
    /// An empty memo.
    pub fn new() -> Self {
        SymbolicMemo::default()
    }

    /// The plan computed for `text`, if it is among the kept ones.
    pub fn get(&self, text: &str) -> Option<Arc<SymbolicPlan>> {
        let entries = self.entries.lock().ok()?;
        entries
            .iter()
            .find(|(key, _)| key == text)
            .map(|(_, plan)| Arc::clone(plan))
    }

    /// Keeps the symbolic half of a finished decision, moved out of it: done after the
    /// iteration, a decision never pays for filling the memo.
    pub fn keep(&self, decision: Decision) {
        let Decision {
            problem,
            optimistic,
            task,
            skeletons,
            ..
        } = decision;
        let plan = SymbolicPlan {
            optimistic,
            task,
            skeletons,
        };
        self.insert(problem.problem.file.text(), Arc::new(plan));
    }

    /// Keeps `plan` for `text`, forgetting the oldest entry beyond
    /// [`SYMBOLIC_MEMO_CAPACITY`].
    pub fn insert(&self, text: &str, plan: Arc<SymbolicPlan>) {
        let Ok(mut entries) = self.entries.lock() else {
            return;
        };
        entries.retain(|(key, _)| key != text);
        if entries.len() == SYMBOLIC_MEMO_CAPACITY {
            entries.pop_front();
        }
        entries.push_back((text.to_string(), plan));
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
