//! The initial view: the camera the first observation of a generated scene is taken from.
//!
//! Shelf and tabletop scenes look at their clutter from the robot's side, 0.3 m in front of
//! the support's front edge (the plane of the frontal viewpoint grid) and 0.15 m above the
//! support, aimed at the support's centre 5 cm above it; cluster scenes use an overview
//! camera farther back so all three clusters are in the image. The target is generated
//! hidden from this camera, and its pose is recorded in `truth.toml`.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::geometry::{CameraSettings, SupportSurface};
use crate::render::{Camera, RenderError, Viewpoint};

/// A camera placement given by its eye and the point it looks at (image up is world up).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialView {
    /// Camera centre, world frame, metres.
    pub eye: [f64; 3],
    /// The point the optical axis passes through.
    pub look_at: [f64; 3],
}

impl InitialView {
    /// The view of `surface` from `standoff` in front of its front edge (its local `+x`
    /// side) and `height` above it, aimed `aim_height` above the surface's centre.
    pub fn in_front_of(
        surface: &SupportSurface,
        standoff: f64,
        height: f64,
        aim_height: f64,
    ) -> InitialView {
        let local_eye = Point3::new(surface.half_extents[0] + standoff, 0.0, height);
        let eye = surface.pose * local_eye;
        let look_at = surface.pose * Point3::new(0.0, 0.0, aim_height);
        InitialView {
            eye: round(eye),
            look_at: round(look_at),
        }
    }

    /// The view as a render viewpoint.
    pub fn viewpoint(&self) -> Result<Viewpoint, RenderError> {
        Viewpoint::aimed(
            Point3::from(self.eye),
            Point3::from(self.look_at),
            &Vector3::z(),
            &Vector3::x(),
        )
    }

    /// A camera at this view with `settings`' field of view and clipping, its image
    /// `scale` times the settings' size in each direction (`scale = 1`: the scene's camera).
    ///
    /// With an odd `scale`, every pixel centre of the unscaled image is also a pixel centre
    /// of the scaled one, so a count of zero at scale 3 implies zero at scale 1.
    pub fn camera(&self, settings: &CameraSettings, scale: u32) -> Result<Camera, RenderError> {
        let scale = scale.max(1);
        self.viewpoint()?
            .camera(
                settings.width.saturating_mul(scale),
                settings.height.saturating_mul(scale),
            )?
            .with_vertical_fov_degrees(settings.fov_deg)?
            .with_near(settings.near)?
            .with_far(settings.far)
    }
}

fn round(p: Point3<f64>) -> [f64; 3] {
    let r = |v: f64| super::quantize::quantize_length(v);
    [r(p.x), r(p.y), r(p.z)]
}
