//! Captured images as `foxglove.RawImage`: colour (`rgb8`), z-depth (`32FC1`, metres) and
//! segmentation (each object in its label colour, `rgb8`).

use foxglove::bytes::Bytes;
use foxglove::messages::{RawImage, Timestamp};

use crate::exec::DepthImage;
use crate::render::{RgbImage, Segmentation, segmentation_image};

/// An RGB image in the camera's optical frame.
pub(crate) fn rgb_image(image: &RgbImage, frame: &str, stamp: Timestamp) -> RawImage {
    RawImage {
        timestamp: Some(stamp),
        frame_id: frame.to_owned(),
        width: image.width(),
        height: image.height(),
        encoding: "rgb8".to_owned(),
        step: 3 * image.width(),
        data: Bytes::copy_from_slice(image.as_bytes()),
    }
}

/// A depth image: little-endian `f32` z-depths in metres, `+inf` where nothing was hit and
/// `NaN` where a sensor had no reading (the REP 118 conventions).
pub(crate) fn depth_image(depth: &DepthImage, frame: &str, stamp: Timestamp) -> RawImage {
    let mut data = Vec::with_capacity(4 * depth.as_slice().len());
    for d in depth.as_slice() {
        data.extend_from_slice(&d.to_le_bytes());
    }
    RawImage {
        timestamp: Some(stamp),
        frame_id: frame.to_owned(),
        width: depth.width(),
        height: depth.height(),
        encoding: "32FC1".to_owned(),
        step: 4 * depth.width(),
        data: Bytes::from(data),
    }
}

/// A segmentation in the colours of [`segmentation_image`] (background black).
pub(crate) fn segmentation_rgb(
    segmentation: &Segmentation,
    frame: &str,
    stamp: Timestamp,
) -> RawImage {
    rgb_image(&segmentation_image(segmentation), frame, stamp)
}
