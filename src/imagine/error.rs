//! Errors of scene imagination and determinization.

use crate::geometry::{ObjectId, SceneError};
use crate::render::RenderError;

/// Everything that can go wrong while imagining hidden geometry or inserting a ghost target.
#[derive(Debug, thiserror::Error)]
pub enum ImagineError {
    /// A setting is out of range; `key` names it as the config file spells it.
    #[error("invalid imagination setting `{key}`: {reason}")]
    InvalidConfig {
        /// The setting, e.g. `imagination.unknown-space.resolution`.
        key: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The unknown-space grid over a support surface would hold too many cells.
    #[error(
        "the unknown-space grid over `{surface}` would hold {cells} cells (at most {max}); \
         use a coarser resolution"
    )]
    GridTooLarge {
        /// The support surface.
        surface: String,
        /// Cells it would need.
        cells: u64,
        /// The limit.
        max: u64,
    },
    /// An image of the observation does not have the camera's size.
    #[error(
        "the observation's {image} image is {got_width}x{got_height}, the camera is {width}x{height}"
    )]
    ImageSizeMismatch {
        /// `depth` or `segmentation`.
        image: &'static str,
        /// The image's width.
        got_width: u32,
        /// The image's height.
        got_height: u32,
        /// The camera's width.
        width: u32,
        /// The camera's height.
        height: u32,
    },
    /// Primitive completion needs per-pixel labels and the observation has none.
    #[error("the observation has no segmentation; {imagination} needs per-pixel labels")]
    NoSegmentation {
        /// The imagination that needed it.
        imagination: &'static str,
    },
    /// The target's id in the executor's labels cannot be determined, so it cannot be kept
    /// out of the imagined scene.
    #[error(
        "cannot tell which segmentation label is the target `{name}`: give its id, or put it \
         in the prior scene or the model catalogue"
    )]
    UnresolvedTarget {
        /// The target's name.
        name: String,
    },
    /// Two objects of the imagined scene claim the same id.
    #[error("object id {id} is claimed by both `{first}` and `{second}`")]
    IdConflict {
        /// The id.
        id: ObjectId,
        /// The object placed first.
        first: String,
        /// The object that collided with it.
        second: String,
    },
    /// The belief holds no particle, so no ghost target can be placed.
    #[error("the belief over `{target}` holds no particle; no ghost target can be placed")]
    EmptyBelief {
        /// The target's name.
        target: String,
    },
    /// The id asked for the ghost target is taken by another object.
    #[error("cannot place the ghost target `{target}` at id {id}: `{occupant}` has that id")]
    GhostIdTaken {
        /// The target's name.
        target: String,
        /// The requested id.
        id: ObjectId,
        /// The object holding it.
        occupant: String,
    },
    /// Building the imagined scene failed.
    #[error("{context}: {source}")]
    Scene {
        /// What was being built.
        context: String,
        /// The scene's complaint.
        #[source]
        source: SceneError,
    },
    /// Rendering a remembered object for the emptiness test failed.
    #[error("{context}: {source}")]
    Render {
        /// What was being rendered.
        context: String,
        /// The renderer's complaint.
        #[source]
        source: RenderError,
    },
}

impl ImagineError {
    pub(crate) fn scene(context: impl Into<String>) -> impl FnOnce(SceneError) -> Self {
        let context = context.into();
        move |source| Self::Scene { context, source }
    }

    pub(crate) fn render(context: impl Into<String>) -> impl FnOnce(RenderError) -> Self {
        let context = context.into();
        move |source| Self::Render { context, source }
    }
}
