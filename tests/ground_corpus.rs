//! Grounds the IPC corpus pairs 01–49 and cross-checks grounding against lifted validation:
//! every reference plan validates with the cost `optimal.csv` states, the ground initial
//! state holds exactly the init facts, and applying the plan's ground actions with
//! `GroundTask::apply` reaches the goal.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use imagine_tamp::pddl::ast::{Domain, Problem};
use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem, read_source};
use imagine_tamp::task::{GroundTask, Plan, ground, parse_plan, validate};

fn corpus() -> Option<PathBuf> {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared"));
    if !root.exists() {
        println!("skipping: ../shared not found");
        return None;
    }
    Some(root.join("corpora/ipc"))
}

/// The pair folders numbered 01–49, sorted.
fn pairs(ipc: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(ipc)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .and_then(|n| n.get(..2))
                    .and_then(|n| n.parse::<u32>().ok())
                    .is_some_and(|n| (1..=49).contains(&n))
        })
        .collect();
    dirs.sort();
    dirs
}

fn load(dir: &Path) -> Result<(Domain, Problem), String> {
    let dfile = read_source(&dir.join("domain.pddl")).map_err(|e| e.to_string())?;
    let pfile = read_source(&dir.join("problem.pddl")).map_err(|e| e.to_string())?;
    let (domain, _) = lower_domain(&dfile).map_err(|d| d.to_string())?;
    let (problem, _) = lower_problem(&pfile).map_err(|d| d.to_string())?;
    check_problem(&domain, &problem).map_err(|d| d.to_string())?;
    Ok((domain, problem))
}

/// One row of optimal.csv.
#[derive(Debug, Default)]
struct Expected {
    optimal_length: Option<f64>,
    optimal_cost: Option<f64>,
    notes: String,
}

fn expected(ipc: &Path) -> HashMap<String, Expected> {
    let text = std::fs::read_to_string(ipc.join("optimal.csv")).unwrap();
    let mut rows = text.lines().map(split_csv);
    let header = rows.next().unwrap();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (id, len, cost, notes) = (
        col("id"),
        col("optimal_length"),
        col("optimal_cost"),
        col("notes"),
    );
    rows.filter(|r| r.len() == header.len())
        .map(|r| {
            (
                r[id].clone(),
                Expected {
                    optimal_length: r[len].parse().ok(),
                    optimal_cost: r[cost].parse().ok(),
                    notes: r[notes].clone(),
                },
            )
        })
        .collect()
}

/// Splits a CSV line, honouring double-quoted fields.
fn split_csv(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            _ => out.last_mut().unwrap().push(c),
        }
    }
    out
}

/// The state bits of `task.init` as atom texts, and the init facts the task should hold.
fn check_initial_state(name: &str, task: &GroundTask, problem: &Problem) {
    let init_texts: HashSet<String> = problem
        .init
        .iter()
        .map(|a| {
            let mut s = format!("({}", a.predicate.text);
            for t in &a.args {
                s.push(' ');
                s.push_str(&t.name().text);
            }
            s + ")"
        })
        .collect();
    let table: HashSet<String> = task.atoms.iter().map(ToString::to_string).collect();
    let set: HashSet<String> = task
        .init
        .iter()
        .map(|i| task.atoms[i].to_string())
        .collect();
    for fact in &set {
        assert!(
            init_texts.contains(fact),
            "{name}: init bit {fact} is not an init fact"
        );
    }
    for fact in &init_texts {
        assert_eq!(
            set.contains(fact),
            table.contains(fact),
            "{name}: init fact {fact} is in the atom table but not set (or vice versa)"
        );
    }
    for i in task.init.iter() {
        assert!(!task.atoms[i].derived, "{name}: derived atom in init bits");
    }
}

/// Applies `plan` through the ground task; returns the summed ground cost.
fn replay(name: &str, task: &GroundTask, plan: &Plan) -> f64 {
    let index: HashMap<(String, Vec<String>), usize> = task
        .actions
        .iter()
        .enumerate()
        .map(|(i, a)| ((a.schema.clone(), a.args.clone()), i))
        .collect();
    let mut state = task.initial_state();
    let mut cost = 0.0;
    for (k, step) in plan.steps.iter().enumerate() {
        let Some(&i) = index.get(&(step.action.clone(), step.args.clone())) else {
            panic!("{name}: step {} {step} is not a ground action", k + 1);
        };
        let action = &task.actions[i];
        assert!(
            task.applicable(action, &state),
            "{name}: step {} {step} is not applicable in the ground task",
            k + 1
        );
        state = task.apply(action, &state);
        cost += action.cost;
    }
    assert!(
        task.is_goal(&state),
        "{name}: ground replay does not reach the goal"
    );
    cost
}

#[test]
fn corpus_pairs_ground_and_reference_plans_validate() {
    let Some(ipc) = corpus() else { return };
    let expected = expected(&ipc);
    let mut checked_plans = 0;
    for dir in pairs(&ipc) {
        let name = dir.file_name().unwrap().to_str().unwrap().to_string();
        let row = expected.get(&name);
        let (domain, problem) = match load(&dir) {
            Ok(x) => x,
            Err(e) => {
                // The CSV marks the domains strict parsers reject; only those may fail.
                assert!(
                    row.is_some_and(|r| r.notes.contains("MALFORMED")),
                    "{name}: failed to load: {e}"
                );
                continue;
            }
        };
        let task = ground(&domain, &problem).unwrap_or_else(|e| panic!("{name}: {e}"));
        check_initial_state(&name, &task, &problem);
        let unit_cost = !task.has_costs;
        let plans_dir = dir.join("plans");
        let Ok(entries) = std::fs::read_dir(&plans_dir) else {
            continue;
        };
        let mut plan_files: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
        plan_files.sort();
        for path in plan_files {
            let kind = path.file_stem().unwrap().to_str().unwrap().to_string();
            let file = read_source(&path).unwrap();
            let plan = parse_plan(&file).unwrap_or_else(|e| panic!("{name}/{kind}: {e}"));
            let report = validate(&domain, &problem, &plan);
            let Some(cost) = report.cost() else {
                panic!("{name}/{kind}: {report}");
            };
            let ground_cost = replay(&format!("{name}/{kind}"), &task, &plan);
            assert_eq!(
                cost, ground_cost,
                "{name}/{kind}: lifted and ground costs differ"
            );
            let row = row.unwrap_or_else(|| panic!("{name}: no optimal.csv row"));
            if unit_cost {
                // Every reference planner's plan is length-optimal on unit-cost tasks.
                assert_eq!(Some(plan.len() as f64), row.optimal_length, "{name}/{kind}");
                assert_eq!(cost, plan.len() as f64, "{name}/{kind}");
            } else {
                match kind.as_str() {
                    "fd_len" => {
                        assert_eq!(Some(plan.len() as f64), row.optimal_length, "{name}/{kind}")
                    }
                    "fd_cost" | "symk" => {
                        assert_eq!(Some(cost), row.optimal_cost, "{name}/{kind}")
                    }
                    _ => {}
                }
            }
            checked_plans += 1;
        }
    }
    assert!(checked_plans > 100, "only {checked_plans} plans checked");
}
