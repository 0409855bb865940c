//! Inverse kinematics by damped least squares with joint limits and seeded restarts.
//!
//! Each iteration solves `(J Jᵀ + λ I) y = e`, `Δq = Jᵀ y` with the damping tied to the
//! current error, `λ = c·½‖e‖² + λ_min` (Levenberg–Marquardt in the style of Sugihara
//! 2011): far from the target the step is short and safe, near it the method becomes
//! Gauss–Newton and converges quadratically. Joint limits are handled by clamping and by
//! an active-set projection: joints that sit on a limit and whose step would push them
//! outward are frozen for that iteration and the step is recomputed without them, so the
//! remaining joints absorb the motion instead of the step being cut. An attempt that stops
//! improving is abandoned and the solver restarts: first from [`IkSeedLibrary`] seeds whose
//! tips stand near the target, those nearest the start first ([`IkConfig::library_restarts`]
//! of them), then from configurations drawn uniformly within the limits, from a seeded
//! ChaCha8 generator.

use nalgebra::{Isometry3, Matrix6xX, Vector3, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use std::sync::Arc;

use super::chain::KinematicChain;
use super::error::KinematicsError;
use super::ik_seeds::IkSeedLibrary;
use super::model::{LinkId, RobotModel, sample_in};
use super::reach_bound::ReachBound;

/// Accepts or rejects a converged IK configuration (e.g. a collision checker).
///
/// `q` is the full model configuration. Rejected solutions count as failed attempts
/// and the solver restarts.
pub trait IkFilter: Sync {
    /// Whether the configuration is usable.
    fn accept(&self, q: &[f64]) -> bool;
}

/// A filter that accepts every configuration.
#[derive(Debug, Clone, Copy, Default)]
pub struct AcceptAll;

impl IkFilter for AcceptAll {
    fn accept(&self, _q: &[f64]) -> bool {
        true
    }
}

impl<F: Fn(&[f64]) -> bool + Sync> IkFilter for F {
    fn accept(&self, q: &[f64]) -> bool {
        self(q)
    }
}

/// Which part of the target pose must be matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IkMode {
    /// Position and orientation.
    #[default]
    Pose,
    /// Position only; orientation is free.
    PositionOnly,
}

/// Tolerances and budgets of the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkConfig {
    /// Largest accepted position error, metres (default 1 mm).
    pub position_tolerance: f64,
    /// Largest accepted orientation error, radians (default 1°).
    pub angle_tolerance: f64,
    /// Pose or position-only.
    pub mode: IkMode,
    /// Iteration budget of one attempt.
    pub max_iterations: usize,
    /// Number of attempts (the first from the initial guess when one is given).
    pub max_attempts: usize,
    /// Damping factor `c` in `λ = c·½‖e‖² + λ_min`.
    pub damping_gain: f64,
    /// Floor `λ_min` of the damping (keeps singular configurations well-conditioned).
    pub min_damping: f64,
    /// Largest change of any joint in one iteration (rad or m).
    pub max_step: f64,
    /// An attempt is abandoned after this many iterations without a 1 % error decrease.
    pub stall_iterations: usize,
    /// Restarts (after the first attempt) that begin at seeds of the chain's
    /// [`IkSeedLibrary`], in [`IkSeedLibrary::restarts`] order, before uniform draws; 0
    /// restarts from uniform draws only. Pose mode only: the library ranks seeds by position
    /// and orientation together.
    pub library_restarts: usize,
    /// The solve gives up once this many converged configurations were refused by its filter
    /// (`usize::MAX`, the default: never before its attempts run out). Where every posture
    /// that reaches a target collides, each refusal costs an attempt and a filter check, and
    /// the attempts left rarely find one that does not.
    pub max_rejections: usize,
}

impl Default for IkConfig {
    fn default() -> Self {
        IkConfig {
            position_tolerance: 1e-3,
            angle_tolerance: 1f64.to_radians(),
            mode: IkMode::Pose,
            max_iterations: 100,
            max_attempts: 50,
            damping_gain: 1.0,
            min_damping: 1e-5,
            max_step: 0.5,
            stall_iterations: 12,
            library_restarts: 4,
            max_rejections: usize::MAX,
        }
    }
}

/// A configuration that reaches the target within tolerance and limits.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Full model configuration (values outside the chain copied from the rest configuration).
    pub q: Vec<f64>,
    /// Distance between the reached and the target position, metres.
    pub position_error: f64,
    /// Angle between the reached and the target orientation, radians.
    pub angle_error: f64,
    /// Attempts used (1 = first try).
    pub attempts: usize,
    /// Iterations over all attempts.
    pub iterations: usize,
}

/// Why IK did not return a solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The request itself is invalid (wrong length, non-finite values, unknown link).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The target pose is not finite.
    #[error("the target pose is not finite")]
    NonFiniteTarget,
    /// The pose is provably out of reach (see [`ReachBound`]): no attempt was made.
    #[error(
        "out of reach: the wrist would be {:.3}–{:.3} m from the shoulder, \
         the arm holds it {:.3}–{:.3} m away",
        wrist.0, wrist.1, span.0, span.1
    )]
    OutOfReach {
        /// Nearest and farthest the wrist could be from the shoulder at this pose, metres.
        wrist: (f64, f64),
        /// Distances from the shoulder the arm can hold the wrist at, metres.
        span: (f64, f64),
    },
    /// Every attempt failed.
    #[error(
        "no IK solution within tolerance after {attempts} attempts \
         (best: {best_position_error:.4} m, {best_angle_error_deg:.2}°; {rejected} rejected by the filter)"
    )]
    NoSolution {
        /// Attempts made.
        attempts: usize,
        /// Smallest position error reached, metres.
        best_position_error: f64,
        /// Orientation error at that point, degrees.
        best_angle_error_deg: f64,
        /// Converged configurations the filter rejected.
        rejected: usize,
    },
}

/// An IK solver for one tip link of one model.
#[derive(Debug, Clone)]
pub struct IkSolver {
    chain: KinematicChain,
    rest: Vec<f64>,
    config: IkConfig,
    reach: Option<Arc<ReachBound>>,
    seeds: Arc<IkSeedLibrary>,
}

/// Scratch space of one solve (allocated once, reused across iterations and attempts).
struct Workspace {
    jacobian: Matrix6xX<f64>,
    weighted: Matrix6xX<f64>,
    step: Vec<f64>,
    blocked: Vec<bool>,
}

impl IkSolver {
    /// A solver for the chain from the model's root to `tip`, with default settings and
    /// the model's neutral configuration for values outside the chain.
    pub fn new(model: &RobotModel, tip: LinkId) -> Result<IkSolver, KinematicsError> {
        let chain = model.chain_to(tip)?;
        Ok(IkSolver {
            reach: ReachBound::of_chain(&chain).map(Arc::new),
            seeds: IkSeedLibrary::shared(&chain),
            chain,
            rest: model.neutral_configuration(),
            config: IkConfig::default(),
        })
    }

    /// Replaces the settings.
    pub fn with_config(mut self, config: IkConfig) -> Self {
        self.config = config;
        self
    }

    /// Sets the values used for joints outside the chain (e.g. the fingers).
    pub fn with_rest_configuration(mut self, rest: &[f64]) -> Result<Self, KinematicsError> {
        if rest.len() != self.rest.len() {
            return Err(KinematicsError::WrongDof {
                expected: self.rest.len(),
                got: rest.len(),
            });
        }
        self.rest = rest.to_vec();
        Ok(self)
    }

    /// The settings.
    pub fn config(&self) -> &IkConfig {
        &self.config
    }

    /// The chain being solved.
    pub fn chain(&self) -> &KinematicChain {
        &self.chain
    }

    /// The chain's shoulder-to-wrist bound, when it has one: poses outside it fail at once.
    pub fn reach_bound(&self) -> Option<&ReachBound> {
        self.reach.as_deref()
    }

    /// The restart seeds of the solver's chain.
    pub fn seed_library(&self) -> &IkSeedLibrary {
        &self.seeds
    }

    /// Solves from random starts drawn from `seed`.
    pub fn solve(&self, target: &Isometry3<f64>, seed: u64) -> Result<IkSolution, IkError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.solve_with(target, None, &AcceptAll, &mut rng)
    }

    /// Full-control solve: optional initial guess (full model configuration) for the first
    /// attempt, a filter, and the generator for restarts.
    pub fn solve_with(
        &self,
        target: &Isometry3<f64>,
        initial: Option<&[f64]>,
        filter: &dyn IkFilter,
        rng: &mut ChaCha8Rng,
    ) -> Result<IkSolution, IkError> {
        let finite = target.translation.vector.iter().all(|v| v.is_finite())
            && target.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(IkError::NonFiniteTarget);
        }
        // Every attempt would fail: the tolerances are part of the bound's test.
        if self.config.mode == IkMode::Pose
            && let Some(bound) = &self.reach
            && !bound.admits(
                target,
                self.config.position_tolerance,
                self.config.angle_tolerance,
            )
        {
            let check = bound.check(target);
            return Err(IkError::OutOfReach {
                wrist: check.wrist,
                span: check.span,
            });
        }
        let mut base = self.rest.clone();
        let mut q = match initial {
            Some(guess) => {
                if guess.len() != self.rest.len() {
                    return Err(KinematicsError::WrongDof {
                        expected: self.rest.len(),
                        got: guess.len(),
                    }
                    .into());
                }
                if let Some(index) = guess.iter().position(|v| !v.is_finite()) {
                    return Err(KinematicsError::NonFinite { index }.into());
                }
                base.copy_from_slice(guess);
                let mut q = self.chain.extract(guess)?;
                self.clamp(&mut q);
                q
            }
            None => self.random_chain_configuration(rng),
        };
        let start = q.clone();
        let n = self.chain.dof();
        let mut work = Workspace {
            jacobian: Matrix6xX::zeros(n),
            weighted: Matrix6xX::zeros(n),
            step: vec![0.0; n],
            blocked: vec![false; n],
        };
        let mut iterations = 0;
        let mut rejected = 0;
        let mut best = (f64::INFINITY, f64::INFINITY);
        // Ranked when the first restart needs them: most solves converge at once.
        let mut library: Option<Vec<usize>> = None;
        let mut attempts = self.config.max_attempts.max(1);
        for attempt in 1..=attempts {
            if attempt > 1 {
                let seeds = library.get_or_insert_with(|| self.library_seeds(target, &start));
                match seeds
                    .get(attempt - 2)
                    .and_then(|&i| self.seeds.configuration(i))
                {
                    Some(seed) => q.copy_from_slice(seed),
                    None => q = self.random_chain_configuration(rng),
                }
            }
            let outcome = self.descend(target, &mut q, &mut work);
            iterations += outcome.iterations;
            if outcome.position_error < best.0 {
                best = (outcome.position_error, outcome.angle_error);
            }
            if outcome.converged {
                let mut full = base.clone();
                self.chain.scatter(&q, &mut full);
                if filter.accept(&full) {
                    return Ok(IkSolution {
                        q: full,
                        position_error: outcome.position_error,
                        angle_error: outcome.angle_error,
                        attempts: attempt,
                        iterations,
                    });
                }
                rejected += 1;
                if rejected >= self.config.max_rejections {
                    attempts = attempt;
                    break;
                }
            }
        }
        Err(IkError::NoSolution {
            attempts,
            best_position_error: best.0,
            best_angle_error_deg: best.1.to_degrees(),
            rejected,
        })
    }

    /// The library seeds the restarts after the first attempt start from, in order.
    fn library_seeds(&self, target: &Isometry3<f64>, start: &[f64]) -> Vec<usize> {
        if self.config.mode != IkMode::Pose {
            return Vec::new();
        }
        self.seeds.restarts(
            target,
            start,
            self.chain.limits(),
            self.config.library_restarts,
        )
    }

    fn random_chain_configuration(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.chain
            .limits()
            .iter()
            .map(|&(lo, hi)| sample_in(rng, lo, hi))
            .collect()
    }

    fn clamp(&self, q: &mut [f64]) {
        for (v, (lo, hi)) in q.iter_mut().zip(self.chain.limits()) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// One damped-least-squares descent from `q` (updated in place).
    fn descend(&self, target: &Isometry3<f64>, q: &mut [f64], work: &mut Workspace) -> Descent {
        let config = &self.config;
        let position_only = config.mode == IkMode::PositionOnly;
        let limits = self.chain.limits();
        let mut best_cost = f64::INFINITY;
        let mut since_improvement = 0;
        let mut last = Descent::default();
        for iteration in 0..config.max_iterations {
            let pose = self.chain.pose_and_jacobian_into(q, &mut work.jacobian);
            let (position_error, rotation_error) = pose_error(target, &pose);
            let p_err = position_error.norm();
            let a_err = rotation_error.norm();
            last = Descent {
                converged: false,
                position_error: p_err,
                angle_error: a_err,
                iterations: iteration + 1,
            };
            if p_err <= config.position_tolerance
                && (position_only || a_err <= config.angle_tolerance)
            {
                last.converged = true;
                return last;
            }
            let mut error = Vector6::zeros();
            error.fixed_rows_mut::<3>(0).copy_from(&position_error);
            if !position_only {
                error.fixed_rows_mut::<3>(3).copy_from(&rotation_error);
            }
            let cost = 0.5 * error.norm_squared();
            if cost < best_cost * 0.99 {
                best_cost = cost;
                since_improvement = 0;
            } else {
                since_improvement += 1;
                if since_improvement >= config.stall_iterations {
                    return last;
                }
            }
            let damping = config.damping_gain * cost + config.min_damping;
            work.weighted.copy_from(&work.jacobian);
            if position_only {
                work.weighted.fixed_rows_mut::<3>(3).fill(0.0);
            }
            work.blocked.iter_mut().for_each(|b| *b = false);
            // Second pass only when the first step pushes some joint through a limit it sits on.
            for _pass in 0..2 {
                if !damped_step(&work.weighted, &error, damping, &mut work.step) {
                    return last;
                }
                let mut newly_blocked = false;
                for (j, &(lo, hi)) in limits.iter().enumerate() {
                    let at_lower = q[j] <= lo && work.step[j] < 0.0;
                    let at_upper = q[j] >= hi && work.step[j] > 0.0;
                    if (at_lower || at_upper) && !work.blocked[j] {
                        work.blocked[j] = true;
                        work.weighted.column_mut(j).fill(0.0);
                        newly_blocked = true;
                    }
                }
                if !newly_blocked {
                    break;
                }
            }
            let largest = work.step.iter().fold(0.0_f64, |m, s| m.max(s.abs()));
            let scale = if largest > config.max_step {
                config.max_step / largest
            } else {
                1.0
            };
            for (j, value) in q.iter_mut().enumerate() {
                if !work.blocked[j] {
                    let (lo, hi) = limits[j];
                    *value = (*value + scale * work.step[j]).clamp(lo, hi);
                }
            }
        }
        // Budget spent: report the final configuration's error.
        let pose = self.chain.pose_unchecked(q);
        let (position_error, rotation_error) = pose_error(target, &pose);
        last.position_error = position_error.norm();
        last.angle_error = rotation_error.norm();
        last.converged = last.position_error <= config.position_tolerance
            && (position_only || last.angle_error <= config.angle_tolerance);
        last
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Descent {
    converged: bool,
    position_error: f64,
    angle_error: f64,
    iterations: usize,
}

/// Position error (target − current) and rotation error as a world-frame rotation vector.
#[inline]
pub fn pose_error(
    target: &Isometry3<f64>,
    current: &Isometry3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let position = target.translation.vector - current.translation.vector;
    let rotation = (target.rotation * current.rotation.inverse()).scaled_axis();
    (position, rotation)
}

/// `step = Jᵀ (J Jᵀ + λ I)⁻¹ e`; false when the system is not positive definite.
///
/// The 6 × 6 normal matrix is factorised by hand (lower triangle only, fixed loops): this runs
/// once or twice per IK iteration, and the generic decomposition cost as much as the
/// forward kinematics and Jacobian together.
#[inline]
fn damped_step(
    jacobian: &Matrix6xX<f64>,
    error: &Vector6<f64>,
    damping: f64,
    step: &mut [f64],
) -> bool {
    let columns = jacobian.as_slice().chunks_exact(6);
    let mut l = [[0.0_f64; 6]; 6];
    for c in columns.clone() {
        // A fixed-size view lets the loops run without bounds checks; every entry still
        // sums its products column by column, so the result is the same to the bit.
        let Ok(c) = <&[f64; 6]>::try_from(c) else {
            continue;
        };
        for (i, row) in l.iter_mut().enumerate() {
            let ci = c[i];
            for (entry, cj) in row.iter_mut().zip(c).take(i + 1) {
                *entry += ci * cj;
            }
        }
    }
    for (d, row) in l.iter_mut().enumerate() {
        row[d] += damping;
    }
    for j in 0..6 {
        let pivot = l[j][..j].iter().fold(l[j][j], |p, v| p - v * v);
        if pivot.is_nan() || pivot <= 0.0 {
            return false;
        }
        let root = pivot.sqrt();
        l[j][j] = root;
        for i in j + 1..6 {
            let sum = l[i][..j]
                .iter()
                .zip(&l[j][..j])
                .fold(l[i][j], |s, (a, b)| s - a * b);
            l[i][j] = sum / root;
        }
    }
    let mut y = [0.0_f64; 6];
    for i in 0..6 {
        let mut sum = error[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    for i in (0..6).rev() {
        let mut sum = y[i];
        for k in i + 1..6 {
            sum -= l[k][i] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    for (s, c) in step.iter_mut().zip(columns) {
        *s = c.iter().zip(&y).map(|(a, b)| a * b).sum();
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;
    use rand::Rng;

    #[test]
    fn damped_step_matches_the_generic_cholesky_solution() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for n in [3, 6, 7, 9] {
            for _ in 0..50 {
                let jacobian = Matrix6xX::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
                let error = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
                let damping = rng.random_range(1e-5..1.0);
                let mut step = vec![0.0; n];
                assert!(damped_step(&jacobian, &error, damping, &mut step));
                let normal: Matrix6<f64> =
                    &jacobian * jacobian.transpose() + Matrix6::identity() * damping;
                let y = normal.cholesky().unwrap().solve(&error);
                let expected = jacobian.transpose() * y;
                for (a, b) in step.iter().zip(expected.iter()) {
                    assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn damped_step_refuses_a_system_that_is_not_positive_definite() {
        let jacobian = Matrix6xX::zeros(7);
        let mut step = vec![0.0; 7];
        assert!(!damped_step(&jacobian, &Vector6::zeros(), 0.0, &mut step));
        assert!(!damped_step(
            &jacobian,
            &Vector6::zeros(),
            f64::NAN,
            &mut step
        ));
    }
}
