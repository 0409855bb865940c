//! The TAMP engine on the shipped examples (`problems/pick-place`, `blocked-region`, `stack`,
//! `sort`): each is solved on the simulator with its goal true on the world, and the plans
//! have the structure the problems demand.

// The helpers below are only called from tests; clippy's in-test allowance does not reach them.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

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

/// An executor that refuses its first grasp, as a robot whose grasp slips: the refused
/// command leaves robot and world as they were (the executor contract).
struct FirstGraspRefused {
    inner: Box<dyn imagine_tamp::exec::Executor>,
    refused: bool,
}

impl imagine_tamp::exec::Executor for FirstGraspRefused {
    fn name(&self) -> &'static str {
        "first-grasp-refused"
    }

    fn robot_state(
        &mut self,
    ) -> Result<imagine_tamp::exec::RobotState, imagine_tamp::exec::ExecError> {
        self.inner.robot_state()
    }

    fn execute_trajectory(
        &mut self,
        trajectory: &imagine_tamp::robot::JointTrajectory,
        allowed_contacts: &[imagine_tamp::geometry::ObjectId],
    ) -> Result<imagine_tamp::exec::MotionReport, imagine_tamp::exec::ExecError> {
        self.inner.execute_trajectory(trajectory, allowed_contacts)
    }

    fn grasp(
        &mut self,
        object: imagine_tamp::geometry::ObjectId,
    ) -> Result<imagine_tamp::exec::GraspReport, imagine_tamp::exec::ExecError> {
        if !self.refused {
            self.refused = true;
            return Err(imagine_tamp::exec::ExecError::RobotRefused {
                command: "grasp",
                message: "the object slipped".into(),
            });
        }
        self.inner.grasp(object)
    }

    fn release(
        &mut self,
    ) -> Result<imagine_tamp::exec::ReleaseReport, imagine_tamp::exec::ExecError> {
        self.inner.release()
    }

    fn capture(
        &mut self,
        source: &imagine_tamp::exec::CaptureSource,
    ) -> Result<imagine_tamp::exec::Observation, imagine_tamp::exec::ExecError> {
        self.inner.capture(source)
    }

    fn scene_snapshot(
        &self,
    ) -> Result<imagine_tamp::geometry::Scene, imagine_tamp::exec::ExecError> {
        self.inner.scene_snapshot()
    }
}

#[test]
fn a_refused_grasp_is_replanned_from_the_observed_state() {
    let config = RunConfig::load(&example("blocked-region"), &[]).expect("config");
    let setup = TampSetup::from_config(&config, &BuiltinResolver).expect("setup");
    let inner = imagine_tamp::runner::setup::executor_for(
        &setup.scene,
        None,
        &config.planner,
        &config.executor,
    )
    .expect("executor");
    let mut exec = FirstGraspRefused {
        inner,
        refused: false,
    };
    let record = solve(&setup, &mut exec, &mut Silent).expect("solve");
    assert_solved(&record);
    assert!(record.replans >= 1, "{record:?}");
    let first = record.iterations.first().expect("an iteration");
    assert_eq!(first.executed, 0, "{first:?}");
    assert!(first.outcome.contains("grasp failed"), "{}", first.outcome);
    // The blocker is still moved before a goes in.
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
fn the_effort_cost_stream_ranks_the_orders_and_the_cheapest_wins() {
    // Every order of sort's four pick-and-place pairs is a skeleton of the same length: unit
    // costs cannot tell them apart; the effort cost stream prices each action by the arm's
    // displacement from where the previous one left it, and the cheapest order is executed.
    let unit = solved("sort", &["planner.method=uc"]);
    let effort = solved("sort", &["planner.method=effort"]);
    assert_solved(&unit);
    assert_solved(&effort);
    let first_round = |r: &TampRecord| r.iterations[0].rounds.last().cloned().expect("a round");
    let unit_costs = first_round(&unit).feasible_costs;
    assert!(unit_costs.len() > 1);
    assert!(unit_costs.iter().all(|&c| c == 8.0), "{unit_costs:?}");
    let effort_costs = first_round(&effort).feasible_costs;
    assert!(effort_costs.len() > 1, "{effort_costs:?}");
    let cheapest = effort_costs[0];
    assert!(
        effort_costs.iter().any(|&c| c > cheapest + 1e-6),
        "the orders cost the same: {effort_costs:?}"
    );
    assert_eq!(effort.iterations[0].estimated_cost, Some(cheapest));
}
