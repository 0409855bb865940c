//! An object carried by the robot during a motion, and its sphere cover for the cost kernels.

use nalgebra::{Point3, Vector3};

use crate::geometry::collision::{AttachedObject, signed_distance_local};
use crate::geometry::{ObjectId, Pose, Shape};
use crate::robot::LinkId;

/// Largest number of cover cells along one axis of a held shape.
const MAX_CELLS_PER_AXIS: usize = 4;

/// A grasped object: `shape` rigidly attached to `link` at `grasp` (the object's pose in the
/// link frame). Dense validation checks the exact shape; the optimiser sees a sphere cover.
#[derive(Clone, Debug)]
pub struct HeldObject {
    shape: Shape,
    link: LinkId,
    grasp: Pose,
    ignore_objects: Vec<ObjectId>,
    ignore_links: Vec<LinkId>,
    touching: Vec<ObjectId>,
    touch_depth: f64,
}

impl HeldObject {
    /// `shape` held by `link` with the object at `grasp` in the link frame.
    pub fn new(shape: Shape, link: LinkId, grasp: Pose) -> Self {
        Self {
            shape,
            link,
            grasp,
            ignore_objects: Vec::new(),
            ignore_links: vec![link],
            touching: Vec::new(),
            touch_depth: 0.0,
        }
    }

    /// Scene bodies it may rest against, penetrating them at most `depth` anywhere along the
    /// motion (its support when it is picked up or put down): unlike ignored bodies, it
    /// cannot be dragged through them.
    pub fn touching(mut self, objects: impl IntoIterator<Item = ObjectId>, depth: f64) -> Self {
        self.touching.extend(objects);
        self.touch_depth = depth.max(0.0);
        self
    }

    /// Scene bodies it may touch (itself while still in the scene, its support surface).
    pub fn ignoring_objects(mut self, objects: impl IntoIterator<Item = ObjectId>) -> Self {
        self.ignore_objects.extend(objects);
        self
    }

    /// Robot links it may touch besides the holding link (the fingers).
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

    /// The object's pose in the holding link's frame.
    pub fn grasp(&self) -> &Pose {
        &self.grasp
    }

    /// Scene bodies it may touch.
    pub fn ignored_objects(&self) -> &[ObjectId] {
        &self.ignore_objects
    }

    /// Links it may touch (the holding link first).
    pub fn ignored_links(&self) -> &[LinkId] {
        &self.ignore_links
    }

    /// The exact attachment for collision checking.
    pub fn attached_object(&self) -> AttachedObject {
        AttachedObject::new(self.shape.clone(), self.link, self.grasp)
            .ignoring_objects(self.ignore_objects.iter().copied())
            .ignoring_links(self.ignore_links.iter().copied())
            .touching(self.touching.iter().copied(), self.touch_depth)
    }

    /// Spheres (centre in the holding link's frame, radius) whose union contains the shape.
    pub fn sphere_cover(&self) -> Vec<(Point3<f64>, f64)> {
        cover_with_spheres(&self.shape, 0.03)
            .into_iter()
            .map(|(c, r)| (self.grasp * c, r))
            .collect()
    }
}

/// Spheres whose union contains `shape` (in its local frame): the shape's box is cut into
/// near-cubic cells of side about `cell` (at most four per axis), and every cell that
/// touches the shape gets the ball through its corners.
///
/// Why it covers: a point of the shape lies in some cell; that cell's centre is within half a
/// diagonal of the point, so the centre's signed distance is at most the ball radius and the
/// cell is kept, and the ball contains the whole cell.
pub fn cover_with_spheres(shape: &Shape, cell: f64) -> Vec<(Point3<f64>, f64)> {
    let aabb = shape.local_aabb();
    let extent: Vector3<f64> = aabb.maxs - aabb.mins;
    let cell = if cell.is_finite() && cell > 0.0 {
        cell
    } else {
        extent.max().max(1e-6)
    };
    let counts = extent.map(|e| ((e / cell).ceil() as usize).clamp(1, MAX_CELLS_PER_AXIS));
    let size = Vector3::new(
        extent.x / counts.x as f64,
        extent.y / counts.y as f64,
        extent.z / counts.z as f64,
    );
    let radius = 0.5 * size.norm();
    let mut spheres = Vec::new();
    for i in 0..counts.x {
        for j in 0..counts.y {
            for k in 0..counts.z {
                let centre = aabb.mins
                    + Vector3::new(
                        (i as f64 + 0.5) * size.x,
                        (j as f64 + 0.5) * size.y,
                        (k as f64 + 0.5) * size.z,
                    );
                if signed_distance_local(shape, &centre).0 <= radius {
                    spheres.push((centre, radius));
                }
            }
        }
    }
    spheres
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn cover_contains_every_point_of_the_shape() {
        let shapes = [
            Shape::cuboid(0.05, 0.08, 0.15),
            Shape::cylinder(0.066, 0.1),
            Shape::Sphere { radius: 0.04 },
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for shape in &shapes {
            let cover = cover_with_spheres(shape, 0.03);
            assert!(!cover.is_empty() && cover.len() <= 64);
            let aabb = shape.local_aabb();
            let mut inside = 0;
            while inside < 500 {
                let p = Point3::new(
                    rng.random_range(aabb.mins.x..aabb.maxs.x),
                    rng.random_range(aabb.mins.y..aabb.maxs.y),
                    rng.random_range(aabb.mins.z..aabb.maxs.z),
                );
                if signed_distance_local(shape, &p).0 > 0.0 {
                    continue;
                }
                inside += 1;
                assert!(
                    cover.iter().any(|(c, r)| (p - c).norm() <= r + 1e-12),
                    "{shape:?}: {p} uncovered"
                );
            }
        }
    }
}
