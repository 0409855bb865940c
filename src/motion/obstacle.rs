//! Scene bodies as signed-distance fields for the cost kernels: closed-form distances and
//! unit gradients for every primitive, in the kernel's precision.
//!
//! These mirror `geometry::collision::point_distance` (which is `f64` and tied to the exact
//! checker); convex meshes use the largest face-plane distance, exact inside and a lower bound
//! outside, so the optimiser errs towards clearance and never needs a projection.

use super::real::Real;
use super::vector::{M3, V3};
use crate::geometry::{ObjectId, Pose, Scene, Shape};

/// The local-frame shape of an obstacle.
#[derive(Clone, Debug, PartialEq)]
pub enum ObstacleShape<T> {
    /// Box with half side lengths.
    Box {
        /// Half extents along local x, y, z.
        half_extents: V3<T>,
    },
    /// Ball.
    Sphere {
        /// Radius.
        radius: T,
    },
    /// Capsule along local z.
    Capsule {
        /// Radius.
        radius: T,
        /// Half length of the core segment.
        half_height: T,
    },
    /// Solid cylinder along local z.
    Cylinder {
        /// Radius.
        radius: T,
        /// Half of the length.
        half_height: T,
    },
    /// A convex polytope as outward face planes `n·p ≤ offset`.
    Planes {
        /// Unit outward normals.
        normals: Vec<V3<T>>,
        /// Plane offsets.
        offsets: Vec<T>,
    },
    /// Everything below the local plane z = 0 (a floor).
    HalfSpace,
}

/// One obstacle placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle<T> {
    /// The scene object it stands for (`None` for synthetic bodies such as a floor).
    pub object: Option<ObjectId>,
    /// Local → world rotation.
    rotation: M3<T>,
    /// Local → world translation.
    translation: V3<T>,
    /// World box (infinite sides for a half-space).
    aabb_min: V3<T>,
    aabb_max: V3<T>,
    shape: ObstacleShape<T>,
}

impl<T: Real> Obstacle<T> {
    /// A scene shape at `pose`.
    pub fn new(object: Option<ObjectId>, shape: &Shape, pose: &Pose) -> Self {
        let aabb = shape.aabb(pose);
        let shape = match shape {
            Shape::Box { half_extents } => ObstacleShape::Box {
                half_extents: V3::of(half_extents),
            },
            Shape::Sphere { radius } => ObstacleShape::Sphere {
                radius: T::of(*radius),
            },
            Shape::Capsule {
                radius,
                half_height,
            } => ObstacleShape::Capsule {
                radius: T::of(*radius),
                half_height: T::of(*half_height),
            },
            Shape::Cylinder {
                radius,
                half_height,
            } => ObstacleShape::Cylinder {
                radius: T::of(*radius),
                half_height: T::of(*half_height),
            },
            Shape::ConvexMesh(mesh) => ObstacleShape::Planes {
                normals: mesh.planes().iter().map(|(n, _)| V3::of(n)).collect(),
                offsets: mesh.planes().iter().map(|(_, o)| T::of(*o)).collect(),
            },
        };
        Self {
            object,
            rotation: M3::of(pose.rotation.to_rotation_matrix().matrix()),
            translation: V3::of(&pose.translation.vector),
            aabb_min: V3::of_point(&aabb.mins),
            aabb_max: V3::of_point(&aabb.maxs),
            shape,
        }
    }

    /// The horizontal floor `z ≤ height`.
    pub fn floor(height: f64) -> Self {
        let inf = T::of(f64::INFINITY);
        Self {
            object: None,
            rotation: M3::identity(),
            translation: V3::new(T::ZERO, T::ZERO, T::of(height)),
            aabb_min: V3::new(-inf, -inf, -inf),
            aabb_max: V3::new(inf, inf, T::of(height)),
            shape: ObstacleShape::HalfSpace,
        }
    }

    /// The local-frame shape.
    pub fn shape(&self) -> &ObstacleShape<T> {
        &self.shape
    }

    /// Lower and upper corners of the world box.
    pub fn aabb(&self) -> (V3<T>, V3<T>) {
        (self.aabb_min, self.aabb_max)
    }

    /// A world point in the obstacle's local frame.
    #[inline(always)]
    pub fn to_local(&self, p: V3<T>) -> V3<T> {
        self.rotation.tr_mul_vec(p - self.translation)
    }

    /// A local direction in the world frame.
    #[inline(always)]
    pub fn to_world(&self, v: V3<T>) -> V3<T> {
        self.rotation.mul_vec(v)
    }

    /// Squared distance from a world point to the obstacle's world box (0 inside).
    #[inline(always)]
    pub fn aabb_distance_squared(&self, p: V3<T>) -> T {
        let gap = |lo: T, hi: T, v: T| (lo - v).max(v - hi).max(T::ZERO);
        let dx = gap(self.aabb_min.x, self.aabb_max.x, p.x);
        let dy = gap(self.aabb_min.y, self.aabb_max.y, p.y);
        let dz = gap(self.aabb_min.z, self.aabb_max.z, p.z);
        dx * dx + dy * dy + dz * dz
    }

    /// Signed distance (negative inside) from a world point and its unit world gradient.
    #[inline(always)]
    pub fn signed_distance(&self, p: V3<T>) -> (T, V3<T>) {
        let local = self.rotation.tr_mul_vec(p - self.translation);
        let (d, g) = local_distance(&self.shape, local);
        (d, self.rotation.mul_vec(g))
    }
}

/// Length and direction of `v` (+z for a zero vector).
#[inline(always)]
pub(crate) fn unit_or_z<T: Real>(v: V3<T>) -> (T, V3<T>) {
    let n = v.norm();
    if n > T::of(1e-12) {
        (n, v * (T::ONE / n))
    } else {
        (T::ZERO, V3::new(T::ZERO, T::ZERO, T::ONE))
    }
}

#[inline(always)]
pub(crate) fn local_distance<T: Real>(shape: &ObstacleShape<T>, p: V3<T>) -> (T, V3<T>) {
    match shape {
        ObstacleShape::Box { half_extents } => box_distance(*half_extents, p),
        ObstacleShape::Sphere { radius } => {
            let (d, g) = unit_or_z(p);
            (d - *radius, g)
        }
        ObstacleShape::Capsule {
            radius,
            half_height,
        } => {
            let core = V3::new(T::ZERO, T::ZERO, p.z.max(-*half_height).min(*half_height));
            let (d, g) = unit_or_z(p - core);
            (d - *radius, g)
        }
        ObstacleShape::Cylinder {
            radius,
            half_height,
        } => cylinder_distance(*radius, *half_height, p),
        ObstacleShape::Planes { normals, offsets } => {
            let mut best = T::of(f64::NEG_INFINITY);
            let mut normal = V3::new(T::ZERO, T::ZERO, T::ONE);
            for (n, o) in normals.iter().zip(offsets) {
                let s = n.dot(p) - *o;
                if s > best {
                    best = s;
                    normal = *n;
                }
            }
            (best, normal)
        }
        ObstacleShape::HalfSpace => (p.z, V3::new(T::ZERO, T::ZERO, T::ONE)),
    }
}

#[inline(always)]
pub(crate) fn box_distance<T: Real>(he: V3<T>, p: V3<T>) -> (T, V3<T>) {
    let a = p.abs();
    let q = a - he;
    let outside = V3::new(q.x.max(T::ZERO), q.y.max(T::ZERO), q.z.max(T::ZERO));
    let n2 = outside.norm_squared();
    if n2 > T::ZERO {
        let n = n2.sqrt();
        let inv = T::ONE / n;
        let g = V3::new(
            outside.x.copysign(p.x),
            outside.y.copysign(p.y),
            outside.z.copysign(p.z),
        ) * inv;
        return (n, g);
    }
    // Inside: the nearest face is the one with the largest (least negative) q.
    if q.x >= q.y && q.x >= q.z {
        (q.x, V3::new(T::ONE.copysign(p.x), T::ZERO, T::ZERO))
    } else if q.y >= q.z {
        (q.y, V3::new(T::ZERO, T::ONE.copysign(p.y), T::ZERO))
    } else {
        (q.z, V3::new(T::ZERO, T::ZERO, T::ONE.copysign(p.z)))
    }
}

#[inline(always)]
pub(crate) fn cylinder_distance<T: Real>(radius: T, half_height: T, p: V3<T>) -> (T, V3<T>) {
    let rho = (p.x * p.x + p.y * p.y).sqrt();
    let radial = if rho > T::of(1e-12) {
        V3::new(p.x / rho, p.y / rho, T::ZERO)
    } else {
        V3::new(T::ONE, T::ZERO, T::ZERO)
    };
    let axial = V3::new(T::ZERO, T::ZERO, T::ONE.copysign(p.z));
    let dr = rho - radius;
    let dz = p.z.abs() - half_height;
    if dr <= T::ZERO && dz <= T::ZERO {
        return if dr > dz { (dr, radial) } else { (dz, axial) };
    }
    let a = dr.max(T::ZERO);
    let b = dz.max(T::ZERO);
    let d = (a * a + b * b).sqrt();
    (d, (radial * a + axial * b) * (T::ONE / d))
}

/// The obstacles of one scene, in scene id order, optionally with a floor.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObstacleSet<T> {
    obstacles: Vec<Obstacle<T>>,
}

impl<T: Real> ObstacleSet<T> {
    /// Every object of the scene (fixture parts included).
    pub fn from_scene(scene: &Scene) -> Self {
        Self {
            obstacles: scene
                .objects()
                .map(|o| Obstacle::new(Some(o.id()), o.shape(), o.pose()))
                .collect(),
        }
    }

    /// Adds an obstacle.
    pub fn push(&mut self, obstacle: Obstacle<T>) {
        self.obstacles.push(obstacle);
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// All obstacles.
    pub fn as_slice(&self) -> &[Obstacle<T>] {
        &self.obstacles
    }

    /// The obstacle at `index`.
    pub fn get(&self, index: usize) -> Option<&Obstacle<T>> {
        self.obstacles.get(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::collision::signed_distance_local;
    use crate::geometry::pose::pose_from_position_rpy;
    use nalgebra::Point3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn matches_the_exact_geometry_distances() {
        let shapes = [
            Shape::cuboid(0.3, 0.2, 0.1),
            Shape::cylinder(0.1, 0.3),
            Shape::Sphere { radius: 0.07 },
            Shape::Capsule {
                radius: 0.05,
                half_height: 0.1,
            },
        ];
        let pose = pose_from_position_rpy([0.4, -0.2, 0.6], [0.3, -0.7, 1.1]);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for shape in &shapes {
            let obstacle = Obstacle::<f64>::new(None, shape, &pose);
            for _ in 0..200 {
                let p = Point3::new(
                    rng.random_range(0.0..0.8),
                    rng.random_range(-0.6..0.2),
                    rng.random_range(0.2..1.0),
                );
                let local = pose.inverse_transform_point(&p);
                let (d_ref, g_ref) = signed_distance_local(shape, &local);
                let (d, g) = obstacle.signed_distance(V3::of_point(&p));
                assert!(
                    (d - d_ref).abs() < 1e-12,
                    "{shape:?} at {p}: {d} vs {d_ref}"
                );
                assert!((g.to_vector() - pose.rotation * g_ref).norm() < 1e-9);
                let box_gap = obstacle.aabb_distance_squared(V3::of_point(&p)).sqrt();
                assert!(
                    box_gap <= d.max(0.0) + 1e-9,
                    "the box bound must not exceed d"
                );
            }
        }
    }

    #[test]
    fn floor_distance_is_height() {
        let floor = Obstacle::<f32>::floor(0.1);
        let (d, g) = floor.signed_distance(V3::new(3.0, -2.0, 0.35));
        assert!((d - 0.25).abs() < 1e-6 && g == V3::new(0.0, 0.0, 1.0));
        assert_eq!(floor.aabb_distance_squared(V3::new(5.0, 5.0, 0.0)), 0.0);
    }
}
