//! The hand where a tool pose puts it, before any IK is run.
//!
//! The links carried by an arm's last chain joint (the hand, its fingers, a camera on the
//! wrist) are rigid with the tool link once the values outside the IK chain are fixed, so
//! their collision spheres stand wherever the tool is, whatever the arm configuration. A
//! sphere that is within the world's margin of a body even after shrinking it by the IK
//! tolerances' worst displacement of its centre (the position tolerance plus the angle
//! tolerance times its distance from the tool point) collides at every configuration IK could
//! return within those tolerances. A stream that keeps only collision-free solutions can then
//! fail the pose at once, exactly as all its rejected attempts would have failed it.

use crate::geometry::collision::{CollisionWorld, WorldSphere};
use crate::geometry::{ObjectId, Pose};
use crate::robot::{IkMode, LinkId, RobotModel};
use crate::streams::context::RobotContext;

/// The hand's collision spheres in the tool frame at one setting of the values outside the
/// IK chain, shrunk by the IK tolerances.
pub(crate) struct HandModel {
    spheres: Vec<HandSphere>,
}

impl HandModel {
    /// The hand of `robot` with the values outside the chain as in `q` (a full
    /// configuration). Empty, so never blocked, when IK does not solve for the full pose (the
    /// hand may then turn freely).
    pub(crate) fn new(robot: &RobotContext, q: &[f64]) -> HandModel {
        if robot.ik.config().mode != IkMode::Pose {
            return HandModel {
                spheres: Vec::new(),
            };
        }
        let rigid = links_rigid_with_tool(robot);
        HandModel {
            spheres: hand_spheres(robot, &rigid, q),
        }
    }

    /// Whether the hand collides with `world` (ignoring `ignore`) wherever IK puts the tool
    /// link within its tolerances of `tool` (base frame).
    pub(crate) fn blocked_at(
        &self,
        robot: &RobotContext,
        world: &CollisionWorld,
        ignore: &[ObjectId],
        tool: &Pose,
    ) -> bool {
        !self.spheres.is_empty() && hand_collides(robot, world, ignore, tool, &self.spheres)
    }
}

/// The hands of one robot context by setting of the values outside the chain, built once
/// each: the tuples of a batch share the context, and most of them its current finger
/// setting (or the few openings their grasps ask for).
#[derive(Default)]
pub(crate) struct HandModels {
    built: std::sync::Mutex<Vec<(Vec<u64>, std::sync::Arc<HandModel>)>>,
}

impl HandModels {
    /// [`HandModel::new`] of `robot` at `q`, built on first use. Every context passed to
    /// one set must be the same (the cache knows the setting only).
    pub(crate) fn at(&self, robot: &RobotContext, q: &[f64]) -> std::sync::Arc<HandModel> {
        let key: Vec<u64> = q.iter().map(|v| v.to_bits()).collect();
        if let Ok(built) = self.built.lock()
            && let Some((_, hand)) = built.iter().find(|(k, _)| *k == key)
        {
            return std::sync::Arc::clone(hand);
        }
        let hand = std::sync::Arc::new(HandModel::new(robot, q));
        if let Ok(mut built) = self.built.lock() {
            built.push((key, std::sync::Arc::clone(&hand)));
        }
        hand
    }
}

/// For each link, whether its pose relative to the tool link is fixed once the values
/// outside the IK chain are: the descendants of the child link of the chain's last moving
/// joint, reached through joints that are not chain variables.
fn links_rigid_with_tool(robot: &RobotContext) -> Vec<bool> {
    let model: &RobotModel = &robot.model;
    let chain = robot.ik.chain();
    let parent_joint = |link: LinkId| {
        model
            .link(link)
            .and_then(|l| l.parent_joint)
            .and_then(|j| model.joint(j))
    };
    let is_chain_joint = |link: LinkId| {
        parent_joint(link)
            .and_then(|j| j.variable)
            .is_some_and(|v| chain.variables().contains(&v))
    };
    // A link and its ancestors, walking up to the root.
    let up_from =
        |link: LinkId| std::iter::successors(Some(link), |&l| parent_joint(l).map(|j| j.parent));
    // The carrier: the nearest link at or above the tool moved by a chain joint.
    let links = model.links().len();
    let Some(carrier) = up_from(robot.tool_link).find(|&l| is_chain_joint(l)) else {
        return vec![false; links];
    };
    // A link is rigid with the tool when walking up from it meets the carrier before any
    // other chain joint.
    (0..links)
        .map(|link| {
            up_from(LinkId(link)).find(|&l| l == carrier || is_chain_joint(l)) == Some(carrier)
        })
        .collect()
}

/// A collision sphere of the hand in the tool frame, shrunk by the IK tolerances' worst
/// displacement of its centre; spheres that shrink to nothing are left out.
struct HandSphere {
    center: nalgebra::Point3<f64>,
    radius: f64,
    link: LinkId,
}

/// The spheres of the links marked in `rigid` in the tool frame, the values outside the
/// chain as in `q`.
fn hand_spheres(robot: &RobotContext, rigid: &[bool], q: &[f64]) -> Vec<HandSphere> {
    let config = robot.ik.config();
    let Ok(poses) = robot.model.link_poses(q) else {
        return Vec::new();
    };
    let Some(tool_now) = poses.get(robot.tool_link.0) else {
        return Vec::new();
    };
    let tool_from_base = tool_now.inverse();
    robot
        .model
        .collision_spheres()
        .iter()
        .filter(|s| rigid.get(s.link.0).copied().unwrap_or(false))
        .filter_map(|s| {
            let link_pose = poses.get(s.link.0)?;
            let center = tool_from_base * (link_pose * s.center);
            let slack =
                config.position_tolerance + config.angle_tolerance * center.coords.norm() + 1e-9;
            let radius = s.radius - slack;
            (radius > 0.0).then_some(HandSphere {
                center,
                radius,
                link: s.link,
            })
        })
        .collect()
}

/// Whether any of the `hand` spheres collides with `world` (ignoring `ignore`) with the tool
/// link at `tool` (base frame). The spheres go to the world together, so the bodies far from
/// the hand are set aside once for all of them.
fn hand_collides(
    robot: &RobotContext,
    world: &CollisionWorld,
    ignore: &[ObjectId],
    tool: &Pose,
    hand: &[HandSphere],
) -> bool {
    let world_from_tool = robot.world_from_base * tool;
    let spheres: Vec<WorldSphere> = hand
        .iter()
        .map(|s| WorldSphere::new(world_from_tool * s.center, s.radius, s.link))
        .collect();
    world.any_collision(&spheres, ignore)
}
