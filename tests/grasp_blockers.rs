//! What the loop offers the search besides occluders: the objects in the way of grasping the
//! target on a generated shelf (runner::blockers).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use imagine_tamp::geometry::collision::CollisionWorld;
use imagine_tamp::runner::blockers::GraspBlockers;
use imagine_tamp::scenario::{ScenarioKind, ScenarioSpec, generate};

#[test]
fn clearing_the_blockers_of_the_least_obstructed_grasp_frees_it() {
    let spec = ScenarioSpec::new(ScenarioKind::Shelf, 12, 0).unwrap();
    let mut scene = generate(&spec).unwrap().scene;
    let target = scene.target().unwrap().name().to_string();
    let mut blockers = GraspBlockers::new(&scene).unwrap();
    let world = CollisionWorld::new(&scene);
    let first = blockers.blockers_of(&scene, &world, &target).unwrap();
    assert!(
        !first.is_empty(),
        "the can hides at the back of a crowded tier"
    );
    for name in &first {
        let o = scene.find(name).unwrap();
        assert!(o.is_movable(), "{name} is a fixture");
        let id = o.id();
        scene.remove(id);
    }
    let world = CollisionWorld::new(&scene);
    assert_eq!(blockers.blockers_of(&scene, &world, &target), Some(vec![]));
    assert_eq!(blockers.blockers_of(&scene, &world, "no-such-object"), None);
}

#[test]
fn obstructions_put_prerequisites_first_and_respect_the_cap() {
    let spec = ScenarioSpec::new(ScenarioKind::Shelf, 12, 0).unwrap();
    let scene = generate(&spec).unwrap().scene;
    let target = scene.target().unwrap().name().to_string();
    let mut blockers = GraspBlockers::new(&scene).unwrap();
    let offered = blockers.obstructions(&scene, &target, &[], 20);
    assert!(!offered.contains(&target));
    let world = CollisionWorld::new(&scene);
    // Each offered object comes after everything that blocks its own best grasp, unless the
    // two block each other.
    for (i, name) in offered.iter().enumerate() {
        let own = blockers
            .blockers_of(&scene, &world, name)
            .unwrap_or_default();
        for b in own {
            if let Some(j) = offered.iter().position(|o| *o == b) {
                let mutual = blockers
                    .blockers_of(&scene, &world, &b)
                    .unwrap_or_default()
                    .contains(name);
                assert!(j < i || mutual, "{b} blocks {name} but is offered after it");
            }
        }
    }
    let capped = blockers.obstructions(&scene, &target, &[], 2);
    assert_eq!(capped.as_slice(), &offered[..offered.len().min(2)]);
}
