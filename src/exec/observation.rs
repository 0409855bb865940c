//! What a camera capture returns: images, the camera, and whether the target was detected.

use crate::geometry::{ObjectId, Pose};
use crate::render::viewpoints::Viewpoint;
use crate::render::{Camera, RgbImage, Segmentation};

/// Which camera a capture uses.
#[derive(Clone, Debug, PartialEq)]
pub enum CaptureSource {
    /// The camera carried by the robot, wherever the executed motions have put it.
    Mounted,
    /// The camera at this viewpoint. An executor whose camera is on the arm checks that the
    /// arm has put it there (within its tolerance) and refuses otherwise; one with a free
    /// camera (a simulator configured so) places it there.
    Viewpoint(Viewpoint),
}

/// A z-depth image in metres, row-major from the top-left pixel; `f32::INFINITY` where
/// nothing was seen (and `NaN` where a real sensor had no reading).
#[derive(Clone, Debug, PartialEq)]
pub struct DepthImage {
    width: u32,
    height: u32,
    data: Vec<f32>,
}

impl DepthImage {
    /// Wraps depths; `None` when their count is not `width × height`.
    pub fn from_raw(width: u32, height: u32, data: Vec<f32>) -> Option<Self> {
        (data.len() == width as usize * height as usize).then_some(Self {
            width,
            height,
            data,
        })
    }

    /// The depths of a rendered segmentation.
    pub fn from_segmentation(segmentation: &Segmentation) -> Self {
        Self {
            width: segmentation.width(),
            height: segmentation.height(),
            data: segmentation.depths().to_vec(),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The depth at pixel `(u, v)`; `None` outside the image or where nothing was measured.
    pub fn depth(&self, u: u32, v: u32) -> Option<f32> {
        if u >= self.width || v >= self.height {
            return None;
        }
        self.data
            .get(v as usize * self.width as usize + u as usize)
            .copied()
            .filter(|d| d.is_finite())
    }

    /// Every depth, row-major.
    pub fn as_slice(&self) -> &[f32] {
        &self.data
    }
}

/// Why a capture did or did not detect the target (known where the executor knows the truth).
///
/// The target is detected iff its centre lies inside the camera's field of view (and between
/// the clipping distances), the line of sight from the camera to that centre is not blocked by
/// another body (when the line-of-sight test is enabled), and at least `min_target_pixels`
/// pixels of the image show it.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectionVerdict {
    /// The target.
    pub target: ObjectId,
    /// Whether its centre projects into the image in front of the camera.
    pub in_field_of_view: bool,
    /// Whether the ray from the camera to its centre meets nothing else first.
    pub line_of_sight_clear: bool,
    /// The body blocking the line of sight, if one does.
    pub blocked_by: Option<ObjectId>,
    /// Pixels of the image showing it.
    pub target_pixels: usize,
    /// Pixels needed for a detection.
    pub min_target_pixels: usize,
}

impl DetectionVerdict {
    /// Whether the conditions for a detection hold.
    pub fn detected(&self) -> bool {
        self.in_field_of_view
            && self.line_of_sight_clear
            && self.target_pixels >= self.min_target_pixels
    }
}

/// One camera capture.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// The camera: world pose of its optical frame and its intrinsics.
    pub camera: Camera,
    /// The colour image.
    pub rgb: RgbImage,
    /// Z-depths in metres.
    pub depth: DepthImage,
    /// Per-pixel object ids of the executor's scene, where it can label them.
    pub segmentation: Option<Segmentation>,
    /// The target's pose when it was detected (with the executor's sensing noise).
    pub detected: Option<Pose>,
    /// The detection test in detail, where the executor knows the ground truth.
    pub verdict: Option<DetectionVerdict>,
    /// Capture counter of the executor, from 0.
    pub sequence: u64,
}
