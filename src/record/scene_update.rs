//! A scene as one self-contained `foxglove.SceneUpdate`: every object and placement region,
//! replacing whatever the topic showed before.

use foxglove::messages::scene_entity_deletion::Type as DeletionType;
use foxglove::messages::{
    KeyValuePair, LinePrimitive, SceneEntity, SceneEntityDeletion, SceneUpdate, Timestamp,
    line_primitive,
};
use nalgebra::Point3;

use super::convert;
use super::primitives::add_shape;
use crate::geometry::{PlacementRegion, Scene, SceneObject};

/// The world frame every scene, particle and trajectory is drawn in.
pub const WORLD_FRAME: &str = "world";

/// Opacity of movable objects and fixtures (opaque) and of placement regions' outlines.
const OBJECT_ALPHA: f64 = 1.0;
const REGION_ALPHA: f64 = 0.8;
/// Line width of region outlines in metres.
const REGION_LINE_WIDTH: f64 = 0.004;
/// Regions are drawn slightly above their surface so the outline is not hidden in the board.
const REGION_LIFT: f64 = 0.002;

/// The scene at `stamp`: one entity per object (id = object name) and per placement region
/// (id = `region/<name>`), preceded by a deletion of everything older, so each message is a
/// full snapshot and objects that left the scene disappear.
pub(crate) fn scene_update(scene: &Scene, stamp: Timestamp) -> SceneUpdate {
    let target = scene.target().map(SceneObject::id);
    let mut entities: Vec<SceneEntity> = scene
        .objects()
        .map(|object| object_entity(object, target == Some(object.id()), stamp))
        .collect();
    entities.extend(scene.regions().iter().map(|r| region_entity(r, stamp)));
    SceneUpdate {
        deletions: vec![delete_all_before(stamp)],
        entities,
    }
}

/// A deletion of every entity of the topic older than `stamp`.
pub(crate) fn delete_all_before(stamp: Timestamp) -> SceneEntityDeletion {
    SceneEntityDeletion {
        timestamp: Some(stamp),
        r#type: DeletionType::All as i32,
        id: String::new(),
    }
}

/// A world-frame entity with no primitives yet.
pub(crate) fn world_entity(id: String, stamp: Timestamp) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp),
        frame_id: WORLD_FRAME.to_owned(),
        id,
        ..SceneEntity::default()
    }
}

/// A metadata entry.
pub(crate) fn pair(key: &str, value: impl Into<String>) -> KeyValuePair {
    KeyValuePair {
        key: key.to_owned(),
        value: value.into(),
    }
}

fn object_entity(object: &SceneObject, is_target: bool, stamp: Timestamp) -> SceneEntity {
    let mut entity = world_entity(object.name().to_owned(), stamp);
    let color = convert::colour(object.colour(), OBJECT_ALPHA);
    add_shape(&mut entity, object.shape(), object.pose(), color);
    entity
        .metadata
        .push(pair("shape", object.shape().kind_name()));
    entity
        .metadata
        .push(pair("movable", object.is_movable().to_string()));
    if let Some(label) = object.label() {
        entity.metadata.push(pair("label", label));
    }
    if let Some(fixture) = object.fixture_name() {
        entity.metadata.push(pair("fixture", fixture));
    }
    if is_target {
        entity.metadata.push(pair("target", "true"));
    }
    entity
}

fn region_entity(region: &PlacementRegion, stamp: Timestamp) -> SceneEntity {
    let mut entity = world_entity(format!("region/{}", region.name), stamp);
    let [hx, hy] = region.half_extents;
    let corners = [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
        .map(|(x, y)| convert::point(&Point3::new(x, y, REGION_LIFT)));
    entity.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineLoop as i32,
        pose: Some(convert::pose(&region.pose)),
        thickness: REGION_LINE_WIDTH,
        scale_invariant: false,
        points: corners.to_vec(),
        color: Some(convert::rgb8([40, 160, 255], REGION_ALPHA)),
        colors: Vec::new(),
        indices: Vec::new(),
    });
    entity
        .metadata
        .push(pair("surface", region.surface.clone()));
    entity.metadata.push(pair(
        "height_range",
        format!("{}..{}", region.height_range[0], region.height_range[1]),
    ));
    entity
}
