//! The scene's bodies as parry shapes, for the exact queries the sphere-based collision world
//! does not answer: penetration depth of a held object and line-of-sight rays.

use nalgebra::{Point3, Vector3};
use parry3d::query::Ray;

use crate::geometry::convert::{self, ParryShape};
use crate::geometry::{Aabb, ObjectId, Pose, Scene, Shape};

/// One scene body.
#[derive(Clone, Debug)]
pub(crate) struct ScenePrimitive {
    pub(crate) id: ObjectId,
    pub(crate) name: String,
    shape: Shape,
    parry: ParryShape,
    pose: Pose,
    aabb: Aabb,
}

/// Every body of a scene, kept in step with the executor's scene.
#[derive(Clone, Debug, Default)]
pub(crate) struct ScenePrimitives {
    items: Vec<ScenePrimitive>,
}

impl ScenePrimitives {
    /// Every object of `scene`, fixtures included.
    pub(crate) fn new(scene: &Scene) -> Self {
        Self {
            items: scene
                .objects()
                .map(|o| ScenePrimitive {
                    id: o.id(),
                    name: o.name().to_owned(),
                    shape: o.shape().clone(),
                    parry: convert::shape_to_parry(o.shape()),
                    pose: *o.pose(),
                    aabb: o.aabb(),
                })
                .collect(),
        }
    }

    /// Moves one body.
    pub(crate) fn set_pose(&mut self, id: ObjectId, pose: Pose) {
        if let Some(item) = self.items.iter_mut().find(|i| i.id == id) {
            item.pose = pose;
            item.aabb = item.shape.aabb(&pose);
        }
    }

    /// The name of a body.
    pub(crate) fn name(&self, id: ObjectId) -> &str {
        self.items
            .iter()
            .find(|i| i.id == id)
            .map_or("?", |i| i.name.as_str())
    }

    /// Bodies (not in `ignore`) that `shape` at `pose` penetrates deeper than `tolerance`,
    /// with the depth.
    pub(crate) fn penetrations(
        &self,
        shape: &Shape,
        parry: &ParryShape,
        pose: &Pose,
        ignore: &[ObjectId],
        tolerance: f64,
    ) -> Vec<(ObjectId, f64)> {
        let aabb = shape.aabb(pose);
        let parry_pose = parry.world_pose(pose);
        let mut hits = Vec::new();
        for item in &self.items {
            if ignore.contains(&item.id) || !item.aabb.intersects(&aabb) {
                continue;
            }
            let body_pose = item.parry.world_pose(&item.pose);
            let contact = parry3d::query::contact(
                &parry_pose,
                &*parry.shape,
                &body_pose,
                &*item.parry.shape,
                0.0,
            );
            if let Ok(Some(contact)) = contact {
                let depth = -f64::from(contact.dist);
                if depth > tolerance {
                    hits.push((item.id, depth));
                }
            }
        }
        hits
    }

    /// Distance along the ray `origin + t·direction` (unit `direction`) at which it enters
    /// body `id`; 0 when the origin is inside it.
    pub(crate) fn ray_entry(
        &self,
        id: ObjectId,
        origin: &Point3<f64>,
        direction: &Vector3<f64>,
        max_distance: f64,
    ) -> Option<f64> {
        let item = self.items.iter().find(|i| i.id == id)?;
        cast(item, origin, direction, max_distance)
    }

    /// The nearest body other than `skip` that the ray meets before `max_distance`, and where.
    pub(crate) fn first_hit(
        &self,
        origin: &Point3<f64>,
        direction: &Vector3<f64>,
        max_distance: f64,
        skip: ObjectId,
    ) -> Option<(ObjectId, f64)> {
        self.items
            .iter()
            .filter(|i| i.id != skip)
            .filter_map(|i| cast(i, origin, direction, max_distance).map(|t| (i.id, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

fn cast(
    item: &ScenePrimitive,
    origin: &Point3<f64>,
    direction: &Vector3<f64>,
    max_distance: f64,
) -> Option<f64> {
    let ray = Ray::new(
        convert::point_to_parry(origin),
        convert::vector_to_parry(direction),
    );
    let pose = item.parry.world_pose(&item.pose);
    item.parry
        .shape
        .cast_ray(&pose, &ray, max_distance as f32, true)
        .map(f64::from)
}
