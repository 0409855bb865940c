//! Camera defaults of a scene (renderers and sensing streams start from these).

/// Intrinsics a scene file suggests for its camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSettings {
    /// Vertical field of view in degrees.
    pub fov_deg: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Near clipping distance in metres.
    pub near: f64,
    /// Far clipping distance in metres.
    pub far: f64,
}

impl Default for CameraSettings {
    /// 60° field of view (the paper's detection cone), 64 × 64 pixels, 1 cm to 5 m.
    fn default() -> Self {
        Self {
            fov_deg: 60.0,
            width: 64,
            height: 64,
            near: 0.01,
            far: 5.0,
        }
    }
}
