//! The world a motion is planned in: the scene's bodies prepared for the exact checker and
//! for the cost kernels, the robot's base and an optional floor.

use super::obstacle::{Obstacle, ObstacleSet};
use super::real::Real;
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{ObjectId, Pose, Scene, Shape};

/// One scene body as the kernels need it.
#[derive(Clone, Debug)]
struct Body {
    id: ObjectId,
    name: String,
    shape: Shape,
    pose: Pose,
}

/// A scene prepared for motion planning. Rebuild it after objects move.
#[derive(Clone, Debug)]
pub struct MotionScene {
    world: CollisionWorld,
    bodies: Vec<Body>,
    base: Pose,
    floor: Option<f64>,
}

impl MotionScene {
    /// Every body of `scene` (fixture parts included), the robot at `scene.robot_base()`,
    /// no floor.
    pub fn new(scene: &Scene) -> Self {
        Self {
            world: CollisionWorld::new(scene),
            bodies: scene
                .objects()
                .map(|o| Body {
                    id: o.id(),
                    name: o.name().to_string(),
                    shape: o.shape().clone(),
                    pose: *o.pose(),
                })
                .collect(),
            base: *scene.robot_base(),
            floor: None,
        }
    }

    /// Adds a floor at height `z`: no sphere but the root link's may dip below it.
    pub fn with_floor(mut self, z: f64) -> Self {
        self.floor = Some(z);
        self
    }

    /// The exact collision world.
    pub fn collision_world(&self) -> &CollisionWorld {
        &self.world
    }

    /// The robot's base pose.
    pub fn base(&self) -> &Pose {
        &self.base
    }

    /// The floor height, if any.
    pub fn floor(&self) -> Option<f64> {
        self.floor
    }

    /// Number of scene bodies (the floor not counted).
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// Whether the scene has no body.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// The name of a scene object (its id when unknown).
    pub fn object_name(&self, id: ObjectId) -> String {
        self.bodies
            .iter()
            .find(|b| b.id == id)
            .map_or_else(|| id.to_string(), |b| b.name.clone())
    }

    /// The bodies (and the floor) as signed-distance obstacles in precision `T`.
    pub fn obstacles<T: Real>(&self) -> ObstacleSet<T> {
        let mut set = ObstacleSet::default();
        for body in &self.bodies {
            set.push(Obstacle::new(Some(body.id), &body.shape, &body.pose));
        }
        if let Some(z) = self.floor {
            set.push(Obstacle::floor(z));
        }
        set
    }
}
