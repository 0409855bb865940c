//! Limited-memory BFGS with a backtracking Armijo line search and a step-length cap.
//!
//! The cap (largest change of any variable per iteration) keeps early steepest-descent steps
//! from jumping through thin obstacles; the curvature pair of a step is stored only when
//! `sᵀy > 0`, so the inverse-Hessian estimate stays positive definite.

/// A differentiable objective.
pub trait Objective {
    /// What an evaluation reports besides the value (kept with the accepted point).
    type Info: Copy;
    /// Value at `x`; writes the gradient into `grad`.
    fn evaluate(&mut self, x: &[f64], grad: &mut [f64]) -> (f64, Self::Info);

    /// Applies a fixed symmetric positive-definite preconditioner `P ≈ H⁻¹` to `v` in place
    /// (the identity by default). L-BFGS then starts every two-loop recursion from `γP`
    /// instead of `γI`.
    fn precondition(&self, _v: &mut [f64]) {}
}

/// Settings of the minimiser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LbfgsConfig {
    /// Number of curvature pairs kept.
    pub memory: usize,
    /// Largest change of any variable in one iteration.
    pub max_step: f64,
    /// Sufficient-decrease constant of the Armijo condition.
    pub armijo: f64,
    /// Trial points per line search.
    pub max_backtracks: usize,
}

impl Default for LbfgsConfig {
    fn default() -> Self {
        Self {
            memory: 8,
            max_step: 0.15,
            armijo: 1e-4,
            max_backtracks: 8,
        }
    }
}

/// What one iteration achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepOutcome {
    /// The value decreased by this much.
    Improved(f64),
    /// No decrease along the steepest-descent direction: a (numerical) stationary point.
    Stalled,
}

/// The minimiser's state.
#[derive(Clone, Debug)]
pub struct Lbfgs<I> {
    config: LbfgsConfig,
    x: Vec<f64>,
    f: f64,
    g: Vec<f64>,
    info: I,
    s: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    rho: Vec<f64>,
    /// `yᵀ P y` of each pair.
    ypy: Vec<f64>,
    scratch: Vec<f64>,
    /// Index of the oldest pair in the ring.
    head: usize,
    direction: Vec<f64>,
    x_trial: Vec<f64>,
    g_trial: Vec<f64>,
    alpha: Vec<f64>,
    iterations: usize,
    evaluations: usize,
}

impl<I: Copy> Lbfgs<I> {
    /// Starts at `x0` (evaluated once).
    pub fn new<O: Objective<Info = I>>(
        x0: Vec<f64>,
        config: LbfgsConfig,
        objective: &mut O,
    ) -> Self {
        let n = x0.len();
        let mut g = vec![0.0; n];
        let (f, info) = objective.evaluate(&x0, &mut g);
        let memory = config.memory.max(1);
        Self {
            config,
            x: x0,
            f,
            g,
            info,
            s: Vec::with_capacity(memory),
            y: Vec::with_capacity(memory),
            rho: Vec::with_capacity(memory),
            ypy: Vec::with_capacity(memory),
            scratch: vec![0.0; n],
            head: 0,
            direction: vec![0.0; n],
            x_trial: vec![0.0; n],
            g_trial: vec![0.0; n],
            alpha: vec![0.0; memory],
            iterations: 0,
            evaluations: 1,
        }
    }

    /// Current point.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Value at the current point.
    pub fn value(&self) -> f64 {
        self.f
    }

    /// Gradient at the current point.
    pub fn gradient(&self) -> &[f64] {
        &self.g
    }

    /// Report of the current point's evaluation.
    pub fn info(&self) -> I {
        self.info
    }

    /// Iterations done.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Objective evaluations done.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    fn clear_memory(&mut self) {
        self.s.clear();
        self.y.clear();
        self.rho.clear();
        self.ypy.clear();
        self.head = 0;
    }

    /// `direction = −H g` by the two-loop recursion, started from `γP`.
    fn compute_direction<O: Objective<Info = I>>(&mut self, objective: &O) {
        let m = self.s.len();
        let d = &mut self.direction;
        for (di, gi) in d.iter_mut().zip(&self.g) {
            *di = -gi;
        }
        // Newest to oldest.
        for k in (0..m).rev() {
            let idx = (self.head + k) % m;
            let a = self.rho[idx] * dot(&self.s[idx], d);
            self.alpha[idx] = a;
            axpy(-a, &self.y[idx], d);
        }
        objective.precondition(d);
        if m > 0 {
            let newest = (self.head + m - 1) % m;
            let ypy = self.ypy[newest];
            if ypy > 0.0 {
                let gamma = 1.0 / (self.rho[newest] * ypy);
                d.iter_mut().for_each(|v| *v *= gamma);
            }
        }
        for k in 0..m {
            let idx = (self.head + k) % m;
            let b = self.rho[idx] * dot(&self.y[idx], d);
            axpy(self.alpha[idx] - b, &self.s[idx], d);
        }
    }

    fn push_pair<O: Objective<Info = I>>(&mut self, objective: &O) {
        let s: Vec<f64> = self
            .x_trial
            .iter()
            .zip(&self.x)
            .map(|(a, b)| a - b)
            .collect();
        let y: Vec<f64> = self
            .g_trial
            .iter()
            .zip(&self.g)
            .map(|(a, b)| a - b)
            .collect();
        let sy = dot(&s, &y);
        let positive_curvature = sy > 1e-12 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt();
        if !positive_curvature {
            return;
        }
        self.scratch.copy_from_slice(&y);
        objective.precondition(&mut self.scratch);
        let ypy = dot(&y, &self.scratch);
        let memory = self.config.memory.max(1);
        if self.s.len() < memory {
            self.s.push(s);
            self.y.push(y);
            self.rho.push(1.0 / sy);
            self.ypy.push(ypy);
        } else {
            self.s[self.head] = s;
            self.y[self.head] = y;
            self.rho[self.head] = 1.0 / sy;
            self.ypy[self.head] = ypy;
            self.head = (self.head + 1) % memory;
        }
    }

    /// One iteration: direction, capped backtracking line search, memory update.
    pub fn step<O: Objective<Info = I>>(&mut self, objective: &mut O) -> StepOutcome {
        self.iterations += 1;
        for attempt in 0..2 {
            self.compute_direction(objective);
            let mut slope = dot(&self.g, &self.direction);
            let descends = |slope: f64| slope < 0.0 && slope.is_finite();
            if !descends(slope) {
                self.clear_memory();
                self.compute_direction(objective);
                slope = dot(&self.g, &self.direction);
                if !descends(slope) {
                    return StepOutcome::Stalled;
                }
            }
            let largest = self.direction.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut t = if largest > self.config.max_step {
                self.config.max_step / largest
            } else {
                1.0
            };
            for _ in 0..self.config.max_backtracks.max(1) {
                for ((xt, x), d) in self.x_trial.iter_mut().zip(&self.x).zip(&self.direction) {
                    *xt = x + t * d;
                }
                let (ft, info) = objective.evaluate(&self.x_trial, &mut self.g_trial);
                self.evaluations += 1;
                if ft.is_finite() && ft <= self.f + self.config.armijo * t * slope {
                    let decrease = self.f - ft;
                    self.push_pair(objective);
                    std::mem::swap(&mut self.x, &mut self.x_trial);
                    std::mem::swap(&mut self.g, &mut self.g_trial);
                    self.f = ft;
                    self.info = info;
                    return StepOutcome::Improved(decrease);
                }
                // Minimiser of the quadratic through f, slope and ft, kept within [0.1t, 0.5t].
                let curvature = ft - self.f - t * slope;
                let t_quad = if curvature > 0.0 && ft.is_finite() {
                    -slope * t * t / (2.0 * curvature)
                } else {
                    0.5 * t
                };
                t = t_quad.clamp(0.1 * t, 0.5 * t);
            }
            // The quasi-Newton direction failed; retry once along steepest descent.
            if attempt == 0 && !self.s.is_empty() {
                self.clear_memory();
                continue;
            }
            break;
        }
        StepOutcome::Stalled
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Rosenbrock;

    impl Objective for Rosenbrock {
        type Info = ();
        fn evaluate(&mut self, x: &[f64], g: &mut [f64]) -> (f64, ()) {
            let mut f = 0.0;
            g.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..x.len() - 1 {
                let a = x[i + 1] - x[i] * x[i];
                let b = 1.0 - x[i];
                f += 100.0 * a * a + b * b;
                g[i] += -400.0 * a * x[i] - 2.0 * b;
                g[i + 1] += 200.0 * a;
            }
            (f, ())
        }
    }

    #[test]
    fn minimises_rosenbrock() {
        let config = LbfgsConfig {
            max_step: 1.0,
            max_backtracks: 20,
            ..LbfgsConfig::default()
        };
        let mut solver = Lbfgs::new(vec![-1.2, 1.0, -0.5, 0.8], config, &mut Rosenbrock);
        for _ in 0..500 {
            if solver.step(&mut Rosenbrock) == StepOutcome::Stalled {
                break;
            }
        }
        assert!(solver.value() < 1e-10, "f = {}", solver.value());
        for v in solver.x() {
            assert!((v - 1.0).abs() < 1e-4);
        }
    }

    /// `½ Σ kᵢ xᵢ²` with condition number 10⁶, exactly preconditioned by `1/kᵢ`.
    struct Stiff(bool);

    impl Objective for Stiff {
        type Info = ();
        fn evaluate(&mut self, x: &[f64], g: &mut [f64]) -> (f64, ()) {
            let mut f = 0.0;
            for (i, (xi, gi)) in x.iter().zip(g.iter_mut()).enumerate() {
                let k = 10f64.powi(i as i32);
                f += 0.5 * k * xi * xi;
                *gi = k * xi;
            }
            (f, ())
        }
        fn precondition(&self, v: &mut [f64]) {
            if self.0 {
                for (i, vi) in v.iter_mut().enumerate() {
                    *vi /= 10f64.powi(i as i32);
                }
            }
        }
    }

    #[test]
    fn a_good_preconditioner_converges_at_once() {
        let config = LbfgsConfig {
            max_step: 10.0,
            ..LbfgsConfig::default()
        };
        let x0 = vec![1.0; 7];
        let mut plain = Lbfgs::new(x0.clone(), config, &mut Stiff(false));
        let mut conditioned = Lbfgs::new(x0, config, &mut Stiff(true));
        for _ in 0..3 {
            plain.step(&mut Stiff(false));
            conditioned.step(&mut Stiff(true));
        }
        assert!(conditioned.value() < 1e-20, "{}", conditioned.value());
        assert!(
            plain.value() > 1e-6,
            "the plain method needs many more steps"
        );
    }

    #[test]
    fn step_cap_bounds_every_change() {
        let config = LbfgsConfig {
            max_step: 0.05,
            ..LbfgsConfig::default()
        };
        let mut solver = Lbfgs::new(vec![-1.2, 1.0], config, &mut Rosenbrock);
        for _ in 0..20 {
            let before = solver.x().to_vec();
            solver.step(&mut Rosenbrock);
            for (a, b) in before.iter().zip(solver.x()) {
                assert!((a - b).abs() <= 0.05 + 1e-12);
            }
        }
    }
}
