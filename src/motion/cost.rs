//! The trajectory cost: smoothness + swept sphere-vs-scene collision + self-collision + joint
//! limits over `T` waypoints in joint space, with its analytic gradient.
//!
//! The first and last waypoints are the fixed start and goal; the variables are the `T − 2`
//! interior waypoints, flattened waypoint-major. Every term is scaled as a discretised
//! integral over the path parameter `s ∈ [0, 1]` (`h = 1/(T−1)`), so weights mean the same
//! whatever `T` is:
//!
//! - velocity `w_v ∫ |q'|² ≈ w_v/h Σ |Δq|²`, acceleration `w_a ∫ |q''|² ≈ w_a/h³ Σ |Δ²q|²`;
//! - collision `w_c ∫ Σ φ(d)`, sampled at every interior waypoint and at every segment
//!   midpoint (sphere centres averaged in the workspace, the sweep between waypoints), with
//!   `φ` zero beyond the margin `η`, quadratic inside it and linear once penetrating
//!   (`φ(d) = (η − d)²/2η` for `0 ≤ d < η`, `η/2 − d` for `d < 0`), so gradients stay bounded;
//! - self-collision of sphere pairs at interior waypoints, same `φ` with its own margin;
//! - joint limits `w_l ∫ Σ max(0, q − (hi − δ), (lo + δ) − q)²`.
//!
//! Collision is computed in the kernel's precision `T` (`f32` when planning); smoothness and
//! limits, and all sums, in `f64`. Culling: each link's spheres sit in a ball, tested against
//! each obstacle's world box before any sphere is.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::error::MotionError;
use super::obstacle::{
    Obstacle, ObstacleSet, ObstacleShape, box_distance, cylinder_distance, local_distance,
};
use super::real::Real;
use super::sphere_robot::{JointAxes, LinkFrames, SphereGroup, SphereRobot};
use super::vector::V3;
use crate::geometry::ObjectId;

/// Weights and margins of the cost terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostWeights {
    /// Weight of `∫ |q'|²`.
    pub velocity: f64,
    /// Weight of `∫ |q''|²`.
    pub acceleration: f64,
    /// Weight of the sphere-vs-scene term.
    pub collision: f64,
    /// Weight of the self-collision term.
    pub self_collision: f64,
    /// Weight of the joint-limit term.
    pub joint_limits: f64,
    /// Distance (m) below which scene clearance is penalised.
    pub collision_margin: f64,
    /// Distance (m) below which sphere pairs of the robot are penalised.
    pub self_margin: f64,
    /// Distance (rad or m) inside the limits below which the limit term starts.
    pub limit_margin: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self {
            velocity: 1.0,
            acceleration: 0.02,
            collision: 2000.0,
            self_collision: 2000.0,
            joint_limits: 2000.0,
            collision_margin: 0.02,
            self_margin: 0.01,
            limit_margin: 0.01,
        }
    }
}

impl CostWeights {
    /// Checks that weights are finite and non-negative and margins positive.
    pub fn validate(&self) -> Result<(), MotionError> {
        let weights = [
            ("velocity", self.velocity),
            ("acceleration", self.acceleration),
            ("collision", self.collision),
            ("self_collision", self.self_collision),
            ("joint_limits", self.joint_limits),
        ];
        for (key, value) in weights {
            if !value.is_finite() || value < 0.0 {
                return Err(MotionError::InvalidConfig {
                    key,
                    message: format!("a weight must be finite and non-negative, got {value}"),
                });
            }
        }
        let margins = [
            ("collision_margin", self.collision_margin),
            ("self_margin", self.self_margin),
            ("limit_margin", self.limit_margin),
        ];
        for (key, value) in margins {
            if !value.is_finite() || value <= 0.0 {
                return Err(MotionError::InvalidConfig {
                    key,
                    message: format!("a margin must be finite and positive, got {value}"),
                });
            }
        }
        Ok(())
    }
}

/// The terms of one evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostValue {
    /// Sum of all terms.
    pub total: f64,
    /// Velocity and acceleration terms.
    pub smoothness: f64,
    /// Sphere-vs-scene term.
    pub collision: f64,
    /// Self-collision term.
    pub self_collision: f64,
    /// Joint-limit term.
    pub joint_limits: f64,
    /// Smallest sphere-vs-scene signed distance over the samples that came within the margin
    /// (infinite when none did).
    pub min_distance: f64,
    /// Smallest self-collision pair distance that came within the margin (infinite if none).
    pub min_self_distance: f64,
    /// Largest excursion beyond a joint limit (≤ 0 when every waypoint is inside).
    pub limit_violation: f64,
}

impl CostValue {
    /// No sampled penetration and every waypoint within the limits.
    pub fn is_feasible(&self) -> bool {
        self.min_distance >= 0.0 && self.min_self_distance >= 0.0 && self.limit_violation <= 0.0
    }
}

/// Scratch memory of one evaluation, reused between calls (no allocation per waypoint).
#[derive(Clone, Debug)]
pub struct CostWorkspace<T> {
    q: Vec<T>,
    frames: LinkFrames<T>,
    axes: Vec<V3<T>>,
    origins: Vec<V3<T>>,
    cx: Vec<T>,
    cy: Vec<T>,
    cz: Vec<T>,
    gx: Vec<T>,
    gy: Vec<T>,
    gz: Vec<T>,
    balls: Vec<V3<T>>,
    bx: Vec<T>,
    by: Vec<T>,
    bz: Vec<T>,
    br2: Vec<T>,
    bd2: Vec<T>,
    force: Vec<V3<T>>,
    moment: Vec<V3<T>>,
}

/// The cost of trajectories between one start and one goal in one scene.
#[derive(Clone, Debug)]
pub struct TrajectoryCost<T> {
    robot: SphereRobot<T>,
    obstacles: ObstacleSet<T>,
    /// Per obstacle, bit masks (64 groups a word) of the groups that test it.
    obstacle_groups: Vec<Vec<u64>>,
    obstacle_boxes: ObstacleBoxes<T>,
    start: Vec<f64>,
    goal: Vec<f64>,
    limits: Vec<(f64, f64)>,
    waypoints: usize,
    weights: CostWeights,
    preconditioner: Option<SmoothnessMetric>,
}

/// The Hessian `K ⊗ I` of the smoothness terms (the same banded `K` for every joint), kept
/// as a Cholesky factor: `K⁻¹` is the natural preconditioner of the cost (CHOMP's covariant
/// metric), which makes the otherwise stiff acceleration term cost one iteration, not
/// hundreds.
#[derive(Clone, Debug)]
struct SmoothnessMetric {
    factor: nalgebra::Cholesky<f64, nalgebra::Dyn>,
}

impl SmoothnessMetric {
    fn new(waypoints: usize, weights: &CostWeights) -> Option<Self> {
        let m = waypoints.checked_sub(2)?;
        if m == 0 {
            return None;
        }
        let inv_h = (waypoints - 1) as f64;
        let cv = weights.velocity * inv_h;
        let ca = weights.acceleration * inv_h * inv_h * inv_h;
        let mut k = DMatrix::<f64>::zeros(m, m);
        // Velocity: segments (i, i+1) for i = 0..T-2 over waypoints; interior index = i - 1.
        for seg in 0..waypoints - 1 {
            let (a, b) = (seg.checked_sub(1), (seg + 1 < waypoints - 1).then_some(seg));
            for (p, sp) in [(a, -1.0), (b, 1.0)] {
                for (q, sq) in [(a, -1.0), (b, 1.0)] {
                    if let (Some(p), Some(q)) = (p, q) {
                        k[(p, q)] += 2.0 * cv * sp * sq;
                    }
                }
            }
        }
        // Acceleration: centres i = 1..T-2 with stencil (1, -2, 1) on waypoints i-1, i, i+1.
        for centre in 1..waypoints - 1 {
            let taps = [(centre - 1, 1.0), (centre, -2.0), (centre + 1, 1.0)];
            for &(wp, cp) in &taps {
                for &(wq, cq) in &taps {
                    let interior = |w: usize| (w >= 1 && w + 1 < waypoints).then(|| w - 1);
                    if let (Some(p), Some(q)) = (interior(wp), interior(wq)) {
                        k[(p, q)] += 2.0 * ca * cp * cq;
                    }
                }
            }
        }
        let ridge = 1e-9 * (k.trace() / m as f64).max(1e-12);
        for i in 0..m {
            k[(i, i)] += ridge;
        }
        k.cholesky().map(|factor| Self { factor })
    }

    /// `v ← (K ⊗ I)⁻¹ v` for `v` laid out waypoint-major with `n` values per waypoint.
    fn apply(&self, v: &mut [f64], n: usize) {
        let m = self.factor.l_dirty().nrows();
        if n == 0 || v.len() != m * n {
            return;
        }
        let mut column = DVector::<f64>::zeros(m);
        for j in 0..n {
            for i in 0..m {
                column[i] = v[i * n + j];
            }
            self.factor.solve_mut(&mut column);
            for i in 0..m {
                v[i * n + j] = column[i];
            }
        }
    }
}

/// Objects each part of the robot may touch.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactAllowance<'a> {
    /// Scene objects the arm's spheres ignore.
    pub arm: &'a [ObjectId],
    /// Scene objects the held object's spheres ignore.
    pub held: &'a [ObjectId],
}

impl<T: Real> TrajectoryCost<T> {
    /// A cost over `waypoints` waypoints (≥ 3) from `start` to `goal` (planned values, within
    /// `limits`). The root link never tests the floor (it stands on it).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        robot: SphereRobot<T>,
        obstacles: ObstacleSet<T>,
        allowance: ContactAllowance<'_>,
        start: Vec<f64>,
        goal: Vec<f64>,
        limits: Vec<(f64, f64)>,
        waypoints: usize,
        weights: CostWeights,
    ) -> Result<Self, MotionError> {
        weights.validate()?;
        if waypoints < 3 {
            return Err(MotionError::InvalidConfig {
                key: "waypoints",
                message: format!("need at least 3 waypoints, got {waypoints}"),
            });
        }
        let n = robot.dof();
        if start.len() != n || goal.len() != n || limits.len() != n {
            return Err(MotionError::InvalidConfig {
                key: "planned_joints",
                message: format!(
                    "start, goal and limits must have {n} values, got {}, {} and {}",
                    start.len(),
                    goal.len(),
                    limits.len()
                ),
            });
        }
        let groups = robot.groups();
        let words = groups.len().div_ceil(64);
        let obstacle_groups = obstacles
            .as_slice()
            .iter()
            .map(|o| {
                let mut mask = vec![0u64; words];
                for (gi, g) in groups.iter().enumerate() {
                    let ignored = if g.held {
                        allowance.held
                    } else {
                        allowance.arm
                    };
                    let tests = g.moves
                        && match o.object {
                            Some(id) => !ignored.contains(&id),
                            // The floor: everything but the root link, which stands on it.
                            None => g.link != 0,
                        };
                    if tests {
                        mask[gi / 64] |= 1 << (gi % 64);
                    }
                }
                mask
            })
            .collect();
        let obstacle_boxes = ObstacleBoxes {
            lo: obstacles.as_slice().iter().map(|o| o.aabb().0).collect(),
            hi: obstacles.as_slice().iter().map(|o| o.aabb().1).collect(),
        };
        Ok(Self {
            robot,
            obstacles,
            obstacle_groups,
            obstacle_boxes,
            start,
            goal,
            limits,
            waypoints,
            preconditioner: SmoothnessMetric::new(waypoints, &weights),
            weights,
        })
    }

    /// Number of variables: `(T − 2) × dof`.
    pub fn variables(&self) -> usize {
        (self.waypoints - 2) * self.robot.dof()
    }

    /// Number of waypoints `T`, start and goal included.
    pub fn waypoints(&self) -> usize {
        self.waypoints
    }

    /// Planned values per waypoint.
    pub fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// The weights.
    pub fn weights(&self) -> &CostWeights {
        &self.weights
    }

    /// Replaces the weights (after validating them).
    pub fn set_weights(&mut self, weights: CostWeights) -> Result<(), MotionError> {
        weights.validate()?;
        self.preconditioner = SmoothnessMetric::new(self.waypoints, &weights);
        self.weights = weights;
        Ok(())
    }

    /// Applies the inverse of the smoothness Hessian to `v` (a gradient-shaped vector): the
    /// preconditioner the optimiser uses. The identity when the smoothness weights are 0.
    pub fn precondition(&self, v: &mut [f64]) {
        if let Some(metric) = &self.preconditioner {
            metric.apply(v, self.dof());
        }
    }

    /// The planned start values.
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// The planned goal values.
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }

    /// The sphere robot.
    pub fn robot(&self) -> &SphereRobot<T> {
        &self.robot
    }

    /// Scratch memory sized for this cost.
    pub fn workspace(&self) -> CostWorkspace<T> {
        let links = self.robot.links();
        let samples = self.waypoints * self.robot.spheres();
        CostWorkspace {
            q: vec![T::ZERO; self.robot.dof()],
            frames: LinkFrames::new(links),
            axes: vec![V3::zero(); self.waypoints * links],
            origins: vec![V3::zero(); self.waypoints * links],
            cx: vec![T::ZERO; samples],
            cy: vec![T::ZERO; samples],
            cz: vec![T::ZERO; samples],
            gx: vec![T::ZERO; samples],
            gy: vec![T::ZERO; samples],
            gz: vec![T::ZERO; samples],
            balls: vec![V3::zero(); self.waypoints * self.robot.groups().len()],
            bx: vec![T::ZERO; self.robot.groups().len()],
            by: vec![T::ZERO; self.robot.groups().len()],
            bz: vec![T::ZERO; self.robot.groups().len()],
            br2: vec![T::ZERO; self.robot.groups().len()],
            bd2: vec![T::ZERO; self.robot.groups().len()],
            force: vec![V3::zero(); links],
            moment: vec![V3::zero(); links],
        }
    }

    /// The variables of the straight line from start to goal.
    pub fn straight_line(&self) -> Vec<f64> {
        let n = self.dof();
        let last = (self.waypoints - 1) as f64;
        let mut x = Vec::with_capacity(self.variables());
        for i in 1..self.waypoints - 1 {
            let s = i as f64 / last;
            x.extend((0..n).map(|j| self.start[j] + s * (self.goal[j] - self.start[j])));
        }
        x
    }

    /// Start, interior waypoints from `x`, goal (planned values).
    pub fn full_waypoints(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let n = self.dof();
        let mut out = Vec::with_capacity(self.waypoints);
        out.push(self.start.clone());
        out.extend(x.chunks(n).map(<[f64]>::to_vec));
        out.push(self.goal.clone());
        out
    }

    /// Waypoint `i` (start and goal included) of trajectory `x`.
    #[inline]
    fn waypoint<'x>(&'x self, x: &'x [f64], i: usize) -> &'x [f64] {
        let n = self.dof();
        if i == 0 {
            &self.start
        } else if i + 1 == self.waypoints {
            &self.goal
        } else {
            &x[(i - 1) * n..i * n]
        }
    }

    /// Evaluates trajectory `x` (length [`Self::variables`]); when `grad` is given it is
    /// overwritten with the gradient.
    pub fn evaluate(
        &self,
        x: &[f64],
        mut grad: Option<&mut [f64]>,
        ws: &mut CostWorkspace<T>,
    ) -> CostValue {
        let n = self.dof();
        let tw = self.waypoints;
        let links = self.robot.links();
        let spheres = self.robot.spheres();
        let groups = self.robot.groups().len();
        let h = 1.0 / (tw - 1) as f64;
        if let Some(g) = grad.as_deref_mut() {
            g.iter_mut().for_each(|v| *v = 0.0);
        }

        for i in 0..tw {
            for (dst, src) in ws.q.iter_mut().zip(self.waypoint(x, i)) {
                *dst = T::of(*src);
            }
            let joints = JointAxes {
                axis: &mut ws.axes[i * links..(i + 1) * links],
                origin: &mut ws.origins[i * links..(i + 1) * links],
            };
            self.robot.forward(&ws.q, &mut ws.frames, joints);
            let range = i * spheres..(i + 1) * spheres;
            self.robot.sphere_centers(
                &ws.frames,
                &mut ws.cx[range.clone()],
                &mut ws.cy[range.clone()],
                &mut ws.cz[range],
            );
            self.robot
                .group_centers(&ws.frames, &mut ws.balls[i * groups..(i + 1) * groups]);
        }
        ws.gx.iter_mut().for_each(|v| *v = T::ZERO);
        ws.gy.iter_mut().for_each(|v| *v = T::ZERO);
        ws.gz.iter_mut().for_each(|v| *v = T::ZERO);

        let want_grad = grad.is_some();
        let mut scene = SampleTotals::default();
        // Waypoints and midpoints sample the path every h/2.
        let w_c = T::of(self.weights.collision * 0.5 * h);
        let eta = T::of(self.weights.collision_margin);
        for i in 1..tw - 1 {
            self.scene_sample(ws, i, i, w_c, eta, want_grad, &mut scene);
        }
        for i in 0..tw - 1 {
            self.scene_sample(ws, i, i + 1, w_c, eta, want_grad, &mut scene);
        }
        let mut own = SampleTotals::default();
        let w_s = T::of(self.weights.self_collision * h);
        let eta_s = T::of(self.weights.self_margin);
        for i in 1..tw - 1 {
            self.self_sample(ws, i, w_s, eta_s, want_grad, &mut own);
        }

        if let Some(g) = grad.as_deref_mut() {
            for i in 1..tw - 1 {
                let range = i * spheres..(i + 1) * spheres;
                self.robot.accumulate_gradient(
                    &ws.axes[i * links..(i + 1) * links],
                    &ws.origins[i * links..(i + 1) * links],
                    (
                        &ws.cx[range.clone()],
                        &ws.cy[range.clone()],
                        &ws.cz[range.clone()],
                    ),
                    (&ws.gx[range.clone()], &ws.gy[range.clone()], &ws.gz[range]),
                    &mut ws.force,
                    &mut ws.moment,
                    &mut g[(i - 1) * n..i * n],
                );
            }
        }

        let smoothness = self.smoothness(x, grad.as_deref_mut());
        let (joint_limits, limit_violation) = self.limit_term(x, grad);
        let collision = self.weights.collision * 0.5 * h * scene.penalty;
        let self_collision = self.weights.self_collision * h * own.penalty;
        CostValue {
            total: smoothness + collision + self_collision + joint_limits,
            smoothness,
            collision,
            self_collision,
            joint_limits,
            min_distance: scene.min_distance,
            min_self_distance: own.min_distance,
            limit_violation,
        }
    }

    /// Scene collision of the spheres halfway between waypoints `a` and `b` (`a == b`: at the
    /// waypoint); a midpoint's centre is the mean of the two, so each gets half its gradient.
    ///
    /// Broad phase per obstacle: every group ball against the obstacle's box in one pass over
    /// the groups (structure of arrays), masked by the groups allowed to test it; then the
    /// narrow phase, specialised per shape, over the spheres of each surviving group.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn scene_sample(
        &self,
        ws: &mut CostWorkspace<T>,
        a: usize,
        b: usize,
        weight: T,
        eta: T,
        want_grad: bool,
        totals: &mut SampleTotals,
    ) {
        let groups = self.robot.groups();
        let count = groups.len();
        for (gi, group) in groups.iter().enumerate() {
            let ball = (ws.balls[a * count + gi] + ws.balls[b * count + gi]) * T::HALF;
            let reach = group.radius + eta;
            ws.bx[gi] = ball.x;
            ws.by[gi] = ball.y;
            ws.bz[gi] = ball.z;
            ws.br2[gi] = reach * reach;
        }
        let share = if a == b { T::ONE } else { T::HALF };
        let pass = SamplePass {
            sa: a * self.robot.spheres(),
            sb: b * self.robot.spheres(),
            scale: weight * share,
            eta,
            want_grad,
        };
        let boxes = &self.obstacle_boxes;
        for (oi, obstacle) in self.obstacles.as_slice().iter().enumerate() {
            let (lo, hi) = (boxes.lo[oi], boxes.hi[oi]);
            for (chunk, &allowed) in self.obstacle_groups[oi].iter().enumerate() {
                if allowed == 0 {
                    continue;
                }
                let first = chunk * 64;
                let last = (first + 64).min(count);
                // Ball-to-box clearances minus reach in a branch-free loop the compiler
                // vectorises, folded into a bit mask, so the scan below visits only the
                // groups that are near (usually none) instead of every allowed group.
                let range = first..last;
                let out = &mut ws.bd2[range.clone()];
                let balls = ws.bx[range.clone()]
                    .iter()
                    .zip(&ws.by[range.clone()])
                    .zip(&ws.bz[range.clone()])
                    .zip(&ws.br2[range]);
                for (d2, (((&x, &y), &z), &r2)) in out.iter_mut().zip(balls) {
                    let gap = |l: T, h: T, v: T| (l - v).max(v - h).max(T::ZERO);
                    let (dx, dy, dz) = (gap(lo.x, hi.x, x), gap(lo.y, hi.y, y), gap(lo.z, hi.z, z));
                    *d2 = dx * dx + dy * dy + dz * dz - r2;
                }
                let close = out.iter().enumerate().fold(0u64, |mask, (bit, &v)| {
                    mask | (u64::from(v <= T::ZERO) << bit)
                });
                let mut near = allowed & close;
                while near != 0 {
                    let bit = near.trailing_zeros() as usize;
                    near &= near - 1;
                    let gi = first + bit;
                    if let Some(group) = groups.get(gi) {
                        self.narrow_phase(ws, obstacle, group, &pass, totals);
                    }
                }
            }
        }
    }

    /// One obstacle against the spheres of one group, with the shape dispatch hoisted out of
    /// the sphere loop.
    #[inline]
    fn narrow_phase(
        &self,
        ws: &mut CostWorkspace<T>,
        obstacle: &Obstacle<T>,
        group: &SphereGroup<T>,
        pass: &SamplePass<T>,
        totals: &mut SampleTotals,
    ) {
        match obstacle.shape() {
            ObstacleShape::Box { half_extents } => {
                let he = *half_extents;
                self.spheres_against(ws, obstacle, group, pass, totals, |p| box_distance(he, p));
            }
            ObstacleShape::Cylinder {
                radius,
                half_height,
            } => {
                let (r, h) = (*radius, *half_height);
                self.spheres_against(ws, obstacle, group, pass, totals, |p| {
                    cylinder_distance(r, h, p)
                });
            }
            shape => {
                self.spheres_against(ws, obstacle, group, pass, totals, |p| {
                    local_distance(shape, p)
                });
            }
        }
    }

    #[inline(always)]
    fn spheres_against(
        &self,
        ws: &mut CostWorkspace<T>,
        obstacle: &Obstacle<T>,
        group: &SphereGroup<T>,
        pass: &SamplePass<T>,
        totals: &mut SampleTotals,
        distance: impl Fn(V3<T>) -> (T, V3<T>),
    ) {
        let radii = self.robot.radii();
        let (sa, sb, eta) = (pass.sa, pass.sb, pass.eta);
        let spheres = radii.iter().enumerate().take(group.end).skip(group.start);
        for (s, &radius) in spheres {
            let c = V3::new(
                (ws.cx[sa + s] + ws.cx[sb + s]) * T::HALF,
                (ws.cy[sa + s] + ws.cy[sb + s]) * T::HALF,
                (ws.cz[sa + s] + ws.cz[sb + s]) * T::HALF,
            );
            let reach = radius + eta;
            if obstacle.aabb_distance_squared(c) > reach * reach {
                continue;
            }
            let (d, g) = distance(obstacle.to_local(c));
            let d = d - radius;
            if d >= eta {
                continue;
            }
            if d.to_f64() < totals.min_distance {
                totals.min_distance = d.to_f64();
            }
            let (phi, slope) = margin_penalty(d, eta);
            totals.penalty += phi.to_f64();
            if pass.want_grad {
                let f = obstacle.to_world(g) * (pass.scale * slope);
                ws.gx[sa + s] += f.x;
                ws.gy[sa + s] += f.y;
                ws.gz[sa + s] += f.z;
                if sa != sb {
                    ws.gx[sb + s] += f.x;
                    ws.gy[sb + s] += f.y;
                    ws.gz[sb + s] += f.z;
                }
            }
        }
    }

    /// Self-collision at waypoint `i`.
    #[inline]
    fn self_sample(
        &self,
        ws: &mut CostWorkspace<T>,
        i: usize,
        weight: T,
        eta: T,
        want_grad: bool,
        totals: &mut SampleTotals,
    ) {
        let spheres = self.robot.spheres();
        let groups = self.robot.groups();
        let radii = self.robot.radii();
        let base = i * spheres;
        let balls = &ws.balls[i * groups.len()..(i + 1) * groups.len()];
        for block in self.robot.self_blocks() {
            let (Some(ga), Some(gb)) = (groups.get(block.a), groups.get(block.b)) else {
                continue;
            };
            let reach = ga.radius + gb.radius + eta;
            if (balls[block.a] - balls[block.b]).norm_squared() > reach * reach {
                continue;
            }
            for &(p, q) in &block.pairs {
                let (p, q) = (p as usize, q as usize);
                let diff = V3::new(
                    ws.cx[base + p] - ws.cx[base + q],
                    ws.cy[base + p] - ws.cy[base + q],
                    ws.cz[base + p] - ws.cz[base + q],
                );
                let length = diff.norm();
                let d = length - radii[p] - radii[q];
                if d < eta {
                    if d.to_f64() < totals.min_distance {
                        totals.min_distance = d.to_f64();
                    }
                    let (phi, slope) = margin_penalty(d, eta);
                    totals.penalty += phi.to_f64();
                    if want_grad {
                        let unit = if length > T::of(1e-9) {
                            diff * (T::ONE / length)
                        } else {
                            V3::new(T::ZERO, T::ZERO, T::ONE)
                        };
                        let f = unit * (weight * slope);
                        ws.gx[base + p] += f.x;
                        ws.gy[base + p] += f.y;
                        ws.gz[base + p] += f.z;
                        ws.gx[base + q] -= f.x;
                        ws.gy[base + q] -= f.y;
                        ws.gz[base + q] -= f.z;
                    }
                }
            }
        }
    }

    /// Velocity and acceleration terms; adds their gradient.
    fn smoothness(&self, x: &[f64], mut grad: Option<&mut [f64]>) -> f64 {
        let n = self.dof();
        let tw = self.waypoints;
        let inv_h = (tw - 1) as f64;
        let wv = self.weights.velocity * inv_h;
        let wa = self.weights.acceleration * inv_h * inv_h * inv_h;
        let mut cost = 0.0;
        for i in 0..tw - 1 {
            let (q0, q1) = (self.waypoint(x, i), self.waypoint(x, i + 1));
            for j in 0..n {
                let d = q1[j] - q0[j];
                cost += wv * d * d;
                if let Some(g) = grad.as_deref_mut() {
                    if i >= 1 {
                        g[(i - 1) * n + j] -= 2.0 * wv * d;
                    }
                    if i + 1 < tw - 1 {
                        g[i * n + j] += 2.0 * wv * d;
                    }
                }
            }
        }
        for i in 1..tw - 1 {
            let (qp, q0, qn) = (
                self.waypoint(x, i - 1),
                self.waypoint(x, i),
                self.waypoint(x, i + 1),
            );
            for j in 0..n {
                let a = qn[j] - 2.0 * q0[j] + qp[j];
                cost += wa * a * a;
                if let Some(g) = grad.as_deref_mut() {
                    let k = 2.0 * wa * a;
                    if i >= 2 {
                        g[(i - 2) * n + j] += k;
                    }
                    g[(i - 1) * n + j] -= 2.0 * k;
                    if i + 1 < tw - 1 {
                        g[i * n + j] += k;
                    }
                }
            }
        }
        cost
    }

    /// Joint-limit term (with its gradient added) and the largest excursion past a limit.
    fn limit_term(&self, x: &[f64], mut grad: Option<&mut [f64]>) -> (f64, f64) {
        let n = self.dof();
        let h = 1.0 / (self.waypoints - 1) as f64;
        let w = self.weights.joint_limits * h;
        let delta = self.weights.limit_margin;
        let mut cost = 0.0;
        let mut worst = f64::NEG_INFINITY;
        for (k, &v) in x.iter().enumerate() {
            let (lo, hi) = self.limits[k % n];
            worst = worst.max(v - hi).max(lo - v);
            let excess = if v > hi - delta {
                v - (hi - delta)
            } else if v < lo + delta {
                v - (lo + delta)
            } else {
                continue;
            };
            cost += w * excess * excess;
            if let Some(g) = grad.as_deref_mut() {
                g[k] += 2.0 * w * excess;
            }
        }
        (cost, worst)
    }

    /// Evaluates many trajectories (`xs` holds them back to back) in parallel, writing each
    /// gradient into the matching slice of `grads`.
    pub fn evaluate_batch(&self, xs: &[f64], grads: &mut [f64]) -> Vec<CostValue> {
        let m = self.variables().max(1);
        xs.par_chunks(m)
            .zip(grads.par_chunks_mut(m))
            .map_init(
                || self.workspace(),
                |ws, (x, g)| self.evaluate(x, Some(g), ws),
            )
            .collect()
    }
}

/// What one scene sample shares with its narrow phases.
#[derive(Clone, Copy, Debug)]
struct SamplePass<T> {
    /// First sphere index of waypoint `a` and of waypoint `b` in the workspace arrays.
    sa: usize,
    sb: usize,
    /// Weight times the midpoint share.
    scale: T,
    eta: T,
    want_grad: bool,
}

/// Obstacle boxes as arrays, for the broad phase.
#[derive(Clone, Debug, Default)]
struct ObstacleBoxes<T> {
    lo: Vec<V3<T>>,
    hi: Vec<V3<T>>,
}

/// Accumulated penalty and smallest distance of a set of samples.
#[derive(Clone, Copy, Debug)]
struct SampleTotals {
    penalty: f64,
    min_distance: f64,
}

impl Default for SampleTotals {
    fn default() -> Self {
        Self {
            penalty: 0.0,
            min_distance: f64::INFINITY,
        }
    }
}

/// `φ(d)` and `dφ/dd` for margin `eta` (see the module documentation).
#[inline(always)]
fn margin_penalty<T: Real>(d: T, eta: T) -> (T, T) {
    let p = eta - d;
    if p <= T::ZERO {
        (T::ZERO, T::ZERO)
    } else if p <= eta {
        (p * p * T::HALF / eta, -(p / eta))
    } else {
        (p - eta * T::HALF, -T::ONE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margin_penalty_is_continuous_with_continuous_slope() {
        let eta = 0.02f64;
        for d in [eta, 0.0] {
            let (a, sa) = margin_penalty(d - 1e-9, eta);
            let (b, sb) = margin_penalty(d + 1e-9, eta);
            assert!(
                (a - b).abs() < 1e-8 && (sa - sb).abs() < 1e-6,
                "kink at {d}"
            );
        }
        assert_eq!(margin_penalty(0.05, eta), (0.0, 0.0));
        assert_eq!(margin_penalty(-0.1, eta).1, -1.0);
    }
}
