//! Search on hand-built and seeded random tasks, checked against brute force.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::search::heuristic::Heuristic;
use crate::search::test_tasks::{TaskBuilder, pos};
use crate::search::*;
use crate::task::{ActionId, CondEffect, Conjunction, GroundTask, StateBits};

fn solve(task: &GroundTask, k: usize) -> SearchResult {
    search(task, &SearchConfig::top_k(k)).expect("valid task")
}

fn with_heuristic(task: &GroundTask, k: usize, kind: HeuristicKind) -> SearchResult {
    let config = SearchConfig {
        heuristic: HeuristicChoice::Fixed(kind),
        ..SearchConfig::top_k(k)
    };
    search(task, &config).expect("valid task")
}

/// Costs of every loop-free plan with cost ≤ `bound`, sorted, by depth-first search.
fn brute_force_costs(task: &GroundTask, bound: f64) -> Vec<f64> {
    fn dfs(
        task: &GroundTask,
        state: &StateBits,
        g: f64,
        bound: f64,
        path: &mut Vec<StateBits>,
        out: &mut Vec<f64>,
    ) {
        if task.is_goal(state) {
            out.push(g);
        }
        for a in &task.actions {
            if !task.applicable(a, state) {
                continue;
            }
            let g2 = g + action_cost(task, a);
            if g2 > bound + 1e-9 {
                continue;
            }
            let next = task.apply(a, state);
            if path.contains(&next) {
                continue;
            }
            path.push(next.clone());
            dfs(task, &next, g2, bound, path, out);
            path.pop();
        }
    }
    let init = task.initial_state();
    let mut out = Vec::new();
    dfs(task, &init, 0.0, bound, &mut vec![init.clone()], &mut out);
    out.sort_by(f64::total_cmp);
    out
}

/// Asserts every plan is valid, loop-free, distinct, correctly costed and in order.
fn check_plans(task: &GroundTask, plans: &[Plan]) {
    let mut seen = std::collections::HashSet::new();
    for w in plans.windows(2) {
        assert!(w[0].cost <= w[1].cost + 1e-9, "costs out of order");
    }
    for p in plans {
        assert!(
            seen.insert(p.pddl(task)),
            "duplicate plan {:?}",
            p.pddl(task)
        );
        let cost = plan_cost(task, &p.actions).expect("plan must be valid");
        assert!(
            (cost - p.cost).abs() < 1e-9,
            "reported cost {} != {}",
            p.cost,
            cost
        );
        let mut state = task.initial_state();
        let mut visited = vec![state.clone()];
        for a in &p.actions {
            state = task.apply(&task.actions[a.index()], &state);
            assert!(!visited.contains(&state), "plan repeats a state");
            visited.push(state.clone());
        }
    }
}

/// A task where the cheapest plan is the longest: a→b→c→g at 1 each, or a→g at 5.
fn detour_task(costs: bool) -> GroundTask {
    let mut b = TaskBuilder::new();
    let [a, bb, c, g] = ["a", "b", "c", "g"].map(|n| b.atom(n));
    b.action("ab", &[a], &[bb], &[a], 1.0);
    b.action("bc", &[bb], &[c], &[bb], 1.0);
    b.action("cg", &[c], &[g], &[c], 1.0);
    b.action("ag", &[a], &[g], &[a], 5.0);
    b.init(&[a]).goal(pos(&[g]));
    if costs {
        b.costs();
    }
    b.build()
}

#[test]
fn cheapest_plan_is_found_with_costs_and_shortest_without() {
    for kind in [
        HeuristicKind::Blind,
        HeuristicKind::HMax,
        HeuristicKind::LmCut,
    ] {
        let r = with_heuristic(&detour_task(true), 1, kind);
        assert_eq!(r.status, SearchStatus::Found);
        assert_eq!(r.plans[0].cost, 3.0, "{kind}");
        assert_eq!(r.plans[0].len(), 3);
        let r = with_heuristic(&detour_task(false), 1, kind);
        assert_eq!(r.plans[0].cost, 1.0, "{kind}");
        assert_eq!(r.plans[0].pddl(&detour_task(false)), vec!["(ag)"]);
    }
}

#[test]
fn zero_cost_cycles_terminate_and_stay_optimal() {
    let mut b = TaskBuilder::new();
    let [x, y, z, g] = ["x", "y", "z", "g"].map(|n| b.atom(n));
    b.action("xy", &[x], &[y], &[x], 0.0);
    b.action("yx", &[y], &[x], &[y], 0.0);
    b.action("yz", &[y], &[z], &[y], 0.0);
    b.action("zx", &[z], &[x], &[z], 0.0);
    b.action("zg", &[z], &[g], &[], 2.0);
    b.action("xg", &[x], &[g], &[], 3.0);
    b.init(&[x]).goal(pos(&[g])).costs();
    let task = b.build();
    let r = solve(&task, 1);
    assert_eq!(r.plans[0].cost, 2.0);
    check_plans(&task, &r.plans);
    let r = solve(&task, 10);
    check_plans(&task, &r.plans);
    let expected = brute_force_costs(&task, 100.0);
    let got: Vec<f64> = r.plans.iter().map(|p| p.cost).collect();
    assert_eq!(got, expected[..got.len()].to_vec());
    assert_eq!(r.status, SearchStatus::AllPlansFound);
    assert_eq!(got.len(), expected.len());
}

#[test]
fn conditional_effects_are_applied_under_every_heuristic() {
    // `press` adds `done` only when the light is on.
    let mut b = TaskBuilder::new();
    let [light, done, hand, pressed] = ["light", "done", "hand", "pressed"].map(|n| b.atom(n));
    b.action("switch", &[hand], &[light], &[], 1.0);
    b.action_with(
        "press",
        pos(&[hand]),
        vec![
            CondEffect {
                condition: Conjunction::default(),
                add: vec![pressed],
                del: vec![],
            },
            CondEffect {
                condition: pos(&[light]),
                add: vec![done],
                del: vec![],
            },
        ],
        1.0,
    );
    b.init(&[hand]).goal(pos(&[done]));
    let task = b.build();
    for kind in [
        HeuristicKind::Blind,
        HeuristicKind::HMax,
        HeuristicKind::LmCut,
    ] {
        let r = with_heuristic(&task, 1, kind);
        assert_eq!(
            r.plans[0].pddl(&task),
            vec!["(switch)", "(press)"],
            "{kind}"
        );
    }
    // `press` with and without its conditional effect are separate relaxed actions, so the
    // landmarks {press-with-light} and {switch} give 2.
    let mut h = Heuristic::new(&task, HeuristicKind::LmCut);
    assert_eq!(h.evaluate(&task.initial_state()), 2.0);
}

#[test]
fn derived_goals_and_negation_as_failure() {
    // ready <- p ∧ q (layer 0); blocked <- ¬ready (layer 1); goal: ready ∧ ¬blocked ∧ r.
    let mut b = TaskBuilder::new();
    let [p, q, r] = ["p", "q", "r"].map(|n| b.atom(n));
    let ready = b.derived("ready");
    let blocked = b.derived("blocked");
    b.axiom(0, ready, pos(&[p, q]));
    b.axiom(
        1,
        blocked,
        Conjunction {
            pos: vec![],
            neg: vec![ready],
        },
    );
    b.action("make-p", &[], &[p], &[], 1.0);
    b.action("make-q", &[], &[q], &[], 1.0);
    // `finish` needs the derived atom.
    b.action("finish", &[ready], &[r], &[], 1.0);
    b.init(&[]).goal(Conjunction {
        pos: vec![ready, r],
        neg: vec![blocked],
    });
    let task = b.build();
    for kind in [
        HeuristicKind::Blind,
        HeuristicKind::HMax,
        HeuristicKind::LmCut,
    ] {
        let res = with_heuristic(&task, 1, kind);
        assert_eq!(res.plans[0].len(), 3, "{kind}");
        check_plans(&task, &res.plans);
    }
}

#[test]
fn dead_ends_are_pruned_without_losing_the_plan() {
    // `trap` reaches `t` cheaply but destroys the key the goal needs.
    let mut b = TaskBuilder::new();
    let [s, key, g, t] = ["s", "key", "g", "t"].map(|n| b.atom(n));
    b.action("trap", &[s], &[t], &[s, key], 1.0);
    b.action("walk", &[s], &[g], &[], 2.0);
    b.action("open", &[key, g], &[t], &[], 1.0);
    b.init(&[s, key]).goal(pos(&[t, key])).costs();
    let task = b.build();
    let mut h = Heuristic::new(&task, HeuristicKind::LmCut);
    let mut dead = StateBits::new(task.atoms.len());
    dead.insert(t.index());
    assert_eq!(h.evaluate(&dead), f64::INFINITY);
    let r = solve(&task, 1);
    assert_eq!(r.plans[0].cost, 3.0);
    assert_eq!(r.plans[0].pddl(&task), vec!["(walk)", "(open)"]);
}

#[test]
fn empty_goal_gives_the_empty_plan_first() {
    let mut b = TaskBuilder::new();
    let [x, y] = ["x", "y"].map(|n| b.atom(n));
    b.action("xy", &[x], &[y], &[x], 1.0);
    b.init(&[x]);
    let task = b.build();
    let r = solve(&task, 1);
    assert_eq!(r.plans[0].cost, 0.0);
    assert!(r.plans[0].is_empty());
    let r = solve(&task, 5);
    assert_eq!(r.plans.len(), 2);
    assert_eq!(r.status, SearchStatus::AllPlansFound);
    assert!(r.plans[0].is_empty());
    assert_eq!(r.plans[1].pddl(&task), vec!["(xy)"]);
}

#[test]
fn unreachable_goal_reports_no_plan() {
    let mut b = TaskBuilder::new();
    let [x, y, g] = ["x", "y", "g"].map(|n| b.atom(n));
    b.action("xy", &[x], &[y], &[x], 1.0);
    b.action("yx", &[y], &[x], &[y], 1.0);
    b.init(&[x]).goal(pos(&[g]));
    let task = b.build();
    for k in [1, 3] {
        let r = solve(&task, k);
        assert_eq!(r.status, SearchStatus::NoPlan);
        assert!(r.plans.is_empty());
    }
    // With blind search the space is actually explored before giving up. (Top-K search
    // keeps every action; optimal search may first disable moves no optimal plan needs,
    // here the shuttle to `y`.)
    let r = with_heuristic(&task, 3, HeuristicKind::Blind);
    assert_eq!(r.status, SearchStatus::NoPlan);
    assert_eq!(r.stats.states, 2);
    let r = with_heuristic(&task, 1, HeuristicKind::Blind);
    assert_eq!(r.status, SearchStatus::NoPlan);
    assert_eq!(r.stats.states, 1);
}

#[test]
fn state_limit_cuts_instead_of_claiming_no_plan() {
    let task = detour_task(true);
    let config = SearchConfig {
        limits: SearchLimits {
            max_states: Some(1),
            ..SearchLimits::default()
        },
        heuristic: HeuristicChoice::Fixed(HeuristicKind::Blind),
        ..SearchConfig::default()
    };
    let r = search(&task, &config).expect("valid task");
    assert!(matches!(
        r.status,
        SearchStatus::Cut(LimitReached::States(1))
    ));
    assert!(r.plans.is_empty());
}

#[test]
fn zero_plans_and_broken_tasks_are_errors() {
    let task = detour_task(true);
    assert_eq!(
        search(&task, &SearchConfig::top_k(0)).err(),
        Some(SearchError::ZeroPlansRequested(0))
    );
    let mut bad = task.clone();
    bad.actions[0].cost = -1.0;
    assert!(matches!(
        search(&bad, &SearchConfig::default()),
        Err(SearchError::InvalidActionCost { .. })
    ));
    let mut bad = task;
    bad.goal.pos.push(crate::task::AtomId(99));
    assert!(matches!(
        search(&bad, &SearchConfig::default()),
        Err(SearchError::AtomOutOfRange { atom: 99, .. })
    ));
}

#[test]
fn actions_printing_alike_give_one_plan() {
    let mut b = TaskBuilder::new();
    let [x, g] = ["x", "g"].map(|n| b.atom(n));
    b.action("go", &[x], &[g], &[x], 1.0);
    b.action("go", &[x], &[g], &[x], 1.0);
    b.init(&[x]).goal(pos(&[g]));
    let task = b.build();
    let r = solve(&task, 5);
    assert_eq!(r.plans.len(), 1);
    assert_eq!(r.status, SearchStatus::AllPlansFound);
}

/// A seeded random task over `n` atoms: some negative preconditions and conditional
/// effects, costs 1..3.
fn random_task(rng: &mut ChaCha8Rng, n: usize, actions: usize, costs: bool) -> GroundTask {
    let mut b = TaskBuilder::new();
    let atoms: Vec<_> = (0..n).map(|i| b.atom(&format!("p{i}"))).collect();
    let pick = |rng: &mut ChaCha8Rng, m: usize| -> Vec<_> {
        let mut v: Vec<_> = (0..m).map(|_| atoms[rng.random_range(0..n)]).collect();
        v.sort();
        v.dedup();
        v
    };
    for i in 0..actions {
        let pre = {
            let m = rng.random_range(0..3);
            pick(rng, m)
        };
        let neg = if rng.random_bool(0.2) {
            pick(rng, 1)
        } else {
            vec![]
        };
        let add = {
            let m = rng.random_range(1..3);
            pick(rng, m)
        };
        let del = {
            let m = rng.random_range(0..3);
            pick(rng, m)
        };
        let cost = if costs {
            rng.random_range(1..4) as f64
        } else {
            1.0
        };
        let mut effects = vec![CondEffect {
            condition: Conjunction::default(),
            add,
            del,
        }];
        if rng.random_bool(0.3) {
            effects.push(CondEffect {
                condition: pos(&pick(rng, 1)),
                add: pick(rng, 1),
                del: pick(rng, 1),
            });
        }
        b.action_with(
            &format!("a{i}"),
            Conjunction { pos: pre, neg },
            effects,
            cost,
        );
    }
    let init = pick(rng, 2);
    let goal = {
        let m = rng.random_range(1..4);
        pick(rng, m)
    };
    b.init(&init).goal(pos(&goal));
    if costs {
        b.costs();
    }
    b.build()
}

#[test]
fn random_tasks_match_brute_force_for_every_heuristic() {
    const BOUND: f64 = 7.0;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut solved = 0;
    for round in 0..120 {
        let task = random_task(&mut rng, 5, 7, round % 2 == 0);
        let all = brute_force_costs(&task, BOUND);
        let blind = with_heuristic(&task, 1, HeuristicKind::Blind);
        for kind in [HeuristicKind::HMax, HeuristicKind::LmCut] {
            let r = with_heuristic(&task, 1, kind);
            assert_eq!(r.status, blind.status, "round {round} {kind}");
            if let (Some(p), Some(q)) = (r.plans.first(), blind.plans.first()) {
                assert_eq!(p.cost, q.cost, "round {round} {kind}");
            }
        }
        let raced = solve(&task, 1);
        assert_eq!(raced.status, blind.status, "round {round} auto");
        assert_eq!(
            raced.plans.first().map(|p| p.cost),
            blind.plans.first().map(|p| p.cost),
            "round {round} auto"
        );
        if let Some(p) = blind.plans.first() {
            solved += 1;
            check_plans(&task, &blind.plans);
            if p.cost <= BOUND {
                assert_eq!(all.first(), Some(&p.cost), "round {round}");
            }
            let k = 25;
            let r = solve(&task, k);
            check_plans(&task, &r.plans);
            let got: Vec<f64> = r.plans.iter().map(|p| p.cost).collect();
            let within: Vec<f64> = got.iter().copied().filter(|&c| c <= BOUND).collect();
            assert_eq!(within, all[..within.len()].to_vec(), "round {round}");
            if r.status == SearchStatus::AllPlansFound {
                assert!(got.len() < k);
                assert_eq!(within.len(), all.len(), "round {round}");
            } else {
                assert_eq!(got.len(), k, "round {round}");
                if got.last().is_some_and(|&c| c < BOUND) {
                    // Brute force must agree on how many plans are at most this cheap.
                    let last = got[k - 1];
                    let cheaper = all.iter().filter(|&&c| c < last).count();
                    assert!(cheaper < k, "round {round}");
                }
            }
        }
    }
    assert!(solved > 20, "too few solvable random tasks ({solved})");
}

/// Three removals, each needed at the end, and one look that may come before, between or
/// after them: 24 sequences, 8 observation strategies (which removals precede the look).
fn removals_and_a_look() -> (GroundTask, ActionId) {
    let mut b = TaskBuilder::new();
    let unseen = b.atom("unseen");
    let seen = b.atom("seen");
    let mut init = vec![unseen];
    let mut goal = vec![seen];
    for i in 0..3 {
        let here = b.atom(&format!("at-shelf-{i}"));
        let away = b.atom(&format!("moved-{i}"));
        b.action(&format!("remove-{i}"), &[here], &[away], &[here], 1.0);
        init.push(here);
        goal.push(away);
    }
    let look = b.action("look", &[unseen], &[seen], &[unseen], 1.0);
    b.init(&init).goal(pos(&goal));
    (b.build(), look)
}

#[test]
fn skeletons_that_only_reorder_between_observations_are_one_strategy() {
    let (task, look) = removals_and_a_look();
    let every = solve(&task, 100);
    assert_eq!(every.plans.len(), 24);
    let mut observing = vec![false; task.actions.len()];
    observing[look.index()] = true;
    let config = SearchConfig {
        identity: PlanIdentity::BetweenObservations(observing.into()),
        ..SearchConfig::top_k(100)
    };
    let strategies = search(&task, &config).expect("valid task");
    check_plans(&task, &strategies.plans);
    assert_eq!(strategies.status, SearchStatus::AllPlansFound);
    // Each strategy is the set of removals before the look: all eight, once each.
    let before = |plans: &[Plan]| -> std::collections::BTreeSet<Vec<usize>> {
        plans
            .iter()
            .map(|p| {
                let at = p.actions.iter().position(|&a| a == look).expect("a look");
                let mut set: Vec<usize> = p.actions[..at].iter().map(|a| a.index()).collect();
                set.sort_unstable();
                set
            })
            .collect()
    };
    assert_eq!(strategies.plans.len(), 8);
    assert_eq!(before(&strategies.plans).len(), 8);
    // Asked for fewer, each is still a strategy of its own, not a reordering of another.
    let config = SearchConfig { k: 4, ..config };
    let four = search(&task, &config).expect("valid task");
    assert_eq!(four.plans.len(), 4);
    assert_eq!(before(&four.plans).len(), 4);
}

#[test]
fn plans_that_cannot_observe_are_enumerated_by_sequences() {
    let (task, _) = removals_and_a_look();
    let config = SearchConfig {
        identity: PlanIdentity::BetweenObservations(vec![false; task.actions.len()].into()),
        ..SearchConfig::top_k(100)
    };
    assert_eq!(search(&task, &config).expect("valid task").plans.len(), 24);
    // An observing action no plan can take (the target is located already) leaves the
    // reorderings of the removals distinct.
    let (mut located, _) = removals_and_a_look();
    let seen = located
        .atoms
        .iter()
        .position(|a| a.predicate == "seen")
        .expect("seen");
    located.init.insert(seen);
    let unseen = located
        .atoms
        .iter()
        .position(|a| a.predicate == "unseen")
        .expect("unseen");
    located.init.remove(unseen);
    let mut observing = vec![false; located.actions.len()];
    let look = located
        .actions
        .iter()
        .position(|a| a.schema == "look")
        .expect("look");
    observing[look] = true;
    let config = SearchConfig {
        identity: PlanIdentity::BetweenObservations(observing.into()),
        ..SearchConfig::top_k(100)
    };
    assert_eq!(
        search(&located, &config).expect("valid task").plans.len(),
        6
    );
}
