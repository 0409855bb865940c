//! Whole-robot collision checks of a configuration: arm spheres vs scene, self-collision and
//! held objects.

use super::attached::AttachedObject;
use super::self_collision::{SelfCollisionPairs, SelfContact};
use super::sphere::{WorldSphere, robot_spheres_at};
use super::world::{CollisionWorld, SphereContact};
use crate::geometry::object::ObjectId;
use crate::geometry::pose::Pose;
use crate::robot::{KinematicsError, RobotModel};

/// Everything in collision at one configuration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CollisionReport {
    /// Robot spheres touching scene bodies.
    pub scene: Vec<SphereContact>,
    /// Robot sphere pairs touching each other.
    pub self_contacts: Vec<SelfContact>,
    /// Scene bodies hit by held objects, per held object (same order as attached).
    pub attached_scene: Vec<Vec<ObjectId>>,
    /// Whether a held object hits the arm.
    pub attached_robot: bool,
}

impl CollisionReport {
    /// Whether nothing collides.
    pub fn is_free(&self) -> bool {
        self.scene.is_empty()
            && self.self_contacts.is_empty()
            && self.attached_scene.iter().all(Vec::is_empty)
            && !self.attached_robot
    }
}

/// Checks configurations of one robot standing in one collision world. `Send + Sync`.
#[derive(Clone, Debug)]
pub struct RobotCollisionChecker<'a> {
    model: &'a RobotModel,
    world: &'a CollisionWorld,
    base: Pose,
    self_pairs: SelfCollisionPairs,
    self_margin: f64,
    attached: Vec<AttachedObject>,
    ignore_objects: Vec<ObjectId>,
}

impl<'a> RobotCollisionChecker<'a> {
    /// The robot's root at `base` (usually `Scene::robot_base`) in `world`.
    pub fn new(model: &'a RobotModel, world: &'a CollisionWorld, base: Pose) -> Self {
        Self {
            model,
            world,
            base,
            self_pairs: SelfCollisionPairs::for_model(model),
            self_margin: 0.0,
            attached: Vec::new(),
            ignore_objects: Vec::new(),
        }
    }

    /// Adds a held object.
    pub fn with_attached(mut self, attached: AttachedObject) -> Self {
        self.attached.push(attached);
        self
    }

    /// Scene bodies the arm may touch (e.g. the object being grasped).
    pub fn ignoring_objects(mut self, objects: impl IntoIterator<Item = ObjectId>) -> Self {
        self.ignore_objects.extend(objects);
        self
    }

    /// Sphere pairs closer than this count as self-collision (default 0).
    pub fn with_self_margin(mut self, margin: f64) -> Self {
        self.self_margin = margin;
        self
    }

    /// The sphere pairs tested for self-collision.
    pub fn self_pairs(&self) -> &SelfCollisionPairs {
        &self.self_pairs
    }

    /// World spheres and link poses at `q`.
    pub fn spheres_at(&self, q: &[f64]) -> Result<(Vec<WorldSphere>, Vec<Pose>), KinematicsError> {
        robot_spheres_at(self.model, &self.base, q)
    }

    /// Whether `q` is free of scene, self and held-object collisions (`false` for a
    /// configuration the model rejects).
    pub fn is_free(&self, q: &[f64]) -> bool {
        let Ok((spheres, poses)) = self.spheres_at(q) else {
            return false;
        };
        self.free(&spheres, &spheres, &poses)
    }

    /// Whether both `q` and `variant` are free, as two [`RobotCollisionChecker::is_free`]
    /// calls would say. Meant for configurations that differ in a few joints (the fingers
    /// opened, say): at `variant` only the spheres of links that moved are tested against the
    /// scene again, and only link pairs with a moved link for self-collision, since the
    /// others sit exactly where they were found free.
    pub fn is_free_both(&self, q: &[f64], variant: &[f64]) -> bool {
        let Ok((spheres, poses)) = self.spheres_at(q) else {
            return false;
        };
        if !self.free(&spheres, &spheres, &poses) {
            return false;
        }
        let Ok((variant_spheres, variant_poses)) = self.spheres_at(variant) else {
            return false;
        };
        let moved_links: Vec<bool> = (0..variant_poses.len().max(poses.len()))
            .map(|l| poses.get(l) != variant_poses.get(l))
            .collect();
        let moved: Vec<WorldSphere> = variant_spheres
            .iter()
            .filter(|s| moved_links.get(s.link.0).copied().unwrap_or(true))
            .copied()
            .collect();
        let mut groups = Vec::with_capacity(self.self_pairs.links());
        if !self.self_pairs.link_groups(&variant_spheres, &mut groups) {
            return self.free(&moved, &variant_spheres, &variant_poses);
        }
        // Pairs of links that both stayed put were found free at `q`.
        !self.world.any_collision(&moved, &self.ignore_objects)
            && !self.self_pairs.collides_grouped_moved(
                &variant_spheres,
                &groups,
                &moved_links,
                self.self_margin,
            )
            && self.attached_free(&variant_spheres, &variant_poses)
    }

    /// Whether `against_scene` clear the scene and the configuration that has `spheres` and
    /// link `poses` is free of self and held-object collisions.
    fn free(&self, against_scene: &[WorldSphere], spheres: &[WorldSphere], poses: &[Pose]) -> bool {
        // The links' bounding balls serve the scene test and the self-collision test alike.
        let mut groups = Vec::with_capacity(self.self_pairs.links());
        if !self.self_pairs.link_groups(spheres, &mut groups) {
            return !self
                .world
                .any_collision(against_scene, &self.ignore_objects)
                && !self.self_pairs.collides(spheres, self.self_margin)
                && self.attached_free(spheres, poses);
        }
        let whole = std::ptr::eq(against_scene, spheres);
        let scene_hit = if whole {
            self.world
                .any_collision_grouped(spheres, &groups, &self.ignore_objects)
        } else {
            self.world
                .any_collision(against_scene, &self.ignore_objects)
        };
        !scene_hit
            && !self
                .self_pairs
                .collides_grouped(spheres, &groups, self.self_margin)
            && self.attached_free(spheres, poses)
    }

    fn attached_free(&self, spheres: &[WorldSphere], poses: &[Pose]) -> bool {
        self.attached.iter().all(|a| {
            let Some(link_pose) = poses.get(a.link().0).map(|p| self.base * p) else {
                return false;
            };
            !a.collides_with_scene(self.world, &link_pose)
                && !a.collides_with_robot(spheres, &link_pose)
        })
    }

    /// The scene bodies the robot's spheres touch at `q` (each once, in body order; held
    /// objects and self-contact are not looked at), or the model's error for a bad `q`.
    pub fn scene_bodies_hit(&self, q: &[f64]) -> Result<Vec<ObjectId>, KinematicsError> {
        let (spheres, _) = self.spheres_at(q)?;
        Ok(self.scene_bodies_hit_by(&spheres))
    }

    /// [`RobotCollisionChecker::scene_bodies_hit`] given the robot's spheres at the
    /// configuration (as [`RobotCollisionChecker::spheres_at`] places them), for a caller
    /// that keeps them while the robot stands still.
    pub fn scene_bodies_hit_by(&self, spheres: &[WorldSphere]) -> Vec<ObjectId> {
        let mut groups = Vec::with_capacity(self.self_pairs.links());
        if self.self_pairs.link_groups(spheres, &mut groups) {
            self.world
                .bodies_hit_grouped(spheres, &groups, &self.ignore_objects)
        } else {
            self.world.bodies_hit(spheres, &self.ignore_objects)
        }
    }

    /// Everything in collision at `q`.
    pub fn report(&self, q: &[f64]) -> Result<CollisionReport, KinematicsError> {
        let (spheres, poses) = self.spheres_at(q)?;
        let mut report = CollisionReport::default();
        self.world
            .colliding_pairs(&spheres, &self.ignore_objects, &mut report.scene);
        self.self_pairs
            .contacts(&spheres, self.self_margin, &mut report.self_contacts);
        for a in &self.attached {
            let link_pose = poses
                .get(a.link().0)
                .map(|p| self.base * p)
                .ok_or_else(|| KinematicsError::UnknownLink(format!("#{}", a.link().0)))?;
            report
                .attached_scene
                .push(a.scene_contacts(self.world, &link_pose));
            report.attached_robot |= a.collides_with_robot(&spheres, &link_pose);
        }
        Ok(report)
    }
}
