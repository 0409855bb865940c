//! Fitting a known model to the points an observation shows of it: the pose (position and yaw
//! about the vertical) that puts the points on the model's surface.
//!
//! Residuals are the points' signed distances to the posed model, plus a weak pull towards the
//! starting pose so that directions the visible surface does not constrain (a face seen
//! head-on can slide along itself) stay where they started. Levenberg–Marquardt with central
//! differences over four parameters.

use nalgebra::{Matrix4, Point3, Translation3, UnitQuaternion, Vector3, Vector4};

use crate::geometry::collision::signed_distance_local;
use crate::geometry::{Pose, Shape};

/// Points used at most (evenly strided), which bounds the cost on large images.
const MAX_POINTS: usize = 400;
/// Residual (metres) per metre of translation away from the start.
const TRANSLATION_PULL: f64 = 0.02;
/// Residual (metres) per radian of yaw away from the start.
const YAW_PULL: f64 = 0.002;

/// A fitted pose and how well it explains the points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseFit {
    /// The model's pose.
    pub pose: Pose,
    /// Root mean square of the points' distances to the model's surface, metres.
    pub rms: f64,
}

/// Root mean square distance of `points` to the surface of `shape` at `pose`.
pub fn surface_rms(shape: &Shape, pose: &Pose, points: &[Point3<f64>]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let sum: f64 = points
        .iter()
        .map(|p| {
            signed_distance_local(shape, &pose.inverse_transform_point(p))
                .0
                .powi(2)
        })
        .sum();
    (sum / points.len() as f64).sqrt()
}

/// The best fit of `shape` to `points` from each of `starts`, each start also tried turned by
/// every angle of `yaw_offsets` about the world vertical.
pub fn register(
    shape: &Shape,
    points: &[Point3<f64>],
    starts: &[Pose],
    yaw_offsets: &[f64],
) -> Option<PoseFit> {
    let stride = points.len().div_ceil(MAX_POINTS).max(1);
    let sample: Vec<Point3<f64>> = points.iter().step_by(stride).copied().collect();
    let mut best: Option<PoseFit> = None;
    for start in starts {
        for yaw in yaw_offsets
            .iter()
            .copied()
            .chain(yaw_offsets.is_empty().then_some(0.0))
        {
            let start = turned(start, yaw);
            let fit = refine(shape, &sample, &start);
            if best.is_none_or(|b| fit.rms < b.rms) {
                best = Some(fit);
            }
        }
    }
    best.map(|fit| PoseFit {
        rms: surface_rms(shape, &fit.pose, points),
        ..fit
    })
}

/// `pose` turned by `yaw` about the world vertical through its origin.
fn turned(pose: &Pose, yaw: f64) -> Pose {
    Pose::from_parts(
        pose.translation,
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * pose.rotation,
    )
}

fn moved(start: &Pose, x: &Vector4<f64>) -> Pose {
    let yawed = turned(start, x.w);
    Pose::from_parts(
        Translation3::from(start.translation.vector + Vector3::new(x.x, x.y, x.z)),
        yawed.rotation,
    )
}

fn cost(shape: &Shape, points: &[Point3<f64>], start: &Pose, x: &Vector4<f64>) -> f64 {
    residuals(shape, points, start, x)
        .iter()
        .map(|r| r * r)
        .sum()
}

fn residuals(shape: &Shape, points: &[Point3<f64>], start: &Pose, x: &Vector4<f64>) -> Vec<f64> {
    let pose = moved(start, x);
    points
        .iter()
        .map(|p| signed_distance_local(shape, &pose.inverse_transform_point(p)).0)
        .chain([
            TRANSLATION_PULL * x.x,
            TRANSLATION_PULL * x.y,
            TRANSLATION_PULL * x.z,
            YAW_PULL * x.w,
        ])
        .collect()
}

fn refine(shape: &Shape, points: &[Point3<f64>], start: &Pose) -> PoseFit {
    let mut x = Vector4::zeros();
    let mut current = cost(shape, points, start, &x);
    let mut lambda = 1e-3;
    let h = 1e-6;
    for _ in 0..50 {
        let r0 = residuals(shape, points, start, &x);
        let mut columns = Vec::with_capacity(4);
        for k in 0..4 {
            let mut plus = x;
            let mut minus = x;
            plus[k] += h;
            minus[k] -= h;
            let rp = residuals(shape, points, start, &plus);
            let rm = residuals(shape, points, start, &minus);
            columns.push(
                rp.iter()
                    .zip(&rm)
                    .map(|(a, b)| (a - b) / (2.0 * h))
                    .collect::<Vec<_>>(),
            );
        }
        let mut jtj = Matrix4::zeros();
        let mut jtr = Vector4::zeros();
        for (i, r) in r0.iter().enumerate() {
            let row = Vector4::from_fn(|k, _| {
                columns
                    .get(k)
                    .and_then(|c| c.get(i))
                    .copied()
                    .unwrap_or(0.0)
            });
            jtj += row * row.transpose();
            jtr += row * *r;
        }
        let mut improved = false;
        for _ in 0..10 {
            let damped =
                jtj + Matrix4::from_diagonal(&(jtj.diagonal() * lambda + Vector4::repeat(1e-12)));
            let Some(step) = damped.lu().solve(&(-jtr)) else {
                lambda *= 10.0;
                continue;
            };
            let candidate = x + step;
            let c = cost(shape, points, start, &candidate);
            if c < current {
                let converged = step.norm() < 1e-9 || current - c < 1e-14;
                x = candidate;
                current = c;
                lambda = (lambda * 0.3).max(1e-9);
                improved = !converged;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let pose = moved(start, &x);
    PoseFit {
        pose,
        rms: surface_rms(shape, &pose, points),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_yaw;

    /// Points on the faces of a box a camera at +x above it would see (front and top).
    fn visible_box_points(pose: &Pose, half: Vector3<f64>) -> Vec<Point3<f64>> {
        let mut points = Vec::new();
        for i in 0..=10 {
            for j in 0..=10 {
                let (s, t) = (i as f64 / 10.0 * 2.0 - 1.0, j as f64 / 10.0 * 2.0 - 1.0);
                points.push(pose * Point3::new(half.x, s * half.y, t * half.z));
                points.push(pose * Point3::new(s * half.x, t * half.y, half.z));
            }
        }
        points
    }

    #[test]
    fn recovers_a_shifted_and_turned_box() {
        let half = Vector3::new(0.03, 0.05, 0.07);
        let shape = Shape::Box { half_extents: half };
        let truth = pose_from_position_yaw([0.7, 0.1, 0.57], 0.2);
        let points = visible_box_points(&truth, half);
        let start = pose_from_position_yaw([0.72, 0.085, 0.57], 0.0);
        let fit = register(&shape, &points, &[start], &[0.0]).unwrap();
        assert!(fit.rms < 1e-4, "rms {}", fit.rms);
        let (angle, distance) = crate::geometry::pose::pose_difference(&fit.pose, &truth);
        assert!(distance < 2e-3 && angle < 0.01, "{distance} {angle}");
    }
}
