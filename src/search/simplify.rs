//! Derived atoms whose value does not depend on the state, removed before search.
//!
//! Grounding compiles quantifiers and disjunctions into derived atoms one instance at a
//! time, so a `forall` over objects most of which satisfy a static guard leaves thousands
//! of atoms derived by an axiom with an empty body (always true), atoms with no axiom at all
//! (always false) and atoms derived by a single one-literal axiom (just another name for
//! that literal). Searching on them costs axiom evaluation in every state and hides the
//! literal they stand for from the delete relaxation. This pass decides the constant ones,
//! substitutes the aliases, drops derived atoms nothing refers to, and renumbers the atoms.
//! Actions keep their indices, so plans found on the simplified task are plans of the
//! original one.

use crate::task::{
    AtomId, Axiom, CondEffect, Conjunction, GroundAction, GroundAtom, GroundTask, StateBits,
};

/// Name of the atom that stands for a condition that can never hold.
const NEVER_ATOM: &str = "@never";

/// What is known about a derived atom.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Value {
    /// Depends on the state.
    Open,
    /// Holds in every state.
    True,
    /// Holds in no state.
    False,
    /// Equals the literal (atom, negated).
    Alias(u32, bool),
}

/// A simplified effect condition (positive, negative atoms) and the effect's index.
type Effect = (Vec<u32>, Vec<u32>, usize);

/// A simplified precondition (positive, negative atoms) and the effects that can fire.
type SimpleAction = (Vec<u32>, Vec<u32>, Vec<Effect>);

/// A literal after substitution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Resolved {
    True,
    False,
    Literal(u32, bool),
}

struct Rule {
    head: u32,
    layer: usize,
    pos: Vec<u32>,
    neg: Vec<u32>,
    alive: bool,
}

/// The task with constant and alias derived atoms removed, or `None` when there is nothing
/// to remove (no axioms, or every derived atom depends on the state and is used).
pub(crate) fn simplify_derived(task: &GroundTask) -> Option<GroundTask> {
    if !task.has_axioms() {
        return None;
    }
    let n = task.atoms.len();
    let mut value = vec![Value::Open; n];
    let mut rules: Vec<Rule> = Vec::new();
    for (layer, axioms) in task.axiom_layers.iter().enumerate() {
        for ax in axioms {
            rules.push(Rule {
                head: ax.head.0,
                layer,
                pos: ax.body.pos.iter().map(|a| a.0).collect(),
                neg: ax.body.neg.iter().map(|a| a.0).collect(),
                alive: true,
            });
        }
    }
    let mut by_head: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (r, rule) in rules.iter().enumerate() {
        by_head[rule.head as usize].push(r as u32);
    }
    let derived: Vec<bool> = task.atoms.iter().map(|a| a.derived).collect();

    // Fixpoint: simplify bodies under what is known, then classify heads.
    loop {
        let mut changed = false;
        for rule in rules.iter_mut().filter(|r| r.alive) {
            let before = (rule.pos.len(), rule.neg.len());
            match simplify_literals(&value, &rule.pos, &rule.neg) {
                None => {
                    rule.alive = false;
                    changed = true;
                }
                Some((pos, neg)) => {
                    // `h <- h ∧ ...` never derives `h` in the least fixpoint.
                    if pos.contains(&rule.head) {
                        rule.alive = false;
                        changed = true;
                        continue;
                    }
                    changed |= (pos.len(), neg.len()) != before || pos != rule.pos;
                    rule.pos = pos;
                    rule.neg = neg;
                }
            }
        }
        for atom in 0..n {
            if !derived[atom] || value[atom] != Value::Open {
                continue;
            }
            let alive: Vec<u32> = by_head[atom]
                .iter()
                .copied()
                .filter(|&r| rules[r as usize].alive)
                .collect();
            let new = if alive
                .iter()
                .any(|&r| rules[r as usize].pos.is_empty() && rules[r as usize].neg.is_empty())
            {
                Value::True
            } else if alive.is_empty() {
                Value::False
            } else if let [r] = alive[..] {
                let rule = &rules[r as usize];
                match (&rule.pos[..], &rule.neg[..]) {
                    ([a], []) => Value::Alias(*a, false),
                    ([], [a]) => Value::Alias(*a, true),
                    _ => Value::Open,
                }
            } else {
                Value::Open
            };
            if new != Value::Open {
                value[atom] = new;
                for &r in &by_head[atom] {
                    rules[r as usize].alive = false;
                }
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    if value.iter().all(|v| *v == Value::Open) {
        return None;
    }

    // Conditions of the simplified task, over old atom numbers; `None`: never holds.
    let condition = |c: &Conjunction| -> Option<(Vec<u32>, Vec<u32>)> {
        let pos: Vec<u32> = c.pos.iter().map(|a| a.0).collect();
        let neg: Vec<u32> = c.neg.iter().map(|a| a.0).collect();
        simplify_literals(&value, &pos, &neg)
    };
    let goal = condition(&task.goal);
    let mut actions: Vec<Option<SimpleAction>> = Vec::with_capacity(task.actions.len());
    for action in &task.actions {
        let Some((pre_pos, pre_neg)) = condition(&action.precondition) else {
            actions.push(None);
            continue;
        };
        let mut effects = Vec::with_capacity(action.effects.len());
        for (i, e) in action.effects.iter().enumerate() {
            let Some((mut pos, mut neg)) = condition(&e.condition) else {
                continue;
            };
            // The precondition holds whenever the condition is evaluated.
            pos.retain(|a| pre_pos.binary_search(a).is_err());
            neg.retain(|a| pre_neg.binary_search(a).is_err());
            effects.push((pos, neg, i));
        }
        actions.push(Some((pre_pos, pre_neg, effects)));
    }

    // Relevance: derived atoms reachable from the conditions through live axiom bodies.
    let mut relevant = vec![false; n];
    let mut stack: Vec<u32> = Vec::new();
    let mark = |a: u32, relevant: &mut Vec<bool>, stack: &mut Vec<u32>| {
        if !relevant[a as usize] {
            relevant[a as usize] = true;
            stack.push(a);
        }
    };
    if let Some((pos, neg)) = &goal {
        for &a in pos.iter().chain(neg) {
            mark(a, &mut relevant, &mut stack);
        }
    }
    for (pre_pos, pre_neg, effects) in actions.iter().flatten() {
        for &a in pre_pos.iter().chain(pre_neg) {
            mark(a, &mut relevant, &mut stack);
        }
        for (pos, neg, _) in effects {
            for &a in pos.iter().chain(neg) {
                mark(a, &mut relevant, &mut stack);
            }
        }
    }
    while let Some(a) = stack.pop() {
        for &r in &by_head[a as usize] {
            let rule = &rules[r as usize];
            if rule.alive {
                for &b in rule.pos.iter().chain(&rule.neg) {
                    mark(b, &mut relevant, &mut stack);
                }
            }
        }
    }

    // Renumber: fluents stay, derived atoms stay when open and relevant.
    let mut new_id = vec![u32::MAX; n];
    let mut atoms = Vec::new();
    for (a, atom) in task.atoms.iter().enumerate() {
        if !derived[a] || (value[a] == Value::Open && relevant[a]) {
            new_id[a] = atoms.len() as u32;
            atoms.push(atom.clone());
        }
    }
    // Conditions that can never hold need an atom that is never true: a derived atom
    // without axioms.
    let needs_never = goal.is_none() || actions.iter().any(Option::is_none);
    let never = needs_never.then(|| {
        atoms.push(GroundAtom {
            predicate: NEVER_ATOM.to_string(),
            args: Vec::new(),
            derived: true,
        });
        AtomId(atoms.len() as u32 - 1)
    });
    let never_conjunction = || Conjunction {
        pos: never.into_iter().collect(),
        neg: Vec::new(),
    };
    let ids = |v: &[u32]| -> Vec<AtomId> {
        let mut out: Vec<AtomId> = v.iter().map(|&a| AtomId(new_id[a as usize])).collect();
        out.sort_unstable();
        out.dedup();
        out
    };
    let conj = |(pos, neg): &(Vec<u32>, Vec<u32>)| Conjunction {
        pos: ids(pos),
        neg: ids(neg),
    };
    let mut init = StateBits::new(atoms.len());
    for a in task.init.iter() {
        if a < n && !derived[a] {
            init.insert(new_id[a] as usize);
        }
    }
    let mut out_actions: Vec<GroundAction> = Vec::with_capacity(task.actions.len());
    for (action, simplified) in task.actions.iter().zip(&actions) {
        let Some((pre_pos, pre_neg, effects)) = simplified else {
            out_actions.push(GroundAction {
                schema: action.schema.clone(),
                args: action.args.clone(),
                precondition: never_conjunction(),
                effects: Vec::new(),
                cost: action.cost,
            });
            continue;
        };
        let effects = effects
            .iter()
            .filter_map(|(pos, neg, i)| {
                let e = action.effects.get(*i)?;
                Some(CondEffect {
                    condition: conj(&(pos.clone(), neg.clone())),
                    add: ids(&e.add.iter().map(|a| a.0).collect::<Vec<_>>()),
                    del: ids(&e.del.iter().map(|a| a.0).collect::<Vec<_>>()),
                })
            })
            .collect();
        out_actions.push(GroundAction {
            schema: action.schema.clone(),
            args: action.args.clone(),
            precondition: conj(&(pre_pos.clone(), pre_neg.clone())),
            effects,
            cost: action.cost,
        });
    }
    let mut axiom_layers: Vec<Vec<Axiom>> = vec![Vec::new(); task.axiom_layers.len()];
    for rule in &rules {
        let h = rule.head as usize;
        if rule.alive && value[h] == Value::Open && relevant[h] {
            axiom_layers[rule.layer].push(Axiom {
                head: AtomId(new_id[h]),
                body: conj(&(rule.pos.clone(), rule.neg.clone())),
            });
        }
    }
    axiom_layers.retain(|l| !l.is_empty());
    Some(GroundTask {
        atoms,
        init,
        goal: goal.as_ref().map_or_else(never_conjunction, conj),
        actions: out_actions,
        axiom_layers,
        has_costs: task.has_costs,
    })
}

/// Follows aliases and constants from the literal (`atom`, `negated`).
fn resolve(value: &[Value], mut atom: u32, mut negated: bool) -> Resolved {
    // Alias chains cannot cycle (an alias target is open when the alias is made and a
    // self-alias is dropped as a useless rule), so the loop ends; the cap guards the
    // invariant.
    for _ in 0..=value.len() {
        match value[atom as usize] {
            Value::Open => return Resolved::Literal(atom, negated),
            Value::True => {
                return if negated {
                    Resolved::False
                } else {
                    Resolved::True
                };
            }
            Value::False => {
                return if negated {
                    Resolved::True
                } else {
                    Resolved::False
                };
            }
            Value::Alias(a, n) => {
                atom = a;
                negated ^= n;
            }
        }
    }
    Resolved::Literal(atom, negated)
}

/// The literals `pos`/`neg` with constants decided and aliases substituted, sorted; `None`
/// when they can never hold together.
fn simplify_literals(value: &[Value], pos: &[u32], neg: &[u32]) -> Option<(Vec<u32>, Vec<u32>)> {
    let mut out_pos = Vec::with_capacity(pos.len());
    let mut out_neg = Vec::with_capacity(neg.len());
    for (&a, negated) in pos
        .iter()
        .map(|a| (a, false))
        .chain(neg.iter().map(|a| (a, true)))
    {
        match resolve(value, a, negated) {
            Resolved::True => {}
            Resolved::False => return None,
            Resolved::Literal(b, false) => out_pos.push(b),
            Resolved::Literal(b, true) => out_neg.push(b),
        }
    }
    out_pos.sort_unstable();
    out_pos.dedup();
    out_neg.sort_unstable();
    out_neg.dedup();
    if out_pos.iter().any(|a| out_neg.binary_search(a).is_ok()) {
        return None;
    }
    Some((out_pos, out_neg))
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::search::test_tasks::{TaskBuilder, pos};

    /// The fluent part of `s` (derived atoms dropped), over the simplified numbering.
    fn project(task: &GroundTask, simple: &GroundTask, s: &StateBits) -> StateBits {
        let mut out = StateBits::new(simple.atoms.len());
        for a in s.iter() {
            let atom = &task.atoms[a];
            if atom.derived {
                continue;
            }
            let j = simple
                .atoms
                .iter()
                .position(|b| b == atom)
                .expect("fluents are kept");
            out.insert(j);
        }
        out
    }

    #[test]
    fn constants_and_aliases_disappear() {
        let mut b = TaskBuilder::new();
        let [p, q] = ["p", "q"].map(|n| b.atom(n));
        let always = b.derived("always");
        let never = b.derived("never");
        let same = b.derived("same-as-p");
        let not_q = b.derived("not-q");
        let both = b.derived("both");
        b.axiom(0, always, Conjunction::default());
        b.axiom(0, same, pos(&[p]));
        b.axiom(
            0,
            not_q,
            Conjunction {
                pos: vec![],
                neg: vec![q],
            },
        );
        b.axiom(0, both, pos(&[p, q]));
        b.axiom(0, both, pos(&[never]));
        b.action("set-p", &[always], &[p], &[], 1.0);
        b.action("set-q", &[same], &[q], &[], 1.0);
        b.action("blocked", &[never], &[q], &[], 1.0);
        b.init(&[]).goal(Conjunction {
            pos: vec![both, not_q],
            neg: vec![],
        });
        let task = b.build();
        let simple = simplify_derived(&task).expect("something to simplify");
        let names: Vec<String> = simple.atoms.iter().map(|a| a.predicate.clone()).collect();
        assert_eq!(names, ["p", "q", "both", NEVER_ATOM]);
        // set-p needs nothing; set-q needs p itself; blocked can never apply.
        assert!(simple.actions[0].precondition.is_empty());
        assert_eq!(simple.actions[1].precondition.pos, vec![AtomId(0)]);
        assert_eq!(simple.actions[2].precondition.pos, vec![AtomId(3)]);
        assert!(!simple.applicable(&simple.actions[2], &simple.initial_state()));
        // The goal `both ∧ not-q` became `both ∧ ¬q`; `both <- never` is gone.
        assert_eq!(simple.goal.pos, vec![AtomId(2)]);
        assert_eq!(simple.goal.neg, vec![AtomId(1)]);
        assert_eq!(simple.axiom_layers.len(), 1);
        assert_eq!(simple.axiom_layers[0].len(), 1);
        assert_eq!(simple.actions.len(), task.actions.len());
    }

    #[test]
    fn no_axioms_means_nothing_to_do() {
        let mut b = TaskBuilder::new();
        let [p] = ["p"].map(|n| b.atom(n));
        b.action("set", &[], &[p], &[], 1.0);
        b.init(&[]).goal(pos(&[p]));
        assert!(simplify_derived(&b.build()).is_none());
    }

    /// On random stratified tasks, applicability, effects and the goal agree between the
    /// original and the simplified task in every sampled state.
    #[test]
    fn simplified_task_behaves_like_the_original() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut simplified = 0;
        for _ in 0..300 {
            let mut b = TaskBuilder::new();
            let fluents: Vec<_> = (0..5).map(|i| b.atom(&format!("f{i}"))).collect();
            let l0: Vec<_> = (0..4).map(|i| b.derived(&format!("d{i}"))).collect();
            let l1: Vec<_> = (0..3).map(|i| b.derived(&format!("e{i}"))).collect();
            let lit = |rng: &mut ChaCha8Rng, pool: &[AtomId], m: usize| -> Vec<AtomId> {
                (0..rng.random_range(0..=m))
                    .map(|_| pool[rng.random_range(0..pool.len())])
                    .collect()
            };
            for _ in 0..rng.random_range(0..7) {
                let head = l0[rng.random_range(0..4)];
                let mut p = lit(&mut rng, &fluents, 1);
                p.extend(lit(&mut rng, &l0, 1));
                let n = lit(&mut rng, &fluents, 1);
                b.axiom(0, head, Conjunction { pos: p, neg: n });
            }
            for _ in 0..rng.random_range(0..5) {
                let head = l1[rng.random_range(0..3)];
                let p = lit(&mut rng, &l1, 1);
                let n = lit(&mut rng, &l0, 2);
                b.axiom(1, head, Conjunction { pos: p, neg: n });
            }
            let all: Vec<AtomId> = fluents.iter().chain(&l0).chain(&l1).copied().collect();
            for i in 0..4 {
                let pre = Conjunction {
                    pos: lit(&mut rng, &all, 2),
                    neg: lit(&mut rng, &all, 1),
                };
                let effects = vec![
                    CondEffect {
                        condition: Conjunction::default(),
                        add: lit(&mut rng, &fluents, 2),
                        del: lit(&mut rng, &fluents, 1),
                    },
                    CondEffect {
                        condition: Conjunction {
                            pos: lit(&mut rng, &all, 2),
                            neg: lit(&mut rng, &all, 1),
                        },
                        add: lit(&mut rng, &fluents, 1),
                        del: lit(&mut rng, &fluents, 1),
                    },
                ];
                b.action_with(&format!("a{i}"), pre, effects, 1.0);
            }
            b.init(&[]).goal(Conjunction {
                pos: lit(&mut rng, &all, 2),
                neg: lit(&mut rng, &all, 1),
            });
            let task = b.build();
            let Some(simple) = simplify_derived(&task) else {
                continue;
            };
            simplified += 1;
            for _ in 0..12 {
                let mut s = StateBits::new(task.atoms.len());
                for f in &fluents {
                    if rng.random_bool(0.5) {
                        s.insert(f.index());
                    }
                }
                task.complete_derived(&mut s);
                let mut t = project(&task, &simple, &s);
                simple.complete_derived(&mut t);
                assert_eq!(task.is_goal(&s), simple.is_goal(&t));
                for (a, sa) in task.actions.iter().zip(&simple.actions) {
                    let ok = task.applicable(a, &s);
                    assert_eq!(ok, simple.applicable(sa, &t), "{}", a.pddl());
                    if ok {
                        let next = task.apply(a, &s);
                        let snext = simple.apply(sa, &t);
                        let mut expected = project(&task, &simple, &next);
                        simple.complete_derived(&mut expected);
                        assert_eq!(snext, expected, "{}", a.pddl());
                    }
                }
            }
        }
        assert!(simplified > 100, "too few tasks simplified ({simplified})");
    }
}
