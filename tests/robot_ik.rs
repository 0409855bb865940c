//! IK on the shipped Panda: cold-start success on reachable targets, limits, modes,
//! filters and batch determinism.

#![allow(clippy::expect_used)] // test helpers outside #[test] functions

use imagine_tamp::robot::{
    IkBatchStats, IkConfig, IkError, IkMode, IkSolver, RobotModel, derive_seed, ik::AcceptAll,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn reachable_targets(model: &RobotModel, count: usize, seed: u64) -> Vec<Isometry3<f64>> {
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let q = model.random_configuration(&mut rng);
            model.link_pose(&q, tcp).expect("fk")
        })
        .collect()
}

fn check_solution(model: &RobotModel, target: &Isometry3<f64>, q: &[f64]) -> bool {
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let reached = model.link_pose(q, tcp).expect("fk");
    let position = (reached.translation.vector - target.translation.vector).norm();
    let angle = reached.rotation.angle_to(&target.rotation);
    model.within_limits(q, 0.0) && position <= 1e-3 && angle <= 1f64.to_radians()
}

fn success_rate(count: usize) -> (usize, usize) {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp).expect("solver");
    let targets = reachable_targets(&model, count, 2024);
    let results = solver.solve_batch(&targets, 99, &AcceptAll);
    let solved = results
        .iter()
        .zip(&targets)
        .filter(|(r, t)| r.as_ref().is_ok_and(|s| check_solution(&model, t, &s.q)))
        .count();
    (solved, count)
}

#[test]
fn cold_start_ik_solves_at_least_99_5_percent_of_1000_reachable_targets() {
    let (solved, count) = success_rate(1000);
    assert!(
        solved * 1000 >= count * 995,
        "solved {solved} of {count} reachable targets"
    );
}

#[test]
fn solution_independently_verified_and_inside_limits() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp).expect("solver");
    let target = Isometry3::from_parts(
        Translation3::new(0.5, 0.1, 0.3),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.3),
    );
    let solution = solver.solve(&target, 1).expect("reachable top-down grasp");
    assert!(check_solution(&model, &target, &solution.q));
    assert_eq!(solution.q.len(), 8);
    assert!(solution.position_error <= 1e-3);
}

#[test]
fn unreachable_target_fails_with_best_error() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp)
        .expect("solver")
        .with_config(IkConfig {
            max_attempts: 5,
            // The reach bound refuses far poses only when the orientation is fixed too:
            // position-only, every attempt runs and reports how close it came.
            mode: IkMode::PositionOnly,
            ..IkConfig::default()
        });
    let far = Isometry3::translation(2.0, 0.0, 0.5);
    match solver.solve(&far, 5) {
        Err(IkError::NoSolution {
            attempts,
            best_position_error,
            ..
        }) => {
            assert_eq!(attempts, 5);
            // The arm reaches about 0.86 m from the shoulder at 0.333 m height.
            assert!(best_position_error > 0.9, "best {best_position_error}");
        }
        other => panic!("expected failure, got {other:?}"),
    }
}

#[test]
fn pose_beyond_the_arms_span_fails_without_an_attempt() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp).expect("solver");
    let far = Isometry3::translation(2.0, 0.0, 0.5);
    match solver.solve(&far, 5) {
        Err(error @ IkError::OutOfReach { wrist, span }) => {
            assert!(wrist.0 > span.1, "{wrist:?} vs {span:?}");
            assert!(error.to_string().contains("out of reach"), "{error}");
        }
        other => panic!("expected out of reach, got {other:?}"),
    }
}

#[test]
fn position_only_mode_ignores_orientation() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp)
        .expect("solver")
        .with_config(IkConfig {
            mode: IkMode::PositionOnly,
            ..IkConfig::default()
        });
    // Pointing straight up at this spot is not required in position-only mode.
    let target = Isometry3::from_parts(
        Translation3::new(0.4, -0.2, 0.5),
        UnitQuaternion::identity(),
    );
    let solution = solver.solve(&target, 3).expect("position is reachable");
    let reached = model.link_pose(&solution.q, tcp).expect("fk");
    assert!((reached.translation.vector - target.translation.vector).norm() <= 1e-3);
}

#[test]
fn filter_rejections_force_other_solutions() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp).expect("solver");
    let target = reachable_targets(&model, 1, 11)[0];
    // Only accept elbow configurations with joint 1 positive: a real restriction of the set.
    let filter = |q: &[f64]| q[0] > 0.0;
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    match solver.solve_with(&target, None, &filter, &mut rng) {
        Ok(solution) => {
            assert!(solution.q[0] > 0.0);
            assert!(check_solution(&model, &target, &solution.q));
        }
        Err(IkError::NoSolution { rejected, .. }) => assert!(rejected > 0),
        Err(other) => panic!("unexpected error {other}"),
    }
    let reject_all = |_: &[f64]| false;
    match solver.solve_with(&target, None, &reject_all, &mut rng) {
        Err(IkError::NoSolution { rejected, .. }) => assert!(rejected > 0),
        other => panic!("a filter rejecting everything must fail, got {other:?}"),
    }
}

#[test]
fn initial_guess_at_the_answer_converges_immediately() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp).expect("solver");
    let q = vec![0.2, -0.3, 0.1, -2.0, 0.2, 1.9, 0.7, 0.01];
    let target = model.link_pose(&q, tcp).expect("fk");
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let solution = solver
        .solve_with(&target, Some(&q), &AcceptAll, &mut rng)
        .expect("already there");
    assert_eq!(solution.attempts, 1);
    assert_eq!(solution.iterations, 1);
    // Values outside the chain come from the guess.
    assert_eq!(solution.q[7], 0.01);
}

#[test]
fn batch_is_deterministic_across_thread_counts() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp).expect("solver");
    let targets = reachable_targets(&model, 40, 5);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| solver.solve_batch(&targets, 17, &AcceptAll))
    };
    let one = run(1);
    let three = run(3);
    assert_eq!(one, three);
    // And each entry equals a sequential solve with the derived seed.
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(17, 4));
    assert_eq!(
        one[4],
        solver.solve_with(&targets[4], None, &AcceptAll, &mut rng)
    );
    assert!(IkBatchStats::of(&one).solved >= 39);
}

#[test]
fn batch_multi_returns_distinct_solutions() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp).expect("solver");
    let targets = reachable_targets(&model, 3, 21);
    let all = solver.solve_batch_multi(&targets, 4, 2, &AcceptAll);
    assert_eq!(all.len(), 3);
    for (solutions, target) in all.iter().zip(&targets) {
        assert!(solutions.len() >= 3);
        for s in solutions {
            assert!(check_solution(&model, target, &s.q));
        }
        // A redundant arm: independent restarts land on different configurations.
        let spread = solutions
            .iter()
            .map(|s| (s.q[0] - solutions[0].q[0]).abs())
            .fold(0.0, f64::max);
        assert!(spread > 1e-3);
    }
}

#[test]
fn restarts_begin_at_the_library_seeds_in_their_ranked_order_before_any_uniform_draw() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let solver = IkSolver::new(&model, tcp).expect("solver");
    let library = solver.seed_library();
    let chain = solver.chain();
    // A target only one seed reaches exactly, and a start far from it; with a single
    // iteration per attempt, an attempt converges only when it starts at that seed.
    let seed_index = 123;
    let target = chain
        .pose(library.configuration(seed_index).expect("seed"))
        .expect("fk");
    let start = model.neutral_configuration();
    let all = library.len();
    let restarts = library.restarts(
        &target,
        &chain.extract(&start).expect("chain values"),
        chain.limits(),
        all,
    );
    let rank = restarts
        .iter()
        .position(|&i| i == seed_index)
        .expect("every seed is ranked when all are asked for");
    let one_step = IkConfig {
        max_iterations: 1,
        max_attempts: all + 1,
        library_restarts: all,
        ..IkConfig::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let solution = solver
        .clone()
        .with_config(one_step)
        .solve_with(&target, Some(&start), &AcceptAll, &mut rng)
        .expect("the seed that reaches the target is among the restarts");
    assert_eq!(
        solution.attempts,
        rank + 2,
        "first attempt, then the ranked seeds"
    );
    let reached = chain.extract(&solution.q).expect("chain values");
    assert_eq!(reached, library.configuration(seed_index).expect("seed"));

    // Without library restarts the same budget of uniform draws never lands on it.
    let uniform = IkConfig {
        library_restarts: 0,
        max_attempts: 64,
        ..one_step
    };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    assert!(
        solver
            .clone()
            .with_config(uniform)
            .solve_with(&target, Some(&start), &AcceptAll, &mut rng)
            .is_err()
    );
}

#[test]
fn a_solve_gives_up_after_its_rejection_budget_and_reports_the_attempts_it_made() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let target = reachable_targets(&model, 1, 11)[0];
    let refusals = std::sync::atomic::AtomicUsize::new(0);
    let reject_all = |_: &[f64]| {
        refusals.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        false
    };
    let solve = |config: IkConfig| {
        refusals.store(0, std::sync::atomic::Ordering::Relaxed);
        let solver = IkSolver::new(&model, tcp)
            .expect("solver")
            .with_config(config);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let error = solver
            .solve_with(&target, None, &reject_all, &mut rng)
            .expect_err("a filter refusing everything fails the solve");
        (error, refusals.load(std::sync::atomic::Ordering::Relaxed))
    };
    let budget = IkConfig {
        max_attempts: 20,
        ..IkConfig::default()
    };
    // The target is reachable, so attempts converge; the default never stops early.
    let (full, asked) = solve(budget);
    let IkError::NoSolution {
        attempts, rejected, ..
    } = full
    else {
        panic!("expected NoSolution, got {full:?}");
    };
    assert_eq!(attempts, 20);
    assert_eq!(rejected, asked);
    assert!(rejected > 3, "only {rejected} attempts converged");

    let (capped, asked) = solve(IkConfig {
        max_rejections: 3,
        ..budget
    });
    let IkError::NoSolution {
        attempts, rejected, ..
    } = capped
    else {
        panic!("expected NoSolution, got {capped:?}");
    };
    assert_eq!((rejected, asked), (3, 3), "stops at the third refusal");
    assert!(
        (3..20).contains(&attempts),
        "gave up at attempt {attempts}, not after every attempt"
    );
}
