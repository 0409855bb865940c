//! RRT-Connect (Kuffner & LaValle 2000) in the planned joint space, with shortcutting.
//!
//! Two trees grow from start and goal; each iteration extends one tree one step towards a
//! uniform sample and then greedily connects the other tree to the new node. Edges are
//! checked densely by a [`MotionValidity`]. All randomness comes from the caller's seeded
//! generator, and the budget is counted in iterations, so a seed fixes the result (an
//! optional wall-clock limit exists for interactive use and can cut a run short).

use std::time::{Duration, Instant};

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::error::MotionError;
use super::validation::{MotionValidity, lerp};

/// Settings of RRT-Connect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RrtConfig {
    /// Iteration budget (one sample per iteration).
    pub max_iterations: usize,
    /// Longest edge (Euclidean, in joint units).
    pub step: f64,
    /// Shortcut attempts on the found path.
    pub shortcut_iterations: usize,
    /// Optional wall-clock limit (makes results depend on machine speed).
    pub time_limit: Option<Duration>,
}

impl Default for RrtConfig {
    fn default() -> Self {
        Self {
            max_iterations: 4000,
            step: 0.3,
            shortcut_iterations: 60,
            time_limit: None,
        }
    }
}

impl RrtConfig {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), MotionError> {
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(MotionError::InvalidConfig {
                key: "rrt.step",
                message: format!("must be finite and > 0, got {}", self.step),
            });
        }
        Ok(())
    }
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RrtOutcome {
    /// The path (start to goal, after shortcutting), if found.
    pub path: Option<Vec<Vec<f64>>>,
    /// Iterations run.
    pub iterations: usize,
    /// Nodes in both trees.
    pub nodes: usize,
}

/// A tree of configurations stored flat (node `i` at `points[i*dim..]`).
struct Tree {
    dim: usize,
    points: Vec<f64>,
    parents: Vec<u32>,
}

impl Tree {
    fn new(root: &[f64]) -> Self {
        Self {
            dim: root.len(),
            points: root.to_vec(),
            parents: vec![0],
        }
    }

    fn len(&self) -> usize {
        self.parents.len()
    }

    fn point(&self, i: usize) -> &[f64] {
        &self.points[i * self.dim..(i + 1) * self.dim]
    }

    fn push(&mut self, q: &[f64], parent: usize) -> usize {
        self.points.extend_from_slice(q);
        self.parents.push(parent as u32);
        self.len() - 1
    }

    fn nearest(&self, q: &[f64]) -> usize {
        let mut best = (0, f64::INFINITY);
        for (i, p) in self.points.chunks_exact(self.dim).enumerate() {
            let d: f64 = p.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum();
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    /// Root-to-node path.
    fn path_to(&self, mut i: usize) -> Vec<Vec<f64>> {
        let mut path = vec![self.point(i).to_vec()];
        while i != 0 {
            i = self.parents[i] as usize;
            path.push(self.point(i).to_vec());
        }
        path.reverse();
        path
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

/// RRT-Connect over a box of joint limits.
pub struct RrtConnect<'a, V: MotionValidity> {
    validity: &'a V,
    limits: &'a [(f64, f64)],
    config: RrtConfig,
}

impl<'a, V: MotionValidity> RrtConnect<'a, V> {
    /// A planner sampling within `limits` (infinite limits sample within ±π).
    pub fn new(validity: &'a V, limits: &'a [(f64, f64)], config: RrtConfig) -> Self {
        Self {
            validity,
            limits,
            config,
        }
    }

    fn sample(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.limits
            .iter()
            .map(|&(lo, hi)| {
                let lo = if lo.is_finite() {
                    lo
                } else {
                    -std::f64::consts::PI
                };
                let hi = if hi.is_finite() {
                    hi
                } else {
                    std::f64::consts::PI
                };
                if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                }
            })
            .collect()
    }

    fn extend(&self, tree: &mut Tree, target: &[f64]) -> Extend {
        let near = tree.nearest(target);
        let from = tree.point(near).to_vec();
        let distance = from
            .iter()
            .zip(target)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let (new, reached) = if distance <= self.config.step {
            (target.to_vec(), true)
        } else {
            (lerp(&from, target, self.config.step / distance), false)
        };
        if distance == 0.0 {
            return Extend::Reached(near);
        }
        if !self.validity.segment_free(&from, &new) {
            return Extend::Trapped;
        }
        let id = tree.push(&new, near);
        if reached {
            Extend::Reached(id)
        } else {
            Extend::Advanced(id)
        }
    }

    fn connect(&self, tree: &mut Tree, target: &[f64]) -> Extend {
        loop {
            match self.extend(tree, target) {
                Extend::Advanced(_) => continue,
                other => return other,
            }
        }
    }

    /// Plans from `start` to `goal` (both assumed free).
    pub fn plan(&self, start: &[f64], goal: &[f64], rng: &mut ChaCha8Rng) -> RrtOutcome {
        let began = Instant::now();
        if self.validity.segment_free(start, goal) {
            return RrtOutcome {
                path: Some(vec![start.to_vec(), goal.to_vec()]),
                iterations: 0,
                nodes: 2,
            };
        }
        let mut a = Tree::new(start);
        let mut b = Tree::new(goal);
        let mut a_is_start = true;
        for iteration in 1..=self.config.max_iterations {
            if self
                .config
                .time_limit
                .is_some_and(|limit| began.elapsed() > limit)
            {
                return RrtOutcome {
                    path: None,
                    iterations: iteration - 1,
                    nodes: a.len() + b.len(),
                };
            }
            let target = self.sample(rng);
            let new = match self.extend(&mut a, &target) {
                Extend::Trapped => None,
                Extend::Advanced(i) | Extend::Reached(i) => Some(i),
            };
            if let Some(new) = new {
                let q_new = a.point(new).to_vec();
                if let Extend::Reached(joint) = self.connect(&mut b, &q_new) {
                    let (from_start, from_goal) = if a_is_start {
                        (a.path_to(new), b.path_to(joint))
                    } else {
                        (b.path_to(joint), a.path_to(new))
                    };
                    let mut path = from_start;
                    // The goal-side path ends at the shared node; walk it back to the goal.
                    path.extend(from_goal.into_iter().rev().skip(1));
                    let path = self.shortcut(path, rng);
                    return RrtOutcome {
                        path: Some(path),
                        iterations: iteration,
                        nodes: a.len() + b.len(),
                    };
                }
            }
            std::mem::swap(&mut a, &mut b);
            a_is_start = !a_is_start;
        }
        RrtOutcome {
            path: None,
            iterations: self.config.max_iterations,
            nodes: a.len() + b.len(),
        }
    }

    /// Greedy pruning (from each kept node, jump to the farthest node visible in a straight
    /// line), then random shortcuts between points anywhere along the path.
    pub fn shortcut(&self, path: Vec<Vec<f64>>, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        let mut path = self.prune(path);
        for _ in 0..self.config.shortcut_iterations {
            let lengths: Vec<f64> = path.windows(2).map(|w| distance(&w[0], &w[1])).collect();
            let total: f64 = lengths.iter().sum();
            if path.len() < 3 || total <= 0.0 {
                break;
            }
            let mut t = [rng.random_range(0.0..total), rng.random_range(0.0..total)];
            t.sort_by(f64::total_cmp);
            let (i, qa) = point_at(&path, &lengths, t[0]);
            let (j, qb) = point_at(&path, &lengths, t[1]);
            if i == j {
                continue;
            }
            if self.validity.segment_free(&qa, &qb) {
                let mut next = path[..=i].to_vec();
                next.push(qa);
                next.push(qb);
                next.extend_from_slice(&path[j + 1..]);
                next.dedup_by(|x, y| distance(x, y) < 1e-12);
                path = next;
            }
        }
        path
    }

    fn prune(&self, path: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        let Some(first) = path.first() else {
            return path;
        };
        let mut kept = vec![first.clone()];
        let mut i = 0;
        while i + 1 < path.len() {
            let mut j = path.len() - 1;
            while j > i + 1 && !self.validity.segment_free(&path[i], &path[j]) {
                j -= 1;
            }
            kept.push(path[j].clone());
            i = j;
        }
        kept
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The segment index and point at arc length `t` along a path.
fn point_at(path: &[Vec<f64>], lengths: &[f64], t: f64) -> (usize, Vec<f64>) {
    let mut remaining = t;
    for (i, &l) in lengths.iter().enumerate() {
        if remaining <= l || i + 1 == lengths.len() {
            let s = if l > 0.0 {
                (remaining / l).clamp(0.0, 1.0)
            } else {
                0.0
            };
            return (i, lerp(&path[i], &path[i + 1], s));
        }
        remaining -= l;
    }
    (0, path.first().cloned().unwrap_or_default())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// A 2-D square world with a wall at x ∈ [0.4, 0.6] for y < 0.8.
    struct Wall;

    impl MotionValidity for Wall {
        fn config_free(&self, q: &[f64]) -> bool {
            !(q[0] > 0.4 && q[0] < 0.6 && q[1] < 0.8)
        }
        fn segment_free(&self, a: &[f64], b: &[f64]) -> bool {
            (0..=100).all(|k| self.config_free(&lerp(a, b, k as f64 / 100.0)))
        }
    }

    #[test]
    fn goes_around_the_wall_and_shortcut_stays_free() {
        let limits = [(0.0, 1.0), (0.0, 1.0)];
        let config = RrtConfig {
            step: 0.1,
            ..RrtConfig::default()
        };
        let planner = RrtConnect::new(&Wall, &limits, config);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let outcome = planner.plan(&[0.1, 0.1], &[0.9, 0.1], &mut rng);
        let path = outcome.path.unwrap();
        assert!(Wall.path_free(&path));
        assert!(path.iter().any(|q| q[1] >= 0.8), "must pass above the wall");
        assert_eq!(path.first().unwrap(), &vec![0.1, 0.1]);
        assert_eq!(path.last().unwrap(), &vec![0.9, 0.1]);
    }
}
