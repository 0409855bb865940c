//! The motion benchmark behind `imagine-tamp bench motion`: seeded reach problems in the
//! shipped shelf and tabletop scenes, planned one after another with the [`MotionPlanner`],
//! every returned trajectory re-checked independently at a finer resolution, and compared
//! with what a long-budget RRT-Connect solves.
//!
//! A problem is a start configuration and an IK goal for the Panda's tool centre point in
//! front of or between the clutter on the shelf tier or the table: half start near the
//! ready pose, half start at another reach goal in the same scene (moving from one gap in
//! the clutter to another). Goals are collision-free IK solutions; whether a motion exists
//! is what the baseline tells.

use std::time::{Duration, Instant};

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::error::MotionError;
use super::motion_scene::MotionScene;
use super::planner::{MotionConfig, MotionPlanner, MotionRequest, PlanMethod};
use super::rrt_connect::RrtConfig;
use super::validation::{MotionValidity, PathValidator};
use crate::geometry::{Pose, Scene, SceneError};
use crate::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use crate::robot::{IkConfig, IkSolver, KinematicsError, RobotModel, derive_seed};

/// The shipped shelf scene.
pub const SHELF_SCENE: &str = include_str!("../../problems/shelf/scene.toml");
/// The shipped tabletop scene.
pub const TABLETOP_SCENE: &str = include_str!("../../problems/tabletop/scene.toml");

/// Goal draws per problem before the generator gives up.
const MAX_GOAL_DRAWS: usize = 400;

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum MotionBenchError {
    /// A scene did not parse.
    #[error("scene `{name}`: {source}")]
    Scene {
        /// The scene's label.
        name: String,
        /// The parse error.
        source: SceneError,
    },
    /// The benchmark needs at least one scene.
    #[error("no scene to benchmark in")]
    NoScene,
    /// A scene offers no movable object to reach for.
    #[error("scene `{0}` has no movable object to reach for")]
    NothingToReach(String),
    /// No collision-free IK goal could be drawn.
    #[error("scene `{scene}`: no collision-free reach goal in {draws} draws")]
    NoGoal {
        /// The scene.
        scene: String,
        /// Draws made.
        draws: usize,
    },
    /// The robot model or planner could not be set up.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// A kinematic query failed.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
}

/// Settings of the study.
#[derive(Clone, Debug)]
pub struct MotionBenchConfig {
    /// Number of problems (spread evenly over the scenes).
    pub problems: usize,
    /// Seed of the problem generator and of the planner.
    pub seed: u64,
    /// Scenes `(label, scene)`; the shipped shelf and tabletop by default.
    pub scenes: Vec<(String, Scene)>,
    /// Planner settings (the seed is set per problem).
    pub planner: MotionConfig,
    /// Run the long-budget RRT-Connect baseline.
    pub baseline: bool,
    /// Baseline iteration budget per problem.
    pub baseline_iterations: usize,
    /// Baseline wall-clock cap per problem.
    pub baseline_time_limit: Duration,
    /// Resolution of the independent re-check of returned trajectories.
    pub check_resolution: f64,
    /// Floor height of every scene.
    pub floor: f64,
}

impl MotionBenchConfig {
    /// `problems` problems from `seed` in the shipped scenes, with the baseline.
    pub fn shipped(problems: usize, seed: u64) -> Result<Self, MotionBenchError> {
        let scene = |name: &str, text: &str| {
            Scene::from_toml_str(text, &format!("problems/{name}/scene.toml"))
                .map(|s| (name.to_string(), s))
                .map_err(|source| MotionBenchError::Scene {
                    name: name.to_string(),
                    source,
                })
        };
        Ok(Self {
            problems,
            seed,
            scenes: vec![
                scene("shelf", SHELF_SCENE)?,
                scene("tabletop", TABLETOP_SCENE)?,
            ],
            planner: MotionConfig::default(),
            baseline: true,
            baseline_iterations: 50_000,
            baseline_time_limit: Duration::from_secs(20),
            check_resolution: 0.002,
            floor: 0.0,
        })
    }
}

/// One reach problem.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachProblem {
    /// Index into the scenes.
    pub scene: usize,
    /// Start configuration (full).
    pub start: Vec<f64>,
    /// Goal configuration (full).
    pub goal: Vec<f64>,
    /// The tool pose the goal reaches.
    pub target: Pose,
    /// Whether the start is another reach goal (else near the ready pose).
    pub from_reach: bool,
}

/// The outcome of one problem.
#[derive(Clone, Debug, PartialEq)]
pub struct ProblemOutcome {
    /// Whether the planner returned a trajectory.
    pub solved: bool,
    /// Planning time in seconds.
    pub time_s: f64,
    /// Processor time of all threads during planning, seconds (`None` where the platform
    /// does not report it).
    pub cpu_time_s: Option<f64>,
    /// Optimiser iterations over all seeds.
    pub optimizer_iterations: usize,
    /// RRT-Connect iterations of the fallback.
    pub sampling_iterations: usize,
    /// Joint-space length of the returned path (rad).
    pub path_length: f64,
    /// The stage that solved it.
    pub method: Option<PlanMethod>,
    /// Whether the independent re-check found a collision on the returned trajectory.
    pub collision: bool,
    /// Whether the baseline solved it (`None` without a baseline).
    pub baseline_solved: Option<bool>,
    /// The planner's error, if it failed.
    pub error: Option<String>,
}

/// The study's figures.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MotionBenchReport {
    /// Problems run.
    pub problems: usize,
    /// Problems the planner solved.
    pub solved: usize,
    /// `solved / problems`.
    pub success_rate: f64,
    /// Median planning time over all problems, seconds.
    pub median_time_s: f64,
    /// 95th-percentile planning time over all problems, seconds.
    pub p95_time_s: f64,
    /// Mean planning time over all problems, seconds.
    pub mean_time_s: f64,
    /// Median planning time over solved problems, seconds.
    pub median_time_solved_s: f64,
    /// Median processor time (all threads) per problem, seconds.
    pub median_cpu_time_s: Option<f64>,
    /// 95th-percentile processor time per problem, seconds.
    pub p95_cpu_time_s: Option<f64>,
    /// Median joint-space path length of solved problems, rad.
    pub median_path_length: f64,
    /// Returned trajectories in which the independent dense re-check found a collision.
    pub collisions: usize,
    /// Resolution of that re-check.
    pub check_resolution: f64,
    /// Solved by the straight line.
    pub direct: usize,
    /// Solved by the optimiser.
    pub optimized: usize,
    /// Solved by the sampling fallback.
    pub sampled: usize,
    /// Problems the baseline solved (`None` without a baseline).
    pub baseline_solved: Option<usize>,
    /// Problems known solvable: solved by the baseline or by the planner.
    pub solvable: Option<usize>,
    /// `planner-solved ∩ solvable / solvable`.
    pub success_of_solvable: Option<f64>,
    /// Baseline iteration budget.
    pub baseline_iterations: usize,
    /// Baseline wall-clock cap, seconds.
    pub baseline_time_limit_s: f64,
    /// Per-problem outcomes.
    #[serde(skip)]
    pub outcomes: Vec<ProblemOutcome>,
}

/// Draws the problems.
pub fn generate_problems(
    model: &RobotModel,
    planner: &MotionPlanner,
    scenes: &[(String, MotionScene, Scene)],
    count: usize,
    seed: u64,
) -> Result<Vec<ReachProblem>, MotionBenchError> {
    if scenes.is_empty() {
        return Err(MotionBenchError::NoScene);
    }
    let tcp = model.require_link(PANDA_TCP_LINK)?;
    let mut ready = PANDA_READY_ARM.to_vec();
    ready.resize(model.dof(), 0.04);
    model.clamp_to_limits(&mut ready);
    let solver = IkSolver::new(model, tcp)?
        .with_config(IkConfig {
            max_attempts: 8,
            ..IkConfig::default()
        })
        .with_rest_configuration(&ready)?;
    let planned = planner.planned_joints();
    (0..count)
        .map(|k| {
            let scene_index = k % scenes.len();
            let (name, motion_scene, scene) = &scenes[scene_index];
            let request = MotionRequest::new(&ready, &ready);
            let validator = planner.validator(motion_scene, &request)?;
            let free = |q: &[f64]| validator.config_free(&planned.extract(q));
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, k as u64));
            let (goal, target) = draw_goal(&solver, &ready, scene, name, &free, &mut rng, None)?;
            let from_reach = rng.random_bool(0.5);
            let start = if from_reach {
                draw_goal(&solver, &ready, scene, name, &free, &mut rng, Some(&goal))?.0
            } else {
                near_ready(&ready, planned.variables(), model, &free, &mut rng)
            };
            Ok(ReachProblem {
                scene: scene_index,
                start,
                goal,
                target,
                from_reach,
            })
        })
        .collect()
}

/// The ready pose with up to ±0.25 rad of noise per arm joint, collision-free.
fn near_ready(
    ready: &[f64],
    variables: &[usize],
    model: &RobotModel,
    free: &(dyn Fn(&[f64]) -> bool + Sync),
    rng: &mut ChaCha8Rng,
) -> Vec<f64> {
    for _ in 0..100 {
        let mut q = ready.to_vec();
        for &v in variables {
            q[v] += rng.random_range(-0.25..=0.25);
        }
        model.clamp_to_limits(&mut q);
        if free(&q) {
            return q;
        }
    }
    ready.to_vec()
}

/// A collision-free IK goal in front of or between the scene's movable objects (different
/// from `other` by at least 0.3 rad when given).
fn draw_goal(
    solver: &IkSolver,
    ready: &[f64],
    scene: &Scene,
    name: &str,
    free: &(dyn Fn(&[f64]) -> bool + Sync),
    rng: &mut ChaCha8Rng,
    other: Option<&[f64]>,
) -> Result<(Vec<f64>, Pose), MotionBenchError> {
    let objects: Vec<_> = scene.movable_objects().collect();
    if objects.is_empty() {
        return Err(MotionBenchError::NothingToReach(name.to_string()));
    }
    let top_down_allowed = scene
        .fixtures()
        .iter()
        .all(|f| !matches!(f.kind, crate::geometry::FixtureKind::Shelf(_)));
    for _ in 0..MAX_GOAL_DRAWS {
        let a = objects[rng.random_range(0..objects.len())];
        let pa = a.pose().translation.vector;
        let ha = a.shape().local_aabb().half_extents();
        let position = match rng.random_range(0..3) {
            0 => {
                // In front of the object (towards the robot), at its height.
                let standoff = ha.x + rng.random_range(0.015..0.05);
                pa + Vector3::new(
                    -standoff,
                    rng.random_range(-0.02..0.02),
                    rng.random_range(-0.3..0.3) * ha.z,
                )
            }
            1 => {
                // Between it and another object.
                let b = objects[rng.random_range(0..objects.len())];
                let pb = b.pose().translation.vector;
                let mid = 0.5 * (pa + pb);
                mid + Vector3::new(0.0, 0.0, rng.random_range(-0.2..0.2) * ha.z)
            }
            _ => {
                // Behind it, past the occluder, or beside it.
                let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let (dx, dy) = if rng.random_bool(0.5) {
                    (ha.x + rng.random_range(0.03..0.07), 0.0)
                } else {
                    (0.0, side * (ha.y + rng.random_range(0.03..0.06)))
                };
                pa + Vector3::new(dx, dy, rng.random_range(-0.2..0.2) * ha.z)
            }
        };
        let top_down = top_down_allowed && rng.random_bool(0.4);
        let rotation = if top_down {
            let base = Matrix3::from_columns(&[Vector3::x(), -Vector3::y(), -Vector3::z()]);
            Rotation3::from_axis_angle(&Vector3::z_axis(), rng.random_range(-1.5..1.5))
                * Rotation3::from_matrix_unchecked(base)
        } else {
            let base = Matrix3::from_columns(&[-Vector3::z(), Vector3::y(), Vector3::x()]);
            let yaw = rng.random_range(-0.5..0.5);
            let pitch = rng.random_range(-0.25..0.5);
            let roll = rng.random_range(-1.2..1.2);
            Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
                * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
                * Rotation3::from_matrix_unchecked(base)
                * Rotation3::from_axis_angle(&Vector3::z_axis(), roll)
        };
        let world_target = Pose::from_parts(
            Translation3::from(position),
            UnitQuaternion::from_rotation_matrix(&rotation),
        );
        // IK works in the robot's root frame.
        let target = scene.robot_base().inverse() * world_target;
        let filter = |q: &[f64]| {
            free(q)
                && other.is_none_or(|o| {
                    o.iter()
                        .zip(q)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                        > 0.3
                })
        };
        // The first attempt descends from the ready pose, so goals look like a person would
        // pose the arm; restarts are random.
        if let Ok(solution) = solver.solve_with(&target, Some(ready), &filter, rng) {
            return Ok((solution.q, world_target));
        }
    }
    Err(MotionBenchError::NoGoal {
        scene: name.to_string(),
        draws: MAX_GOAL_DRAWS,
    })
}

/// Runs the study.
pub fn run_motion_bench(config: &MotionBenchConfig) -> Result<MotionBenchReport, MotionBenchError> {
    let model = RobotModel::try_panda().map_err(|e| {
        MotionBenchError::Motion(MotionError::InvalidConfig {
            key: "robot",
            message: e.to_string(),
        })
    })?;
    let planner = MotionPlanner::new(&model)?.with_config(config.planner)?;
    let scenes: Vec<(String, MotionScene, Scene)> = config
        .scenes
        .iter()
        .map(|(name, scene)| {
            (
                name.clone(),
                MotionScene::new(scene).with_floor(config.floor),
                scene.clone(),
            )
        })
        .collect();
    let problems = generate_problems(&model, &planner, &scenes, config.problems, config.seed)?;

    let mut outcomes: Vec<ProblemOutcome> = problems
        .iter()
        .enumerate()
        .map(|(k, problem)| {
            let scene = &scenes[problem.scene].1;
            let request = MotionRequest::new(&problem.start, &problem.goal)
                .with_seed(derive_seed(config.seed ^ 0x6d6f_7469_6f6e, k as u64));
            let cpu_before = process_cpu_time();
            let began = Instant::now();
            let result = planner.plan_request(scene, &request);
            let time_s = began.elapsed().as_secs_f64();
            let cpu_time_s = cpu_before
                .zip(process_cpu_time())
                .map(|(a, b)| b.saturating_sub(a).as_secs_f64());
            match result {
                Ok(plan) => ProblemOutcome {
                    solved: true,
                    time_s,
                    cpu_time_s,
                    optimizer_iterations: plan.optimizer.as_ref().map_or(0, |r| r.iterations),
                    sampling_iterations: plan.sampling_iterations,
                    path_length: plan.trajectory.joint_path_length(),
                    method: Some(plan.method),
                    collision: !recheck(
                        &planner,
                        scene,
                        problem,
                        &plan.trajectory.waypoints,
                        config,
                    ),
                    baseline_solved: None,
                    error: None,
                },
                Err(e) => ProblemOutcome {
                    solved: false,
                    time_s,
                    cpu_time_s,
                    optimizer_iterations: 0,
                    sampling_iterations: 0,
                    path_length: 0.0,
                    method: None,
                    collision: false,
                    baseline_solved: None,
                    error: Some(e.to_string()),
                },
            }
        })
        .collect();

    if config.baseline {
        let rrt = RrtConfig {
            max_iterations: config.baseline_iterations,
            shortcut_iterations: 0,
            time_limit: Some(config.baseline_time_limit),
            ..RrtConfig::default()
        };
        let baseline: Vec<bool> = problems
            .par_iter()
            .enumerate()
            .map(|(k, problem)| {
                let scene = &scenes[problem.scene].1;
                let request = MotionRequest::new(&problem.start, &problem.goal)
                    .with_seed(derive_seed(config.seed ^ 0x6261_7365, k as u64));
                planner.plan_sampling_only(scene, &request, rrt).is_ok()
            })
            .collect();
        for (outcome, solved) in outcomes.iter_mut().zip(baseline) {
            outcome.baseline_solved = Some(solved);
        }
    }
    Ok(summarise(config, outcomes))
}

/// The independent dense re-check of a returned trajectory (full configurations).
fn recheck(
    planner: &MotionPlanner,
    scene: &MotionScene,
    problem: &ReachProblem,
    waypoints: &[Vec<f64>],
    config: &MotionBenchConfig,
) -> bool {
    let fine = PathValidator::new(
        planner.model(),
        crate::geometry::collision::RobotCollisionChecker::new(
            planner.model(),
            scene.collision_world(),
            *scene.base(),
        ),
        planner.planned_joints(),
        problem.start.clone(),
        config.check_resolution,
        *scene.base(),
    )
    .with_floor(scene.floor());
    let planned: Vec<Vec<f64>> = waypoints
        .iter()
        .map(|q| planner.planned_joints().extract(q))
        .collect();
    let ends_match = waypoints.first() == Some(&problem.start)
        && waypoints.last().is_some_and(|q| {
            q.iter()
                .zip(&problem.goal)
                .all(|(a, b)| (a - b).abs() < 1e-9)
        });
    ends_match && fine.path_free(&planned)
}

/// Processor time consumed so far by every thread of this process: the sum of the first field
/// of `/proc/self/task/*/schedstat` (nanoseconds on the CPU). Linux only; `None` elsewhere.
/// Unlike wall-clock time it does not grow while other processes hold the cores.
pub fn process_cpu_time() -> Option<Duration> {
    let tasks = std::fs::read_dir("/proc/self/task").ok()?;
    let mut total = 0u64;
    for task in tasks.flatten() {
        let text = std::fs::read_to_string(task.path().join("schedstat")).ok()?;
        total += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(Duration::from_nanos(total))
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    // Nearest-rank percentile.
    let rank = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

fn summarise(config: &MotionBenchConfig, outcomes: Vec<ProblemOutcome>) -> MotionBenchReport {
    let problems = outcomes.len();
    let solved = outcomes.iter().filter(|o| o.solved).count();
    let mut times: Vec<f64> = outcomes.iter().map(|o| o.time_s).collect();
    times.sort_by(f64::total_cmp);
    let mut solved_times: Vec<f64> = outcomes
        .iter()
        .filter(|o| o.solved)
        .map(|o| o.time_s)
        .collect();
    solved_times.sort_by(f64::total_cmp);
    let mut cpu: Vec<f64> = outcomes.iter().filter_map(|o| o.cpu_time_s).collect();
    cpu.sort_by(f64::total_cmp);
    let cpu_known = cpu.len() == problems && problems > 0;
    let mut lengths: Vec<f64> = outcomes
        .iter()
        .filter(|o| o.solved)
        .map(|o| o.path_length)
        .collect();
    lengths.sort_by(f64::total_cmp);
    let count = |f: &dyn Fn(&PlanMethod) -> bool| {
        outcomes
            .iter()
            .filter(|o| o.method.as_ref().is_some_and(f))
            .count()
    };
    let baseline_solved = config.baseline.then(|| {
        outcomes
            .iter()
            .filter(|o| o.baseline_solved == Some(true))
            .count()
    });
    let solvable = config.baseline.then(|| {
        outcomes
            .iter()
            .filter(|o| o.solved || o.baseline_solved == Some(true))
            .count()
    });
    let success_of_solvable = solvable.map(|s| {
        if s == 0 {
            1.0
        } else {
            solved as f64 / s as f64
        }
    });
    MotionBenchReport {
        problems,
        solved,
        success_rate: if problems == 0 {
            0.0
        } else {
            solved as f64 / problems as f64
        },
        median_time_s: percentile(&times, 0.5),
        p95_time_s: percentile(&times, 0.95),
        mean_time_s: times.iter().sum::<f64>() / problems.max(1) as f64,
        median_time_solved_s: percentile(&solved_times, 0.5),
        median_cpu_time_s: cpu_known.then(|| percentile(&cpu, 0.5)),
        p95_cpu_time_s: cpu_known.then(|| percentile(&cpu, 0.95)),
        median_path_length: percentile(&lengths, 0.5),
        collisions: outcomes.iter().filter(|o| o.collision).count(),
        check_resolution: config.check_resolution,
        direct: count(&|m| *m == PlanMethod::Direct),
        optimized: count(&|m| matches!(m, PlanMethod::Optimized { .. })),
        sampled: count(&|m| matches!(m, PlanMethod::Sampling { .. })),
        baseline_solved,
        solvable,
        success_of_solvable,
        baseline_iterations: config.baseline_iterations,
        baseline_time_limit_s: config.baseline_time_limit.as_secs_f64(),
        outcomes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0];
        assert_eq!(percentile(&v, 0.5), 5.0);
        assert_eq!(percentile(&v, 0.95), 10.0);
        assert_eq!(percentile(&[], 0.5), 0.0);
    }
}
