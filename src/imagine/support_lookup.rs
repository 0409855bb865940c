//! Which support surface an observed object stands on.

use nalgebra::Point3;

use crate::geometry::SupportSurface;

/// How far outside a surface's rectangle a footprint centre may lie and still count as on it.
const FOOTPRINT_MARGIN: f64 = 0.02;
/// How far below a surface the lowest visible point may lie (rendering and depth noise).
const BELOW_TOLERANCE: f64 = 0.01;

/// The highest surface under the points' centroid that lies no higher than their lowest point.
pub fn support_below<'a>(
    surfaces: &'a [SupportSurface],
    points: &[Point3<f64>],
) -> Option<&'a SupportSurface> {
    if points.is_empty() {
        return None;
    }
    let centroid = Point3::from(
        points
            .iter()
            .map(|p| p.coords)
            .sum::<nalgebra::Vector3<f64>>()
            / points.len() as f64,
    );
    let lowest = points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    surfaces
        .iter()
        .filter(|s| {
            let local = s.pose.inverse_transform_point(&centroid);
            local.x.abs() <= s.half_extents[0] + FOOTPRINT_MARGIN
                && local.y.abs() <= s.half_extents[1] + FOOTPRINT_MARGIN
                && surface_height(s) <= lowest + BELOW_TOLERANCE
        })
        .max_by(|a, b| surface_height(a).total_cmp(&surface_height(b)))
}

/// World height of the surface.
pub fn surface_height(surface: &SupportSurface) -> f64 {
    surface.pose.translation.vector.z
}
