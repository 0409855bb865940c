//! `-k 1` on every IPC corpus pair 01–49: the plan must be optimal (length for unit-cost
//! tasks, total cost for tasks with a metric, as listed in `optimal.csv`), valid in the
//! ground task and valid under the lifted validator.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem, read_source};
use imagine_tamp::search::{SearchConfig, SearchLimits, SearchStatus, plan_cost, search};
use imagine_tamp::task::{Plan as PlanFile, PlanStep, ground, validate};

fn corpus() -> Option<PathBuf> {
    let root = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/corpora/ipc"
    ));
    root.is_dir().then(|| root.to_path_buf())
}

/// Splits one CSV line, honouring double-quoted fields.
fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            _ => fields.last_mut().expect("non-empty").push(c),
        }
    }
    fields
}

struct Expected {
    id: String,
    length: usize,
    cost: Option<f64>,
}

fn expectations(root: &Path) -> Vec<Expected> {
    let text = std::fs::read_to_string(root.join("optimal.csv")).expect("optimal.csv");
    let mut lines = text.lines();
    let header = csv_fields(lines.next().expect("header"));
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (id, len, cost) = (col("id"), col("optimal_length"), col("optimal_cost"));
    lines
        .map(csv_fields)
        .filter(|f| {
            f[id]
                .get(..2)
                .and_then(|n| n.parse::<u32>().ok())
                .is_some_and(|n| n <= 49)
        })
        .map(|f| Expected {
            id: f[id].clone(),
            length: f[len].parse().expect("optimal_length"),
            cost: f[cost].parse().ok(),
        })
        .collect()
}

/// Grounds and solves one pair, checks it against `expected`, returns the search time.
fn check_pair(root: &Path, expected: &Expected) -> Duration {
    let dir = root.join(&expected.id);
    let dfile = read_source(&dir.join("domain.pddl")).expect("domain readable");
    let pfile = read_source(&dir.join("problem.pddl")).expect("problem readable");
    let (domain, _) = lower_domain(&dfile).expect("domain lowers");
    let (problem, _) = lower_problem(&pfile).expect("problem lowers");
    check_problem(&domain, &problem).expect("problem fits domain");
    let task = ground(&domain, &problem).expect("grounds");
    let start = Instant::now();
    let config = SearchConfig {
        limits: SearchLimits {
            time_limit: Some(Duration::from_secs(300)),
            ..SearchLimits::default()
        },
        ..SearchConfig::default()
    };
    let result = search(&task, &config).expect("search runs");
    let elapsed = start.elapsed();
    assert_eq!(result.status, SearchStatus::Found, "{}", expected.id);
    let plan = &result.plans[0];
    if task.has_costs {
        let cost = expected.cost.expect("metric problems list an optimal cost");
        assert_eq!(plan.cost, cost, "{}: cost", expected.id);
    } else {
        assert_eq!(plan.len(), expected.length, "{}: length", expected.id);
        assert_eq!(
            plan.cost, expected.length as f64,
            "{}: unit cost",
            expected.id
        );
    }
    let replayed = plan_cost(&task, &plan.actions).expect("plan applies and reaches the goal");
    assert_eq!(replayed, plan.cost, "{}: replayed cost", expected.id);
    // Independent check with the lifted validator.
    let steps = plan
        .actions
        .iter()
        .map(|a| {
            let action = &task.actions[a.index()];
            PlanStep::new(action.schema.clone(), action.args.clone())
        })
        .collect();
    let report = validate(&domain, &problem, &PlanFile::from_steps(steps));
    assert!(report.is_valid(), "{}: {report}", expected.id);
    elapsed
}

/// Pairs too slow for the dev profile (opt-level 1); run with `--release -- --ignored`.
/// 39-assembly is solved optimally (length 28, 797k states) but takes about 18 s of CPU in
/// release (the automatic race; 13 s with LM-cut alone, measured on the 2-core machine):
/// its landmarks are disjunctions over which part completes an assembly, so LM-cut
/// starts at 14 of the optimal 28 and prunes little.
const SLOW: &[&str] = &["39-assembly-prob01"];

fn run(select: impl Fn(&str) -> bool) {
    let Some(root) = corpus() else {
        println!("skipping: ../shared not found");
        return;
    };
    let all = expectations(&root);
    assert!(all.len() >= 49, "optimal.csv lists ids 01-49");
    for expected in all.iter().filter(|e| select(&e.id)) {
        let t = check_pair(&root, expected);
        println!("{}: {:.3} s", expected.id, t.as_secs_f64());
    }
}

#[test]
fn k1_plans_are_optimal_on_the_ipc_corpus() {
    run(|id| !SLOW.contains(&id));
}

#[test]
#[ignore = "slow in the dev profile; run with --release -- --ignored"]
fn k1_plans_are_optimal_on_the_slow_ipc_pairs() {
    run(|id| SLOW.contains(&id));
}
