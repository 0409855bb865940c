//! The RGB observation handed to a semantic scorer, verified to show no pixel of the hidden
//! target.
//!
//! A [`ScorerImage`] can only be built through a constructor that counts the target's pixels
//! in the image's segmentation and refuses the image if there is even one: a scorer that saw
//! the target would be detecting it, not reasoning about where it hides (the paper checks the
//! same with the simulator's segmentation mask, Sec. V-C).

use base64::Engine as _;

use super::error::BeliefError;
use crate::geometry::ObjectId;
use crate::render::{Camera, PreparedScene, RgbImage, Segmentation, shaded_image};

/// An RGB image proven free of target pixels by its segmentation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScorerImage {
    rgb: RgbImage,
    visible_objects: Vec<ObjectId>,
}

impl ScorerImage {
    /// Accepts `rgb` when `segmentation` (of the same size) shows no pixel of
    /// `hidden_target`; `target_name` names it in the error.
    pub fn verified(
        rgb: RgbImage,
        segmentation: &Segmentation,
        hidden_target: Option<ObjectId>,
        target_name: &str,
    ) -> Result<Self, BeliefError> {
        if (rgb.width(), rgb.height()) != (segmentation.width(), segmentation.height()) {
            return Err(BeliefError::ScorerImageSize {
                image_width: rgb.width(),
                image_height: rgb.height(),
                segmentation_width: segmentation.width(),
                segmentation_height: segmentation.height(),
            });
        }
        let mut visible_objects = segmentation.visible_objects();
        if let Some(target) = hidden_target {
            let pixels = segmentation.count(target);
            if pixels > 0 {
                return Err(BeliefError::TargetVisibleToScorer {
                    target: target_name.to_owned(),
                    pixels,
                });
            }
            visible_objects.retain(|id| *id != target);
        }
        Ok(Self {
            rgb,
            visible_objects,
        })
    }

    /// Renders a shaded view of `scene` from `camera` and verifies it against the scene's
    /// target (rendered or not). Returns the segmentation too, for picking the candidates.
    pub fn render(
        scene: &PreparedScene,
        camera: &Camera,
        target_name: &str,
    ) -> Result<(Self, Segmentation), BeliefError> {
        let segmentation = scene.segment(camera);
        let rgb = shaded_image(scene, camera, &segmentation);
        let image = Self::verified(rgb, &segmentation, scene.target(), target_name)?;
        Ok((image, segmentation))
    }

    /// The image.
    pub fn rgb(&self) -> &RgbImage {
        &self.rgb
    }

    /// The objects that show in it, in id order (never the target).
    pub fn visible_objects(&self) -> &[ObjectId] {
        &self.visible_objects
    }

    /// The image as an 8-bit RGB PNG file in memory.
    pub fn png_bytes(&self) -> Result<Vec<u8>, BeliefError> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.rgb.width(), self.rgb.height());
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(BeliefError::EncodeImage)?;
            writer
                .write_image_data(self.rgb.as_bytes())
                .map_err(BeliefError::EncodeImage)?;
            writer.finish().map_err(BeliefError::EncodeImage)?;
        }
        Ok(bytes)
    }

    /// The PNG as a `data:image/png;base64,…` URL (what chat-completions endpoints take).
    pub fn png_data_url(&self) -> Result<String, BeliefError> {
        let encoded = base64::engine::general_purpose::STANDARD.encode(self.png_bytes()?);
        Ok(format!("data:image/png;base64,{encoded}"))
    }
}
