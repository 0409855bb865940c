//! The visibility `ν(v, x) ∈ [0, 1]` of a target hypothesis `x` from viewpoint `v`, computed
//! by rendering the known scene with the target placed at `x`.
//!
//! A pixel shows the hypothetical target when the target's hit depth along that pixel's ray
//! is strictly smaller than the depth of the known scene there: the target is rendered last,
//! so it loses exact ties, which is the renderer's nearest-hit rule. The count therefore
//! equals `count_object_pixels` of the known scene with the target appended, but costs only
//! a render of the target alone per hypothesis (the known scene's depth is rendered once per
//! view).

use super::error::BeliefError;

/// Target pixels needed for a detection when nothing else is said: a few percent of a soup
/// can's silhouette at shelf distance on a 64 × 64 render.
pub const DEFAULT_MIN_TARGET_PIXELS: usize = 10;

/// How `ν(v, x)` follows from the rendered pixel counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VisibilityModel {
    /// `ν = 1` when the target at `x` would be detected — inside the camera's field of view,
    /// its centre in sight and at least `min_target_pixels` unoccluded pixels — else `0`.
    /// This is the simulator executor's detector, taken as exact.
    Detection {
        /// Unoccluded target pixels a detection needs (at least 1).
        min_target_pixels: usize,
    },
    /// `ν = 1` when the target at `x` would be detected (as [`Self::Detection`]); otherwise
    /// `ν = ½ · min(1, n_vis / min_target_pixels)`.
    ///
    /// The counts come from the imagined scene and the camera the executor reports, both
    /// approximations of what the detector saw; a hypothesis that should have shown some of
    /// its pixels is therefore weaker evidence than a hidden one even below the detection
    /// threshold. Without this, a ghost showing a few pixels from the best viewpoint keeps its
    /// weight after every failed look and the planner repeats the same uninformative detect.
    GradedDetection {
        /// Unoccluded target pixels a detection needs (at least 1).
        min_target_pixels: usize,
    },
    /// `ν = n_vis / n_free`: the fraction of the target's silhouette (its pixels were nothing
    /// else in the way, `n_free`) that is unoccluded (`n_vis`); `0` outside the field of view.
    VisibleFraction,
}

impl Default for VisibilityModel {
    /// Detection with [`DEFAULT_MIN_TARGET_PIXELS`].
    fn default() -> Self {
        Self::Detection {
            min_target_pixels: DEFAULT_MIN_TARGET_PIXELS,
        }
    }
}

/// Pixel counts of one target hypothesis in one view.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct TargetPixels {
    /// Pixels that show the target in the scene (`n_vis`).
    pub visible: usize,
    /// Pixels the target covers when nothing else is rendered (`n_free ≥ n_vis`).
    pub silhouette: usize,
    /// Whether the pixel holding the projection of the target's centre shows the target:
    /// the line of sight from the camera to the centre meets nothing else first.
    pub centre_visible: bool,
}

impl VisibilityModel {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), BeliefError> {
        match self {
            Self::Detection {
                min_target_pixels: 0,
            }
            | Self::GradedDetection {
                min_target_pixels: 0,
            } => Err(BeliefError::InvalidConfig {
                key: "visibility.min_target_pixels",
                value: "0".into(),
                reason: "must be at least 1 (0 would make every particle visible)",
            }),
            _ => Ok(()),
        }
    }

    /// `ν` for the given pixel counts.
    pub fn nu(&self, pixels: TargetPixels) -> f64 {
        match *self {
            Self::Detection { min_target_pixels } => {
                if detected(pixels, min_target_pixels) {
                    1.0
                } else {
                    0.0
                }
            }
            Self::GradedDetection { min_target_pixels } => {
                if detected(pixels, min_target_pixels) {
                    1.0
                } else {
                    0.5 * (pixels.visible as f64 / min_target_pixels.max(1) as f64).min(1.0)
                }
            }
            Self::VisibleFraction => {
                if pixels.silhouette == 0 {
                    0.0
                } else {
                    (pixels.visible as f64 / pixels.silhouette as f64).clamp(0.0, 1.0)
                }
            }
        }
    }
}

/// The detector's rule: centre in sight and enough unoccluded pixels.
fn detected(pixels: TargetPixels, min_target_pixels: usize) -> bool {
    pixels.centre_visible && pixels.visible >= min_target_pixels.max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_is_a_threshold_and_fraction_a_ratio() {
        let detect = VisibilityModel::Detection {
            min_target_pixels: 10,
        };
        let px = |visible, silhouette| TargetPixels {
            visible,
            silhouette,
            centre_visible: true,
        };
        assert_eq!(detect.nu(px(9, 40)), 0.0);
        assert_eq!(detect.nu(px(10, 40)), 1.0);
        let centre_hidden = TargetPixels {
            centre_visible: false,
            ..px(30, 40)
        };
        assert_eq!(detect.nu(centre_hidden), 0.0);
        let graded = VisibilityModel::GradedDetection {
            min_target_pixels: 20,
        };
        assert_eq!(graded.nu(px(20, 40)), 1.0);
        assert_eq!(graded.nu(px(10, 40)), 0.25);
        assert_eq!(graded.nu(px(0, 40)), 0.0);
        assert_eq!(graded.nu(centre_hidden), 0.5);
        assert!(
            VisibilityModel::GradedDetection {
                min_target_pixels: 0
            }
            .validate()
            .is_err()
        );
        assert_eq!(VisibilityModel::VisibleFraction.nu(px(10, 40)), 0.25);
        assert_eq!(VisibilityModel::VisibleFraction.nu(px(0, 0)), 0.0);
        assert!(
            VisibilityModel::Detection {
                min_target_pixels: 0
            }
            .validate()
            .is_err()
        );
    }
}
