//! Tabletop viewpoints: cameras spread over a hemisphere around the target.
//!
//! The directions follow a Fibonacci (golden-angle) spiral over the band of elevations, which
//! covers the band almost uniformly for any count and is fully deterministic.

use nalgebra::{Point3, Vector3};

use super::viewpoint::Viewpoint;
use crate::render::RenderError;

/// Parameters of a hemisphere of viewpoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hemisphere {
    /// Distance of every camera from the centre, metres.
    pub radius: f64,
    /// Number of viewpoints.
    pub count: usize,
    /// Lowest elevation above the horizontal plane through the centre, degrees.
    pub min_elevation_deg: f64,
    /// Highest elevation, degrees (90 is straight above).
    pub max_elevation_deg: f64,
    /// Azimuth of the first view about the up axis, degrees from world `+x`.
    pub azimuth_offset_deg: f64,
}

impl Default for Hemisphere {
    /// 25 views 0.5 m from the target, 20°–80° above the table.
    fn default() -> Self {
        Self {
            radius: 0.5,
            count: 25,
            min_elevation_deg: 20.0,
            max_elevation_deg: 80.0,
            azimuth_offset_deg: 0.0,
        }
    }
}

/// Upper bound on the number of views one call may generate.
pub const MAX_HEMISPHERE_VIEWS: usize = 10_000;

/// Viewpoints on the upper hemisphere (world `+z` up) of `spec.radius` around `center`, each
/// looking at `center`, ordered from the lowest elevation to the highest.
pub fn hemisphere(center: &Point3<f64>, spec: &Hemisphere) -> Result<Vec<Viewpoint>, RenderError> {
    let invalid = |reason: String| RenderError::InvalidViewpointParameters { reason };
    if spec.count == 0 || spec.count > MAX_HEMISPHERE_VIEWS {
        return Err(invalid(format!(
            "a hemisphere needs 1..={MAX_HEMISPHERE_VIEWS} views, got {}",
            spec.count
        )));
    }
    if !(spec.radius.is_finite() && spec.radius > 0.0) {
        return Err(invalid(format!(
            "hemisphere radius must be positive and finite, got {}",
            spec.radius
        )));
    }
    let (lo, hi) = (spec.min_elevation_deg, spec.max_elevation_deg);
    if !(lo.is_finite() && hi.is_finite() && (0.0..=90.0).contains(&lo) && lo <= hi && hi <= 90.0) {
        return Err(invalid(format!(
            "hemisphere elevations must satisfy 0 <= min <= max <= 90 degrees, got {lo} and {hi}"
        )));
    }
    if !(center.iter().all(|c| c.is_finite()) && spec.azimuth_offset_deg.is_finite()) {
        return Err(invalid("hemisphere centre or azimuth is not finite".into()));
    }
    // Equal-area spacing: uniform in sin(elevation) between the band's limits.
    let (s_lo, s_hi) = (lo.to_radians().sin(), hi.to_radians().sin());
    let golden_angle = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let up = Vector3::z();
    (0..spec.count)
        .map(|i| {
            let s = if spec.count > 1 {
                s_lo + (s_hi - s_lo) * i as f64 / (spec.count - 1) as f64
            } else {
                0.5 * (s_lo + s_hi)
            };
            let horizontal = (1.0 - s * s).max(0.0).sqrt();
            let azimuth = spec.azimuth_offset_deg.to_radians() + golden_angle * i as f64;
            let direction = Vector3::new(horizontal * azimuth.cos(), horizontal * azimuth.sin(), s);
            // At the pole the image's up follows the azimuth direction (towards the far side).
            let fallback = -Vector3::new(azimuth.cos(), azimuth.sin(), 0.0);
            Viewpoint::aimed(center + direction * spec.radius, *center, &up, &fallback)
        })
        .collect()
}
