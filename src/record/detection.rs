//! What a capture concluded about the target, as JSON next to the capture's images.

use schemars::JsonSchema;
use serde::Serialize;

use crate::exec::{DetectionVerdict, Observation};
use crate::geometry::pose::{position_of, quaternion_xyzw_of};

/// Schema name of [`DetectionMessage`].
pub(crate) const DETECTION_SCHEMA: &str = "imagine_tamp.Detection";

/// One capture's detection result.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct DetectionMessage {
    /// Capture counter of the executor.
    sequence: u64,
    /// Whether the target was detected.
    detected: bool,
    /// Where it was seen, when it was detected.
    pose: Option<PoseJson>,
    /// The detection test in detail, where the executor knows the truth.
    verdict: Option<VerdictJson>,
}

/// A pose as position and `[x, y, z, w]` quaternion.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct PoseJson {
    /// Position in metres, world frame.
    position: [f64; 3],
    /// Orientation as `[x, y, z, w]`.
    orientation: [f64; 4],
}

/// [`DetectionVerdict`] with object ids as numbers.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct VerdictJson {
    /// The target's object id.
    target: u32,
    /// Whether its centre projects into the image in front of the camera.
    in_field_of_view: bool,
    /// Whether the line of sight to its centre is clear.
    line_of_sight_clear: bool,
    /// The object blocking the line of sight, if one does.
    blocked_by: Option<u32>,
    /// Pixels showing the target.
    target_pixels: usize,
    /// Pixels needed for a detection.
    min_target_pixels: usize,
}

impl DetectionMessage {
    /// The detection result of `observation`.
    pub(crate) fn of(observation: &Observation) -> Self {
        Self {
            sequence: observation.sequence,
            detected: observation.detected.is_some(),
            pose: observation.detected.as_ref().map(|pose| PoseJson {
                position: position_of(pose),
                orientation: quaternion_xyzw_of(pose),
            }),
            verdict: observation.verdict.as_ref().map(VerdictJson::of),
        }
    }
}

impl VerdictJson {
    fn of(verdict: &DetectionVerdict) -> Self {
        let id = |o: crate::geometry::ObjectId| o.index() as u32;
        Self {
            target: id(verdict.target),
            in_field_of_view: verdict.in_field_of_view,
            line_of_sight_clear: verdict.line_of_sight_clear,
            blocked_by: verdict.blocked_by.map(id),
            target_pixels: verdict.target_pixels,
            min_target_pixels: verdict.min_target_pixels,
        }
    }
}
