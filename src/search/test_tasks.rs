//! Hand-built tasks for unit tests.

use crate::task::{
    ActionId, AtomId, Axiom, CondEffect, Conjunction, GroundAction, GroundAtom, GroundTask,
    StateBits,
};

/// Builds small ground tasks by name.
#[derive(Default)]
pub(crate) struct TaskBuilder {
    task: GroundTask,
    init: Vec<AtomId>,
}

pub(crate) fn pos(atoms: &[AtomId]) -> Conjunction {
    Conjunction {
        pos: atoms.to_vec(),
        neg: Vec::new(),
    }
}

impl TaskBuilder {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    pub(crate) fn atom(&mut self, name: &str) -> AtomId {
        self.push_atom(name, false)
    }

    pub(crate) fn derived(&mut self, name: &str) -> AtomId {
        self.push_atom(name, true)
    }

    fn push_atom(&mut self, name: &str, derived: bool) -> AtomId {
        self.task.atoms.push(GroundAtom {
            predicate: name.to_string(),
            args: Vec::new(),
            derived,
        });
        AtomId(self.task.atoms.len() as u32 - 1)
    }

    pub(crate) fn init(&mut self, atoms: &[AtomId]) -> &mut Self {
        self.init.extend_from_slice(atoms);
        self
    }

    pub(crate) fn goal(&mut self, goal: Conjunction) -> &mut Self {
        self.task.goal = goal;
        self
    }

    pub(crate) fn costs(&mut self) -> &mut Self {
        self.task.has_costs = true;
        self
    }

    /// A STRIPS action `name pre → +add −del` with `cost`.
    pub(crate) fn action(
        &mut self,
        name: &str,
        pre: &[AtomId],
        add: &[AtomId],
        del: &[AtomId],
        cost: f64,
    ) -> ActionId {
        self.action_with(
            name,
            pos(pre),
            vec![CondEffect {
                condition: Conjunction::default(),
                add: add.to_vec(),
                del: del.to_vec(),
            }],
            cost,
        )
    }

    pub(crate) fn action_with(
        &mut self,
        name: &str,
        precondition: Conjunction,
        effects: Vec<CondEffect>,
        cost: f64,
    ) -> ActionId {
        self.task.actions.push(GroundAction {
            schema: name.to_string(),
            args: Vec::new(),
            precondition,
            effects,
            cost,
        });
        ActionId(self.task.actions.len() as u32 - 1)
    }

    pub(crate) fn axiom(&mut self, layer: usize, head: AtomId, body: Conjunction) -> &mut Self {
        while self.task.axiom_layers.len() <= layer {
            self.task.axiom_layers.push(Vec::new());
        }
        self.task.axiom_layers[layer].push(Axiom { head, body });
        self
    }

    pub(crate) fn build(&self) -> GroundTask {
        let mut task = self.task.clone();
        let mut init = StateBits::new(task.atoms.len());
        for a in &self.init {
            init.insert(a.index());
        }
        task.init = init;
        task
    }
}
