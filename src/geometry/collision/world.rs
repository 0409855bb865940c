//! The collision world: the scene's bodies prepared for fast sphere and shape queries.

use nalgebra::{Matrix3, Point3, Vector3};
use parry3d::partitioning::{Bvh, BvhBuildStrategy};

use super::box_core::{BoxCore, has_exact_distance};
use super::point_distance::signed_distance_local;
use super::sphere::WorldSphere;
use crate::geometry::aabb::Aabb;
use crate::geometry::convert::{self, ParryShape};
use crate::geometry::error::SceneError;
use crate::geometry::object::ObjectId;
use crate::geometry::pose::Pose;
use crate::geometry::scene::Scene;
use crate::geometry::shape::Shape;
use parry3d::math::Pose as ParryPose;

/// Above this many bodies the broad phase walks parry's BVH instead of scanning boxes.
pub const BVH_THRESHOLD: usize = 48;

/// How candidate bodies are found for a query volume.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BroadPhase {
    /// Scan every body's box (fastest for the tens of bodies of a tabletop or shelf scene).
    Scan,
    /// Walk parry's bounding-volume hierarchy (for large scenes).
    Bvh,
}

/// One scene body with its pose cached in the forms the queries need.
#[derive(Clone, Debug)]
struct Body {
    id: ObjectId,
    shape: Shape,
    pose: Pose,
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
    aabb: Aabb,
    parry: ParryShape,
    is_fixture: bool,
}

impl Body {
    fn new(id: ObjectId, shape: Shape, pose: Pose, is_fixture: bool) -> Self {
        let parry = convert::shape_to_parry(&shape);
        let mut body = Self {
            id,
            aabb: shape.aabb(&pose),
            shape,
            pose,
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
            parry,
            is_fixture,
        };
        body.set_pose(pose);
        body
    }

    fn set_pose(&mut self, pose: Pose) {
        self.pose = pose;
        self.rotation = *pose.rotation.to_rotation_matrix().matrix();
        self.translation = pose.translation.vector;
        self.aabb = self.shape.aabb(&pose);
    }

    /// Signed distance from a world point and its world gradient.
    #[inline]
    fn point_distance(&self, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let local = Point3::from(self.rotation.tr_mul(&(p.coords - self.translation)));
        let (d, g) = signed_distance_local(&self.shape, &local);
        (d, self.rotation * g)
    }
}

/// A sphere touching or penetrating a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereContact {
    /// Index of the sphere in the query slice.
    pub sphere: usize,
    /// The body.
    pub object: ObjectId,
    /// Signed distance (negative: penetration depth).
    pub distance: f64,
}

/// Signed distance from a sphere to one body, with the gradient w.r.t. the sphere centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereDistance {
    /// Index of the sphere in the query slice.
    pub sphere: usize,
    /// The body.
    pub object: ObjectId,
    /// Surface-to-surface signed distance (negative inside).
    pub distance: f64,
    /// Unit gradient of `distance` w.r.t. the sphere centre (world frame).
    pub gradient: Vector3<f64>,
}

/// The scene's bodies in a form built once and queried many times; `Send + Sync`, so rayon
/// tasks can share one world by reference. Rebuild or [`CollisionWorld::set_pose`] after the
/// scene changes.
#[derive(Clone, Debug)]
pub struct CollisionWorld {
    bodies: Vec<Body>,
    /// `ObjectId::index()` → position in `bodies`.
    slot_of: Vec<Option<u32>>,
    broad_phase: BroadPhase,
    bvh: Option<Bvh>,
    margin: f64,
}

impl CollisionWorld {
    /// Prepares every object of the scene (fixtures included).
    pub fn new(scene: &Scene) -> Self {
        let mut world = Self {
            bodies: Vec::new(),
            slot_of: Vec::new(),
            broad_phase: BroadPhase::Scan,
            bvh: None,
            margin: 0.0,
        };
        world.rebuild(scene);
        world
    }

    /// Re-reads every object of the scene.
    pub fn rebuild(&mut self, scene: &Scene) {
        self.bodies = scene
            .objects()
            .map(|o| Body::new(o.id(), o.shape().clone(), *o.pose(), o.is_fixture()))
            .collect();
        self.slot_of = vec![None; scene.object_set().id_bound()];
        for (slot, body) in self.bodies.iter().enumerate() {
            if let Some(entry) = self.slot_of.get_mut(body.id.index()) {
                *entry = Some(slot as u32);
            }
        }
        let strategy = if self.bodies.len() > BVH_THRESHOLD {
            BroadPhase::Bvh
        } else {
            BroadPhase::Scan
        };
        self.set_broad_phase(strategy);
    }

    /// Chooses the broad phase (the default depends on the body count).
    pub fn set_broad_phase(&mut self, broad_phase: BroadPhase) {
        self.broad_phase = broad_phase;
        self.rebuild_bvh();
    }

    fn rebuild_bvh(&mut self) {
        self.bvh = (self.broad_phase == BroadPhase::Bvh).then(|| {
            Bvh::from_iter(
                BvhBuildStrategy::Binned,
                self.bodies.iter().enumerate().map(|(i, b)| {
                    // Loosened so f32 rounding never drops a touching candidate.
                    (i, convert::aabb_to_parry(&b.aabb.loosened(1e-4)))
                }),
            )
        });
    }

    /// Bodies closer than `margin` count as colliding (default 0: only penetration).
    pub fn set_margin(&mut self, margin: f64) {
        self.margin = margin;
    }

    /// The collision margin.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// Moves one body (keep it in step with `Scene::set_pose`).
    pub fn set_pose(&mut self, id: ObjectId, pose: Pose) -> Result<(), SceneError> {
        let slot = self.slot(id).ok_or(SceneError::UnknownObject(id))?;
        if let Some(body) = self.bodies.get_mut(slot) {
            body.set_pose(pose);
        }
        if self.bvh.is_some() {
            self.rebuild_bvh();
        }
        Ok(())
    }

    fn slot(&self, id: ObjectId) -> Option<usize> {
        self.slot_of
            .get(id.index())
            .copied()
            .flatten()
            .map(|s| s as usize)
    }

    /// World box of a body.
    pub fn aabb(&self, id: ObjectId) -> Option<Aabb> {
        self.slot(id)
            .and_then(|s| self.bodies.get(s))
            .map(|b| b.aabb)
    }

    /// Whether the body is part of a fixture.
    pub fn is_fixture(&self, id: ObjectId) -> bool {
        self.slot(id)
            .and_then(|s| self.bodies.get(s))
            .is_some_and(|b| b.is_fixture)
    }

    /// Calls `visit(slot)` for every body whose box lies within `reach` of `center` until it
    /// returns `true`; returns whether it did.
    #[inline]
    fn candidates_near(
        &self,
        center: &Point3<f64>,
        reach: f64,
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        match &self.bvh {
            Some(bvh) => {
                let query = convert::aabb_to_parry(&Aabb::from_center_half_extents(
                    *center,
                    Vector3::repeat(reach),
                ));
                for leaf in bvh.intersect_aabb(&query) {
                    if visit(leaf as usize) {
                        return true;
                    }
                }
                false
            }
            None => {
                let reach2 = reach * reach;
                for (slot, body) in self.bodies.iter().enumerate() {
                    if body.aabb.distance_squared_to_point(center) <= reach2 && visit(slot) {
                        return true;
                    }
                }
                false
            }
        }
    }

    /// Signed distance from a ball to one body and its gradient w.r.t. the ball's centre.
    pub fn sphere_distance(
        &self,
        center: &Point3<f64>,
        radius: f64,
        id: ObjectId,
    ) -> Option<(f64, Vector3<f64>)> {
        let body = self.slot(id).and_then(|s| self.bodies.get(s))?;
        let (d, g) = body.point_distance(center);
        Some((d - radius, g))
    }

    /// Whether a ball is within the margin of any body not in `ignore`.
    pub fn sphere_collides(&self, center: &Point3<f64>, radius: f64, ignore: &[ObjectId]) -> bool {
        let limit = self.margin;
        self.candidates_near(center, radius + limit.max(0.0), |slot| {
            let Some(body) = self.bodies.get(slot) else {
                return false;
            };
            !ignore.contains(&body.id) && body.point_distance(center).0 - radius < limit
        })
    }

    /// Whether any sphere collides with any body not in `ignore`.
    pub fn any_collision(&self, spheres: &[WorldSphere], ignore: &[ObjectId]) -> bool {
        let Some(near) = self.near_robot(spheres, ignore) else {
            return false;
        };
        spheres.iter().any(|s| {
            near.iter()
                .any(|&slot| self.bodies.get(slot).is_some_and(|b| self.touches(b, s)))
        })
    }

    /// [`CollisionWorld::any_collision`] for spheres grouped under bounding balls (each
    /// group's `members` index `spheres`; together the groups hold every sphere): a group's
    /// spheres are tested only against the bodies its ball comes within the margin of. The
    /// answer is the ungrouped one; grouping only skips tests that cannot succeed.
    pub fn any_collision_grouped(
        &self,
        spheres: &[WorldSphere],
        groups: &[SphereGroup<'_>],
        ignore: &[ObjectId],
    ) -> bool {
        let Some(near) = self.near_robot(spheres, ignore) else {
            return false;
        };
        groups.iter().any(|g| {
            near.iter().any(|&slot| {
                self.bodies
                    .get(slot)
                    .is_some_and(|b| self.group_touches(b, g, spheres))
            })
        })
    }

    /// Whether a member of `group` is within the margin of `body`, its ball first.
    fn group_touches(&self, body: &Body, group: &SphereGroup<'_>, spheres: &[WorldSphere]) -> bool {
        let limit = group.radius + self.margin.max(0.0);
        body.aabb.distance_squared_to_point(&group.center) <= limit * limit
            && group.members.iter().any(|&i| {
                spheres
                    .get(i as usize)
                    .is_some_and(|s| self.touches(body, s))
            })
    }

    /// The slots of the bodies not in `ignore` whose boxes meet a box around all `spheres`
    /// grown by the margin; `None` when there is none. Most bodies are far from the arm, so
    /// this box comes first.
    fn near_robot(
        &self,
        spheres: &[WorldSphere],
        ignore: &[ObjectId],
    ) -> Option<smallvec_like::Slots> {
        let reach = self.robot_box(spheres)?;
        let near: smallvec_like::Slots = self
            .bodies
            .iter()
            .enumerate()
            .filter(|(_, b)| b.aabb.intersects(&reach) && !ignore.contains(&b.id))
            .map(|(i, _)| i)
            .collect();
        (!near.is_empty()).then_some(near)
    }

    /// Whether `sphere` is within the margin of `body` (its box first, then the exact distance).
    fn touches(&self, body: &Body, sphere: &WorldSphere) -> bool {
        let reach = sphere.radius + self.margin.max(0.0);
        body.aabb.distance_squared_to_point(&sphere.center) <= reach * reach
            && body.point_distance(&sphere.center).0 - sphere.radius < self.margin
    }

    /// The bodies not in `ignore` that some sphere is within the margin of, each once, in
    /// body order: what [`CollisionWorld::colliding_pairs`] would name, without the pairs.
    /// A body is tested sphere by sphere only until one touches it.
    pub fn bodies_hit(&self, spheres: &[WorldSphere], ignore: &[ObjectId]) -> Vec<ObjectId> {
        let Some(reach) = self.robot_box(spheres) else {
            return Vec::new();
        };
        self.bodies
            .iter()
            .filter(|b| b.aabb.intersects(&reach) && !ignore.contains(&b.id))
            .filter(|b| spheres.iter().any(|s| self.touches(b, s)))
            .map(|b| b.id)
            .collect()
    }

    /// [`CollisionWorld::bodies_hit`] with `spheres` also gathered in `groups` (every sphere
    /// in some group, as [`CollisionWorld::any_collision_grouped`] takes them): a body is
    /// tested only against the members of groups whose balls come within the margin of its
    /// box. The same bodies, in the same order.
    pub fn bodies_hit_grouped(
        &self,
        spheres: &[WorldSphere],
        groups: &[SphereGroup<'_>],
        ignore: &[ObjectId],
    ) -> Vec<ObjectId> {
        let Some(near) = self.near_robot(spheres, ignore) else {
            return Vec::new();
        };
        near.iter()
            .filter_map(|&slot| self.bodies.get(slot))
            .filter(|b| groups.iter().any(|g| self.group_touches(b, g, spheres)))
            .map(|b| b.id)
            .collect()
    }

    fn robot_box(&self, spheres: &[WorldSphere]) -> Option<Aabb> {
        let grow = self.margin.max(0.0);
        spheres
            .iter()
            .map(|s| Aabb::from_center_half_extents(s.center, Vector3::repeat(s.radius + grow)))
            .reduce(|a, b| a.merged(&b))
    }

    /// Every (sphere, body) pair within the margin, appended to `out` (cleared first).
    pub fn colliding_pairs(
        &self,
        spheres: &[WorldSphere],
        ignore: &[ObjectId],
        out: &mut Vec<SphereContact>,
    ) {
        out.clear();
        let margin = self.margin;
        for (i, s) in spheres.iter().enumerate() {
            self.candidates_near(&s.center, s.radius + margin.max(0.0), |slot| {
                if let Some(body) = self.bodies.get(slot)
                    && !ignore.contains(&body.id)
                {
                    let d = body.point_distance(&s.center).0 - s.radius;
                    if d < margin {
                        out.push(SphereContact {
                            sphere: i,
                            object: body.id,
                            distance: d,
                        });
                    }
                }
                false
            });
        }
    }

    /// Every (sphere, body) pair with signed distance below `cutoff`, with gradients, appended
    /// to `out` (cleared first). Pairs beyond the cutoff contribute nothing to a hinge cost,
    /// so the broad phase skips them.
    pub fn signed_distances(
        &self,
        spheres: &[WorldSphere],
        cutoff: f64,
        ignore: &[ObjectId],
        out: &mut Vec<SphereDistance>,
    ) {
        out.clear();
        for (i, s) in spheres.iter().enumerate() {
            self.candidates_near(&s.center, s.radius + cutoff.max(0.0), |slot| {
                if let Some(body) = self.bodies.get(slot)
                    && !ignore.contains(&body.id)
                {
                    let (d, g) = body.point_distance(&s.center);
                    let d = d - s.radius;
                    if d < cutoff {
                        out.push(SphereDistance {
                            sphere: i,
                            object: body.id,
                            distance: d,
                            gradient: g,
                        });
                    }
                }
                false
            });
        }
    }

    /// For each sphere, the nearest body within `cutoff` (`None` when none is that close).
    pub fn closest_distances(
        &self,
        spheres: &[WorldSphere],
        cutoff: f64,
        ignore: &[ObjectId],
        out: &mut Vec<Option<SphereDistance>>,
    ) {
        out.clear();
        for (i, s) in spheres.iter().enumerate() {
            let mut best: Option<SphereDistance> = None;
            self.candidates_near(&s.center, s.radius + cutoff.max(0.0), |slot| {
                if let Some(body) = self.bodies.get(slot)
                    && !ignore.contains(&body.id)
                {
                    let (d, g) = body.point_distance(&s.center);
                    let d = d - s.radius;
                    if d < cutoff && best.is_none_or(|b| d < b.distance) {
                        best = Some(SphereDistance {
                            sphere: i,
                            object: body.id,
                            distance: d,
                            gradient: g,
                        });
                    }
                }
                false
            });
            out.push(best);
        }
    }

    /// Bodies (not in `ignore`) that a shape placed at `pose` intersects (or comes within the
    /// margin of). Exact for all shapes, through parry in single precision.
    pub fn shape_contacts(&self, shape: &Shape, pose: &Pose, ignore: &[ObjectId]) -> Vec<ObjectId> {
        let mut hits = Vec::new();
        self.shape_query(None, shape, pose, ignore, |id| {
            hits.push(id);
            false
        });
        hits
    }

    /// Whether a shape placed at `pose` collides with a body not in `ignore`.
    pub fn shape_collides(&self, shape: &Shape, pose: &Pose, ignore: &[ObjectId]) -> bool {
        self.shape_query(None, shape, pose, ignore, |_| true)
    }

    pub(crate) fn shape_collides_prepared(
        &self,
        parry: &ParryShape,
        shape: &Shape,
        pose: &Pose,
        ignore: &[ObjectId],
    ) -> bool {
        self.shape_query(Some(parry), shape, pose, ignore, |_| true)
    }

    /// Whether a shape placed at `pose` penetrates one of the bodies `only` deeper than
    /// `depth` (bodies it merely touches, or penetrates less, do not count).
    pub(crate) fn shape_penetrates_prepared(
        &self,
        parry: &ParryShape,
        shape: &Shape,
        pose: &Pose,
        only: &[ObjectId],
        depth: f64,
    ) -> bool {
        let aabb = shape.aabb(pose);
        let parry_pose = parry.world_pose(pose);
        only.iter().any(|id| {
            let Some(body) = self.slot(*id).and_then(|s| self.bodies.get(s)) else {
                return false;
            };
            if !body.aabb.intersects(&aabb) {
                return false;
            }
            let body_pose = body.parry.world_pose(&body.pose);
            parry3d::query::contact(
                &parry_pose,
                &*parry.shape,
                &body_pose,
                &*body.parry.shape,
                0.0,
            )
            .is_ok_and(|c| c.is_some_and(|c| -f64::from(c.dist) > depth))
        })
    }

    /// The bodies a shape at `pose` touches, reported to `hit` until it returns true. The
    /// shape's parry form is built (when not `prepared`) only for a body the quick box
    /// verdicts leave open.
    fn shape_query(
        &self,
        prepared: Option<&ParryShape>,
        shape: &Shape,
        pose: &Pose,
        ignore: &[ObjectId],
        mut hit: impl FnMut(ObjectId) -> bool,
    ) -> bool {
        let aabb = shape.aabb(pose).loosened(self.margin.max(0.0));
        let margin = self.margin as f32;
        // Set up when a first body passes its box test: most queries have none.
        let mut core: Option<Option<BoxCore>> = None;
        // Both set up when a first body is left open by the box verdicts.
        let mut built: Option<ParryShape> = None;
        let mut parry_pose: Option<ParryPose> = None;
        for body in &self.bodies {
            if ignore.contains(&body.id) || !body.aabb.intersects(&aabb) {
                continue;
            }
            let quick = core
                .get_or_insert_with(|| BoxCore::of(shape, pose))
                .as_ref()
                .filter(|_| has_exact_distance(&body.shape))
                .and_then(|core| core.verdict(self.margin, |p| body.point_distance(p).0));
            let touching = match quick {
                Some(verdict) => verdict,
                None => {
                    let parry: &ParryShape = match prepared {
                        Some(parry) => parry,
                        None => built.get_or_insert_with(|| convert::shape_to_parry(shape)),
                    };
                    let parry_pose = *parry_pose.get_or_insert_with(|| parry.world_pose(pose));
                    let body_pose = body.parry.world_pose(&body.pose);
                    if margin > 0.0 {
                        parry3d::query::distance(
                            &parry_pose,
                            &*parry.shape,
                            &body_pose,
                            &*body.parry.shape,
                        )
                        .is_ok_and(|d| d.distance < margin)
                    } else {
                        parry3d::query::intersection_test(
                            &parry_pose,
                            &*parry.shape,
                            &body_pose,
                            &*body.parry.shape,
                        )
                        .is_ok_and(|i| i.intersecting)
                    }
                }
            };
            if touching && hit(body.id) {
                return true;
            }
        }
        false
    }

    /// Approximate memory held by the world in bytes.
    pub fn memory_footprint(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.bodies.capacity() * std::mem::size_of::<Body>()
            + self.slot_of.capacity() * std::mem::size_of::<Option<u32>>()
            + self.bvh.as_ref().map_or(0, Bvh::heap_memory_size)
    }
}

/// Spheres (indices into a list) and a ball around them all.
#[derive(Debug, Clone, Copy)]
pub struct SphereGroup<'a> {
    /// Centre of the bounding ball.
    pub center: Point3<f64>,
    /// Its radius: no member reaches farther from the centre.
    pub radius: f64,
    /// The members' indices.
    pub members: &'a [u32],
}

/// A fixed-capacity list of body slots without heap allocation in the hot path.
mod smallvec_like {
    /// Up to 64 body slots inline; beyond that the rest spill to a vector.
    pub struct Slots {
        inline: [usize; 64],
        len: usize,
        spill: Vec<usize>,
    }

    impl FromIterator<usize> for Slots {
        fn from_iter<I: IntoIterator<Item = usize>>(iter: I) -> Self {
            let mut s = Slots {
                inline: [0; 64],
                len: 0,
                spill: Vec::new(),
            };
            for v in iter {
                if let Some(slot) = s.inline.get_mut(s.len) {
                    *slot = v;
                    s.len += 1;
                } else {
                    s.spill.push(v);
                }
            }
            s
        }
    }

    impl Slots {
        pub fn is_empty(&self) -> bool {
            self.len == 0
        }
        pub fn iter(&self) -> impl Iterator<Item = &usize> + '_ {
            self.inline[..self.len].iter().chain(self.spill.iter())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send_sync<T: Send + Sync>() {}

    #[test]
    fn world_is_send_and_sync() {
        assert_send_sync::<CollisionWorld>();
    }
}
