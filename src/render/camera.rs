//! Pinhole camera: image size, field of view, pose and the pixel-ray convention.
//!
//! # Conventions
//! * The camera pose maps the *optical frame* to the world: `+z` looks forward, `+x` points to
//!   the right of the image and `+y` points down the image (the OpenCV/ROS optical convention).
//! * Pixel `(u, v)` is column `u` counted from the left and row `v` counted from the top; its
//!   ray passes through the pixel **centre**, i.e. image-plane coordinates `(u + 0.5, v + 0.5)`.
//! * Pixels are square; the principal point is the image centre `(width / 2, height / 2)`; the
//!   focal length follows from the vertical field of view:
//!   `f = (height / 2) / tan(fov_y / 2)` pixels.
//! * Ray parameters and depths are **z-depths** (distance along the optical axis), not
//!   Euclidean ray lengths: the unnormalised ray direction has optical-frame `z = 1`.
//! * Surfaces closer than the near distance are clipped, as a rasteriser's near plane would.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::RenderError;

/// A pinhole camera with square pixels and its principal point at the image centre.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pose: Isometry3<f64>,
    width: u32,
    height: u32,
    vertical_fov: f64,
    near: f64,
    far: f64,
}

impl Camera {
    /// Default vertical field of view: 60°, the field of view of the paper's sensing poses.
    pub const DEFAULT_VERTICAL_FOV_DEGREES: f64 = 60.0;
    /// Default near clipping distance in metres.
    pub const DEFAULT_NEAR: f64 = 1e-3;
    /// Largest accepted image side in pixels (keeps buffers bounded for user input).
    pub const MAX_DIMENSION: u32 = 8192;
    /// Default image side used by the visibility evaluator (the paper's 64×64 renders).
    pub const DEFAULT_SIZE: u32 = 64;

    /// A camera at `pose` (optical frame to world) with the default field of view.
    pub fn new(pose: Isometry3<f64>, width: u32, height: u32) -> Result<Self, RenderError> {
        if width == 0 || height == 0 || width > Self::MAX_DIMENSION || height > Self::MAX_DIMENSION
        {
            return Err(RenderError::InvalidImageSize {
                width,
                height,
                max: Self::MAX_DIMENSION,
            });
        }
        Ok(Self {
            pose,
            width,
            height,
            vertical_fov: Self::DEFAULT_VERTICAL_FOV_DEGREES.to_radians(),
            near: Self::DEFAULT_NEAR,
            far: f64::INFINITY,
        })
    }

    /// A camera at `eye` looking at `look_at`, rolled so that `up` appears upwards in the image.
    pub fn look_at(
        eye: &Point3<f64>,
        look_at: &Point3<f64>,
        up: &Vector3<f64>,
        width: u32,
        height: u32,
    ) -> Result<Self, RenderError> {
        Self::new(look_at_pose(eye, look_at, up)?, width, height)
    }

    /// The same camera with a different vertical field of view, in degrees.
    pub fn with_vertical_fov_degrees(mut self, degrees: f64) -> Result<Self, RenderError> {
        if !(degrees.is_finite() && degrees > 0.0 && degrees < 180.0) {
            return Err(RenderError::InvalidFieldOfView { degrees });
        }
        self.vertical_fov = degrees.to_radians();
        Ok(self)
    }

    /// The same camera with a different near clipping distance, in metres.
    pub fn with_near(mut self, near: f64) -> Result<Self, RenderError> {
        if !(near.is_finite() && near >= 0.0 && near < self.far) {
            return Err(RenderError::InvalidNearDistance { near });
        }
        self.near = near;
        Ok(self)
    }

    /// The same camera with a far clipping distance (z-depth) in metres; surfaces beyond it
    /// are background. Must exceed the near distance (`f64::INFINITY` disables it).
    pub fn with_far(mut self, far: f64) -> Result<Self, RenderError> {
        if far.is_nan() || far <= self.near {
            return Err(RenderError::InvalidFarDistance {
                far,
                near: self.near,
            });
        }
        self.far = far;
        Ok(self)
    }

    /// The same camera moved to a new pose (intrinsics unchanged).
    pub fn with_pose(mut self, pose: Isometry3<f64>) -> Self {
        self.pose = pose;
        self
    }

    /// Optical frame to world.
    pub fn pose(&self) -> &Isometry3<f64> {
        &self.pose
    }

    /// Camera centre in world coordinates.
    pub fn eye(&self) -> Point3<f64> {
        Point3::from(self.pose.translation.vector)
    }

    /// Unit viewing direction (optical `+z`) in world coordinates.
    pub fn forward(&self) -> Vector3<f64> {
        self.pose.rotation * Vector3::z()
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Vertical field of view in radians.
    pub fn vertical_fov(&self) -> f64 {
        self.vertical_fov
    }

    /// Near clipping distance (z-depth) in metres.
    pub fn near(&self) -> f64 {
        self.near
    }

    /// Far clipping distance (z-depth) in metres; `f64::INFINITY` when unlimited.
    pub fn far(&self) -> f64 {
        self.far
    }

    /// Focal length in pixels (equal horizontally and vertically).
    pub fn focal_length_pixels(&self) -> f64 {
        0.5 * f64::from(self.height) / (0.5 * self.vertical_fov).tan()
    }

    /// Principal point `(cx, cy)` in pixels: the image centre.
    pub fn principal_point(&self) -> (f64, f64) {
        (0.5 * f64::from(self.width), 0.5 * f64::from(self.height))
    }

    /// Direction of the ray through the centre of pixel `(u, v)` in the optical frame,
    /// scaled so that its `z` component is 1 (its parameter is then the z-depth).
    pub fn optical_ray_direction(&self, u: f64, v: f64) -> Vector3<f64> {
        let f = self.focal_length_pixels();
        let (cx, cy) = self.principal_point();
        Vector3::new((u + 0.5 - cx) / f, (v + 0.5 - cy) / f, 1.0)
    }

    /// World-frame ray through the centre of pixel `(u, v)`: origin (the eye) and a direction
    /// whose optical `z` component is 1, so `origin + t * direction` lies at z-depth `t`.
    pub fn pixel_ray(&self, u: u32, v: u32) -> (Point3<f64>, Vector3<f64>) {
        let d = self.optical_ray_direction(f64::from(u), f64::from(v));
        (self.eye(), self.pose.rotation * d)
    }

    /// Projects a world point to continuous image coordinates `(x, y)` (pixel `(u, v)` spans
    /// `[u, u + 1) × [v, v + 1)`) and its z-depth. `None` when the point is not in front of
    /// the near plane.
    pub fn project(&self, point: &Point3<f64>) -> Option<(f64, f64, f64)> {
        let p = self.pose.inverse_transform_point(point);
        if p.z <= self.near.max(f64::EPSILON) {
            return None;
        }
        let f = self.focal_length_pixels();
        let (cx, cy) = self.principal_point();
        Some((f * p.x / p.z + cx, f * p.y / p.z + cy, p.z))
    }
}

/// Pose of an optical frame at `eye` whose `+z` points at `look_at` and whose image-up
/// (`-y`) is as close as possible to `up`.
pub fn look_at_pose(
    eye: &Point3<f64>,
    look_at: &Point3<f64>,
    up: &Vector3<f64>,
) -> Result<Isometry3<f64>, RenderError> {
    let degenerate = |reason| RenderError::DegenerateLookAt {
        eye: [eye.x, eye.y, eye.z],
        look_at: [look_at.x, look_at.y, look_at.z],
        up: [up.x, up.y, up.z],
        reason,
    };
    let finite = eye
        .iter()
        .chain(look_at.iter())
        .chain(up.iter())
        .all(|c| c.is_finite());
    if !finite {
        return Err(degenerate("a coordinate is not finite"));
    }
    let forward = look_at - eye;
    let distance = forward.norm();
    if distance < 1e-9 {
        return Err(degenerate("eye and look-at point coincide"));
    }
    let z = forward / distance;
    let right = z.cross(up);
    let right_norm = right.norm();
    if right_norm < 1e-9 * up.norm().max(1e-300) || right_norm < 1e-12 {
        return Err(degenerate("up is parallel to the viewing direction"));
    }
    let x = right / right_norm;
    let y = z.cross(&x);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Ok(Isometry3::from_parts(
        Translation3::from(eye.coords),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_centre_pixel_ray_points_at_target() {
        let eye = Point3::new(1.0, 2.0, 0.5);
        let target = Point3::new(-0.3, 0.4, 0.9);
        let cam = Camera::look_at(&eye, &target, &Vector3::z(), 64, 64).unwrap();
        // With an even size the image centre is the corner shared by four pixels, so the
        // optical axis passes through continuous coordinate (32, 32).
        let (x, y, depth) = cam.project(&target).unwrap();
        assert!(
            (x - 32.0).abs() < 1e-9 && (y - 32.0).abs() < 1e-9,
            "{x} {y}"
        );
        assert!((depth - (target - eye).norm()).abs() < 1e-9);
    }

    #[test]
    fn up_appears_up_and_right_appears_right() {
        // Looking along +x with z up: world +z projects to smaller rows, world -y to larger
        // columns (right-handed world: -y is to the right when looking along +x).
        let cam = Camera::look_at(
            &Point3::origin(),
            &Point3::new(1.0, 0.0, 0.0),
            &Vector3::z(),
            100,
            100,
        )
        .unwrap();
        let (_, y_up, _) = cam.project(&Point3::new(1.0, 0.0, 0.1)).unwrap();
        let (x_right, _, _) = cam.project(&Point3::new(1.0, -0.1, 0.0)).unwrap();
        assert!(y_up < 50.0);
        assert!(x_right > 50.0);
    }

    #[test]
    fn pixel_ray_projects_back_to_pixel_centre() {
        let cam = Camera::look_at(
            &Point3::new(0.0, -1.0, 1.0),
            &Point3::new(0.1, 0.0, 0.8),
            &Vector3::z(),
            40,
            30,
        )
        .unwrap()
        .with_vertical_fov_degrees(45.0)
        .unwrap();
        let (o, d) = cam.pixel_ray(7, 21);
        let (x, y, depth) = cam.project(&(o + 2.5 * d)).unwrap();
        assert!((x - 7.5).abs() < 1e-9 && (y - 21.5).abs() < 1e-9);
        assert!((depth - 2.5).abs() < 1e-9, "parameter is z-depth");
    }

    #[test]
    fn vertical_fov_spans_image_height() {
        let cam = Camera::new(Isometry3::identity(), 10, 20).unwrap();
        let half = (30f64).to_radians().tan();
        let (_, top, _) = cam.project(&Point3::new(0.0, -half, 1.0)).unwrap();
        let (_, bottom, _) = cam.project(&Point3::new(0.0, half, 1.0)).unwrap();
        assert!(top.abs() < 1e-9 && (bottom - 20.0).abs() < 1e-9);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Camera::new(Isometry3::identity(), 0, 10).is_err());
        assert!(Camera::new(Isometry3::identity(), 10, Camera::MAX_DIMENSION + 1).is_err());
        let cam = Camera::new(Isometry3::identity(), 8, 8).unwrap();
        assert!(cam.clone().with_vertical_fov_degrees(180.0).is_err());
        assert!(cam.clone().with_vertical_fov_degrees(f64::NAN).is_err());
        assert!(cam.with_near(-1.0).is_err());
        let p = Point3::new(0.0, 0.0, 1.0);
        assert!(look_at_pose(&p, &p, &Vector3::z()).is_err());
        assert!(look_at_pose(&Point3::origin(), &p, &Vector3::z()).is_err());
    }
}
