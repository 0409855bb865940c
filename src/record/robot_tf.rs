//! The robot as a transform tree (`world → root link → … → every link`), its link geometry
//! attached to those frames, and its joint values.

use foxglove::messages::{
    FrameTransform, FrameTransforms, JointState, JointStates, SceneEntity, SceneUpdate, Timestamp,
};
use nalgebra::Isometry3;

use super::convert;
use super::primitives::add_link_shape;
use super::scene_update::{WORLD_FRAME, delete_all_before, pair};
use crate::robot::{KinematicsError, LinkId, RobotModel};

/// Colour of the robot's links (a light grey, like the Panda's shells).
const LINK_RGB: [u8; 3] = [218, 220, 226];

/// The frame name of a link: its URDF name, unless that is the world frame's own name (some
/// URDFs call their root `world`), which is prefixed with the robot's name to keep the tree
/// acyclic.
pub(crate) fn link_frame(model: &RobotModel, link: LinkId) -> String {
    match model.link(link) {
        Some(l) if l.name != WORLD_FRAME => l.name.clone(),
        Some(l) => format!("{}/{}", model.name(), l.name),
        None => format!("{}/link{}", model.name(), link.0),
    }
}

/// Transforms placing every link at configuration `conf`: the root in the world by
/// `world_from_base`, each other link in its parent link by its joint.
pub(crate) fn robot_transforms(
    model: &RobotModel,
    world_from_base: &Isometry3<f64>,
    conf: &[f64],
    stamp: Timestamp,
) -> Result<FrameTransforms, KinematicsError> {
    let poses = model.link_poses(conf)?;
    let transform = |parent: String, child: String, pose: &Isometry3<f64>| FrameTransform {
        timestamp: Some(stamp),
        parent_frame_id: parent,
        child_frame_id: child,
        translation: Some(convert::vector(&pose.translation.vector)),
        rotation: Some(convert::quaternion(&pose.rotation)),
    };
    let root = model.root();
    let mut transforms = Vec::with_capacity(model.links().len());
    transforms.push(transform(
        WORLD_FRAME.to_owned(),
        link_frame(model, root),
        world_from_base,
    ));
    for joint in model.joints() {
        let (Some(parent), Some(child)) = (poses.get(joint.parent.0), poses.get(joint.child.0))
        else {
            continue;
        };
        transforms.push(transform(
            link_frame(model, joint.parent),
            link_frame(model, joint.child),
            &(parent.inverse() * child),
        ));
    }
    Ok(FrameTransforms { transforms })
}

/// The joint values of `conf` by active-joint name (`conf` has been checked by
/// [`robot_transforms`]).
pub(crate) fn joint_states(model: &RobotModel, conf: &[f64], stamp: Timestamp) -> JointStates {
    JointStates {
        timestamp: Some(stamp),
        joints: model
            .active_joint_names()
            .into_iter()
            .zip(conf)
            .map(|(name, &position)| JointState {
                name: name.to_owned(),
                position: Some(position),
                ..JointState::default()
            })
            .collect(),
    }
}

/// Every link's geometry as an entity locked to the link's frame (visuals; collision shapes
/// for links without visuals), so the transforms alone move the drawn robot.
pub(crate) fn robot_geometry(model: &RobotModel, stamp: Timestamp) -> SceneUpdate {
    let color = convert::rgb8(LINK_RGB, 1.0);
    let entities = model
        .links()
        .iter()
        .enumerate()
        .filter_map(|(i, link)| {
            let geometry = if link.visuals.is_empty() {
                &link.collisions
            } else {
                &link.visuals
            };
            if geometry.is_empty() {
                return None;
            }
            let frame = link_frame(model, LinkId(i));
            let mut entity = SceneEntity {
                timestamp: Some(stamp),
                frame_id: frame.clone(),
                id: frame,
                frame_locked: true,
                ..SceneEntity::default()
            };
            for piece in geometry {
                add_link_shape(&mut entity, &piece.shape, &piece.origin, color);
            }
            entity.metadata.push(pair("robot", model.name()));
            Some(entity)
        })
        .collect();
    SceneUpdate {
        deletions: vec![delete_all_before(stamp)],
        entities,
    }
}
