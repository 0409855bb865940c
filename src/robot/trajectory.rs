//! Joint-space trajectories: the currency between motion planning, refinement and executors.

use super::error::KinematicsError;

/// A time-stamped sequence of robot configurations.
///
/// Every waypoint has the robot's full configuration layout ([`super::RobotModel::dof`]);
/// `times[i]` is the time in seconds at which `waypoints[i]` is reached, starting at 0 and
/// strictly increasing. Between waypoints the configuration is interpolated linearly, so a
/// collision check of a trajectory must check the segments, not only the waypoints.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointTrajectory {
    /// Configurations, one per waypoint.
    pub waypoints: Vec<Vec<f64>>,
    /// Time stamps in seconds, one per waypoint.
    pub times: Vec<f64>,
}

impl JointTrajectory {
    /// A trajectory through `waypoints` with times `times`, checked by [`Self::validate`].
    pub fn new(waypoints: Vec<Vec<f64>>, times: Vec<f64>) -> Result<Self, KinematicsError> {
        let trajectory = JointTrajectory { waypoints, times };
        trajectory.validate()?;
        Ok(trajectory)
    }

    /// A trajectory through `waypoints` at one waypoint per `dt` seconds.
    pub fn uniform(waypoints: Vec<Vec<f64>>, dt: f64) -> Result<Self, KinematicsError> {
        let times = (0..waypoints.len()).map(|i| i as f64 * dt).collect();
        Self::new(waypoints, times)
    }

    /// Checks the invariants: at least one waypoint, equal widths, finite values, one time per
    /// waypoint, starting at 0 and strictly increasing.
    pub fn validate(&self) -> Result<(), KinematicsError> {
        let invalid = |reason: String| Err(KinematicsError::InvalidTrajectory(reason));
        let Some(first) = self.waypoints.first() else {
            return invalid("a trajectory needs at least one waypoint".into());
        };
        if self.times.len() != self.waypoints.len() {
            return invalid(format!(
                "{} waypoints but {} time stamps",
                self.waypoints.len(),
                self.times.len()
            ));
        }
        for (i, q) in self.waypoints.iter().enumerate() {
            if q.len() != first.len() {
                return invalid(format!(
                    "waypoint {i} has {} values, waypoint 0 has {}",
                    q.len(),
                    first.len()
                ));
            }
            if let Some(j) = q.iter().position(|v| !v.is_finite()) {
                return invalid(format!("waypoint {i} value {j} is not finite"));
            }
        }
        if self.times.first().is_some_and(|&t| t != 0.0) {
            return invalid("the first time stamp must be 0".into());
        }
        for (i, pair) in self.times.windows(2).enumerate() {
            if !pair[1].is_finite() || pair[1] <= pair[0] {
                return invalid(format!(
                    "time stamp {} ({}) does not follow {} strictly",
                    i + 1,
                    pair[1],
                    pair[0]
                ));
            }
        }
        Ok(())
    }

    /// Number of waypoints.
    pub fn len(&self) -> usize {
        self.waypoints.len()
    }

    /// True when there is no waypoint (an invalid trajectory).
    pub fn is_empty(&self) -> bool {
        self.waypoints.is_empty()
    }

    /// Duration in seconds.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// First configuration.
    pub fn start(&self) -> Option<&[f64]> {
        self.waypoints.first().map(Vec::as_slice)
    }

    /// Last configuration.
    pub fn end(&self) -> Option<&[f64]> {
        self.waypoints.last().map(Vec::as_slice)
    }

    /// Path length in joint space: the sum of Euclidean distances between waypoints.
    pub fn joint_path_length(&self) -> f64 {
        self.waypoints
            .windows(2)
            .map(|w| joint_distance(&w[0], &w[1]))
            .sum()
    }

    /// The configuration at time `t` (clamped to the trajectory's span), linearly interpolated.
    pub fn sample(&self, t: f64) -> Option<Vec<f64>> {
        let last = self.waypoints.len().checked_sub(1)?;
        if t <= 0.0 || last == 0 {
            return self.waypoints.first().cloned();
        }
        let i = self.times.partition_point(|&ti| ti <= t);
        if i > last {
            return self.waypoints.get(last).cloned();
        }
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        let s = (t - t0) / (t1 - t0);
        Some(lerp(&self.waypoints[i - 1], &self.waypoints[i], s))
    }

    /// The waypoints densified so no two consecutive configurations are farther apart than
    /// `resolution` (max-norm over joints), for dense collision checking.
    pub fn densified(&self, resolution: f64) -> Vec<Vec<f64>> {
        let mut out = Vec::with_capacity(self.waypoints.len());
        if let Some(first) = self.waypoints.first() {
            out.push(first.clone());
        }
        for w in self.waypoints.windows(2) {
            let span = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| (b - a).abs())
                .fold(0.0, f64::max);
            let steps = if resolution > 0.0 && span.is_finite() {
                ((span / resolution).ceil() as usize).clamp(1, 1 << 16)
            } else {
                1
            };
            for k in 1..=steps {
                out.push(lerp(&w[0], &w[1], k as f64 / steps as f64));
            }
        }
        out
    }
}

/// Euclidean distance between two configurations (over the shorter of the two).
pub fn joint_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn lerp(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_unordered_times_and_ragged_waypoints() {
        assert!(JointTrajectory::new(vec![vec![0.0], vec![1.0]], vec![0.0, 0.0]).is_err());
        assert!(JointTrajectory::new(vec![vec![0.0], vec![1.0, 2.0]], vec![0.0, 1.0]).is_err());
        assert!(JointTrajectory::new(vec![], vec![]).is_err());
        assert!(JointTrajectory::new(vec![vec![f64::NAN]], vec![0.0]).is_err());
    }

    #[test]
    fn samples_between_waypoints_linearly() {
        let t = JointTrajectory::uniform(vec![vec![0.0, 0.0], vec![2.0, -2.0]], 1.0).unwrap();
        assert_eq!(t.sample(0.25).unwrap(), vec![0.5, -0.5]);
        assert_eq!(t.sample(5.0).unwrap(), vec![2.0, -2.0]);
        assert!((t.joint_path_length() - 8f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn densified_steps_never_exceed_resolution() {
        let t = JointTrajectory::uniform(vec![vec![0.0, 0.0], vec![1.0, 0.1]], 1.0).unwrap();
        let dense = t.densified(0.3);
        assert_eq!(dense.len(), 5);
        for w in dense.windows(2) {
            assert!((w[1][0] - w[0][0]).abs() <= 0.3 + 1e-12);
        }
        assert_eq!(dense.last().unwrap(), &vec![1.0, 0.1]);
    }
}
