//! Geometric Jacobians (6 × n, base/world frame; rows: linear velocity, then angular).

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::chain::{ChainJointKind, KinematicChain};
use super::error::KinematicsError;
use super::model::{LinkId, RobotModel};

impl KinematicChain {
    /// Tip pose and geometric Jacobian of the tip origin, both in the base frame.
    pub fn pose_and_jacobian(
        &self,
        q: &[f64],
    ) -> Result<(Isometry3<f64>, Matrix6xX<f64>), KinematicsError> {
        self.check(q)?;
        let mut jacobian = Matrix6xX::zeros(self.dof());
        let pose = self.pose_and_jacobian_into(q, &mut jacobian);
        Ok((pose, jacobian))
    }

    /// Fills `jacobian` (must be 6 × `dof()`) and returns the tip pose; `q` must be checked.
    ///
    /// The frame is carried as a rotation matrix and a translation: this runs once per IK
    /// iteration, and composing quaternions cost three times as much.
    #[inline]
    pub(crate) fn pose_and_jacobian_into(
        &self,
        q: &[f64],
        jacobian: &mut Matrix6xX<f64>,
    ) -> Isometry3<f64> {
        let columns = jacobian.as_mut_slice();
        columns.fill(0.0);
        let mut r = Matrix3::identity();
        let mut t = Vector3::zeros();
        // First pass: joint axes and positions in the base frame; the columns need the tip
        // position, so lever arms are completed once it is known.
        for (joint, fixed) in self.joints().iter().zip(&self.frames) {
            t += r * fixed.translation;
            r *= fixed.rotation;
            let axis = if fixed.z_axis {
                r.column(2).into_owned()
            } else {
                r * fixed.axis
            };
            let Some(column) = columns.get_mut(6 * joint.variable..6 * joint.variable + 6) else {
                continue;
            };
            let m = joint.multiplier;
            let x = m * q[joint.variable] + joint.offset;
            match joint.kind {
                ChainJointKind::Rotate => {
                    // Store -axis × origin now; adding axis × tip later gives axis × (tip - origin).
                    let partial = -axis.cross(&t);
                    for k in 0..3 {
                        column[k] += m * partial[k];
                        column[k + 3] += m * axis[k];
                    }
                    let (s, c) = x.sin_cos();
                    if fixed.z_axis {
                        let (c0, c1) = (r.column(0).into_owned(), r.column(1).into_owned());
                        r.set_column(0, &(c0 * c + c1 * s));
                        r.set_column(1, &(c1 * c - c0 * s));
                    } else {
                        r *= rotation_about(&fixed.axis, s, c);
                    }
                }
                ChainJointKind::Slide => {
                    for k in 0..3 {
                        column[k] += m * axis[k];
                    }
                    t += axis * x;
                }
            }
        }
        let tip_t = t + r * self.tip_frame.translation;
        let tip_r = r * self.tip_frame.rotation;
        for column in columns.chunks_exact_mut(6) {
            let w = Vector3::new(column[3], column[4], column[5]);
            let lever = w.cross(&tip_t);
            for k in 0..3 {
                column[k] += lever[k];
            }
        }
        Isometry3::from_parts(
            Translation3::from(tip_t),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(tip_r)),
        )
    }

    /// [`KinematicChain::pose_and_jacobian_into`] composed from the joints' isometries: the
    /// reference the matrix version is tested against.
    #[cfg(test)]
    pub(crate) fn pose_and_jacobian_reference(
        &self,
        q: &[f64],
        jacobian: &mut Matrix6xX<f64>,
    ) -> Isometry3<f64> {
        jacobian.fill(0.0);
        let mut frame = Isometry3::identity();
        for joint in self.joints() {
            frame *= joint.origin;
            let axis: Vector3<f64> = frame.rotation * joint.axis.into_inner();
            let origin = frame.translation.vector;
            let mut column = jacobian.column_mut(joint.variable);
            match joint.kind {
                ChainJointKind::Rotate => {
                    let partial = -axis.cross(&origin);
                    for r in 0..3 {
                        column[r] += joint.multiplier * partial[r];
                        column[r + 3] += joint.multiplier * axis[r];
                    }
                }
                ChainJointKind::Slide => {
                    for r in 0..3 {
                        column[r] += joint.multiplier * axis[r];
                    }
                }
            }
            frame *= joint.motion(q[joint.variable]);
        }
        let tip = frame * self.tip_offset();
        let p = tip.translation.vector;
        for c in 0..self.dof() {
            let w = Vector3::new(jacobian[(3, c)], jacobian[(4, c)], jacobian[(5, c)]);
            let lever = w.cross(&p);
            for r in 0..3 {
                jacobian[(r, c)] += lever[r];
            }
        }
        tip
    }
}

/// The rotation by the angle whose sine and cosine are `s` and `c` about the unit `axis`
/// (Rodrigues' formula).
fn rotation_about(axis: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let v = 1.0 - c;
    Matrix3::new(
        c + x * x * v,
        x * y * v - z * s,
        x * z * v + y * s,
        y * x * v + z * s,
        c + y * y * v,
        y * z * v - x * s,
        z * x * v - y * s,
        z * y * v + x * s,
        c + z * z * v,
    )
}

impl RobotModel {
    /// Geometric Jacobian (6 × dof, root frame) of `link`'s origin for configuration `q`;
    /// columns of values that do not move the link are zero.
    pub fn jacobian(&self, q: &[f64], link: LinkId) -> Result<Matrix6xX<f64>, KinematicsError> {
        self.check_configuration(q)?;
        let chain = KinematicChain::new(self, self.root(), link)?;
        let q_chain = chain.extract(q)?;
        let (_, chain_jacobian) = chain.pose_and_jacobian(&q_chain)?;
        let mut full = Matrix6xX::zeros(self.dof());
        for (c, &v) in chain.variables().iter().enumerate() {
            full.set_column(v, &chain_jacobian.column(c));
        }
        Ok(full)
    }

    /// The chain from the root to `link`.
    pub fn chain_to(&self, link: LinkId) -> Result<KinematicChain, KinematicsError> {
        KinematicChain::new(self, self.root(), link)
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::robot::panda::PANDA_TCP_LINK;

    #[test]
    fn matrix_jacobian_matches_the_isometry_composition() {
        let model = RobotModel::panda();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // The arm to the tool point (revolute, z axes) and to a finger (a prismatic joint).
        for tip in [PANDA_TCP_LINK, "panda_leftfinger"] {
            let chain = model.chain_to(model.require_link(tip).unwrap()).unwrap();
            let (mut fast, mut slow) =
                (Matrix6xX::zeros(chain.dof()), Matrix6xX::zeros(chain.dof()));
            for _ in 0..200 {
                let q = chain
                    .extract(&model.random_configuration(&mut rng))
                    .unwrap();
                let a = chain.pose_and_jacobian_into(&q, &mut fast);
                let b = chain.pose_and_jacobian_reference(&q, &mut slow);
                assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
                assert!(a.rotation.angle_to(&b.rotation) < 1e-9, "{tip}");
                assert!(
                    (&fast - &slow).abs().max() < 1e-12,
                    "{tip}: {fast} vs {slow}"
                );
            }
        }
    }

    #[test]
    fn rodrigues_matches_the_axis_angle_quaternion() {
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let angle: f64 = 0.7;
        let (s, c) = angle.sin_cos();
        let expected = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), angle)
            .to_rotation_matrix()
            .into_inner();
        assert!((rotation_about(&axis, s, c) - expected).abs().max() < 1e-12);
    }
}
