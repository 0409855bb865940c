//! The ghost target: the hypothesised target drawn translucent where determinization placed it.

use foxglove::messages::{SceneUpdate, Timestamp};

use super::convert;
use super::primitives::add_shape;
use super::scene_update::{delete_all_before, pair, world_entity};
use crate::belief::TargetModel;
use crate::geometry::Pose;

/// Opacity of the ghost: see-through, so the real objects around it stay visible.
const GHOST_ALPHA: f64 = 0.45;

/// Entity id of the ghost on its topic.
pub(crate) const GHOST_ENTITY: &str = "ghost";

/// The ghost of `target` at `pose`, or only the removal of the previous ghost when there is
/// no hypothesis (`None`).
pub(crate) fn ghost_update(
    target: &TargetModel,
    pose: Option<&Pose>,
    stamp: Timestamp,
) -> SceneUpdate {
    let entities = pose
        .map(|pose| {
            let mut entity = world_entity(GHOST_ENTITY.to_owned(), stamp);
            add_shape(
                &mut entity,
                target.shape(),
                pose,
                convert::colour(target.colour(), GHOST_ALPHA),
            );
            entity.metadata.push(pair("target", target.name()));
            if let Some(label) = target.label() {
                entity.metadata.push(pair("label", label));
            }
            entity
        })
        .into_iter()
        .collect();
    SceneUpdate {
        deletions: vec![delete_all_before(stamp)],
        entities,
    }
}
