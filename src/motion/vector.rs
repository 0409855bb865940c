//! Minimal 3-vectors and 3×3 matrices over [`Real`], laid out as plain fields so the kernels
//! compile to straight-line arithmetic in either precision.

use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use nalgebra::{Matrix3, Point3, Vector3};

use super::real::Real;

/// A 3-vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3<T> {
    /// x component.
    pub x: T,
    /// y component.
    pub y: T,
    /// z component.
    pub z: T,
}

impl<T: Real> V3<T> {
    /// A vector from its components.
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        Self { x, y, z }
    }

    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(T::ZERO, T::ZERO, T::ZERO)
    }

    /// From an `f64` nalgebra vector.
    #[inline]
    pub fn of(v: &Vector3<f64>) -> Self {
        Self::new(T::of(v.x), T::of(v.y), T::of(v.z))
    }

    /// From an `f64` nalgebra point.
    #[inline]
    pub fn of_point(p: &Point3<f64>) -> Self {
        Self::new(T::of(p.x), T::of(p.y), T::of(p.z))
    }

    /// As an `f64` nalgebra vector.
    #[inline]
    pub fn to_vector(self) -> Vector3<f64> {
        Vector3::new(self.x.to_f64(), self.y.to_f64(), self.z.to_f64())
    }

    /// Dot product.
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Cross product.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    /// Squared length.
    #[inline(always)]
    pub fn norm_squared(self) -> T {
        self.dot(self)
    }

    /// Length.
    #[inline(always)]
    pub fn norm(self) -> T {
        self.norm_squared().sqrt()
    }

    /// Componentwise absolute value.
    #[inline(always)]
    pub fn abs(self) -> Self {
        Self::new(self.x.abs(), self.y.abs(), self.z.abs())
    }
}

impl<T: Real> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<T: Real> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<T: Real> Neg for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
}

impl<T: Real> Mul<T> for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: T) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
}

impl<T: Real> AddAssign for V3<T> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        self.x += o.x;
        self.y += o.y;
        self.z += o.z;
    }
}

impl<T: Real> SubAssign for V3<T> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        self.x -= o.x;
        self.y -= o.y;
        self.z -= o.z;
    }
}

/// A 3×3 matrix (rotations), row-major.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct M3<T> {
    /// Rows.
    pub r: [V3<T>; 3],
}

impl<T: Real> M3<T> {
    /// The identity.
    #[inline]
    pub fn identity() -> Self {
        Self {
            r: [
                V3::new(T::ONE, T::ZERO, T::ZERO),
                V3::new(T::ZERO, T::ONE, T::ZERO),
                V3::new(T::ZERO, T::ZERO, T::ONE),
            ],
        }
    }

    /// From an `f64` nalgebra matrix.
    pub fn of(m: &Matrix3<f64>) -> Self {
        let row = |i: usize| V3::new(T::of(m[(i, 0)]), T::of(m[(i, 1)]), T::of(m[(i, 2)]));
        Self {
            r: [row(0), row(1), row(2)],
        }
    }

    /// `self * v`.
    #[inline(always)]
    pub fn mul_vec(&self, v: V3<T>) -> V3<T> {
        V3::new(self.r[0].dot(v), self.r[1].dot(v), self.r[2].dot(v))
    }

    /// `selfᵀ * v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: V3<T>) -> V3<T> {
        self.r[0] * v.x + self.r[1] * v.y + self.r[2] * v.z
    }

    /// `self * o`.
    #[inline(always)]
    pub fn mul_mat(&self, o: &Self) -> Self {
        let row = |a: V3<T>| o.r[0] * a.x + o.r[1] * a.y + o.r[2] * a.z;
        Self {
            r: [row(self.r[0]), row(self.r[1]), row(self.r[2])],
        }
    }

    /// `self * Rz(θ)` from `cos θ` and `sin θ` (12 flops instead of a full product).
    #[inline(always)]
    pub fn mul_rot_z(&self, c: T, s: T) -> Self {
        let row = |r: V3<T>| V3::new(r.x * c + r.y * s, r.y * c - r.x * s, r.z);
        Self {
            r: [row(self.r[0]), row(self.r[1]), row(self.r[2])],
        }
    }

    /// Rotation by `angle` about the unit `axis` (Rodrigues).
    #[inline(always)]
    pub fn axis_angle(axis: V3<T>, angle: T) -> Self {
        let (s, c) = angle.sin_cos();
        let t = T::ONE - c;
        let V3 { x, y, z } = axis;
        Self {
            r: [
                V3::new(t * x * x + c, t * x * y - s * z, t * x * z + s * y),
                V3::new(t * x * y + s * z, t * y * y + c, t * y * z - s * x),
                V3::new(t * x * z - s * y, t * y * z + s * x, t * z * z + c),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    #[test]
    fn axis_angle_matches_nalgebra() {
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
        let ours = M3::<f64>::axis_angle(V3::of(&axis), 0.7);
        let theirs = M3::<f64>::of(Rotation3::from_axis_angle(&axis, 0.7).matrix());
        for (a, b) in ours.r.iter().zip(&theirs.r) {
            assert!((*a - *b).norm() < 1e-12);
        }
        let z = V3::new(0.0, 0.0, 1.0);
        let fast = theirs.mul_rot_z(0.4f64.cos(), 0.4f64.sin());
        let slow = theirs.mul_mat(&M3::axis_angle(z, 0.4));
        for (a, b) in fast.r.iter().zip(&slow.r) {
            assert!((*a - *b).norm() < 1e-12);
        }
        let v = V3::new(1.0, 2.0, 3.0);
        let back = ours.tr_mul_vec(ours.mul_vec(v));
        assert!((back - v).norm() < 1e-12);
    }
}
