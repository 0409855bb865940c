//! Settling a released object under rapier physics.
//!
//! A fresh rapier world is built from the scene for each release: fixtures and immovable
//! objects become fixed colliders, the released object a dynamic body, the floor a fixed slab.
//! The other movable objects start *dormant*: fixed bodies that turn dynamic the moment an
//! awake body comes within touching distance of them. So a release moves exactly the objects
//! it touches (directly or through others), and everything else keeps its pose bit for bit.
//! (Creating them as sleeping dynamic bodies is not an option: rapier 0.36 never creates
//! contacts for a body that is put to sleep before its first collision detection, and such
//! a body falls through its support once woken.) The world is stepped until every awake
//! body has been still for a number of steps, or the step budget is spent. Rapier runs
//! single-threaded here (no `parallel` feature) and the world is built in scene order, so the
//! same scene and release give bit-identical settled poses.

use parry3d::bounding_volume::BoundingVolume;
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
    RigidBodyType, SharedShape, Vector,
};

use super::config::PhysicsConfig;
use crate::exec::{ExecError, Settled};
use crate::geometry::convert::{self, pose_from_parry, pose_to_parry};
use crate::geometry::{ObjectId, Pose, Scene};

/// Half extents of the floor slab (it only has to be larger than any scene).
const FLOOR_HALF_EXTENTS: [f32; 3] = [100.0, 100.0, 0.5];
/// `user_data` of the floor collider; scene objects carry `index + 1`.
const FLOOR_TAG: u128 = 0;

/// How a release ended: the released object's rest and every object that moved.
#[derive(Clone, Debug)]
pub(crate) struct SettleOutcome {
    pub(crate) settled: Settled,
    /// New poses of the released object and of every object it disturbed.
    pub(crate) moved: Vec<(ObjectId, Pose)>,
}

/// A movable object's body.
struct MovableBody {
    id: ObjectId,
    handle: RigidBodyHandle,
    collider: ColliderHandle,
    start: rapier3d::math::Pose,
    /// Still fixed: nothing awake has touched it yet.
    dormant: bool,
}

fn tag(id: ObjectId) -> u128 {
    id.index() as u128 + 1
}

fn untag(tag: u128) -> Option<ObjectId> {
    tag.checked_sub(1)
        .and_then(|i| u32::try_from(i).ok())
        .map(ObjectId)
}

/// Surface distance between two colliders (`None` when either is missing or the pair is
/// not supported).
fn collider_distance(world: &PhysicsWorld, a: ColliderHandle, b: ColliderHandle) -> Option<f32> {
    let (a, b) = (world.colliders.get(a)?, world.colliders.get(b)?);
    parry3d::query::distance(a.position(), a.shape(), b.position(), b.shape())
        .ok()
        .map(|d| d.distance)
}

/// Whether the boxes of two colliders come within `reach` of each other.
fn boxes_within(world: &PhysicsWorld, a: ColliderHandle, b: ColliderHandle, reach: f32) -> bool {
    match (world.colliders.get(a), world.colliders.get(b)) {
        (Some(a), Some(b)) => a
            .compute_aabb()
            .loosened(reach)
            .intersects(&b.compute_aabb()),
        _ => false,
    }
}

/// Turns dormant bodies that an awake body touches (or will touch within two steps at its
/// current speed) into dynamic ones; returns whether any woke. Distances are computed here
/// rather than read from rapier's contact manifolds, whose points are not refreshed for
/// pairs with a fixed body.
fn wake_touched(
    world: &mut PhysicsWorld,
    bodies: &mut [MovableBody],
    config: &PhysicsConfig,
) -> bool {
    let skin = 2.0 * config.contact_skin as f32;
    let dt = config.timestep as f32;
    let mut wake = Vec::new();
    for active in bodies.iter().filter(|b| !b.dormant) {
        let speed = world
            .bodies
            .get(active.handle)
            .map_or(0.0, |b| b.linvel().length());
        let reach = skin + 2.0 * speed * dt + 1e-4;
        for (index, dormant) in bodies.iter().enumerate().filter(|(_, b)| b.dormant) {
            if wake.contains(&index)
                || !boxes_within(world, active.collider, dormant.collider, reach)
            {
                continue;
            }
            if collider_distance(world, active.collider, dormant.collider)
                .is_some_and(|d| d <= reach)
            {
                wake.push(index);
            }
        }
    }
    for &index in &wake {
        if let Some(body) = bodies.get_mut(index) {
            body.dormant = false;
            if let Some(rigid) = world.bodies.get_mut(body.handle) {
                rigid.set_body_type(RigidBodyType::Dynamic, true);
            }
        }
    }
    !wake.is_empty()
}

/// Lets `released` (already at its release pose in `scene`) settle.
pub(crate) fn settle(
    scene: &Scene,
    released: ObjectId,
    config: &PhysicsConfig,
) -> Result<SettleOutcome, ExecError> {
    let name = scene
        .object(released)
        .map(|o| o.name().to_owned())
        .ok_or(ExecError::UnknownObject(released))?;
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -(config.gravity as f32));
    let params = &mut world.integration_parameters;
    params.dt = config.timestep as f32;
    params.num_solver_iterations = config.solver_iterations;
    // Resting pairs may sink into each other's skin by at most half a skin, so settled
    // shapes stay apart.
    params.normalized_allowed_linear_error = (config.contact_skin * 0.5) as f32;
    let skin = config.contact_skin as f32;

    let mut bodies = Vec::new();
    let mut released_collider: Option<ColliderHandle> = None;
    for object in scene.objects() {
        let parry = convert::shape_to_parry(object.shape());
        let collider = ColliderBuilder::new(parry.shape.clone())
            .friction(config.friction as f32)
            .restitution(config.restitution as f32)
            .contact_skin(skin)
            .user_data(tag(object.id()));
        if object.is_fixture() || !object.is_movable() {
            world.insert_collider(collider.position(parry.world_pose(object.pose())), None);
            continue;
        }
        let start = pose_to_parry(object.pose());
        let dormant = object.id() != released;
        let body = if dormant {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        let (handle, collider_handle) = world.insert(
            body.pose(start).user_data(tag(object.id())),
            collider
                .position(parry.offset)
                .density(config.density as f32),
        );
        if !dormant {
            released_collider = Some(collider_handle);
        }
        bodies.push(MovableBody {
            id: object.id(),
            handle,
            collider: collider_handle,
            start,
            dormant,
        });
    }
    if let Some(floor) = config.floor_height {
        let [hx, hy, hz] = FLOOR_HALF_EXTENTS;
        let pose = rapier3d::math::Pose::from_translation(Vector::new(0.0, 0.0, floor as f32 - hz));
        world.insert_collider(
            ColliderBuilder::new(SharedShape::cuboid(hx, hy, hz))
                .position(pose)
                .friction(config.friction as f32)
                .restitution(config.restitution as f32)
                .contact_skin(skin)
                .user_data(FLOOR_TAG),
            None,
        );
    }
    let Some(released_collider) = released_collider else {
        return Err(ExecError::NotMovable { name });
    };

    let (lin, ang) = (
        config.rest_linear_speed as f32,
        config.rest_angular_speed as f32,
    );
    let mut still = 0;
    let mut steps = 0;
    let mut at_rest = false;
    while steps < config.max_steps {
        world.step();
        steps += 1;
        if !world.quarantine().is_empty() {
            return Err(ExecError::Physics {
                name,
                reason: format!("a body's state became non-finite at step {steps}"),
            });
        }
        let woke = wake_touched(&mut world, &mut bodies, config);
        let moving = world.bodies.iter().any(|(_, b)| {
            b.is_dynamic()
                && !b.is_sleeping()
                && (b.linvel().length() > lin || b.angvel().length() > ang)
        });
        if moving || woke {
            still = 0;
        } else {
            still += 1;
            if still >= config.rest_steps {
                at_rest = true;
                break;
            }
        }
    }

    let mut moved = Vec::new();
    let mut settled_pose = None;
    for body in &bodies {
        let Some(rigid) = world.bodies.get(body.handle) else {
            continue;
        };
        let pose = *rigid.position();
        let finite = pose.translation.is_finite() && pose.rotation.is_finite();
        if !finite {
            return Err(ExecError::Physics {
                name: scene
                    .object(body.id)
                    .map_or_else(|| body.id.to_string(), |o| o.name().to_owned()),
                reason: "its settled pose is not finite".into(),
            });
        }
        if body.id == released {
            let pose = pose_from_parry(&pose);
            settled_pose = Some(pose);
            moved.push((body.id, pose));
        } else if pose != body.start {
            moved.push((body.id, pose_from_parry(&pose)));
        }
    }
    let pose = settled_pose.ok_or(ExecError::UnknownObject(released))?;

    // Bodies the settled object touches, the most supporting (contact normal closest to +z)
    // first.
    let reach = 2.0 * skin + 1e-3;
    let mut touching: Vec<(Option<ObjectId>, f32)> = Vec::new();
    let Some(settled_collider) = world.colliders.get(released_collider) else {
        return Err(ExecError::UnknownObject(released));
    };
    for (handle, other) in world.colliders.iter() {
        if handle == released_collider || !boxes_within(&world, released_collider, handle, reach) {
            continue;
        }
        let contact = parry3d::query::contact(
            settled_collider.position(),
            settled_collider.shape(),
            other.position(),
            other.shape(),
            reach,
        );
        if let Ok(Some(contact)) = contact {
            // `normal1` points from the settled object towards the other body: down when the
            // other body carries it.
            touching.push((untag(other.user_data), -contact.normal1.z));
        }
    }
    touching.sort_by(|a, b| b.1.total_cmp(&a.1));
    let on_floor = touching.iter().any(|(id, _)| id.is_none());
    let disturbed = moved
        .iter()
        .filter(|(id, _)| *id != released)
        .copied()
        .collect();
    Ok(SettleOutcome {
        settled: Settled {
            pose,
            steps,
            simulated_time: steps as f64 * config.timestep,
            at_rest,
            touching: touching.into_iter().filter_map(|(id, _)| id).collect(),
            on_floor,
            disturbed,
        },
        moved,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::collision::CollisionWorld;
    use crate::geometry::pose::pose_from_position_yaw;
    use crate::geometry::{Colour, Fixture, FixtureKind, SceneObject, Shape, Shelf};

    /// A one-tier shelf (top at 0.5 m, board x 0.375–0.725), a block to drop at (x, y, z) and
    /// a bystander standing elsewhere on the tier.
    fn scene(x: f64, y: f64, z: f64) -> (Scene, ObjectId, ObjectId) {
        let mut scene = Scene::new("drop");
        scene
            .insert_fixture(Fixture {
                name: "shelf".into(),
                pose: pose_from_position_yaw([0.55, 0.0, 0.0], std::f64::consts::PI),
                colour: Colour::WOOD,
                kind: FixtureKind::Shelf(Shelf {
                    width: 0.8,
                    depth: 0.35,
                    tiers: vec![0.5],
                    board_thickness: 0.02,
                    wall_thickness: 0.02,
                    side_walls: true,
                    back_wall: true,
                    height: 0.6,
                }),
            })
            .unwrap();
        let bystander = scene
            .insert(SceneObject::new(
                "bystander",
                Shape::cylinder(0.06, 0.12),
                pose_from_position_yaw([0.6, 0.25, 0.56], 0.3),
            ))
            .unwrap();
        let block = scene
            .insert(SceneObject::new(
                "block",
                Shape::cuboid(0.05, 0.05, 0.1),
                pose_from_position_yaw([x, y, z], 0.0),
            ))
            .unwrap();
        (scene, block, bystander)
    }

    #[test]
    fn a_dropped_block_rests_on_the_tier_and_leaves_the_rest_alone() {
        let (scene, block, bystander) = scene(0.5, -0.1, 0.58);
        let outcome = settle(&scene, block, &PhysicsConfig::default()).unwrap();
        let settled = &outcome.settled;
        assert!(settled.at_rest);
        let board = scene.find("shelf/board0").unwrap().id();
        assert_eq!(settled.touching, vec![board]);
        let bottom = settled.pose.translation.vector.z - 0.05;
        assert!((0.5..0.503).contains(&bottom), "bottom at {bottom}");
        let mut after = scene.clone();
        after.set_pose(block, settled.pose).unwrap();
        let shape = Shape::cuboid(0.05, 0.05, 0.1);
        assert!(
            CollisionWorld::new(&after)
                .shape_contacts(&shape, &settled.pose, &[block])
                .is_empty()
        );
        assert_eq!(outcome.moved.len(), 1, "only the block moved");
        assert!(outcome.moved.iter().all(|(id, _)| *id != bystander));
        assert!(settled.disturbed.is_empty());
    }

    #[test]
    fn a_block_released_past_the_front_edge_falls_to_the_floor() {
        let (scene, block, _) = scene(0.2, 0.0, 0.6);
        let outcome = settle(&scene, block, &PhysicsConfig::default()).unwrap();
        assert!(outcome.settled.on_floor, "{:?}", outcome.settled);
        assert!(outcome.settled.pose.translation.vector.z < 0.06);
    }

    #[test]
    fn a_block_dropped_on_another_object_wakes_it() {
        let (mut scene, block, bystander) = scene(0.6, 0.25, 0.7);
        // The block falls onto the bystander's top (0.62) from 3 cm.
        scene
            .set_pose(
                block,
                pose_from_position_yaw([0.6, 0.25, 0.62 + 0.05 + 0.03], 0.0),
            )
            .unwrap();
        let outcome = settle(&scene, block, &PhysicsConfig::default()).unwrap();
        assert_eq!(outcome.settled.touching.first(), Some(&bystander));
        let bottom = outcome.settled.pose.translation.vector.z - 0.05;
        assert!((0.62..0.626).contains(&bottom), "bottom at {bottom}");
        assert!(outcome.moved.iter().any(|(id, _)| *id == bystander));
    }

    #[test]
    fn the_budget_ends_a_settling_that_has_not_come_to_rest() {
        let (scene, block, _) = scene(0.5, -0.1, 0.9);
        let config = PhysicsConfig {
            max_steps: 10,
            ..PhysicsConfig::default()
        };
        let outcome = settle(&scene, block, &config).unwrap();
        assert!(!outcome.settled.at_rest);
        assert_eq!(outcome.settled.steps, 10);
        assert!(outcome.settled.pose.translation.vector.z < 0.9);
    }
}
