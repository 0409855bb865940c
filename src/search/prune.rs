//! Actions no optimal plan needs, found in "token" atom groups, disabled before an optimal
//! (`k = 1`) search.
//!
//! A token group is a set of atoms of which exactly one holds in every reachable state:
//! exactly one holds initially, and every action touching the group moves the token, i.e.
//! requires one member, deletes it and adds another (a resource that is available or
//! committed to one user). A member `x` is idle when nothing reads it except the actions
//! that move the token from `x` straight back to a member `d`, and every action that moves
//! the token into `x` comes straight from `d` and does nothing else. A plan that parks the
//! token at an idle member does nothing useful meanwhile: dropping the move in and the move
//! back leaves the token at `d`, which no condition reads negatively, and the plan stays
//! valid and no costlier. So the moves into idle members can be disabled for optimal
//! search (never for top-K, whose plans may park tokens).

use crate::task::{AtomId, Conjunction, GroundAtom, GroundTask};

/// Name of the atom that stands for a condition that can never hold.
const NEVER_ATOM: &str = "@never";

/// How an atom is read by conditions.
#[derive(Clone, Copy, Default)]
struct Reads {
    /// In a precondition, positively.
    pre_pos: bool,
    /// Anywhere else: negatively, in the goal, in an effect condition or an axiom body.
    elsewhere: bool,
}

/// `task` with the actions that move a token into an idle member disabled (their
/// precondition replaced by a never-true atom), or `None` when there are none. Action
/// indices are kept.
pub(crate) fn disable_idle_moves(task: &GroundTask) -> Option<GroundTask> {
    let n = task.atoms.len();
    let mut reads = vec![Reads::default(); n];
    let note_elsewhere = |c: &Conjunction, reads: &mut Vec<Reads>| {
        for a in c.pos.iter().chain(&c.neg) {
            if let Some(r) = reads.get_mut(a.index()) {
                r.elsewhere = true;
            }
        }
    };
    note_elsewhere(&task.goal, &mut reads);
    for ax in task.axiom_layers.iter().flatten() {
        note_elsewhere(&ax.body, &mut reads);
    }
    for action in &task.actions {
        for a in &action.precondition.pos {
            if let Some(r) = reads.get_mut(a.index()) {
                r.pre_pos = true;
            }
        }
        let neg = Conjunction {
            pos: Vec::new(),
            neg: action.precondition.neg.clone(),
        };
        note_elsewhere(&neg, &mut reads);
        for e in &action.effects {
            note_elsewhere(&e.condition, &mut reads);
        }
    }

    // A pure move: one unconditional effect deleting a required atom and adding another.
    let pure_move = |i: usize| -> Option<(u32, u32)> {
        let action = task.actions.get(i)?;
        let [e] = &action.effects[..] else {
            return None;
        };
        match (&e.del[..], &e.add[..]) {
            ([from], [to])
                if e.condition.is_empty()
                    && from != to
                    && action.precondition.pos.contains(from) =>
            {
                Some((from.0, to.0))
            }
            _ => None,
        }
    };
    // Actions adding / deleting each atom.
    let mut adders: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut deleters: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (i, action) in task.actions.iter().enumerate() {
        for e in &action.effects {
            for a in &e.add {
                adders[a.index()].push(i as u32);
            }
            for a in &e.del {
                deleters[a.index()].push(i as u32);
            }
        }
    }
    for list in adders.iter_mut().chain(deleters.iter_mut()) {
        list.dedup();
    }

    // Token groups: connected components of pure moves, then checked for conservation.
    let mut group_of = vec![u32::MAX; n];
    let mut groups: Vec<Vec<u32>> = Vec::new();
    for start in 0..n {
        if group_of[start] != u32::MAX || task.atoms[start].derived {
            continue;
        }
        let touches = adders[start]
            .iter()
            .chain(&deleters[start])
            .any(|&i| pure_move(i as usize).is_some());
        if !touches {
            continue;
        }
        let g = groups.len() as u32;
        let mut members = vec![start as u32];
        group_of[start] = g;
        let mut k = 0;
        while k < members.len() {
            let m = members[k] as usize;
            k += 1;
            for &i in adders[m].iter().chain(&deleters[m]) {
                if let Some((from, to)) = pure_move(i as usize) {
                    for other in [from, to] {
                        if group_of[other as usize] == u32::MAX
                            && !task.atoms[other as usize].derived
                        {
                            group_of[other as usize] = g;
                            members.push(other);
                        }
                    }
                }
            }
        }
        groups.push(members);
    }
    let in_group = |a: AtomId, g: u32| group_of.get(a.index()) == Some(&g);
    let conserved = |g: u32, members: &[u32]| -> bool {
        if members
            .iter()
            .filter(|&&m| task.init.contains(m as usize))
            .count()
            != 1
        {
            return false;
        }
        let mut touching: Vec<u32> = members
            .iter()
            .flat_map(|&m| {
                adders[m as usize]
                    .iter()
                    .chain(&deleters[m as usize])
                    .copied()
            })
            .collect();
        touching.sort_unstable();
        touching.dedup();
        touching.iter().all(|&i| {
            let action = &task.actions[i as usize];
            let mut added = 0;
            let mut moved_from = 0;
            for e in &action.effects {
                let touches = e.add.iter().chain(&e.del).any(|&a| in_group(a, g));
                if touches && !e.condition.is_empty() {
                    return false;
                }
                added += e.add.iter().filter(|&&a| in_group(a, g)).count();
                for &a in e.del.iter().filter(|&&a| in_group(a, g)) {
                    if !action.precondition.pos.contains(&a) {
                        return false;
                    }
                    moved_from += 1;
                }
            }
            added == 1 && moved_from == 1
        })
    };

    let mut disabled = vec![false; task.actions.len()];
    let mut any = false;
    for (g, members) in groups.iter().enumerate() {
        let g = g as u32;
        if !conserved(g, members) {
            continue;
        }
        for &x in members {
            let xi = x as usize;
            if reads[xi].elsewhere || task.init.contains(xi) {
                continue;
            }
            // Every move out of `x` is a pure return to one member `d`, every move in a pure
            // move from that `d`, and only the returns read `x`.
            let mut home: Option<u32> = None;
            let mut same_home = |d: u32| match home {
                None => {
                    home = Some(d);
                    true
                }
                Some(h) => h == d,
            };
            let returns_ok = deleters[xi].iter().all(|&i| {
                matches!(pure_move(i as usize), Some((from, to)) if from == x && same_home(to))
            });
            let entries_ok = adders[xi].iter().all(|&i| {
                matches!(pure_move(i as usize), Some((from, to)) if to == x && same_home(from))
            });
            let only_returns_read = task.actions.iter().enumerate().all(|(i, a)| {
                !a.precondition.pos.iter().any(|p| p.0 == x) || deleters[xi].contains(&(i as u32))
            });
            let Some(d) = home else {
                continue;
            };
            if !(returns_ok && entries_ok && only_returns_read) || reads[d as usize].elsewhere {
                continue;
            }
            for &i in &adders[xi] {
                disabled[i as usize] = true;
                any = true;
            }
        }
    }
    if !any {
        return None;
    }
    let mut out = task.clone();
    let never = out
        .atoms
        .iter()
        .position(|a| a.predicate == NEVER_ATOM && a.derived)
        .unwrap_or_else(|| {
            out.atoms.push(GroundAtom {
                predicate: NEVER_ATOM.to_string(),
                args: Vec::new(),
                derived: true,
            });
            let mut init = crate::task::StateBits::new(out.atoms.len());
            for a in task.init.iter() {
                init.insert(a);
            }
            out.init = init;
            out.atoms.len() - 1
        });
    for (action, off) in out.actions.iter_mut().zip(&disabled) {
        if *off {
            action.precondition = Conjunction {
                pos: vec![AtomId(never as u32)],
                neg: Vec::new(),
            };
            action.effects.clear();
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::test_tasks::{TaskBuilder, pos};
    use crate::search::{HeuristicChoice, HeuristicKind, SearchConfig, search};

    /// A tool that is free or held by one of three users; only `user-a` and `user-b` do
    /// something with it.
    fn tool_task() -> GroundTask {
        let mut b = TaskBuilder::new();
        let free = b.atom("free");
        let held: Vec<AtomId> = ["a", "b", "idle"]
            .map(|u| b.atom(&format!("held-{u}")))
            .into();
        let [done_a, done_b] = ["done-a", "done-b"].map(|n| b.atom(n));
        for (u, &h) in ["a", "b", "idle"].iter().zip(&held) {
            b.action(&format!("take-{u}"), &[free], &[h], &[free], 1.0);
            b.action(&format!("give-{u}"), &[h], &[free], &[h], 1.0);
        }
        b.action("work-a", &[held[0]], &[done_a], &[], 1.0);
        b.action("work-b", &[held[1]], &[done_b], &[], 1.0);
        b.init(&[free]).goal(pos(&[done_a, done_b]));
        b.build()
    }

    #[test]
    fn moves_into_an_idle_holder_are_disabled() {
        let task = tool_task();
        let pruned = disable_idle_moves(&task).expect("the idle holder is found");
        let names: Vec<String> = task.actions.iter().map(|a| a.pddl()).collect();
        let off: Vec<&str> = pruned
            .actions
            .iter()
            .zip(&names)
            .filter(|(a, _)| a.effects.is_empty())
            .map(|(_, n)| n.as_str())
            .collect();
        assert_eq!(off, ["(take-idle)"]);
        assert!(!pruned.applicable(&pruned.actions[4], &pruned.initial_state()));
        // The optimum is unchanged: take-a work-a give-a take-b work-b.
        for heuristic in [HeuristicKind::Blind, HeuristicKind::LmCut] {
            let config = SearchConfig {
                heuristic: HeuristicChoice::Fixed(heuristic),
                ..SearchConfig::default()
            };
            let r = search(&task, &config).expect("valid task");
            assert_eq!(r.plans[0].cost, 5.0);
        }
    }

    /// Random tasks around a token group (one tool, several holders, some of them read by
    /// random work actions): the optimal cost with pruning (k = 1) equals the cost of the
    /// first plan of an unpruned top-K search.
    #[test]
    fn pruning_keeps_the_optimal_cost_on_random_token_tasks() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut pruned_some = 0;
        for round in 0..150 {
            let mut b = TaskBuilder::new();
            let free = b.atom("free");
            let holders: Vec<AtomId> = (0..4).map(|i| b.atom(&format!("held{i}"))).collect();
            let facts: Vec<AtomId> = (0..4).map(|i| b.atom(&format!("f{i}"))).collect();
            for (i, &h) in holders.iter().enumerate() {
                b.action(
                    &format!("take{i}"),
                    &[free],
                    &[h],
                    &[free],
                    rng.random_range(0..3) as f64,
                );
                b.action(
                    &format!("give{i}"),
                    &[h],
                    &[free],
                    &[h],
                    rng.random_range(0..3) as f64,
                );
            }
            for j in 0..5 {
                let mut pre = vec![facts[rng.random_range(0..4)]];
                if rng.random_bool(0.7) {
                    pre.push(holders[rng.random_range(0..4)]);
                }
                let add = vec![facts[rng.random_range(0..4)]];
                let del = if rng.random_bool(0.3) {
                    vec![facts[rng.random_range(0..4)]]
                } else {
                    vec![]
                };
                b.action(
                    &format!("work{j}"),
                    &pre,
                    &add,
                    &del,
                    rng.random_range(1..3) as f64,
                );
            }
            let goal = vec![facts[rng.random_range(0..4)], facts[rng.random_range(0..4)]];
            b.init(&[free, facts[0]]).goal(pos(&goal)).costs();
            let task = b.build();
            if disable_idle_moves(&task).is_some() {
                pruned_some += 1;
            }
            let optimal = search(&task, &SearchConfig::default()).expect("valid task");
            let unpruned = search(&task, &SearchConfig::top_k(2)).expect("valid task");
            assert_eq!(
                optimal.status == crate::search::SearchStatus::NoPlan,
                unpruned.plans.is_empty(),
                "round {round}"
            );
            assert_eq!(
                optimal.plans.first().map(|p| p.cost),
                unpruned.plans.first().map(|p| p.cost),
                "round {round}"
            );
        }
        assert!(pruned_some > 30, "too few tasks pruned ({pruned_some})");
    }

    #[test]
    fn a_holder_read_elsewhere_or_a_leaky_group_is_kept() {
        // `held-idle` read by the goal: it is not idle.
        let mut task = tool_task();
        task.goal.pos.push(AtomId(3));
        assert!(disable_idle_moves(&task).is_none());
        // A second way to make `free` true breaks the exactly-one invariant.
        let mut task = tool_task();
        let mut leak = task.actions[0].clone();
        leak.schema = "conjure".into();
        leak.precondition = Conjunction::default();
        leak.effects[0].del.clear();
        leak.effects[0].add = vec![AtomId(0)];
        task.actions.push(leak);
        assert!(disable_idle_moves(&task).is_none());
    }
}
