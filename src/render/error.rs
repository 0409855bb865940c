//! Errors raised while setting up cameras, preparing scenes, rendering and exporting images.

use std::path::PathBuf;

/// Everything that can go wrong in [`crate::render`].
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The image size is zero or larger than [`crate::render::Camera::MAX_DIMENSION`].
    #[error("image size {width}x{height} is invalid (each side must be 1..={max} pixels)")]
    InvalidImageSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// Largest accepted side.
        max: u32,
    },
    /// The vertical field of view is not strictly between 0° and 180°.
    #[error("vertical field of view {degrees}° is invalid (must lie strictly between 0 and 180)")]
    InvalidFieldOfView {
        /// Requested field of view in degrees.
        degrees: f64,
    },
    /// The near clipping distance is negative or not finite.
    #[error(
        "near clipping distance {near} is invalid (must be finite, >= 0 and below the far distance)"
    )]
    InvalidNearDistance {
        /// Requested near distance in metres.
        near: f64,
    },
    /// The far clipping distance does not exceed the near distance.
    #[error("far clipping distance {far} is invalid (must exceed the near distance {near})")]
    InvalidFarDistance {
        /// Requested far distance in metres.
        far: f64,
        /// The camera's near distance in metres.
        near: f64,
    },
    /// A look-at camera was asked to look at its own eye point, or `up` is parallel to the
    /// viewing direction, or a coordinate is not finite.
    #[error("cannot aim a camera from {eye:?} at {look_at:?} with up {up:?}: {reason}")]
    DegenerateLookAt {
        /// Camera position.
        eye: [f64; 3],
        /// Point the camera should look at.
        look_at: [f64; 3],
        /// Requested up direction.
        up: [f64; 3],
        /// What makes the configuration degenerate.
        reason: &'static str,
    },
    /// A shape's dimensions cannot be rendered (negative, zero where forbidden, or not finite).
    #[error("object `{object}`: shape cannot be rendered: {reason}")]
    InvalidShape {
        /// Name of the offending object.
        object: String,
        /// What is wrong with the shape.
        reason: String,
    },
    /// An object named for exclusion or as the target is not part of the scene.
    #[error("object `{name}` is not in the scene")]
    UnknownObject {
        /// The name that was looked up.
        name: String,
    },
    /// The scene has no designated target, but the operation needs one.
    #[error("the scene has no target object")]
    NoTarget,
    /// A viewpoint generator was given parameters that produce no meaningful viewpoints.
    #[error("invalid viewpoint parameters: {reason}")]
    InvalidViewpointParameters {
        /// What is wrong.
        reason: String,
    },
    /// The robot model used for reach filtering could not be built.
    #[error("cannot build the robot model for reach filtering")]
    Robot(#[source] Box<crate::robot::RobotError>),
    /// The robot model lacks the link that carries the camera, or its chain is unusable.
    #[error("the robot cannot carry the camera for reach filtering")]
    Kinematics(#[source] crate::robot::KinematicsError),
    /// An image buffer does not match the dimensions it claims.
    #[error("image buffer holds {actual} values but {width}x{height} needs {expected}")]
    ImageBufferSize {
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
        /// Values required.
        expected: usize,
        /// Values present.
        actual: usize,
    },
    /// Writing an image file failed.
    #[error("cannot write image `{}`", path.display())]
    WriteImage {
        /// Destination path.
        path: PathBuf,
        /// Underlying encoder or I/O error.
        #[source]
        source: png::EncodingError,
    },
    /// Creating an image file failed.
    #[error("cannot create image file `{}`", path.display())]
    CreateImage {
        /// Destination path.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
}
