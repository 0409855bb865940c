//! Motion planning: analytic gradients against finite differences, walls that force a detour
//! (and are never crossed), held objects, reproducibility across seeds and thread counts,
//! RRT-Connect around an obstacle, and time parameterisation within the limits.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use imagine_tamp::geometry::collision::RobotCollisionChecker;
use imagine_tamp::geometry::pose::pose_from_translation;
use imagine_tamp::geometry::{Scene, SceneObject, Shape};
use imagine_tamp::motion::{
    HeldObject, MotionConfig, MotionError, MotionPlanner, MotionRequest, MotionScene,
    MotionValidity, OptimizerConfig, PathValidator, PlanMethod, PlannedJoints, RrtConfig,
    TrajectoryCost, limit_ratios,
};
use imagine_tamp::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use imagine_tamp::robot::{JointTrajectory, RobotModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The ready pose with joint 1 at `q1` and the gripper open.
fn ready_with_q1(q1: f64) -> Vec<f64> {
    let mut q = PANDA_READY_ARM.to_vec();
    q[0] = q1;
    q.push(0.04);
    q
}

/// A wall in front of the robot, between a start swung to the right and a goal swung to the
/// left: at the ready pose the hand sweeps through it at a radius of about 0.31 m.
fn wall_scene(top: f64) -> Scene {
    let mut scene = Scene::new("wall");
    scene
        .insert(SceneObject::new(
            "wall",
            Shape::cuboid(0.04, 0.3, top),
            pose_from_translation(0.31, 0.0, 0.5 * top),
        ))
        .unwrap();
    scene
}

fn planner(config: MotionConfig) -> MotionPlanner {
    MotionPlanner::new(&RobotModel::panda())
        .unwrap()
        .with_config(config)
        .unwrap()
}

/// An independent exact check of a returned trajectory at 1 mrad, held object included.
fn independently_free(
    planner: &MotionPlanner,
    scene: &MotionScene,
    trajectory: &JointTrajectory,
    held: Option<&HeldObject>,
) -> bool {
    let mut checker =
        RobotCollisionChecker::new(planner.model(), scene.collision_world(), *scene.base());
    if let Some(held) = held {
        checker = checker.with_attached(held.attached_object());
    }
    let start = trajectory.start().unwrap().to_vec();
    let validator = PathValidator::new(
        planner.model(),
        checker,
        planner.planned_joints(),
        start,
        0.001,
        *scene.base(),
    )
    .with_floor(scene.floor());
    let planned: Vec<Vec<f64>> = trajectory
        .waypoints
        .iter()
        .map(|q| planner.planned_joints().extract(q))
        .collect();
    validator.path_free(&planned)
}

fn assert_gradient_matches(cost: &TrajectoryCost<f64>, x: &[f64]) {
    let mut ws = cost.workspace();
    let mut grad = vec![0.0; x.len()];
    let value = cost.evaluate(x, Some(&mut grad), &mut ws);
    assert!(
        value.collision > 0.0,
        "the scene term must be active: {value:?}"
    );
    let h = 1e-6;
    let mut worst = 0.0f64;
    for k in 0..x.len() {
        let mut plus = x.to_vec();
        let mut minus = x.to_vec();
        plus[k] += h;
        minus[k] -= h;
        let fd = (cost.evaluate(&plus, None, &mut ws).total
            - cost.evaluate(&minus, None, &mut ws).total)
            / (2.0 * h);
        let error = (fd - grad[k]).abs() / (1.0 + grad[k].abs());
        worst = worst.max(error);
        assert!(
            error < 1e-4,
            "variable {k}: analytic {} vs finite difference {fd}",
            grad[k]
        );
    }
    assert!(
        grad.iter().any(|g| g.abs() > 1.0),
        "gradient should not vanish"
    );
    eprintln!("worst relative gradient error {worst:.2e}");
}

/// A scene with every primitive near the swept path, plus a held box and the floor.
#[test]
fn gradients_match_finite_differences() {
    let mut scene = wall_scene(0.5);
    scene
        .insert(SceneObject::new(
            "can",
            Shape::cylinder(0.08, 0.3),
            pose_from_translation(0.22, 0.22, 0.45),
        ))
        .unwrap();
    scene
        .insert(SceneObject::new(
            "ball",
            Shape::Sphere { radius: 0.06 },
            pose_from_translation(0.2, -0.22, 0.55),
        ))
        .unwrap();
    scene
        .insert(SceneObject::new(
            "rail",
            Shape::Capsule {
                radius: 0.03,
                half_height: 0.3,
            },
            pose_from_translation(0.0, 0.3, 0.7),
        ))
        .unwrap();
    let world = MotionScene::new(&scene).with_floor(0.0);
    let model = RobotModel::panda();
    let tcp = model.link_id(PANDA_TCP_LINK).unwrap();
    let held = HeldObject::new(
        Shape::cuboid(0.04, 0.04, 0.12),
        tcp,
        pose_from_translation(0.0, 0.0, 0.03),
    )
    .ignoring_links(
        ["panda_hand", "panda_leftfinger", "panda_rightfinger"]
            .iter()
            .map(|n| model.link_id(n).unwrap()),
    );
    let planner = planner(MotionConfig::default());
    let (start, goal) = (ready_with_q1(-1.3), ready_with_q1(1.3));
    for held in [None, Some(&held)] {
        let mut request = MotionRequest::new(&start, &goal);
        request.held = held;
        let cost: TrajectoryCost<f64> = planner.trajectory_cost(&world, &request).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let x: Vec<f64> = cost
            .straight_line()
            .iter()
            .map(|v| v + rng.random_range(-0.05..0.05))
            .collect();
        assert_gradient_matches(&cost, &x);

        // The f32 kernel planning uses agrees with the f64 reference.
        let fast: TrajectoryCost<f32> = planner.trajectory_cost(&world, &request).unwrap();
        let (mut g64, mut g32) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        let v64 = cost.evaluate(&x, Some(&mut g64), &mut cost.workspace());
        let v32 = fast.evaluate(&x, Some(&mut g32), &mut fast.workspace());
        assert!((v64.total - v32.total).abs() < 1e-4 * v64.total.abs().max(1.0));
        let diff: f64 = g64.iter().zip(&g32).map(|(a, b)| (a - b) * (a - b)).sum();
        let norm: f64 = g64.iter().map(|a| a * a).sum();
        assert!(diff.sqrt() < 1e-3 * norm.sqrt(), "f32 gradient drifts");
    }
}

#[test]
fn a_wall_forces_a_detour_and_is_never_crossed() {
    let scene = wall_scene(0.5);
    let world = MotionScene::new(&scene).with_floor(0.0);
    let (start, goal) = (ready_with_q1(-1.3), ready_with_q1(1.3));
    let request = MotionRequest::new(&start, &goal).with_seed(3);
    let planner = planner(MotionConfig::default());
    let validator = planner.validator(&world, &request).unwrap();
    let joints = planner.planned_joints();
    assert!(
        !validator.segment_free(&joints.extract(&start), &joints.extract(&goal)),
        "the straight line must cross the wall"
    );

    let plan = planner.plan_request(&world, &request).unwrap();
    assert_ne!(plan.method, PlanMethod::Direct);
    assert!(independently_free(&planner, &world, &plan.trajectory, None));
    assert_eq!(plan.trajectory.start().unwrap(), start.as_slice());
    let end = plan.trajectory.end().unwrap();
    assert!(end.iter().zip(&goal).all(|(a, b)| (a - b).abs() < 1e-12));
    let straight = imagine_tamp::robot::joint_distance(&start, &goal);
    assert!(
        plan.trajectory.joint_path_length() > straight + 1e-3,
        "a detour is longer"
    );

    // Too thin to be seen between sparse samples, with only four waypoints: whatever the
    // optimiser believes, nothing that crosses it comes back.
    let mut thin = Scene::new("thin wall");
    thin.insert(SceneObject::new(
        "sheet",
        Shape::cuboid(0.004, 0.6, 0.7),
        pose_from_translation(0.31, 0.0, 0.35),
    ))
    .unwrap();
    let thin = MotionScene::new(&thin).with_floor(0.0);
    let coarse = planner_with(|c| {
        c.optimizer.waypoints = 4;
        c.sampling_fallback = false;
    });
    match coarse.plan_request(&thin, &request) {
        Ok(plan) => assert!(independently_free(&coarse, &thin, &plan.trajectory, None)),
        Err(e) => assert!(matches!(e, MotionError::NoPath { .. }), "{e}"),
    }

    // Planning joint 1 alone, the only way from start to goal sweeps through the wall: every
    // stage (optimiser and sampling fallback) must fail rather than return that sweep.
    let model = RobotModel::panda();
    let swing_only = planner_with(|_| {})
        .with_planned_joints(PlannedJoints::named(&model, &["panda_joint1"]).unwrap())
        .unwrap();
    let err = swing_only.plan_request(&world, &request).unwrap_err();
    assert!(matches!(err, MotionError::NoPath { .. }), "{err}");
}

fn planner_with(edit: impl FnOnce(&mut MotionConfig)) -> MotionPlanner {
    let mut config = MotionConfig::default();
    edit(&mut config);
    planner(config)
}

#[test]
fn the_held_object_is_kept_clear_of_the_scene() {
    // A low wall the bare arm passes over, but a long held bar hanging below the hand hits.
    let scene = wall_scene(0.3);
    let world = MotionScene::new(&scene).with_floor(0.0);
    let model = RobotModel::panda();
    let tcp = model.link_id(PANDA_TCP_LINK).unwrap();
    let held = HeldObject::new(
        Shape::cuboid(0.03, 0.03, 0.2),
        tcp,
        pose_from_translation(0.0, 0.0, 0.09),
    )
    .ignoring_links(
        ["panda_hand", "panda_leftfinger", "panda_rightfinger"]
            .iter()
            .map(|n| model.link_id(n).unwrap()),
    );
    let (start, goal) = (ready_with_q1(-1.3), ready_with_q1(1.3));
    let planner = planner(MotionConfig::default());
    let joints = planner.planned_joints();
    let (a, b) = (joints.extract(&start), joints.extract(&goal));
    let bare = MotionRequest::new(&start, &goal);
    let holding = MotionRequest::new(&start, &goal)
        .holding(&held)
        .with_seed(5);
    assert!(
        planner
            .validator(&world, &bare)
            .unwrap()
            .segment_free(&a, &b)
    );
    assert!(
        !planner
            .validator(&world, &holding)
            .unwrap()
            .segment_free(&a, &b)
    );

    let plan = planner.plan_request(&world, &holding).unwrap();
    assert_ne!(plan.method, PlanMethod::Direct);
    assert!(independently_free(
        &planner,
        &world,
        &plan.trajectory,
        Some(&held)
    ));
}

#[test]
fn seeded_runs_are_reproducible_whatever_the_thread_count() {
    let scene = wall_scene(0.5);
    let world = MotionScene::new(&scene).with_floor(0.0);
    let (start, goal) = (ready_with_q1(-1.3), ready_with_q1(1.3));
    let planner = planner(MotionConfig::default());
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            planner
                .plan_request(&world, &MotionRequest::new(&start, &goal).with_seed(seed))
                .unwrap()
        })
    };
    let a = run(1, 11);
    let b = run(2, 11);
    let c = run(3, 11);
    assert_ne!(a.method, PlanMethod::Direct);
    assert_eq!(a.trajectory, b.trajectory);
    assert_eq!(a.trajectory, c.trajectory);
    assert_eq!(a.method, b.method);

    // The sampling planner alone is seeded too.
    let rrt = RrtConfig::default();
    let request = MotionRequest::new(&start, &goal).with_seed(2);
    let first = planner.plan_sampling_only(&world, &request, rrt).unwrap();
    let second = planner.plan_sampling_only(&world, &request, rrt).unwrap();
    assert_eq!(first.trajectory, second.trajectory);
}

#[test]
fn rrt_connect_finds_a_path_around_an_obstacle() {
    let scene = wall_scene(0.5);
    let world = MotionScene::new(&scene).with_floor(0.0);
    let (start, goal) = (ready_with_q1(-1.3), ready_with_q1(1.3));
    let planner = planner(MotionConfig::default());
    let request = MotionRequest::new(&start, &goal).with_seed(8);
    let plan = planner
        .plan_sampling_only(&world, &request, RrtConfig::default())
        .unwrap();
    assert!(plan.sampling_iterations > 0, "the straight line is blocked");
    assert!(plan.path.len() >= 3, "a detour needs a corner");
    assert!(independently_free(&planner, &world, &plan.trajectory, None));
}

#[test]
fn timing_respects_velocity_and_acceleration_limits() {
    let scene = wall_scene(0.5);
    let world = MotionScene::new(&scene).with_floor(0.0);
    let (start, goal) = (ready_with_q1(-1.3), ready_with_q1(1.3));
    for scale in [1.0, 0.3] {
        let planner = planner_with(|c| {
            c.velocity_scale = scale;
            c.acceleration_scale = scale;
        });
        let plan = planner
            .plan_request(&world, &MotionRequest::new(&start, &goal))
            .unwrap();
        let joints = planner.planned_joints();
        let points: Vec<Vec<f64>> = plan
            .trajectory
            .waypoints
            .iter()
            .map(|q| joints.extract(q))
            .collect();
        let limits = planner.timing_limits().scaled(scale, scale);
        let (v, a) = limit_ratios(&points, &plan.trajectory.times, &limits);
        assert!(v <= 1.0 + 1e-9, "velocity at {v} of the limit");
        assert!(a <= 1.0 + 1e-9, "acceleration at {a} of the limit");
        assert!(
            v > 0.2 || a > 0.2,
            "timing should use the limits, not crawl"
        );
        plan.trajectory.validate().unwrap();
    }
}

#[test]
fn bad_requests_are_reported_not_planned() {
    let scene = wall_scene(0.5);
    let world = MotionScene::new(&scene).with_floor(0.0);
    let planner = planner(MotionConfig::default());
    let start = ready_with_q1(-1.3);

    let short = vec![0.0; 3];
    let err = planner.plan(&world, &short, &start, None).unwrap_err();
    assert!(
        matches!(err, MotionError::InvalidConfiguration { .. }),
        "{err}"
    );

    let mut outside = start.clone();
    outside[3] = 0.5;
    let err = planner.plan(&world, &start, &outside, None).unwrap_err();
    assert!(matches!(err, MotionError::OutOfLimits { .. }), "{err}");

    let mut fingers = start.clone();
    fingers[7] = 0.0;
    let err = planner.plan(&world, &start, &fingers, None).unwrap_err();
    assert!(
        matches!(err, MotionError::UnplannedJointMoves { .. }),
        "{err}"
    );

    // The hand inside the wall.
    let inside = ready_with_q1(0.0);
    let err = planner.plan(&world, &start, &inside, None).unwrap_err();
    match err {
        MotionError::InCollision { contacts, .. } => {
            assert!(contacts.contains("wall"), "{contacts}")
        }
        other => panic!("expected a collision, got {other}"),
    }

    let bad = MotionConfig {
        dense_resolution: 0.0,
        ..MotionConfig::default()
    };
    assert!(
        MotionPlanner::new(&RobotModel::panda())
            .unwrap()
            .with_config(bad)
            .is_err()
    );
    let bad = MotionConfig {
        optimizer: OptimizerConfig {
            waypoints: 2,
            ..OptimizerConfig::default()
        },
        ..MotionConfig::default()
    };
    assert!(
        MotionPlanner::new(&RobotModel::panda())
            .unwrap()
            .with_config(bad)
            .is_err()
    );
}

#[test]
fn the_preconditioner_inverts_the_smoothness_hessian() {
    // Only the smoothness terms act: no scene, no self-collision or limit weight.
    let mut config = MotionConfig::default();
    config.weights.self_collision = 0.0;
    config.weights.joint_limits = 0.0;
    let planner = planner(config);
    let world = MotionScene::new(&Scene::new("empty"));
    let (start, goal) = (ready_with_q1(-1.0), ready_with_q1(1.0));
    let cost: TrajectoryCost<f64> = planner
        .trajectory_cost(&world, &MotionRequest::new(&start, &goal))
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let line = cost.straight_line();
    let x: Vec<f64> = line
        .iter()
        .map(|v| v + rng.random_range(-0.2..0.2))
        .collect();
    let mut ws = cost.workspace();
    let (mut g_x, mut g_line) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    cost.evaluate(&x, Some(&mut g_x), &mut ws);
    cost.evaluate(&line, Some(&mut g_line), &mut ws);
    // The cost is quadratic, so P (∇f(x) − ∇f(line)) = x − line.
    let mut dg: Vec<f64> = g_x.iter().zip(&g_line).map(|(a, b)| a - b).collect();
    cost.precondition(&mut dg);
    for ((d, a), b) in dg.iter().zip(&x).zip(&line) {
        assert!((d - (a - b)).abs() < 1e-6, "{d} vs {}", a - b);
    }
    // The straight line is the smoothest path: zero gradient.
    assert!(g_line.iter().all(|g| g.abs() < 1e-9));
}
