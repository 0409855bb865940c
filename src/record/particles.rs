//! The particle belief as a `foxglove.PointCloud` with fields `x, y, z, weight` (float32).

use foxglove::bytes::Bytes;
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{PackedElementField, PointCloud, Timestamp};

use super::convert;
use super::scene_update::WORLD_FRAME;
use crate::belief::ParticleBelief;
use crate::geometry::Pose;

/// Names of the per-point fields, in memory order.
pub(crate) const PARTICLE_FIELDS: [&str; 4] = ["x", "y", "z", "weight"];
/// Bytes per point: four little-endian `f32`.
const STRIDE: usize = 4 * PARTICLE_FIELDS.len();

/// Every particle's position and normalised weight, in particle order.
pub(crate) fn particle_cloud(belief: &ParticleBelief, stamp: Timestamp) -> PointCloud {
    let mut data = Vec::with_capacity(STRIDE * belief.len());
    for (particle, weight) in belief.iter() {
        let p = particle.position();
        // f32 keeps the cloud small; sub-micrometre precision is far below what is drawn.
        for value in [p.x, p.y, p.z, weight] {
            data.extend_from_slice(&(value as f32).to_le_bytes());
        }
    }
    PointCloud {
        timestamp: Some(stamp),
        frame_id: WORLD_FRAME.to_owned(),
        pose: Some(convert::pose(&Pose::identity())),
        point_stride: STRIDE as u32,
        fields: PARTICLE_FIELDS
            .iter()
            .enumerate()
            .map(|(i, name)| PackedElementField {
                name: (*name).to_owned(),
                offset: 4 * i as u32,
                r#type: NumericType::Float32 as i32,
            })
            .collect(),
        data: Bytes::from(data),
    }
}
