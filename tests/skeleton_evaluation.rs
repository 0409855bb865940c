//! Skeleton evaluation on the shipped shelf: the soup can hides behind the cereal box. Unit
//! cost prefers detecting at once; the visibility-aware cost prices each detect in the scene
//! its prefix leaves, so a detect after moving the cereal box costs less than one before.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use imagine_tamp::evaluate::{
    CostTerm, EvaluationProblem, GeometricEvaluator, Skeleton, SkeletonEvaluator,
    UnitCostEvaluator, cheapest,
};
use imagine_tamp::geometry::Scene;
use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem, lower_stream, read_source};
use imagine_tamp::robot::RobotModel;
use imagine_tamp::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use imagine_tamp::search::{SearchConfig, search};
use imagine_tamp::streams::{
    BindingTable, BuiltinResolver, RobotContext, StreamParams, StreamSet, Value, ValueTable,
};
use imagine_tamp::task::ground;
use imagine_tamp::task::optimistic::{OptimisticOptions, instantiate};

fn path(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[test]
fn detects_are_priced_in_the_scene_their_prefix_leaves() {
    let (domain, _) =
        lower_domain(&read_source(&path("domains/object-search/domain.pddl")).unwrap()).unwrap();
    let (problem, _) = lower_problem(
        &read_source(&path("problems/object-search/shelf-hidden-soup.pddl")).unwrap(),
    )
    .unwrap();
    check_problem(&domain, &problem).unwrap();
    let (streams, _) =
        lower_stream(&read_source(&path("streams/object-search.pddl")).unwrap()).unwrap();
    let optimistic =
        instantiate(&domain, &problem, &streams, &OptimisticOptions::default()).unwrap();
    let task = ground(&domain, &optimistic.problem).unwrap();
    let result = search(
        &task,
        &SearchConfig {
            k: 10,
            ..SearchConfig::default()
        },
    )
    .unwrap();
    let skeletons: Vec<Skeleton> = result
        .plans
        .iter()
        .map(|p| Skeleton::from_plan(p, &task))
        .collect();

    let set = StreamSet::bind(&streams, &BindingTable::new(), &BuiltinResolver).unwrap();
    let scene = Scene::load(&path("problems/shelf/scene.toml")).unwrap();
    let mut values = ValueTable::new();
    for name in ["soup_can", "cereal_box", "tea_box"] {
        values.insert(
            format!("p-{name}"),
            Value::Pose(*scene.find(name).unwrap().pose()),
        );
    }
    let model = RobotModel::panda();
    let tcp = model.require_link(PANDA_TCP_LINK).unwrap();
    let mut conf = PANDA_READY_ARM.to_vec();
    conf.push(0.04);
    let robot = RobotContext::new(model, tcp, *scene.robot_base(), conf).unwrap();
    let params = StreamParams::default();
    let problem = EvaluationProblem {
        domain: &domain,
        task: &task,
        placeholders: &optimistic.placeholders,
        streams: &set,
        values: &values,
        scene: &scene,
        robot: &robot,
        params: &params,
        pose_fluent: "at-pose",
        samples_per_action: 4,
        seed: 1,
    };

    let uc = UnitCostEvaluator.evaluate(&skeletons, &problem);
    let uc_best = &skeletons[cheapest(&uc).unwrap()];
    assert_eq!(
        uc_best.actions[0].schema, "detect",
        "unit cost detects at once"
    );

    let mc = GeometricEvaluator::effort_and_visibility().evaluate(&skeletons, &problem);
    // The detect of π1 sees the can hidden; the detect after the move sees it exposed.
    let pi1 = mc
        .iter()
        .zip(&skeletons)
        .find(|(_, s)| s.len() == 2)
        .unwrap()
        .0;
    let detect_first = pi1.actions[0].cost;
    assert_eq!(pi1.actions[0].term, CostTerm::View);
    let detect_after = |occluder: &str| {
        let (estimate, _) = mc
            .iter()
            .zip(&skeletons)
            .find(|(_, s)| {
                s.len() == 4 && s.actions[0].schema == "pick" && s.actions[0].args[0] == occluder
            })
            .unwrap();
        let detect = estimate
            .actions
            .iter()
            .find(|a| a.term == CostTerm::View)
            .unwrap();
        assert!(detect.feasible);
        detect.cost
    };
    // Moving the cereal box (in front of the can) exposes it most; the tea box helps less.
    let after_cereal = detect_after("cereal_box");
    let after_tea = detect_after("tea_box");
    assert!(after_cereal < after_tea, "{after_cereal} vs {after_tea}");
    assert!(after_tea < detect_first, "{after_tea} vs {detect_first}");
    // c_view is a convex combination of terms in [0, 1].
    for c in [detect_first, after_cereal, after_tea] {
        assert!((0.0..=1.0).contains(&c), "{c}");
    }

    // Same seed, same numbers.
    let again = GeometricEvaluator::effort_and_visibility().evaluate(&skeletons, &problem);
    assert_eq!(
        mc.iter().map(|e| e.total).collect::<Vec<_>>(),
        again.iter().map(|e| e.total).collect::<Vec<_>>()
    );
}
