//! The run's memo of symbolic plans: a decision that poses a problem again takes its
//! instantiation, grounding and skeletons from the memo and comes out exactly as one that
//! computes them; a problem whose eager tests answer otherwise is computed afresh.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use imagine_tamp::config::RunConfig;
use imagine_tamp::evaluate::Skeleton;
use imagine_tamp::exec::Executor;
use imagine_tamp::render::Viewpoint;
use imagine_tamp::robot::RobotModel;
use imagine_tamp::runner::{
    Decision, DecisionInput, SYMBOLIC_MEMO_CAPACITY, SymbolicMemo, TrialSetup, decide,
    panda_context, stream_params,
};
use imagine_tamp::streams::BuiltinResolver;
use imagine_tamp::tamp::MemoKey;
use nalgebra::{Point3, Vector3};
use std::sync::Arc;

/// What a decision decided: each skeleton's actions and its price.
fn outline(d: &Decision) -> Vec<String> {
    d.order
        .iter()
        .map(|&i| {
            let s: &Skeleton = &d.skeletons()[i];
            let actions: Vec<String> = s.actions.iter().map(|a| a.pddl()).collect();
            format!("{:.12} {}", d.estimates[i].total, actions.join(" "))
        })
        .collect()
}

#[test]
fn a_problem_posed_again_is_decided_from_the_memo_exactly_as_from_scratch() {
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
    let cameras = [camera];
    let stream_params = stream_params(&setup.params);
    let movable: Vec<String> = setup
        .scene
        .movable_objects()
        .filter(|o| o.id() != target.id())
        .map(|o| o.name().to_string())
        .collect();
    assert!(movable.len() > SYMBOLIC_MEMO_CAPACITY, "{movable:?}");
    // The inputs' lifetimes are easiest as 'static: leak the few small values they borrow.
    let memo: &'static SymbolicMemo = Box::leak(Box::new(SymbolicMemo::new()));
    let offers: Vec<&'static [String]> = (0..=SYMBOLIC_MEMO_CAPACITY)
        .map(|i| &*Box::leak(vec![movable[i].clone()].into_boxed_slice()))
        .collect();
    let input = |offered: &'static [String], memo: Option<&'static SymbolicMemo>| DecisionInput {
        domain: &setup.domain,
        stream_file: &setup.stream_file,
        streams: &setup.streams,
        scene: &setup.scene,
        robot: &robot,
        params: &setup.params,
        stream_params: &stream_params,
        target_located: false,
        held: None,
        cameras: &cameras,
        max_occluders: 4,
        offered: Some(offered),
        grasp_options: &[],
        seed: 7,
        memo,
    };

    let fresh = decide(&input(offers[0], None)).unwrap();
    let expected = outline(&fresh);
    assert!(!expected.is_empty());

    assert!(memo.is_empty());
    let first = decide(&input(offers[0], Some(memo))).unwrap();
    assert_eq!(outline(&first), expected);
    assert_eq!(memo.len(), 1, "a computed decision is kept");
    let key = MemoKey {
        text: first.problem.problem.file.text().to_string(),
        k: setup.params.k,
        level: setup.params.max_level,
    };
    assert!(
        !first.symbolic.eager.is_empty(),
        "the shelf's cfree tests run at once"
    );
    let kept = memo.get(&key, |e| e.holds).expect("kept under its text");
    assert!(Arc::ptr_eq(&kept, &first.symbolic));
    assert!(
        memo.get(&key, |e| !e.holds).is_none(),
        "a test answering otherwise invalidates the entry"
    );

    let again = decide(&input(offers[0], Some(memo))).unwrap();
    assert!(
        Arc::ptr_eq(&again.symbolic, &first.symbolic),
        "taken from the memo"
    );
    assert_eq!(outline(&again), expected);
    assert_eq!(again.skeletons(), fresh.skeletons());
    assert_eq!(
        again.symbolic.task.actions.len(),
        fresh.symbolic.task.actions.len()
    );
    assert_eq!(memo.len(), 1, "the same problem is kept once");

    // Other offers are other problems; beyond the capacity the oldest is forgotten.
    for offered in &offers[1..] {
        let d = decide(&input(offered, Some(memo))).unwrap();
        assert_ne!(d.problem.problem.file.text(), key.text);
    }
    assert_eq!(memo.len(), SYMBOLIC_MEMO_CAPACITY);
    assert!(
        memo.get(&key, |e| e.holds).is_none(),
        "the first problem was the oldest"
    );
}
