//! Shelf viewpoints: a grid of cameras in a vertical plane in front of a shelf tier.
//!
//! A shelf can only be looked into from the front, so its candidate views lie in one vertical
//! plane parallel to the shelf's front, a fixed distance in front of the tier's front edge.
//! The grid is centred laterally and vertically on the hypothesised target and every camera
//! looks at the target, so the views differ in the angle through the clutter.

use nalgebra::Point3;

use super::viewpoint::Viewpoint;
use crate::geometry::SupportSurface;
use crate::render::RenderError;

/// Parameters of a frontal grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontalGrid {
    /// Rows of cameras (vertical).
    pub rows: usize,
    /// Columns of cameras (across the shelf).
    pub cols: usize,
    /// Distance of the camera plane in front of the tier's front edge, metres.
    pub distance: f64,
    /// Horizontal span of the grid (first to last column), metres.
    pub width: f64,
    /// Vertical span of the grid (first to last row), metres.
    pub height: f64,
}

impl Default for FrontalGrid {
    /// 5 × 5 = 25 views in a 0.4 m × 0.3 m patch, 0.3 m in front of the shelf.
    fn default() -> Self {
        Self {
            rows: 5,
            cols: 5,
            distance: 0.3,
            width: 0.4,
            height: 0.3,
        }
    }
}

/// Upper bound on the number of views one call may generate (keeps user input bounded).
pub const MAX_GRID_VIEWS: usize = 10_000;

/// The grid of viewpoints in front of `tier` aimed at `target`, row by row from the top,
/// left to right as seen from the cameras.
///
/// The tier's local frame gives the shelf's orientation: local `+x` points out of the open
/// front, local `z` up (see [`crate::geometry::Shelf`]).
pub fn frontal_grid(
    tier: &SupportSurface,
    target: &Point3<f64>,
    grid: &FrontalGrid,
) -> Result<Vec<Viewpoint>, RenderError> {
    let invalid = |reason: String| RenderError::InvalidViewpointParameters { reason };
    if grid.rows == 0 || grid.cols == 0 || grid.rows.saturating_mul(grid.cols) > MAX_GRID_VIEWS {
        return Err(invalid(format!(
            "a frontal grid needs 1..={MAX_GRID_VIEWS} views, got {} x {}",
            grid.rows, grid.cols
        )));
    }
    for (name, value) in [
        ("distance", grid.distance),
        ("width", grid.width),
        ("height", grid.height),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(invalid(format!(
                "frontal grid {name} must be finite and >= 0, got {value}"
            )));
        }
    }
    if !target.iter().all(|c| c.is_finite()) {
        return Err(invalid("target position is not finite".into()));
    }
    let front = tier.pose.rotation * nalgebra::Vector3::x();
    let up = tier.pose.rotation * nalgebra::Vector3::z();
    // Left as seen from a camera facing the shelf (looking along -front).
    let left = front.cross(&up);
    let local_target = tier.pose.inverse_transform_point(target);
    let plane_offset = tier.half_extents[0] + grid.distance - local_target.x;
    if plane_offset <= 0.0 {
        return Err(invalid(format!(
            "the target lies {:.3} m in front of the camera plane",
            -plane_offset
        )));
    }
    let centre = target + front * plane_offset;
    let step = |span: f64, count: usize| {
        if count > 1 {
            span / (count - 1) as f64
        } else {
            0.0
        }
    };
    let (row_step, col_step) = (step(grid.height, grid.rows), step(grid.width, grid.cols));
    let mut views = Vec::with_capacity(grid.rows * grid.cols);
    for row in 0..grid.rows {
        let rise = 0.5 * grid.height - row as f64 * row_step;
        for col in 0..grid.cols {
            let side = 0.5 * grid.width - col as f64 * col_step;
            let eye = centre
                + up * if grid.rows > 1 { rise } else { 0.0 }
                + left * if grid.cols > 1 { side } else { 0.0 };
            views.push(Viewpoint::aimed(eye, *target, &up, &left)?);
        }
    }
    Ok(views)
}
