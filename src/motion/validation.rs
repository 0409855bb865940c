//! Exact collision validation of configurations and of straight joint-space segments at a
//! fixed resolution: the final word on every trajectory a planner returns.

use std::collections::VecDeque;

use super::planned_joints::PlannedJoints;
use crate::geometry::Pose;
use crate::geometry::collision::RobotCollisionChecker;
use crate::robot::RobotModel;

/// Answers whether planned configurations and segments between them are collision-free.
pub trait MotionValidity: Sync {
    /// Whether the configuration is inside the limits and collision-free.
    fn config_free(&self, q: &[f64]) -> bool;

    /// Whether the straight segment from `a` to `b` is free, `a` assumed already checked.
    fn segment_free(&self, a: &[f64], b: &[f64]) -> bool;

    /// Whether every waypoint and every segment between consecutive waypoints is free.
    fn path_free(&self, path: &[Vec<f64>]) -> bool {
        match path.first() {
            None => false,
            Some(first) => {
                self.config_free(first) && path.windows(2).all(|w| self.segment_free(&w[0], &w[1]))
            }
        }
    }
}

/// Dense validation with the exact sphere-model checker (scene, self-collision and the held
/// object's true shape), the joint limits and an optional floor.
#[derive(Clone, Debug)]
pub struct PathValidator<'a> {
    model: &'a RobotModel,
    checker: RobotCollisionChecker<'a>,
    planned: &'a PlannedJoints,
    template: Vec<f64>,
    resolution: f64,
    floor: Option<f64>,
    base: Pose,
}

impl<'a> PathValidator<'a> {
    /// Validates planned values placed into `template` (a full configuration), checking
    /// segments every `resolution` (largest change of any joint between checks).
    pub fn new(
        model: &'a RobotModel,
        checker: RobotCollisionChecker<'a>,
        planned: &'a PlannedJoints,
        template: Vec<f64>,
        resolution: f64,
        base: Pose,
    ) -> Self {
        Self {
            model,
            checker,
            planned,
            template,
            resolution,
            floor: None,
            base,
        }
    }

    /// Spheres of every link but the root must stay above `height`.
    pub fn with_floor(mut self, height: Option<f64>) -> Self {
        self.floor = height;
        self
    }

    /// The segment resolution.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The full configuration for planned values.
    pub fn full(&self, q: &[f64]) -> Vec<f64> {
        self.planned.to_full(q, &self.template)
    }

    fn above_floor(&self, full: &[f64]) -> bool {
        let Some(height) = self.floor else {
            return true;
        };
        let Ok(poses) = self.model.link_poses(full) else {
            return false;
        };
        self.model.collision_spheres().iter().all(|s| {
            s.link.0 == 0
                || poses.get(s.link.0).is_some_and(|pose| {
                    (self.base * pose.transform_point(&s.center)).z - s.radius >= height
                })
        })
    }

    /// Number of checks the segment from `a` to `b` takes at this resolution.
    pub fn steps(&self, a: &[f64], b: &[f64]) -> usize {
        let span = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x).abs())
            .fold(0.0, f64::max);
        if self.resolution > 0.0 && span.is_finite() {
            ((span / self.resolution).ceil() as usize).max(1)
        } else {
            1
        }
    }

    /// The first configuration of a path (planned values) that is not free, scanning at the
    /// resolution in path order: `(segment index, fraction along it)`.
    pub fn first_collision(&self, path: &[Vec<f64>]) -> Option<(usize, f64)> {
        if let Some(first) = path.first()
            && !self.config_free(first)
        {
            return Some((0, 0.0));
        }
        for (i, w) in path.windows(2).enumerate() {
            let steps = self.steps(&w[0], &w[1]);
            for k in 1..=steps {
                let s = k as f64 / steps as f64;
                if !self.config_free(&lerp(&w[0], &w[1], s)) {
                    return Some((i, s));
                }
            }
        }
        None
    }
}

impl MotionValidity for PathValidator<'_> {
    fn config_free(&self, q: &[f64]) -> bool {
        let within = q
            .iter()
            .zip(self.planned.limits())
            .all(|(v, (lo, hi))| *v >= *lo && *v <= *hi);
        if !within || q.len() != self.planned.len() {
            return false;
        }
        let full = self.full(q);
        self.above_floor(&full) && self.checker.is_free(&full)
    }

    fn segment_free(&self, a: &[f64], b: &[f64]) -> bool {
        if !self.config_free(b) {
            return false;
        }
        // Interior points coarse to fine (bisection order): collisions show up early.
        let steps = self.steps(a, b);
        let mut queue = VecDeque::from([(0usize, steps)]);
        while let Some((lo, hi)) = queue.pop_front() {
            if hi - lo < 2 {
                continue;
            }
            let mid = (lo + hi) / 2;
            if !self.config_free(&lerp(a, b, mid as f64 / steps as f64)) {
                return false;
            }
            queue.push_back((lo, mid));
            queue.push_back((mid, hi));
        }
        true
    }
}

/// `a + s (b − a)`.
pub fn lerp(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}
