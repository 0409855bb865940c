//! The motion-planning front: one call from a start and a goal configuration to a timed,
//! densely validated joint trajectory.
//!
//! Order of attempts: the straight joint-space line (when it is already free it is also the
//! smoothest path); the batched trajectory optimiser; RRT-Connect with shortcutting, whose
//! path is then offered to the optimiser as a single seed to smooth it. Every path is checked
//! with the exact checker at [`MotionConfig::dense_resolution`] before it is returned, then
//! timed within the velocity and acceleration limits.

use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::cost::{ContactAllowance, CostWeights, TrajectoryCost};
use super::error::{Endpoint, MotionError};
use super::held_object::HeldObject;
use super::motion_scene::MotionScene;
use super::optimizer::{OptimizerConfig, OptimizerReport, TrajectoryOptimizer};
use super::planned_joints::PlannedJoints;
use super::real::Real;
use super::rrt_connect::{RrtConfig, RrtConnect};
use super::sphere_robot::SphereRobot;
use super::time_parameterization::{TimingLimits, time_parameterize};
use super::validation::{MotionValidity, PathValidator, lerp};
use crate::geometry::ObjectId;
use crate::geometry::collision::RobotCollisionChecker;
use crate::robot::{JointTrajectory, RobotModel, derive_seed};

/// Settings of the motion planner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionConfig {
    /// Seed of every random choice when a request gives none.
    pub seed: u64,
    /// Try the straight line first.
    pub try_direct: bool,
    /// The batched optimiser.
    pub optimizer: OptimizerConfig,
    /// Cost weights and margins.
    pub weights: CostWeights,
    /// Fall back to RRT-Connect when no optimised seed passes.
    pub sampling_fallback: bool,
    /// RRT-Connect settings.
    pub rrt: RrtConfig,
    /// Smooth a sampled path with the optimiser (kept only if it still validates).
    pub polish_sampled: bool,
    /// Largest joint change between two exact collision checks (≤ 5 mm / 5 mrad).
    pub dense_resolution: f64,
    /// Largest joint change between two waypoints of the timed trajectory.
    pub timing_resolution: f64,
    /// Fraction of the velocity limits the timing may use.
    pub velocity_scale: f64,
    /// Fraction of the acceleration limits the timing may use.
    pub acceleration_scale: f64,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            try_direct: true,
            optimizer: OptimizerConfig::default(),
            weights: CostWeights::default(),
            sampling_fallback: true,
            rrt: RrtConfig::default(),
            polish_sampled: true,
            dense_resolution: 0.005,
            timing_resolution: 0.05,
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
        }
    }
}

impl MotionConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), MotionError> {
        self.optimizer.validate()?;
        self.weights.validate()?;
        self.rrt.validate()?;
        let positive = [
            ("dense_resolution", self.dense_resolution),
            ("timing_resolution", self.timing_resolution),
            ("velocity_scale", self.velocity_scale),
            ("acceleration_scale", self.acceleration_scale),
        ];
        for (key, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(MotionError::InvalidConfig {
                    key,
                    message: format!("must be finite and > 0, got {value}"),
                });
            }
        }
        Ok(())
    }
}

/// One motion query.
#[derive(Clone, Copy, Debug)]
pub struct MotionRequest<'a> {
    /// Start configuration (full model layout).
    pub start: &'a [f64],
    /// Goal configuration (full model layout; unplanned values must equal the start's).
    pub goal: &'a [f64],
    /// The object carried, if any.
    pub held: Option<&'a HeldObject>,
    /// Scene objects the arm may touch (e.g. the object being grasped).
    pub ignore_objects: &'a [ObjectId],
    /// Seed of this query (the planner's [`MotionConfig::seed`] when `None`).
    pub seed: Option<u64>,
}

impl<'a> MotionRequest<'a> {
    /// A request with nothing held and nothing ignored.
    pub fn new(start: &'a [f64], goal: &'a [f64]) -> Self {
        Self {
            start,
            goal,
            held: None,
            ignore_objects: &[],
            seed: None,
        }
    }

    /// Carries `held`.
    pub fn holding(mut self, held: &'a HeldObject) -> Self {
        self.held = Some(held);
        self
    }

    /// Lets the arm touch `objects`.
    pub fn ignoring(mut self, objects: &'a [ObjectId]) -> Self {
        self.ignore_objects = objects;
        self
    }

    /// Uses `seed`.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }
}

/// Which stage produced a motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanMethod {
    /// The straight line was free.
    Direct,
    /// An optimised seed.
    Optimized {
        /// Its index (0: the straight-line seed).
        seed: usize,
    },
    /// RRT-Connect with shortcutting.
    Sampling {
        /// Whether the optimiser's smoothing of the sampled path was kept.
        polished: bool,
    },
}

/// A planned motion and how it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionPlan {
    /// The timed trajectory (full configurations).
    pub trajectory: JointTrajectory,
    /// The validated geometric path before timing (full configurations).
    pub path: Vec<Vec<f64>>,
    /// The stage that produced it.
    pub method: PlanMethod,
    /// What the optimiser did (when it ran).
    pub optimizer: Option<OptimizerReport>,
    /// RRT-Connect iterations (0 when it did not run).
    pub sampling_iterations: usize,
    /// Wall-clock planning time.
    pub planning_time: Duration,
}

/// Plans collision-free joint trajectories for one robot.
#[derive(Clone, Debug)]
pub struct MotionPlanner {
    model: RobotModel,
    planned: PlannedJoints,
    timing: TimingLimits,
    config: MotionConfig,
}

impl MotionPlanner {
    /// A planner for the model's serial arm ([`PlannedJoints::arm`]) with default settings
    /// and [`TimingLimits::for_model`].
    pub fn new(model: &RobotModel) -> Result<Self, MotionError> {
        let planned = PlannedJoints::arm(model)?;
        let timing = TimingLimits::for_model(model, &planned);
        Ok(Self {
            model: model.clone(),
            planned,
            timing,
            config: MotionConfig::default(),
        })
    }

    /// Plans these joints instead (timing limits are re-derived from the model).
    pub fn with_planned_joints(mut self, planned: PlannedJoints) -> Result<Self, MotionError> {
        if planned.model_dof() != self.model.dof() {
            return Err(MotionError::InvalidConfig {
                key: "planned_joints",
                message: "built for another model".into(),
            });
        }
        self.timing = TimingLimits::for_model(&self.model, &planned);
        self.planned = planned;
        Ok(self)
    }

    /// Replaces the settings (checked).
    pub fn with_config(mut self, config: MotionConfig) -> Result<Self, MotionError> {
        config.validate()?;
        self.config = config;
        Ok(self)
    }

    /// Replaces the timing limits (one value per planned joint, checked).
    pub fn with_timing_limits(mut self, timing: TimingLimits) -> Result<Self, MotionError> {
        timing.validate(self.planned.len())?;
        self.timing = timing;
        Ok(self)
    }

    /// The settings.
    pub fn config(&self) -> &MotionConfig {
        &self.config
    }

    /// The planned joints.
    pub fn planned_joints(&self) -> &PlannedJoints {
        &self.planned
    }

    /// The timing limits.
    pub fn timing_limits(&self) -> &TimingLimits {
        &self.timing
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Plans from `start` to `goal` in `scene`, carrying `held`: the one-call front.
    pub fn plan(
        &self,
        scene: &MotionScene,
        start: &[f64],
        goal: &[f64],
        held: Option<&HeldObject>,
    ) -> Result<JointTrajectory, MotionError> {
        let mut request = MotionRequest::new(start, goal);
        request.held = held;
        self.plan_request(scene, &request)
            .map(|plan| plan.trajectory)
    }

    /// The exact dense validator of a request (planned values; unplanned held at the start's).
    pub fn validator<'a>(
        &'a self,
        scene: &'a MotionScene,
        request: &MotionRequest<'_>,
    ) -> Result<PathValidator<'a>, MotionError> {
        self.model
            .check_configuration(request.start)
            .map_err(|source| MotionError::InvalidConfiguration {
                endpoint: Endpoint::Start,
                source,
            })?;
        let mut checker =
            RobotCollisionChecker::new(&self.model, scene.collision_world(), *scene.base())
                .ignoring_objects(request.ignore_objects.iter().copied());
        if let Some(held) = request.held {
            checker = checker.with_attached(held.attached_object());
        }
        Ok(PathValidator::new(
            &self.model,
            checker,
            &self.planned,
            request.start.to_vec(),
            self.config.dense_resolution,
            *scene.base(),
        )
        .with_floor(scene.floor()))
    }

    /// The trajectory cost of a request in precision `T` (endpoints are not checked for
    /// collisions here).
    pub fn trajectory_cost<T: Real>(
        &self,
        scene: &MotionScene,
        request: &MotionRequest<'_>,
    ) -> Result<TrajectoryCost<T>, MotionError> {
        self.check_endpoints(request)?;
        let robot = SphereRobot::new(
            &self.model,
            &self.planned,
            request.start,
            scene.base(),
            request.held,
        )?;
        let allowance = ContactAllowance {
            arm: request.ignore_objects,
            held: request.held.map_or(&[], |h| h.ignored_objects()),
        };
        TrajectoryCost::new(
            robot,
            scene.obstacles(),
            allowance,
            self.planned.extract(request.start),
            self.planned.extract(request.goal),
            self.planned.limits().to_vec(),
            self.config.optimizer.waypoints,
            self.config.weights,
        )
    }

    /// Shape, limit and unplanned-joint checks of both endpoints.
    fn check_endpoints(&self, request: &MotionRequest<'_>) -> Result<(), MotionError> {
        for (endpoint, q) in [
            (Endpoint::Start, request.start),
            (Endpoint::Goal, request.goal),
        ] {
            self.model
                .check_configuration(q)
                .map_err(|source| MotionError::InvalidConfiguration { endpoint, source })?;
            for (k, &v) in self.planned.variables().iter().enumerate() {
                let (lower, upper) = self.planned.limits()[k];
                if q[v] < lower || q[v] > upper {
                    return Err(MotionError::OutOfLimits {
                        endpoint,
                        joint: self.planned.names()[k].clone(),
                        value: q[v],
                        lower,
                        upper,
                    });
                }
            }
        }
        let names = self.model.active_joint_names();
        for v in 0..self.model.dof() {
            if !self.planned.contains(v) && request.start[v] != request.goal[v] {
                return Err(MotionError::UnplannedJointMoves {
                    joint: names
                        .get(v)
                        .map_or_else(|| format!("#{v}"), |n| n.to_string()),
                    start: request.start[v],
                    goal: request.goal[v],
                });
            }
        }
        Ok(())
    }

    /// Why a configuration is not free, in words.
    fn describe_collision(
        &self,
        scene: &MotionScene,
        validator: &PathValidator<'_>,
        request: &MotionRequest<'_>,
        q: &[f64],
    ) -> String {
        let mut checker =
            RobotCollisionChecker::new(&self.model, scene.collision_world(), *scene.base())
                .ignoring_objects(request.ignore_objects.iter().copied());
        if let Some(held) = request.held {
            checker = checker.with_attached(held.attached_object());
        }
        let link_of = |sphere: usize| {
            self.model
                .collision_spheres()
                .get(sphere)
                .and_then(|s| self.model.link(s.link))
                .map_or_else(|| format!("sphere {sphere}"), |l| l.name.clone())
        };
        let mut parts = Vec::new();
        if let Ok(report) = checker.report(q) {
            for c in report.scene.iter().take(3) {
                parts.push(format!(
                    "`{}` touches `{}` ({:.1} mm)",
                    link_of(c.sphere),
                    scene.object_name(c.object),
                    c.distance * 1e3
                ));
            }
            for c in report.self_contacts.iter().take(3) {
                parts.push(format!("`{}` touches `{}`", link_of(c.a), link_of(c.b)));
            }
            for hits in &report.attached_scene {
                for id in hits.iter().take(3) {
                    parts.push(format!(
                        "the held object touches `{}`",
                        scene.object_name(*id)
                    ));
                }
            }
            if report.attached_robot {
                parts.push("the held object touches the arm".into());
            }
        }
        if parts.is_empty() {
            let planned = self.planned.extract(q);
            parts.push(if validator.config_free(&planned) {
                "unknown contact".into()
            } else {
                "a link is below the floor".into()
            });
        }
        parts.join("; ")
    }

    /// Plans a request and reports how.
    pub fn plan_request(
        &self,
        scene: &MotionScene,
        request: &MotionRequest<'_>,
    ) -> Result<MotionPlan, MotionError> {
        let started = Instant::now();
        self.check_endpoints(request)?;
        let validator = self.validator(scene, request)?;
        let start = self.planned.extract(request.start);
        let goal = self.planned.extract(request.goal);
        for (endpoint, q, full) in [
            (Endpoint::Start, &start, request.start),
            (Endpoint::Goal, &goal, request.goal),
        ] {
            if !validator.config_free(q) {
                return Err(MotionError::InCollision {
                    endpoint,
                    contacts: self.describe_collision(scene, &validator, request, full),
                });
            }
        }
        let seed = request.seed.unwrap_or(self.config.seed);

        if self.config.try_direct && validator.segment_free(&start, &goal) {
            return self.finish(
                vec![start, goal],
                request.start,
                PlanMethod::Direct,
                None,
                0,
                started,
            );
        }

        let cost = self.trajectory_cost::<f32>(scene, request)?;
        let optimizer = TrajectoryOptimizer::new(self.config.optimizer)?;
        let seeds = optimizer.initial_seeds(&cost, self.planned.limits(), seed);
        let report = optimizer.optimize(&cost, seeds, |w| validator.path_free(w));
        if let Some(result) = report.result.clone() {
            return self.finish(
                result.waypoints,
                request.start,
                PlanMethod::Optimized { seed: result.seed },
                Some(report),
                0,
                started,
            );
        }
        if !self.config.sampling_fallback {
            return Err(MotionError::NoPath {
                seeds: report.seeds,
                iterations: report.iterations,
                rejected: report.rejected,
                sampling: "disabled".into(),
            });
        }

        let rrt = RrtConnect::new(&validator, self.planned.limits(), self.config.rrt);
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, u64::from(u32::MAX)));
        let outcome = rrt.plan(&start, &goal, &mut rng);
        let Some(path) = outcome.path else {
            return Err(MotionError::NoPath {
                seeds: report.seeds,
                iterations: report.iterations,
                rejected: report.rejected,
                sampling: format!(
                    "found nothing in {} iterations ({} nodes)",
                    outcome.iterations, outcome.nodes
                ),
            });
        };
        let (path, polished) = if self.config.polish_sampled {
            let x0 = resample_interior(&path, cost.waypoints());
            let single = TrajectoryOptimizer::new(OptimizerConfig {
                seeds: 1,
                ..self.config.optimizer
            })?;
            let smoothed = single.optimize(&cost, vec![x0], |w| validator.path_free(w));
            match smoothed.result {
                Some(result) => (result.waypoints, true),
                None => (path, false),
            }
        } else {
            (path, false)
        };
        self.finish(
            path,
            request.start,
            PlanMethod::Sampling { polished },
            Some(report),
            outcome.iterations,
            started,
        )
    }

    /// RRT-Connect alone with `rrt` settings (no direct try, no optimiser, no polishing):
    /// the exhaustive baseline of the motion benchmark.
    pub fn plan_sampling_only(
        &self,
        scene: &MotionScene,
        request: &MotionRequest<'_>,
        rrt: RrtConfig,
    ) -> Result<MotionPlan, MotionError> {
        let started = Instant::now();
        rrt.validate()?;
        self.check_endpoints(request)?;
        let validator = self.validator(scene, request)?;
        let start = self.planned.extract(request.start);
        let goal = self.planned.extract(request.goal);
        for (endpoint, q, full) in [
            (Endpoint::Start, &start, request.start),
            (Endpoint::Goal, &goal, request.goal),
        ] {
            if !validator.config_free(q) {
                return Err(MotionError::InCollision {
                    endpoint,
                    contacts: self.describe_collision(scene, &validator, request, full),
                });
            }
        }
        let seed = request.seed.unwrap_or(self.config.seed);
        let planner = RrtConnect::new(&validator, self.planned.limits(), rrt);
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, u64::from(u32::MAX)));
        let outcome = planner.plan(&start, &goal, &mut rng);
        match outcome.path {
            Some(path) => self.finish(
                path,
                request.start,
                PlanMethod::Sampling { polished: false },
                None,
                outcome.iterations,
                started,
            ),
            None => Err(MotionError::NoPath {
                seeds: 0,
                iterations: 0,
                rejected: 0,
                sampling: format!(
                    "found nothing in {} iterations ({} nodes)",
                    outcome.iterations, outcome.nodes
                ),
            }),
        }
    }

    /// Times a validated planned path and wraps it as full configurations.
    fn finish(
        &self,
        path: Vec<Vec<f64>>,
        template: &[f64],
        method: PlanMethod,
        optimizer: Option<OptimizerReport>,
        sampling_iterations: usize,
        started: Instant,
    ) -> Result<MotionPlan, MotionError> {
        let timing = self
            .timing
            .scaled(self.config.velocity_scale, self.config.acceleration_scale);
        let (points, times) = time_parameterize(&path, &timing, self.config.timing_resolution)?;
        let full = |q: &Vec<f64>| self.planned.to_full(q, template);
        let trajectory = JointTrajectory::new(points.iter().map(full).collect(), times)?;
        Ok(MotionPlan {
            trajectory,
            path: path.iter().map(full).collect(),
            method,
            optimizer,
            sampling_iterations,
            planning_time: started.elapsed(),
        })
    }
}

/// The interior of `path` resampled at `waypoints` points equally spaced by arc length, as
/// an optimiser variable vector.
fn resample_interior(path: &[Vec<f64>], waypoints: usize) -> Vec<f64> {
    let lengths: Vec<f64> = path
        .windows(2)
        .map(|w| crate::robot::joint_distance(&w[0], &w[1]))
        .collect();
    let total: f64 = lengths.iter().sum();
    let mut x = Vec::new();
    for i in 1..waypoints.saturating_sub(1) {
        let mut remaining = total * i as f64 / (waypoints - 1) as f64;
        let mut point = path.last().cloned().unwrap_or_default();
        for (k, &l) in lengths.iter().enumerate() {
            if remaining <= l {
                let s = if l > 0.0 { remaining / l } else { 0.0 };
                point = lerp(&path[k], &path[k + 1], s);
                break;
            }
            remaining -= l;
        }
        x.extend(point);
    }
    x
}
