//! The object-search problem says which objects stand in the way of a grasp: every skeleton
//! the search finds moves all objects of one of the target's grasp options before it picks
//! the target, and the pricing then compares skeletons that differ in where the detect goes.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use imagine_tamp::config::RunConfig;
use imagine_tamp::exec::Executor;
use imagine_tamp::render::Viewpoint;
use imagine_tamp::robot::RobotModel;
use imagine_tamp::runner::{DecisionInput, TrialSetup, decide, panda_context, stream_params};
use imagine_tamp::streams::BuiltinResolver;
use nalgebra::{Point3, Vector3};

#[test]
fn every_skeleton_clears_one_grasp_option_before_the_pick() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = RunConfig::load(&root.join("problems/object-search/shelf.toml"), &[]).unwrap();
    let setup = TrialSetup::from_config(&config, &BuiltinResolver).unwrap();
    let mut exec = setup.simulator(&config.executor).unwrap();
    let robot = panda_context(&RobotModel::panda(), &exec.robot_state().unwrap()).unwrap();
    let target = setup.scene.target().unwrap();
    let centre = target.aabb().center();
    let camera = Viewpoint::aimed(
        Point3::new(0.2, centre.y, centre.z + 0.05),
        centre,
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap()
    .camera(64, 64)
    .unwrap();
    let stream_params = stream_params(&setup.params);
    let mut movable: Vec<String> = setup
        .scene
        .movable_objects()
        .filter(|o| o.id() != target.id())
        .map(|o| o.name().to_string())
        .collect();
    movable.truncate(3);
    assert_eq!(
        movable.len(),
        3,
        "the shipped shelf has three objects besides the can"
    );
    let (a, b, c) = (movable[0].clone(), movable[1].clone(), movable[2].clone());
    // Either both a and b go, or c does.
    let grasp_options = vec![(
        target.name().to_string(),
        vec![vec![a.clone(), b.clone()], vec![c.clone()]],
    )];
    let decision = decide(&DecisionInput {
        domain: &setup.domain,
        stream_file: &setup.stream_file,
        streams: &setup.streams,
        scene: &setup.scene,
        robot: &robot,
        params: &setup.params,
        stream_params: &stream_params,
        target_located: false,
        held: None,
        cameras: &[camera],
        max_occluders: 4,
        offered: Some(&movable),
        grasp_options: &grasp_options,
        seed: 7,
        memo: None,
    })
    .unwrap();
    let text = decision.problem.text.clone();
    assert!(
        text.contains(&format!("(constrained {})", target.name())),
        "{text}"
    );
    assert!(text.contains(&format!(
        "(blocks {a} p-{a} {} grasp-option-0)",
        target.name()
    )));
    assert!(text.contains(&format!(
        "(blocks {c} p-{c} {} grasp-option-1)",
        target.name()
    )));
    assert!(!decision.skeletons().is_empty());
    let pick_target = format!("pick({})", target.name());
    for skeleton in decision.skeletons() {
        let outline = skeleton.outline();
        let steps: Vec<&str> = outline.split(" → ").collect();
        let at = steps.iter().position(|s| *s == pick_target).unwrap();
        let placed = |o: &str| steps[..at].contains(&format!("place({o})").as_str());
        assert!(
            (placed(&a) && placed(&b)) || placed(&c),
            "picks the target before clearing a grasp: {outline}"
        );
    }
}
