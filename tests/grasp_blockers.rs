//! What the loop offers the search besides occluders: the objects in the way of grasping the
//! target on a generated shelf, and the ways of clearing each grasp (runner::blockers).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use imagine_tamp::config::RunConfig;
use imagine_tamp::exec::Executor;
use imagine_tamp::geometry::Scene;
use imagine_tamp::geometry::collision::CollisionWorld;
use imagine_tamp::robot::RobotModel;
use imagine_tamp::runner::blockers::{GraspBlockers, Obstructions};
use imagine_tamp::runner::{TrialSetup, panda_context, stream_params};
use imagine_tamp::scenario::{ScenarioKind, ScenarioSpec, generate};
use imagine_tamp::streams::{BuiltinResolver, RobotContext};

/// A generated shelf's setup and the robot where it takes the first look; the folder is
/// removed when the value is dropped.
struct Shelf {
    dir: PathBuf,
    setup: TrialSetup,
    robot: RobotContext,
}

impl Drop for Shelf {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn shelf(occluders: usize, seed: u64) -> Shelf {
    let dir = std::env::temp_dir().join(format!(
        "imagine-tamp-grasp-blockers-{}-{occluders}-{seed}",
        std::process::id()
    ));
    let spec = ScenarioSpec::new(ScenarioKind::Shelf, occluders, seed).unwrap();
    generate(&spec).unwrap().write_to(&dir, true).unwrap();
    let config = RunConfig::load(&dir.join("config.toml"), &[]).unwrap();
    let setup = TrialSetup::from_config(&config, &BuiltinResolver).unwrap();
    let mut exec = setup.simulator(&config.executor).unwrap();
    let robot = panda_context(&RobotModel::panda(), &exec.robot_state().unwrap()).unwrap();
    Shelf { dir, setup, robot }
}

/// Whether moving objects in some order, each only once one of its options is clear (or
/// when it has none), ends with `target` clear.
fn clearable_in_order(obstructions: &Obstructions, target: &str) -> bool {
    let clear = |o: &str, moved: &[String]| match obstructions.options.iter().find(|(n, _)| n == o)
    {
        None => true,
        Some((_, options)) => options
            .iter()
            .any(|set| set.iter().all(|b| moved.contains(b))),
    };
    let mut moved: Vec<String> = Vec::new();
    loop {
        if clear(target, &moved) {
            return true;
        }
        let Some(next) = obstructions
            .offered
            .iter()
            .find(|o| !moved.contains(o) && clear(o, &moved))
        else {
            return false;
        };
        moved.push(next.clone());
    }
}

#[test]
fn clearing_every_object_of_a_grasp_option_frees_the_grasp() {
    let shelf = shelf(12, 0);
    let params = stream_params(&shelf.setup.params);
    let mut scene: Scene = shelf.setup.scene.clone();
    let target = scene.target().unwrap().name().to_string();
    let mut blockers = GraspBlockers::new(&shelf.setup.streams, &params).unwrap();
    let world = CollisionWorld::new(&scene);
    let options = blockers
        .grasp_options_of(&scene, &world, &shelf.robot, &target)
        .unwrap();
    assert!(
        options.iter().all(|set| !set.is_empty()),
        "the can hides at the back of a crowded tier: {options:?}"
    );
    // Minimal sets, smallest first.
    for (i, a) in options.iter().enumerate() {
        assert!(
            options[..i].iter().all(|b| b.len() <= a.len()),
            "{options:?}"
        );
        for b in &options[..i] {
            assert!(!b.iter().all(|o| a.contains(o)), "{b:?} is inside {a:?}");
        }
    }
    for name in &options[0] {
        let o = scene.find(name).unwrap();
        assert!(o.is_movable(), "{name} is a fixture");
        let id = o.id();
        scene.remove(id);
    }
    let world = CollisionWorld::new(&scene);
    assert_eq!(
        blockers.grasp_options_of(&scene, &world, &shelf.robot, &target),
        Some(vec![vec![]])
    );
    assert_eq!(
        blockers.grasp_options_of(&scene, &world, &shelf.robot, "no-such-object"),
        None
    );
    // Out of the arm's reach, nothing that is moved makes it graspable: no option at all
    // (a ghost there is one the loop passes over for the next mode).
    let id = scene.find(&target).unwrap().id();
    let mut far = *scene.find(&target).unwrap().pose();
    far.translation.vector.x += 1.5;
    scene.set_pose(id, far).unwrap();
    let world = CollisionWorld::new(&scene);
    assert_eq!(
        blockers.grasp_options_of(&scene, &world, &shelf.robot, &target),
        None
    );
}

#[test]
fn obstructions_can_be_cleared_in_order_and_respect_the_cap() {
    for seed in [0, 1, 2] {
        let shelf = shelf(15, seed);
        let params = stream_params(&shelf.setup.params);
        let scene = &shelf.setup.scene;
        let target = scene.target().unwrap().name().to_string();
        let mut blockers = GraspBlockers::new(&shelf.setup.streams, &params).unwrap();
        let found = blockers.obstructions(scene, &shelf.robot, &target, &[], 20);
        assert!(!found.offered.contains(&target));
        for (o, options) in &found.options {
            assert!(
                *o == target || found.offered.contains(o),
                "{o} is not offered"
            );
            assert!(!options.is_empty(), "{o} is constrained with no option");
            for b in options.iter().flatten() {
                assert!(
                    found.offered.contains(b),
                    "{b} blocks {o} but is not offered"
                );
            }
        }
        assert!(
            clearable_in_order(&found, &target),
            "seed {seed}: no order clears the target: {}",
            found.describe()
        );
        let capped = blockers.obstructions(scene, &shelf.robot, &target, &[], 2);
        assert_eq!(
            capped.offered.as_slice(),
            &found.offered[..found.offered.len().min(2)]
        );
        assert!(
            clearable_in_order(&capped, &target),
            "{}",
            capped.describe()
        );
    }
}

#[test]
fn regression_blockers_of_blockers_past_the_walk_depth_were_offered_as_free() {
    // The walk follows blockers of blockers three deep; an object it reached at the last
    // level was offered without its options, as if a grasp reached it as things stand, and
    // every skeleton that picked it carried the infeasibility penalty.
    let mut deep = 0;
    for seed in [0, 1, 2, 3] {
        let shelf = shelf(15, seed);
        let params = stream_params(&shelf.setup.params);
        let scene = &shelf.setup.scene;
        let world = CollisionWorld::new(scene);
        let target = scene.target().unwrap().name().to_string();
        let mut blockers = GraspBlockers::new(&shelf.setup.streams, &params).unwrap();
        let found = blockers.obstructions(scene, &shelf.robot, &target, &[], 20);
        for o in &found.offered {
            if found.options.iter().any(|(n, _)| n == o) {
                continue;
            }
            deep += 1;
            assert_eq!(
                blockers.grasp_options_of(scene, &world, &shelf.robot, o),
                Some(vec![vec![]]),
                "seed {seed}: {o} is offered as free but no grasp reaches it: {}",
                found.describe()
            );
        }
    }
    assert!(deep > 0, "no object was offered as free");
}
