//! Imagining hidden geometry (Sec. IV-C) and belief-guided determinization (Sec. IV-D).
//!
//! Each planning iteration turns the latest [`crate::exec::Observation`] and the planner's
//! prior scene into an [`ImaginedScene`] through an [`Imagination`]:
//! - [`KnownGeometry`]: the simulator's object models for everything seen so far, at the poses
//!   fitted to the observed points, remembered while hidden, removed when seen gone;
//! - [`PrimitiveCompletion`]: boxes and cylinders fitted to depth and segmentation alone,
//!   completed at their hidden backs.
//!
//! Both keep [`UnknownSpace`], the voxels over each support surface no camera ray has passed
//! through, which motion and visibility checks treat as occupied. Neither ever puts the search
//! target into the scene before a detection has located it. [`insert_ghost_target`] then
//! determinizes: it places a ghost of the target at the belief's most likely pose.

pub mod error;
pub mod ghost;
pub mod imagination;
pub mod known_geometry;
pub(crate) mod memory;
pub mod planar_fit;
pub mod primitive_completion;
pub mod registration;
pub(crate) mod scene_assembly;
pub mod segment_points;
pub mod support_lookup;
pub mod unknown_space;

pub use error::ImagineError;
pub use ghost::{GhostTarget, insert_ghost_target, insert_ghost_target_with_id};
pub use imagination::{Imagination, ImaginationInput, ImaginedScene, Provenance, TargetIdentity};
pub use known_geometry::KnownGeometry;
pub use primitive_completion::{
    CompletedPrimitive, PrimitiveCompletion, PrimitiveCompletionConfig, PrimitiveKind,
};
pub use unknown_space::{UnknownBox, UnknownSpace, UnknownSpaceConfig};

use crate::config::ImaginationKind;
use crate::geometry::Scene;

/// The imagination a run config's `[imagination] kind` names. Known geometry takes its models
/// from `catalogue` (the executor's scene snapshot); primitive completion ignores it.
pub fn imagination_from_config(
    kind: ImaginationKind,
    catalogue: &Scene,
    config: PrimitiveCompletionConfig,
) -> Result<Box<dyn Imagination>, ImagineError> {
    Ok(match kind {
        ImaginationKind::KnownGeometry => Box::new(KnownGeometry::new(catalogue.clone(), config)?),
        ImaginationKind::PrimitiveCompletion => Box::new(PrimitiveCompletion::new(config)?),
    })
}
