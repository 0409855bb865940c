//! Back-projecting an observation's labelled pixels into world points, one cloud per label.

use std::collections::BTreeMap;

use nalgebra::Point3;

use crate::exec::Observation;
use crate::geometry::ObjectId;
use crate::render::{Camera, Segmentation};

use super::error::ImagineError;

/// The pixels of one label: their image coordinates and back-projected world points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SegmentPoints {
    /// Pixel `(u, v)` of each point.
    pub pixels: Vec<(u32, u32)>,
    /// World point of each pixel (the surface the pixel's ray met).
    pub points: Vec<Point3<f64>>,
}

impl SegmentPoints {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// The world point seen through pixel `(u, v)` at z-depth `depth`.
pub fn back_project(camera: &Camera, u: u32, v: u32, depth: f64) -> Point3<f64> {
    let (origin, direction) = camera.pixel_ray(u, v);
    origin + direction * depth
}

/// Checks that `segmentation` (if any) and the depth image have the camera's size.
pub(crate) fn check_sizes(observation: &Observation) -> Result<(), ImagineError> {
    let (width, height) = (observation.camera.width(), observation.camera.height());
    let mismatch = |image, got_width, got_height| ImagineError::ImageSizeMismatch {
        image,
        got_width,
        got_height,
        width,
        height,
    };
    let depth = &observation.depth;
    if depth.width() != width || depth.height() != height {
        return Err(mismatch("depth", depth.width(), depth.height()));
    }
    if let Some(s) = &observation.segmentation
        && (s.width() != width || s.height() != height)
    {
        return Err(mismatch("segmentation", s.width(), s.height()));
    }
    Ok(())
}

/// The labelled pixels with a measured depth, grouped by label (in id order). Depths come from
/// the observation's depth image, so a sensor's depth is used even when the labels come from
/// elsewhere.
pub fn segment_points(
    observation: &Observation,
    segmentation: &Segmentation,
) -> BTreeMap<ObjectId, SegmentPoints> {
    let camera = &observation.camera;
    let mut segments: BTreeMap<ObjectId, SegmentPoints> = BTreeMap::new();
    for v in 0..segmentation.height() {
        for u in 0..segmentation.width() {
            let (Some(id), Some(depth)) = (segmentation.label(u, v), observation.depth.depth(u, v))
            else {
                continue;
            };
            let segment = segments.entry(id).or_default();
            segment.pixels.push((u, v));
            segment
                .points
                .push(back_project(camera, u, v, f64::from(depth)));
        }
    }
    segments
}
