//! Objects held by the robot: they move with a link and must not hit the scene or the arm.

use super::sphere::WorldSphere;
use super::world::CollisionWorld;
use crate::geometry::convert::{self, ParryShape};
use crate::geometry::object::ObjectId;
use crate::geometry::pose::Pose;
use crate::geometry::shape::Shape;
use crate::robot::LinkId;

/// A grasped object: its shape rigidly attached to a link.
#[derive(Clone, Debug)]
pub struct AttachedObject {
    shape: Shape,
    parry: ParryShape,
    link: LinkId,
    grasp: Pose,
    ignore_objects: Vec<ObjectId>,
    ignore_links: Vec<LinkId>,
    touching: Vec<ObjectId>,
    touch_depth: f64,
}

impl AttachedObject {
    /// `shape` held by `link` with `grasp` = the object's pose in the link frame.
    pub fn new(shape: Shape, link: LinkId, grasp: Pose) -> Self {
        Self {
            parry: convert::shape_to_parry(&shape),
            shape,
            link,
            grasp,
            ignore_objects: Vec::new(),
            ignore_links: vec![link],
            touching: Vec::new(),
            touch_depth: 0.0,
        }
    }

    /// Scene bodies it may rest against, penetrating them at most `depth` (its support while
    /// it is lifted off or set down): contact with them counts only when deeper.
    pub fn touching(mut self, objects: impl IntoIterator<Item = ObjectId>, depth: f64) -> Self {
        self.touching.extend(objects);
        self.touch_depth = depth.max(0.0);
        self
    }

    /// Scene bodies it may touch: itself (when it is still in the scene) and the surface it
    /// was picked from or is being placed on.
    pub fn ignoring_objects(mut self, objects: impl IntoIterator<Item = ObjectId>) -> Self {
        self.ignore_objects.extend(objects);
        self
    }

    /// Links it may touch besides the holding link (the fingers).
    pub fn ignoring_links(mut self, links: impl IntoIterator<Item = LinkId>) -> Self {
        self.ignore_links.extend(links);
        self
    }

    /// The held shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The holding link.
    pub fn link(&self) -> LinkId {
        self.link
    }

    /// Object pose in the holding link's frame.
    pub fn grasp(&self) -> &Pose {
        &self.grasp
    }

    /// World pose given the holding link's world pose.
    pub fn world_pose(&self, link_pose: &Pose) -> Pose {
        link_pose * self.grasp
    }

    /// Whether it collides with a scene body other than the ignored ones, given the holding
    /// link's world pose.
    pub fn collides_with_scene(&self, world: &CollisionWorld, link_pose: &Pose) -> bool {
        let pose = self.world_pose(link_pose);
        if self.touching.is_empty() {
            return world.shape_collides_prepared(
                &self.parry,
                &self.shape,
                &pose,
                &self.ignore_objects,
            );
        }
        let mut ignore = self.ignore_objects.clone();
        ignore.extend(&self.touching);
        world.shape_collides_prepared(&self.parry, &self.shape, &pose, &ignore)
            || world.shape_penetrates_prepared(
                &self.parry,
                &self.shape,
                &pose,
                &self.touching,
                self.touch_depth,
            )
    }

    /// Scene bodies it collides with.
    pub fn scene_contacts(&self, world: &CollisionWorld, link_pose: &Pose) -> Vec<ObjectId> {
        let pose = self.world_pose(link_pose);
        let mut ignore = self.ignore_objects.clone();
        ignore.extend(&self.touching);
        let mut hits = world.shape_contacts(&self.shape, &pose, &ignore);
        for id in &self.touching {
            if world.shape_penetrates_prepared(
                &self.parry,
                &self.shape,
                &pose,
                std::slice::from_ref(id),
                self.touch_depth,
            ) {
                hits.push(*id);
            }
        }
        hits
    }

    /// Whether it overlaps a robot sphere on a link other than the ignored ones.
    pub fn collides_with_robot(&self, spheres: &[WorldSphere], link_pose: &Pose) -> bool {
        let pose = self.world_pose(link_pose);
        let rotation = pose.rotation.to_rotation_matrix();
        let aabb = self.shape.aabb(&pose);
        spheres.iter().any(|s| {
            if self.ignore_links.contains(&s.link)
                || aabb.distance_squared_to_point(&s.center) > s.radius * s.radius
            {
                return false;
            }
            let local = nalgebra::Point3::from(
                rotation.inverse_transform_vector(&(s.center - pose.translation.vector).coords),
            );
            super::point_distance::signed_distance_local(&self.shape, &local).0 < s.radius
        })
    }
}
