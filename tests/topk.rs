//! Top-K enumeration against brute force: the costs of the first K plans must equal the K
//! smallest costs among all loop-free plans (found by depth-first search), and every plan
//! must be valid, loop-free, distinct and in nondecreasing cost.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::collections::{HashMap, HashSet};
use std::path::Path;

use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem, read_source};
use imagine_tamp::search::{Plan, SearchConfig, SearchStatus, action_cost, plan_cost, search};
use imagine_tamp::task::{
    AtomId, CondEffect, Conjunction, GroundAction, GroundAtom, GroundTask, StateBits, ground,
};

fn shared() -> Option<&'static Path> {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/corpora"));
    p.is_dir().then_some(p)
}

fn load(domain: &Path, problem: &Path) -> GroundTask {
    let dfile = read_source(domain).expect("domain readable");
    let pfile = read_source(problem).expect("problem readable");
    let (d, _) = lower_domain(&dfile).expect("domain lowers");
    let (p, _) = lower_problem(&pfile).expect("problem lowers");
    check_problem(&d, &p).expect("problem fits domain");
    ground(&d, &p).expect("grounds")
}

/// Exact goal distance of every reachable state: breadth-first over the whole state space,
/// then Bellman-Ford-style relaxation (independent of the planner's code).
fn goal_distances(task: &GroundTask) -> HashMap<StateBits, f64> {
    let init = task.initial_state();
    let mut states = vec![init.clone()];
    let mut index = HashMap::from([(init, 0usize)]);
    let mut edges = Vec::new();
    let mut i = 0;
    while i < states.len() {
        let s = states[i].clone();
        for a in &task.actions {
            if task.applicable(a, &s) {
                let t = task.apply(a, &s);
                let next = states.len();
                let j = *index.entry(t.clone()).or_insert(next);
                if j == next {
                    states.push(t);
                }
                edges.push((i, j, action_cost(task, a)));
            }
        }
        i += 1;
    }
    let mut dist: Vec<f64> = states
        .iter()
        .map(|s| if task.is_goal(s) { 0.0 } else { f64::INFINITY })
        .collect();
    loop {
        let mut changed = false;
        for &(s, t, c) in &edges {
            if dist[t] + c < dist[s] {
                dist[s] = dist[t] + c;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    index.into_iter().map(|(s, i)| (s, dist[i])).collect()
}

/// Costs of all loop-free plans of cost ≤ `bound`, sorted, by depth-first search (pruned
/// only where even the shortest completion exceeds the bound).
fn brute_force_costs(task: &GroundTask, bound: f64) -> Vec<f64> {
    fn dfs(
        task: &GroundTask,
        dist: &HashMap<StateBits, f64>,
        state: &StateBits,
        g: f64,
        bound: f64,
        path: &mut HashSet<StateBits>,
        out: &mut Vec<f64>,
    ) {
        if task.is_goal(state) {
            out.push(g);
        }
        for a in &task.actions {
            if !task.applicable(a, state) {
                continue;
            }
            let next = task.apply(a, state);
            let g2 = g + action_cost(task, a);
            if g2 + dist[&next] > bound + 1e-9 || !path.insert(next.clone()) {
                continue;
            }
            dfs(task, dist, &next, g2, bound, path, out);
            path.remove(&next);
        }
    }
    let dist = goal_distances(task);
    let init = task.initial_state();
    let mut path = HashSet::from([init.clone()]);
    let mut out = Vec::new();
    dfs(task, &dist, &init, 0.0, bound, &mut path, &mut out);
    out.sort_by(f64::total_cmp);
    out
}

/// Every plan applies, reaches the goal, costs what it says, repeats no state; plans are
/// distinct and ordered.
fn check_plans(task: &GroundTask, plans: &[Plan]) {
    let mut seen = HashSet::new();
    for w in plans.windows(2) {
        assert!(w[0].cost <= w[1].cost, "costs out of order");
    }
    for p in plans {
        assert!(seen.insert(p.pddl(task)), "duplicate plan");
        assert_eq!(
            plan_cost(task, &p.actions),
            Ok(p.cost),
            "plan invalid or miscosted"
        );
        let mut state = task.initial_state();
        let mut visited = HashSet::from([state.clone()]);
        for a in &p.actions {
            state = task.apply(&task.actions[a.index()], &state);
            assert!(visited.insert(state.clone()), "plan repeats a state");
        }
    }
}

/// Compares the first `k` plans with brute force up to the k-th plan's cost.
fn compare_with_brute_force(task: &GroundTask, k: usize) {
    let result = search(task, &SearchConfig::top_k(k)).expect("search runs");
    check_plans(task, &result.plans);
    let got: Vec<f64> = result.plans.iter().map(|p| p.cost).collect();
    let last = *got.last().expect("at least one plan");
    let all = brute_force_costs(task, last);
    match result.status {
        SearchStatus::Found => {
            assert_eq!(got.len(), k);
            assert_eq!(got, all[..k].to_vec());
        }
        SearchStatus::AllPlansFound => assert_eq!(got, all),
        other => panic!("unexpected status {other}"),
    }
}

/// A grid of `n × n` cells, move between neighbours (cost 1, or the column index + 1 with
/// costs): many plans share states.
fn grid(n: usize, costs: bool) -> GroundTask {
    let mut task = GroundTask::default();
    let cell = |x: usize, y: usize| AtomId((y * n + x) as u32);
    for y in 0..n {
        for x in 0..n {
            task.atoms.push(GroundAtom {
                predicate: "at".into(),
                args: vec![format!("c{x}-{y}")],
                derived: false,
            });
        }
    }
    for y in 0..n {
        for x in 0..n {
            let mut to = Vec::new();
            if x + 1 < n {
                to.push((x + 1, y));
            }
            if y + 1 < n {
                to.push((x, y + 1));
            }
            if x > 0 {
                to.push((x - 1, y));
            }
            if y > 0 {
                to.push((x, y - 1));
            }
            for (tx, ty) in to {
                task.actions.push(GroundAction {
                    schema: "move".into(),
                    args: vec![format!("c{x}-{y}"), format!("c{tx}-{ty}")],
                    precondition: Conjunction {
                        pos: vec![cell(x, y)],
                        neg: vec![],
                    },
                    effects: vec![CondEffect {
                        condition: Conjunction::default(),
                        add: vec![cell(tx, ty)],
                        del: vec![cell(x, y)],
                    }],
                    cost: if costs { (tx + 1) as f64 } else { 1.0 },
                });
            }
        }
    }
    let mut init = StateBits::new(n * n);
    init.insert(0);
    task.init = init;
    task.goal = Conjunction {
        pos: vec![cell(n - 1, n - 1)],
        neg: vec![],
    };
    task.has_costs = costs;
    task
}

#[test]
fn grid_plans_match_brute_force() {
    compare_with_brute_force(&grid(3, false), 40);
    compare_with_brute_force(&grid(3, true), 40);
    compare_with_brute_force(&grid(4, false), 100);
}

#[test]
fn blocks_and_gripper_plans_match_brute_force() {
    let Some(root) = shared() else {
        println!("skipping: ../shared not found");
        return;
    };
    let topk = root.join("blocks-topk");
    let blocks4 = load(&topk.join("domain.pddl"), &topk.join("probBLOCKS-4-0.pddl"));
    compare_with_brute_force(&blocks4, 100);
    let ipc = root.join("ipc");
    let blocks3 = load(
        &ipc.join("03-blocks-3op-pfile1/domain.pddl"),
        &ipc.join("03-blocks-3op-pfile1/problem.pddl"),
    );
    // The empty goal holds everywhere: every loop-free path is a plan.
    compare_with_brute_force(&blocks3, 60);
    let gripper = load(
        &ipc.join("04-gripper-01/domain.pddl"),
        &ipc.join("04-gripper-01/problem.pddl"),
    );
    compare_with_brute_force(&gripper, 30);
}

#[test]
fn top_100_on_the_blocks_corpus() {
    let Some(root) = shared() else {
        println!("skipping: ../shared not found");
        return;
    };
    let topk = root.join("blocks-topk");
    for p in ["4", "5", "6", "8"] {
        let task = load(
            &topk.join("domain.pddl"),
            &topk.join(format!("probBLOCKS-{p}-0.pddl")),
        );
        let optimal = search(&task, &SearchConfig::default()).expect("search runs");
        let result = search(&task, &SearchConfig::top_k(100)).expect("search runs");
        assert_eq!(result.status, SearchStatus::Found, "blocks {p}");
        assert_eq!(result.plans.len(), 100);
        check_plans(&task, &result.plans);
        assert_eq!(result.plans[0].cost, optimal.plans[0].cost, "blocks {p}");
    }
}
