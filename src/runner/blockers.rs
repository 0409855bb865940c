//! Which known objects stand in the way of grasping another: the movable bodies the arm
//! would hit at the least obstructed grasp it can reach with every movable object gone.
//!
//! Occluders alone (what covers the ghost's pixels) are not enough to offer the search: on a
//! crowded shelf the target at the back, and the occluders in front of it, can often be
//! grasped only after a neighbour is cleared. Offering those neighbours lets a skeleton start
//! with a pick that refines, and replanning clears the way one object at a time.

use std::collections::HashMap;
use std::sync::Arc;

use rayon::prelude::*;

use crate::geometry::collision::{
    CollisionWorld, RobotCollisionChecker, WorldSphere, robot_spheres_at,
};
use crate::geometry::{ObjectId, Pose, Scene, Shape};
use crate::scenario::reach::{GraspReach, ReachChecker, object_seed};

use super::error::RunError;

/// Reachable grasps kept per object and pose.
const GRASPS_PER_OBJECT: usize = 6;
/// How deep blockers of blockers are followed.
const MAX_DEPTH: usize = 3;
/// Distances behind a grasp's TCP, along its approach, at which the hand is checked too
/// (the hand comes in from there), metres.
const APPROACH_OFFSETS: [f64; 2] = [0.05, 0.1];
/// A box around the Panda hand in the TCP frame (palm and finger roots), half extents and
/// centre, metres.
const HAND_HALF_EXTENTS: [f64; 3] = [0.035, 0.11, 0.05];
const HAND_CENTRE_Z: f64 = -0.07;

/// A reachable grasp with the arm's collision spheres placed at its configuration: they stay
/// where they are while the object does, since the robot's base never moves.
struct PlacedGrasp {
    reach: GraspReach,
    spheres: Vec<WorldSphere>,
}

/// Finds grasp blockers, remembering each object's reachable grasps while it stays put.
pub struct GraspBlockers {
    reach: ReachChecker,
    grasps: HashMap<(String, [i64; 3]), Arc<[PlacedGrasp]>>,
}

impl GraspBlockers {
    /// Blockers for the robot and fixtures of `scene` (fixtures never move in a trial).
    pub fn new(scene: &Scene) -> Result<Self, RunError> {
        Ok(GraspBlockers {
            reach: ReachChecker::panda(scene).map_err(|e| RunError::Setup(e.to_string()))?,
            grasps: HashMap::new(),
        })
    }

    fn reachable(&mut self, name: &str, shape: &Shape, pose: &Pose) -> Arc<[PlacedGrasp]> {
        let t = pose.translation.vector;
        // Millimetre keys: a settled object that did not move keeps its grasps.
        let key = (
            name.to_string(),
            [t.x, t.y, t.z].map(|c| (c * 1e3).round() as i64),
        );
        let reach = &self.reach;
        let placed = self.grasps.entry(key).or_insert_with(|| {
            let model = reach.model();
            reach
                .reachable_grasps(shape, pose, object_seed(name, pose), GRASPS_PER_OBJECT)
                .into_iter()
                .map(|grasp| PlacedGrasp {
                    spheres: robot_spheres_at(model, reach.base(), &grasp.configuration)
                        .map(|(spheres, _)| spheres)
                        .unwrap_or_default(),
                    reach: grasp,
                })
                .collect()
        });
        Arc::clone(placed)
    }

    /// The movable objects of `scene` that the arm or hand hits at the least obstructed
    /// reachable grasp of `object` (ties: the earlier grasp), nearest the robot first; `None`
    /// when no grasp is reachable even with every movable object gone (or no such object).
    pub fn blockers_of(
        &mut self,
        scene: &Scene,
        world: &CollisionWorld,
        object: &str,
    ) -> Option<Vec<String>> {
        let grasps = self.grasps_of(scene, object)?;
        self.blockers_at(scene, world, object, &grasps)
    }

    /// The reachable grasps of `object` where it stands (remembered while it stays put).
    fn grasps_of(&mut self, scene: &Scene, object: &str) -> Option<Arc<[PlacedGrasp]>> {
        let o = scene.find(object)?;
        let (shape, pose) = (o.shape().clone(), *o.pose());
        Some(self.reachable(object, &shape, &pose))
    }

    /// [`GraspBlockers::blockers_of`] given the object's reachable grasps.
    fn blockers_at(
        &self,
        scene: &Scene,
        world: &CollisionWorld,
        object: &str,
        grasps: &[PlacedGrasp],
    ) -> Option<Vec<String>> {
        let id = scene.find(object)?.id();
        let base = *self.reach.base();
        let model = self.reach.model();
        let checker = RobotCollisionChecker::new(model, world, base).ignoring_objects([id]);
        let hand = Shape::Box {
            half_extents: nalgebra::Vector3::from(HAND_HALF_EXTENTS),
        };
        let mut best: Option<Vec<ObjectId>> = None;
        for grasp in grasps {
            let mut hit: Vec<ObjectId> = checker.scene_bodies_hit_by(&grasp.spheres);
            for back in APPROACH_OFFSETS {
                let palm = grasp.reach.tcp_pose
                    * nalgebra::Translation3::new(0.0, 0.0, HAND_CENTRE_Z - back);
                hit.extend(world.shape_contacts(&hand, &palm, &[id]));
            }
            hit.sort();
            hit.dedup();
            hit.retain(|b| scene.object(*b).is_some_and(|o| o.is_movable()));
            if best.as_ref().is_none_or(|b| hit.len() < b.len()) {
                let done = hit.is_empty();
                best = Some(hit);
                if done {
                    break;
                }
            }
        }
        let robot = base.translation.vector;
        let mut named: Vec<(f64, String)> = best?
            .iter()
            .filter_map(|b| scene.object(*b))
            .map(|o| {
                let distance = (o.pose().translation.vector - robot).xy().norm();
                (distance, o.name().to_string())
            })
            .collect();
        // Nearest the robot first: those come off the shelf first.
        named.sort_by(|a, b| a.0.total_cmp(&b.0).then_with(|| a.1.cmp(&b.1)));
        Some(named.into_iter().map(|(_, n)| n).collect())
    }

    /// The objects to offer the search as movable: `occluders` (most occluding first) and,
    /// before each of them and before `target`, what blocks its grasp, blockers of blockers
    /// up to a small depth; at most `max`, prerequisites before what they clear.
    pub fn obstructions(
        &mut self,
        scene: &Scene,
        target: &str,
        occluders: &[String],
        max: usize,
    ) -> Vec<String> {
        let world = CollisionWorld::new(scene);
        let mut roots: Vec<&str> = vec![target];
        roots.extend(occluders.iter().map(String::as_str));
        // The roots' blockers do not depend on one another: their grasps come from the cache
        // (filled here, in order) and their collision checks run in parallel. Deeper
        // blockers are found as the walk meets them.
        let grasps: Vec<(&str, Option<Arc<[PlacedGrasp]>>)> = roots
            .iter()
            .map(|&root| (root, self.grasps_of(scene, root)))
            .collect();
        let this = &*self;
        let mut known: HashMap<String, Option<Vec<String>>> = grasps
            .par_iter()
            .map(|(root, grasps)| {
                let blockers = grasps
                    .as_ref()
                    .and_then(|g| this.blockers_at(scene, &world, root, g));
                (root.to_string(), blockers)
            })
            .collect();
        let mut offered: Vec<String> = Vec::new();
        let mut visiting: Vec<String> = Vec::new();
        for root in roots {
            let mut walk = Walk {
                scene,
                world: &world,
                target,
                visiting: &mut visiting,
                offered: &mut offered,
                known: &mut known,
            };
            self.visit(&mut walk, root, 0);
        }
        offered.truncate(max);
        offered
    }

    fn visit(&mut self, walk: &mut Walk<'_>, object: &str, depth: usize) {
        if walk.offered.iter().any(|o| o == object) || walk.visiting.iter().any(|o| o == object) {
            return;
        }
        walk.visiting.push(object.to_string());
        if depth < MAX_DEPTH {
            let blockers = match walk.known.get(object) {
                Some(known) => known.clone(),
                None => {
                    let found = self.blockers_of(walk.scene, walk.world, object);
                    walk.known.insert(object.to_string(), found.clone());
                    found
                }
            };
            for b in blockers.into_iter().flatten() {
                self.visit(walk, &b, depth + 1);
            }
        }
        walk.visiting.pop();
        if object != walk.target && !walk.offered.iter().any(|o| o == object) {
            walk.offered.push(object.to_string());
        }
    }
}

/// Where the walk over blockers of blockers stands: the objects on the current path, those
/// offered so far, and the blockers found so far in this scene.
struct Walk<'w> {
    scene: &'w Scene,
    world: &'w CollisionWorld,
    target: &'w str,
    visiting: &'w mut Vec<String>,
    offered: &'w mut Vec<String>,
    known: &'w mut HashMap<String, Option<Vec<String>>>,
}
