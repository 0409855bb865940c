//! The TAMP engine on the shipped examples (`problems/pick-place`, `blocked-region`, `stack`,
//! `sort`): each is solved on the simulator with its goal true on the world, and the plans
//! have the structure the problems demand.

use std::path::{Path, PathBuf};

use imagine_tamp::config::RunConfig;
use imagine_tamp::streams::BuiltinResolver;
use imagine_tamp::tamp::{Silent, TampRecord, TampSetup, solve};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name)
        .join("config.toml")
}

fn solved(name: &str, overrides: &[&str]) -> TampRecord {
    let overrides: Vec<_> = overrides
        .iter()
        .map(|o| imagine_tamp::config::ConfigOverride::parse(o).expect("override"))
        .collect();
    let config = RunConfig::load(&example(name), &overrides).expect("config");
    let setup = TampSetup::from_config(&config, &BuiltinResolver).expect("setup");
    let mut exec = imagine_tamp::runner::setup::executor_for(
        &setup.scene,
        None,
        &config.planner,
        &config.executor,
    )
    .expect("executor");
    solve(&setup, exec.as_mut(), &mut Silent).expect("solve")
}

fn assert_solved(record: &TampRecord) {
    assert!(record.success, "{}: {}", record.problem, record.ended);
    assert!(!record.goal_atoms.is_empty());
    assert!(
        record.goal_atoms.iter().all(|g| g.holds),
        "{:?}",
        record.goal_atoms
    );
    assert!(record.disturbed.is_empty(), "{:?}", record.disturbed);
}

/// The schema of each executed action, in order.
fn schemas(record: &TampRecord) -> Vec<String> {
    record
        .plan
        .iter()
        .map(|a| {
            a.trim_start_matches('(')
                .split_whitespace()
                .take(2)
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect()
}

#[test]
fn pick_place_moves_the_block_into_the_goal_zone() {
    let record = solved("pick-place", &[]);
    assert_solved(&record);
    assert_eq!(schemas(&record), ["pick a", "place a"]);
    // The placement's pose came from the region sampler, the configurations from IK.
    let streams: Vec<&str> = record
        .stream_plan
        .iter()
        .map(|s| s.stream.as_str())
        .collect();
    assert!(streams.contains(&"sample-placement"), "{streams:?}");
    assert!(streams.contains(&"inverse-kinematics"), "{streams:?}");
}

#[test]
fn blocked_region_moves_the_blocker_first() {
    let record = solved("blocked-region", &[]);
    assert_solved(&record);
    let plan = schemas(&record);
    let b_placed = plan
        .iter()
        .position(|s| s == "place b")
        .expect("b is set aside");
    let a_placed = plan
        .iter()
        .position(|s| s == "place a")
        .expect("a is placed");
    assert!(b_placed < a_placed, "{plan:?}");
}

#[test]
fn stack_builds_the_tower_from_the_bottom() {
    let record = solved("stack", &[]);
    assert_solved(&record);
    let plan = schemas(&record);
    let b_on_c = plan.iter().position(|s| s == "stack b").expect("b stacked");
    let a_on_b = plan.iter().position(|s| s == "stack a").expect("a stacked");
    assert!(b_on_c < a_on_b, "{plan:?}");
}

#[test]
fn sort_puts_every_can_in_the_bin_of_its_kind() {
    let record = solved("sort", &[]);
    assert_solved(&record);
    assert_eq!(record.goal_atoms.len(), 4);
    assert_eq!(record.plan.len(), 8, "{:?}", record.plan);
}

#[test]
fn the_same_seed_gives_the_same_plan() {
    let a = solved("blocked-region", &["planner.seed=3"]);
    let b = solved("blocked-region", &["planner.seed=3"]);
    assert_eq!(a.plan, b.plan);
    assert_eq!(a.stream_plan, b.stream_plan);
    assert_eq!(
        a.iterations.first().and_then(|i| i.estimated_cost),
        b.iterations.first().and_then(|i| i.estimated_cost)
    );
}
