//! Errors of the particle belief and of semantic belief shaping.

use crate::geometry::SceneError;
use crate::render::RenderError;

/// Everything that can go wrong in [`crate::belief`].
#[derive(Debug, thiserror::Error)]
pub enum BeliefError {
    /// A configuration value is out of its range.
    #[error("invalid belief setting `{key}` = {value}: {reason}")]
    InvalidConfig {
        /// The setting's name, as in [`crate::belief::BeliefConfig`] (e.g. `num_particles`).
        key: &'static str,
        /// The offending value, as written.
        value: String,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// A parameter of an update is out of its range (e.g. `p_det` outside `[0, 1]`).
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name as the paper writes it (`p_det`, `lambda_sem`, …).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The scene names no hidden target, so there is nothing to believe about.
    #[error("the scene has no target object: name one in its [target] section")]
    NoTarget,
    /// The target's shape cannot be rendered or placed.
    #[error("the target `{name}` cannot be used: {reason}")]
    InvalidTarget {
        /// The target's name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// No support surface or region can hold the target.
    #[error("no support can hold the target `{target}`: {reason}")]
    NoSupport {
        /// The target's name.
        target: String,
        /// Why every candidate was rejected.
        reason: String,
    },
    /// A support named in [`crate::belief::SupportSelection::Named`] is neither a surface
    /// nor a placement region of the scene.
    #[error("`{name}` is neither a support surface nor a placement region of the scene")]
    UnknownSupport {
        /// The name that was looked up.
        name: String,
    },
    /// Rejection sampling found too few free supported locations for the target.
    #[error(
        "found only {found} of {wanted} free locations for the target after {attempts} \
         attempts: the supports are (nearly) full; raise `max_attempts_per_particle` or \
         free some space"
    )]
    NoFreeLocation {
        /// Particles placed.
        found: usize,
        /// Particles requested.
        wanted: usize,
        /// Attempts made per particle.
        attempts: usize,
    },
    /// A weight handed to the belief is negative or not finite.
    #[error("particle {index} has an invalid weight {weight} (weights must be finite and >= 0)")]
    InvalidWeight {
        /// Index of the particle.
        index: usize,
        /// The weight.
        weight: f64,
    },
    /// After an update every weight is zero: the observation contradicts every hypothesis
    /// (e.g. `p_det = 1` and every particle was in plain view). The belief is left unchanged;
    /// re-initialise it or lower `p_det`.
    #[error(
        "the update leaves every particle with zero weight (total {total}); the belief is \
         unchanged — re-initialise it or use p_det < 1"
    )]
    Degenerate {
        /// Sum of the unnormalised weights.
        total: f64,
    },
    /// A semantic score is outside `[0, 1]` or not finite.
    #[error("semantic score {score} of `{object}` is invalid (must lie in [0, 1])")]
    InvalidScore {
        /// The object the score belongs to.
        object: String,
        /// The score.
        score: f64,
    },
    /// The image prepared for a semantic scorer shows the hidden target.
    #[error(
        "the image for the semantic scorer shows {pixels} pixel(s) of the hidden target \
         `{target}`; it must show none (render with the target hidden)"
    )]
    TargetVisibleToScorer {
        /// The target's name (or id when unnamed).
        target: String,
        /// Number of target pixels in the image's segmentation.
        pixels: usize,
    },
    /// The image and its segmentation differ in size.
    #[error(
        "the scorer image is {image_width}x{image_height} but its segmentation is {segmentation_width}x{segmentation_height}"
    )]
    ScorerImageSize {
        /// Image width.
        image_width: u32,
        /// Image height.
        image_height: u32,
        /// Segmentation width.
        segmentation_width: u32,
        /// Segmentation height.
        segmentation_height: u32,
    },
    /// Encoding the scorer image as PNG failed.
    #[error("cannot encode the scorer image as PNG")]
    EncodeImage(#[source] png::EncodingError),
    /// The simulated scorer's ground truth is not among the query's options.
    #[error("simulated scorer: {reason}")]
    SimulatedTruth {
        /// What is missing.
        reason: String,
    },
    /// The scorer endpoint configuration is unusable (empty model name, bad URL, …).
    #[error("semantic scorer endpoint setting `{key}`: {reason}")]
    InvalidEndpoint {
        /// The setting's name.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Rendering failed (camera set-up or an invalid shape in the scene).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A scene operation failed.
    #[error(transparent)]
    Scene(#[from] SceneError),
}
