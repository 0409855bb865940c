//! Planar fitting on an object's footprint: convex hull, minimum-area rectangle and circle.

use nalgebra::{Matrix3, Vector2, Vector3};

/// An oriented rectangle in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rectangle {
    /// Centre.
    pub center: Vector2<f64>,
    /// Direction of the first axis, radians from +x.
    pub angle: f64,
    /// Half sizes along the first and the second axis.
    pub half_extents: Vector2<f64>,
}

impl Rectangle {
    /// Unit vectors of the two axes.
    pub fn axes(&self) -> (Vector2<f64>, Vector2<f64>) {
        let (s, c) = self.angle.sin_cos();
        (Vector2::new(c, s), Vector2::new(-s, c))
    }

    /// Coordinates of `p` along the two axes, relative to the centre.
    pub fn local(&self, p: &Vector2<f64>) -> Vector2<f64> {
        let (a, b) = self.axes();
        let d = p - self.center;
        Vector2::new(d.dot(&a), d.dot(&b))
    }
}

/// A circle in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre.
    pub center: Vector2<f64>,
    /// Radius.
    pub radius: f64,
}

/// Convex hull in counter-clockwise order (Andrew's monotone chain); collinear points dropped.
pub fn convex_hull(points: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let mut sorted: Vec<Vector2<f64>> = points
        .iter()
        .copied()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    sorted.dedup();
    if sorted.len() < 3 {
        return sorted;
    }
    let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Vector2<f64>> = Vec::with_capacity(2 * sorted.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vector2<f64>>> = if pass == 0 {
            Box::new(sorted.iter())
        } else {
            Box::new(sorted.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2 {
                let n = hull.len();
                if cross(&hull[n - 2], &hull[n - 1], p) <= 0.0 {
                    hull.pop();
                } else {
                    break;
                }
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

/// The rectangles holding `points` with one side along each edge of their convex hull (a
/// single axis-aligned one for fewer than two distinct points). The smallest-area rectangle is
/// among them.
pub fn hull_edge_rectangles(points: &[Vector2<f64>]) -> Vec<Rectangle> {
    let hull = convex_hull(points);
    let Some(first) = hull.first().copied() else {
        return Vec::new();
    };
    if hull.len() == 1 {
        return vec![Rectangle {
            center: first,
            angle: 0.0,
            half_extents: Vector2::zeros(),
        }];
    }
    let directions = (0..hull.len()).filter_map(|i| {
        let a = hull.get(i)?;
        let b = hull.get((i + 1) % hull.len())?;
        (b - a).try_normalize(1e-12)
    });
    directions
        .map(|axis| {
            let normal = Vector2::new(-axis.y, axis.x);
            let (mut lo, mut hi) = (
                Vector2::repeat(f64::INFINITY),
                Vector2::repeat(f64::NEG_INFINITY),
            );
            for p in &hull {
                let q = Vector2::new(p.dot(&axis), p.dot(&normal));
                lo = lo.inf(&q);
                hi = hi.sup(&q);
            }
            let mid = (lo + hi) * 0.5;
            Rectangle {
                center: axis * mid.x + normal * mid.y,
                angle: axis.y.atan2(axis.x),
                half_extents: (hi - lo) * 0.5,
            }
        })
        .collect()
}

/// The smallest-area rectangle holding `points` (one side lies along a hull edge); for
/// collinear points, the segment they span.
pub fn min_area_rectangle(points: &[Vector2<f64>]) -> Option<Rectangle> {
    hull_edge_rectangles(points).into_iter().min_by(|a, b| {
        let area = |r: &Rectangle| r.half_extents.x * r.half_extents.y;
        area(a).total_cmp(&area(b))
    })
}

/// Least-squares circle through `points`: the algebraic (Kåsa) fit, refined by Gauss–Newton on
/// the geometric distances. `None` for fewer than three points or (nearly) collinear ones.
pub fn fit_circle(points: &[Vector2<f64>]) -> Option<Circle> {
    if points.len() < 3 {
        return None;
    }
    // Centred for conditioning.
    let mean = points.iter().sum::<Vector2<f64>>() / points.len() as f64;
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for p in points {
        let d = p - mean;
        let row = Vector3::new(d.x, d.y, 1.0);
        normal += row * row.transpose();
        rhs += row * -(d.x * d.x + d.y * d.y);
    }
    let solution = normal.lu().solve(&rhs)?;
    let center = Vector2::new(-solution.x * 0.5, -solution.y * 0.5);
    let r2 = center.norm_squared() - solution.z;
    if !(r2.is_finite() && r2 > 0.0) {
        return None;
    }
    let mut circle = Circle {
        center: center + mean,
        radius: r2.sqrt(),
    };
    for _ in 0..20 {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for p in points {
            let d = p - circle.center;
            let dist = d.norm();
            if dist < 1e-12 {
                continue;
            }
            let row = Vector3::new(-d.x / dist, -d.y / dist, -1.0);
            let r = dist - circle.radius;
            jtj += row * row.transpose();
            jtr += row * r;
        }
        let Some(step) = jtj.lu().solve(&(-jtr)) else {
            break;
        };
        circle.center += Vector2::new(step.x, step.y);
        circle.radius += step.z;
        if step.norm() < 1e-10 {
            break;
        }
    }
    (circle.radius.is_finite()
        && circle.radius > 0.0
        && circle.center.iter().all(|c| c.is_finite()))
    .then_some(circle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_of_a_rotated_box_outline() {
        let (angle, half) = (0.4f64, Vector2::new(0.05, 0.02));
        let (s, c) = angle.sin_cos();
        let (a, b) = (Vector2::new(c, s), Vector2::new(-s, c));
        let centre = Vector2::new(0.3, -0.1);
        let points: Vec<_> = (0..=20)
            .flat_map(|i| {
                let t = i as f64 / 20.0 * 2.0 - 1.0;
                [
                    centre + a * half.x * t + b * half.y,
                    centre + a * half.x * t - b * half.y,
                    centre + a * half.x + b * half.y * t,
                ]
            })
            .collect();
        let rect = min_area_rectangle(&points).unwrap();
        assert!((rect.center - centre).norm() < 1e-9);
        let mut he = [rect.half_extents.x, rect.half_extents.y];
        he.sort_by(f64::total_cmp);
        assert!(
            (he[0] - 0.02).abs() < 1e-9 && (he[1] - 0.05).abs() < 1e-9,
            "{he:?}"
        );
    }

    #[test]
    fn circle_from_a_short_arc() {
        let (centre, radius) = (Vector2::new(0.7, 0.1), 0.033);
        let points: Vec<_> = (0..15)
            .map(|i| {
                let t = 2.4 + i as f64 * 0.1;
                centre + Vector2::new(t.cos(), t.sin()) * radius
            })
            .collect();
        let circle = fit_circle(&points).unwrap();
        assert!((circle.center - centre).norm() < 1e-8);
        assert!((circle.radius - radius).abs() < 1e-8);
        let line: Vec<_> = (0..5)
            .map(|i| Vector2::new(i as f64, 2.0 * i as f64))
            .collect();
        assert!(fit_circle(&line).is_none_or(|c| c.radius > 1e3));
    }

    #[test]
    fn hull_drops_interior_points() {
        let mut points = vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 0.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(0.0, 1.0),
        ];
        points.push(Vector2::new(0.5, 0.5));
        points.push(Vector2::new(0.5, 0.0));
        assert_eq!(convex_hull(&points).len(), 4);
    }
}
