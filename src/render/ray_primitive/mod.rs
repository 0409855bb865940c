//! Closed-form ray intersections with the convex primitives the renderer draws.
//!
//! Every kernel works in the primitive's local frame, in `f32`, on an unnormalised ray
//! `o + t d`, and returns the parameter interval in which the ray is inside the solid. All
//! primitives are convex, so that interval is the whole story: the visible surface is its
//! entry, or its exit when the entry lies behind the near plane (camera inside the solid).
//! The kernels avoid data-dependent branches where they can (min/max instead of `if`) so the
//! compiler can vectorise loops over pixels.

mod ray_box;
mod ray_capsule;
mod ray_convex;
mod ray_cylinder;
mod ray_sphere;

pub use ray_box::{box_normal, ray_box};
pub use ray_capsule::{capsule_normal, ray_capsule};
pub use ray_convex::{ConvexPlanes, Plane, convex_normal, ray_convex};
pub use ray_cylinder::{cylinder_normal, ray_cylinder};
pub use ray_sphere::{ray_sphere, sphere_normal};

/// Parameter interval `[enter, exit]` in which a ray is inside a convex solid; empty when
/// `enter > exit` (or either bound is NaN).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayInterval {
    /// Parameter where the ray enters the solid (may be negative: origin inside).
    pub enter: f32,
    /// Parameter where the ray leaves the solid.
    pub exit: f32,
}

impl RayInterval {
    /// The interval of a ray that misses.
    pub const EMPTY: Self = Self {
        enter: f32::INFINITY,
        exit: f32::NEG_INFINITY,
    };

    /// Whether the ray misses the solid.
    #[inline]
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x >= 0)` also rejects NaN, on purpose
    pub fn is_empty(&self) -> bool {
        // Written so that NaN bounds count as a miss.
        !(self.enter <= self.exit)
    }

    /// The first surface crossing at or beyond `near`: the entry when it is not clipped,
    /// otherwise the exit; `f32::INFINITY` when neither exists.
    #[inline]
    pub fn first_hit(&self, near: f32) -> f32 {
        if self.is_empty() {
            f32::INFINITY
        } else if self.enter >= near {
            self.enter
        } else if self.exit >= near {
            self.exit
        } else {
            f32::INFINITY
        }
    }

    /// Intersection of two intervals (a ray inside both solids).
    #[inline]
    pub fn intersect(self, other: Self) -> Self {
        Self {
            enter: self.enter.max(other.enter),
            exit: self.exit.min(other.exit),
        }
    }

    /// Smallest interval holding both; exact for pieces whose union is convex.
    #[inline]
    pub fn hull(self, other: Self) -> Self {
        match (self.is_empty(), other.is_empty()) {
            (true, _) => other,
            (_, true) => self,
            _ => Self {
                enter: self.enter.min(other.enter),
                exit: self.exit.max(other.exit),
            },
        }
    }
}

/// Small `f32` 3-vector helpers kept local so kernels stay plain scalar code.
pub type Vec3f = nalgebra::Vector3<f32>;
