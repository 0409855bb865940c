//! Batched trajectory optimisation: N seeds × T waypoints, each minimised by L-BFGS on its
//! own rayon task, advanced in lock-step rounds so the answer never depends on thread timing.
//!
//! After every round the seeds that have converged (relative decrease over the round below
//! the tolerance, a stalled line search, or the iteration budget spent) and are feasible (no
//! sampled penetration, inside the limits) are offered to the caller's dense check in seed
//! order; the first one it accepts ends the search. Seeds that converge infeasible, or that
//! the dense check rejects, drop out.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::cost::{CostValue, CostWorkspace, TrajectoryCost};
use super::error::MotionError;
use super::lbfgs::{Lbfgs, LbfgsConfig, Objective, StepOutcome};
use super::real::Real;
use crate::robot::derive_seed;

/// Settings of the batched optimiser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimizerConfig {
    /// Seeds optimised in parallel (seed 0 is the straight line).
    pub seeds: usize,
    /// Waypoints per trajectory, start and goal included.
    pub waypoints: usize,
    /// Iteration budget per seed.
    pub max_iterations: usize,
    /// Iterations between convergence checks.
    pub round_iterations: usize,
    /// A seed has converged when its cost fell by less than this fraction over a round.
    pub convergence_tolerance: f64,
    /// How far random seeds bulge away from the straight line, as a fraction of the way to
    /// a random configuration.
    pub seed_spread: f64,
    /// Minimiser settings.
    pub lbfgs: LbfgsConfig,
}

impl Default for OptimizerConfig {
    fn default() -> Self {
        Self {
            seeds: 8,
            waypoints: 32,
            max_iterations: 100,
            round_iterations: 10,
            convergence_tolerance: 2e-3,
            seed_spread: 0.6,
            lbfgs: LbfgsConfig::default(),
        }
    }
}

impl OptimizerConfig {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), MotionError> {
        let invalid =
            |key: &'static str, message: String| Err(MotionError::InvalidConfig { key, message });
        if self.waypoints < 3 {
            return invalid(
                "optimizer.waypoints",
                format!("need ≥ 3, got {}", self.waypoints),
            );
        }
        if self.round_iterations == 0 {
            return invalid("optimizer.round_iterations", "must be ≥ 1".into());
        }
        if !(self.convergence_tolerance.is_finite() && self.convergence_tolerance >= 0.0) {
            return invalid(
                "optimizer.convergence_tolerance",
                format!("must be finite and ≥ 0, got {}", self.convergence_tolerance),
            );
        }
        if !(self.seed_spread.is_finite() && self.seed_spread >= 0.0) {
            return invalid(
                "optimizer.seed_spread",
                format!("must be finite and ≥ 0, got {}", self.seed_spread),
            );
        }
        if !(self.lbfgs.max_step.is_finite() && self.lbfgs.max_step > 0.0) {
            return invalid(
                "optimizer.lbfgs.max_step",
                format!("must be finite and > 0, got {}", self.lbfgs.max_step),
            );
        }
        Ok(())
    }
}

/// The accepted trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizedTrajectory {
    /// Which seed produced it.
    pub seed: usize,
    /// Planned values per waypoint, start and goal included.
    pub waypoints: Vec<Vec<f64>>,
    /// Its cost.
    pub cost: CostValue,
    /// Iterations the seed ran.
    pub iterations: usize,
}

/// What an optimisation did.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizerReport {
    /// The accepted trajectory, if any.
    pub result: Option<OptimizedTrajectory>,
    /// Seeds started.
    pub seeds: usize,
    /// Iterations over all seeds.
    pub iterations: usize,
    /// Cost evaluations over all seeds.
    pub evaluations: usize,
    /// Feasible converged seeds the dense check rejected.
    pub rejected: usize,
    /// Rounds run.
    pub rounds: usize,
}

struct CostObjective<'a, T: Real> {
    cost: &'a TrajectoryCost<T>,
    workspace: &'a mut CostWorkspace<T>,
}

impl<T: Real> Objective for CostObjective<'_, T> {
    type Info = CostValue;
    fn evaluate(&mut self, x: &[f64], grad: &mut [f64]) -> (f64, CostValue) {
        let value = self.cost.evaluate(x, Some(grad), self.workspace);
        (value.total, value)
    }

    fn precondition(&self, v: &mut [f64]) {
        self.cost.precondition(v);
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SeedState {
    Running,
    Converged,
    Failed,
}

struct SeedRun<T: Real> {
    solver: Lbfgs<CostValue>,
    workspace: CostWorkspace<T>,
    state: SeedState,
    round_start: f64,
}

impl<T: Real> SeedRun<T> {
    fn advance(&mut self, cost: &TrajectoryCost<T>, config: &OptimizerConfig) {
        self.round_start = self.solver.value();
        let mut objective = CostObjective {
            cost,
            workspace: &mut self.workspace,
        };
        let mut stalled = false;
        for _ in 0..config.round_iterations {
            if self.solver.iterations() >= config.max_iterations {
                break;
            }
            if self.solver.step(&mut objective) == StepOutcome::Stalled {
                stalled = true;
                break;
            }
        }
        let f = self.solver.value();
        let relative = (self.round_start - f) / self.round_start.abs().max(1e-12);
        if stalled
            || relative < config.convergence_tolerance
            || self.solver.iterations() >= config.max_iterations
        {
            self.state = SeedState::Converged;
        }
    }
}

/// The batched optimiser.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrajectoryOptimizer {
    config: OptimizerConfig,
}

impl TrajectoryOptimizer {
    /// An optimiser with these settings (checked).
    pub fn new(config: OptimizerConfig) -> Result<Self, MotionError> {
        config.validate()?;
        Ok(Self { config })
    }

    /// The settings.
    pub fn config(&self) -> &OptimizerConfig {
        &self.config
    }

    /// Initial trajectories: the straight line, then the straight line bent towards random
    /// configurations by a half-sine profile (seed `k` draws from `derive_seed(seed, k)`),
    /// clamped into the limits.
    pub fn initial_seeds<T: Real>(
        &self,
        cost: &TrajectoryCost<T>,
        limits: &[(f64, f64)],
        seed: u64,
    ) -> Vec<Vec<f64>> {
        let n = cost.dof();
        let tw = cost.waypoints();
        let line = cost.straight_line();
        let (start, goal) = (cost.start(), cost.goal());
        (0..self.config.seeds.max(1))
            .map(|k| {
                if k == 0 {
                    return line.clone();
                }
                let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, k as u64));
                let target: Vec<f64> = limits
                    .iter()
                    .map(|&(lo, hi)| {
                        let (lo, hi) = (
                            finite_or(lo, -std::f64::consts::PI),
                            finite_or(hi, std::f64::consts::PI),
                        );
                        if hi > lo {
                            rng.random_range(lo..=hi)
                        } else {
                            lo
                        }
                    })
                    .collect();
                let spread = self.config.seed_spread * rng.random_range(0.5..=1.0);
                let mut x = line.clone();
                for i in 1..tw - 1 {
                    let s = i as f64 / (tw - 1) as f64;
                    let bump = (std::f64::consts::PI * s).sin() * spread;
                    for j in 0..n {
                        let mid = 0.5 * (start[j] + goal[j]);
                        let (lo, hi) = limits[j];
                        let v = &mut x[(i - 1) * n + j];
                        *v = (*v + bump * (target[j] - mid)).clamp(lo, hi);
                    }
                }
                x
            })
            .collect()
    }

    /// Optimises every seed (variable vectors of `cost`) until one converges feasible and
    /// `accept` (the dense check, given planned waypoints) takes it.
    pub fn optimize<T: Real>(
        &self,
        cost: &TrajectoryCost<T>,
        seeds: Vec<Vec<f64>>,
        accept: impl Fn(&[Vec<f64>]) -> bool,
    ) -> OptimizerReport {
        let config = self.config;
        let count = seeds.len();
        let mut runs: Vec<SeedRun<T>> = seeds
            .into_par_iter()
            .map(|x0| {
                let mut workspace = cost.workspace();
                let mut objective = CostObjective {
                    cost,
                    workspace: &mut workspace,
                };
                let solver = Lbfgs::new(x0, config.lbfgs, &mut objective);
                SeedRun {
                    round_start: solver.value(),
                    solver,
                    workspace,
                    state: SeedState::Running,
                }
            })
            .collect();
        let mut report = OptimizerReport {
            result: None,
            seeds: count,
            iterations: 0,
            evaluations: 0,
            rejected: 0,
            rounds: 0,
        };
        while runs.iter().any(|r| r.state == SeedState::Running) {
            report.rounds += 1;
            runs.par_iter_mut()
                .filter(|r| r.state == SeedState::Running)
                .for_each(|r| r.advance(cost, &config));
            for (k, run) in runs.iter_mut().enumerate() {
                if run.state != SeedState::Converged {
                    continue;
                }
                if !run.solver.info().is_feasible() {
                    run.state = SeedState::Failed;
                    continue;
                }
                let waypoints = cost.full_waypoints(run.solver.x());
                if accept(&waypoints) {
                    report.result = Some(OptimizedTrajectory {
                        seed: k,
                        waypoints,
                        cost: run.solver.info(),
                        iterations: run.solver.iterations(),
                    });
                    break;
                }
                report.rejected += 1;
                run.state = SeedState::Failed;
            }
            if report.result.is_some() {
                break;
            }
        }
        report.iterations = runs.iter().map(|r| r.solver.iterations()).sum();
        report.evaluations = runs.iter().map(|r| r.solver.evaluations()).sum();
        report
    }
}

fn finite_or(v: f64, fallback: f64) -> f64 {
    if v.is_finite() { v } else { fallback }
}
