//! Time stamps for a joint-space path that respect per-joint velocity and acceleration limits.
//!
//! The path is first resampled so no joint moves more than `max_segment` between waypoints
//! (points stay on the original segments, so the geometry, and its collision check, are
//! unchanged). Velocities are the segment slopes `vₖ = Δqₖ/τₖ`; the acceleration at waypoint
//! `k` is the central difference `(vₖ − vₖ₋₁) / ((τₖ₋₁ + τₖ)/2)`, with the robot at rest
//! before the first and after the last waypoint — the definition a position-streaming
//! executor sees. Durations start at the velocity bound and are stretched around every
//! waypoint whose acceleration is too high (stretching both neighbouring segments by `α`
//! divides that acceleration by `α²`); a final uniform stretch guarantees every bound.

use super::error::MotionError;
use super::planned_joints::PlannedJoints;
use super::validation::lerp;
use crate::robot::RobotModel;
use crate::robot::panda::panda_acceleration_limit;

/// Speed assumed for a joint whose URDF gives no velocity limit (rad/s or m/s).
pub const DEFAULT_VELOCITY_LIMIT: f64 = 1.0;

/// Acceleration assumed for a joint without a known limit (rad/s² or m/s²).
pub const DEFAULT_ACCELERATION_LIMIT: f64 = 5.0;

/// Velocity and acceleration bounds per planned joint.
#[derive(Clone, Debug, PartialEq)]
pub struct TimingLimits {
    /// Largest speed per joint (rad/s or m/s), > 0.
    pub velocity: Vec<f64>,
    /// Largest acceleration per joint (rad/s² or m/s²), > 0.
    pub acceleration: Vec<f64>,
}

impl TimingLimits {
    /// The model's velocity limits for the planned joints ([`DEFAULT_VELOCITY_LIMIT`] where the
    /// URDF gives none) and acceleration limits, which URDF cannot express: the Franka
    /// datasheet values for joints named `panda_joint1`…`panda_joint7`, else
    /// [`DEFAULT_ACCELERATION_LIMIT`].
    pub fn for_model(model: &RobotModel, planned: &PlannedJoints) -> Self {
        let velocity = planned
            .variables()
            .iter()
            .map(|&v| {
                model
                    .velocity_limits()
                    .get(v)
                    .copied()
                    .filter(|l| l.is_finite() && *l > 0.0)
                    .unwrap_or(DEFAULT_VELOCITY_LIMIT)
            })
            .collect();
        let acceleration = planned
            .names()
            .iter()
            .map(|name| panda_acceleration_limit(name).unwrap_or(DEFAULT_ACCELERATION_LIMIT))
            .collect();
        Self {
            velocity,
            acceleration,
        }
    }

    /// Checks that both lists have `dof` positive finite entries.
    pub fn validate(&self, dof: usize) -> Result<(), MotionError> {
        for (key, values) in [
            ("velocity_limits", &self.velocity),
            ("acceleration_limits", &self.acceleration),
        ] {
            if values.len() != dof {
                return Err(MotionError::InvalidConfig {
                    key,
                    message: format!("need {dof} values, got {}", values.len()),
                });
            }
            if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(MotionError::InvalidConfig {
                    key,
                    message: format!("limits must be finite and positive, got {v}"),
                });
            }
        }
        Ok(())
    }

    /// Both limits multiplied by the given factors.
    pub fn scaled(&self, velocity: f64, acceleration: f64) -> Self {
        Self {
            velocity: self.velocity.iter().map(|v| v * velocity).collect(),
            acceleration: self.acceleration.iter().map(|a| a * acceleration).collect(),
        }
    }
}

/// Resamples `path` every `max_segment` (largest joint change) and times it; returns the
/// waypoints and their time stamps (starting at 0, strictly increasing).
pub fn time_parameterize(
    path: &[Vec<f64>],
    limits: &TimingLimits,
    max_segment: f64,
) -> Result<(Vec<Vec<f64>>, Vec<f64>), MotionError> {
    let Some(first) = path.first() else {
        return Err(MotionError::InvalidConfig {
            key: "path",
            message: "cannot time an empty path".into(),
        });
    };
    limits.validate(first.len())?;
    if !(max_segment.is_finite() && max_segment > 0.0) {
        return Err(MotionError::InvalidConfig {
            key: "timing_resolution",
            message: format!("must be finite and > 0, got {max_segment}"),
        });
    }
    let mut points = vec![first.clone()];
    for w in path.windows(2) {
        let span = max_abs_difference(&w[0], &w[1]);
        if span <= 1e-12 {
            continue;
        }
        let pieces = ((span / max_segment).ceil() as usize).clamp(1, 1 << 20);
        for k in 1..pieces {
            points.push(lerp(&w[0], &w[1], k as f64 / pieces as f64));
        }
        points.push(w[1].clone());
    }
    if points.len() == 1 {
        return Ok((points, vec![0.0]));
    }
    let durations = segment_durations(&points, limits);
    let mut times = Vec::with_capacity(points.len());
    let mut t = 0.0;
    times.push(t);
    for tau in &durations {
        t += tau;
        times.push(t);
    }
    Ok((points, times))
}

/// Durations of the segments between consecutive `points` (none repeated).
fn segment_durations(points: &[Vec<f64>], limits: &TimingLimits) -> Vec<f64> {
    let deltas: Vec<Vec<f64>> = points
        .windows(2)
        .map(|w| w[1].iter().zip(&w[0]).map(|(b, a)| b - a).collect())
        .collect();
    let mut tau: Vec<f64> = deltas
        .iter()
        .map(|d| {
            d.iter()
                .zip(&limits.velocity)
                .map(|(x, v)| x.abs() / v)
                .fold(1e-6, f64::max)
        })
        .collect();
    let waypoints = deltas.len() + 1;
    for _pass in 0..200 {
        let mut violated = false;
        for m in 0..waypoints {
            let ratio = acceleration_ratio(&deltas, &tau, m, &limits.acceleration);
            if ratio > 1.0 {
                violated = true;
                let stretch = ratio.sqrt() * (1.0 + 1e-9);
                if m > 0 {
                    tau[m - 1] *= stretch;
                }
                if m < deltas.len() {
                    tau[m] *= stretch;
                }
            }
        }
        if !violated {
            break;
        }
    }
    let worst = (0..waypoints)
        .map(|m| acceleration_ratio(&deltas, &tau, m, &limits.acceleration))
        .fold(0.0, f64::max);
    if worst > 1.0 {
        let stretch = worst.sqrt() * (1.0 + 1e-9);
        tau.iter_mut().for_each(|t| *t *= stretch);
    }
    tau
}

/// Largest `|aⱼ| / limitⱼ` at waypoint `m` (rest before the first and after the last).
fn acceleration_ratio(deltas: &[Vec<f64>], tau: &[f64], m: usize, limits: &[f64]) -> f64 {
    let before = m.checked_sub(1).map(|k| (&deltas[k], tau[k]));
    let after = deltas.get(m).map(|d| (d, tau[m]));
    let span = 0.5 * (before.map_or(0.0, |b| b.1) + after.map_or(0.0, |a| a.1));
    if span <= 0.0 {
        return 0.0;
    }
    limits
        .iter()
        .enumerate()
        .map(|(j, limit)| {
            let v_before = before.map_or(0.0, |(d, t)| d[j] / t);
            let v_after = after.map_or(0.0, |(d, t)| d[j] / t);
            ((v_after - v_before) / span).abs() / limit
        })
        .fold(0.0, f64::max)
}

fn max_abs_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Largest finite-difference velocity and acceleration ratios (value / limit) of a timed
/// path, by the definitions above: both ≤ 1 when the limits hold.
pub fn limit_ratios(points: &[Vec<f64>], times: &[f64], limits: &TimingLimits) -> (f64, f64) {
    let deltas: Vec<Vec<f64>> = points
        .windows(2)
        .map(|w| w[1].iter().zip(&w[0]).map(|(b, a)| b - a).collect())
        .collect();
    let tau: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let velocity = deltas
        .iter()
        .zip(&tau)
        .map(|(d, t)| {
            d.iter()
                .zip(&limits.velocity)
                .map(|(x, v)| (x / t).abs() / v)
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let acceleration = (0..points.len())
        .map(|m| acceleration_ratio(&deltas, &tau, m, &limits.acceleration))
        .fold(0.0, f64::max);
    (velocity, acceleration)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_path_respects_both_limits() {
        let limits = TimingLimits {
            velocity: vec![1.0, 2.0],
            acceleration: vec![3.0, 5.0],
        };
        let path = vec![
            vec![0.0, 0.0],
            vec![1.0, 0.0],
            vec![1.0, 1.5],
            vec![0.2, 2.0],
        ];
        let (points, times) = time_parameterize(&path, &limits, 0.05).unwrap();
        let (v, a) = limit_ratios(&points, &times, &limits);
        assert!(v <= 1.0 + 1e-9 && a <= 1.0 + 1e-9, "ratios {v} {a}");
        assert!(v > 0.3, "should not be needlessly slow: {v}");
        for p in &path {
            assert!(
                points.contains(p),
                "the original waypoints stay on the path"
            );
        }
        assert!(times.windows(2).all(|w| w[1] > w[0]));
    }
}
