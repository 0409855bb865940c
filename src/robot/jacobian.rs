//! Geometric Jacobians (6 × n, base/world frame; rows: linear velocity, then angular).

use nalgebra::{Isometry3, Matrix6xX, Vector3};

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
    #[inline]
    pub(crate) fn pose_and_jacobian_into(
        &self,
        q: &[f64],
        jacobian: &mut Matrix6xX<f64>,
    ) -> Isometry3<f64> {
        jacobian.fill(0.0);
        let mut frame = Isometry3::identity();
        // First pass: joint axes and positions in the base frame; the columns need the tip
        // position, so lever arms are completed once it is known.
        for joint in self.joints() {
            frame *= joint.origin;
            let axis: Vector3<f64> = frame.rotation * joint.axis.into_inner();
            let origin = frame.translation.vector;
            let mut column = jacobian.column_mut(joint.variable);
            match joint.kind {
                ChainJointKind::Rotate => {
                    // Store -axis × origin now; adding axis × tip later gives axis × (tip - origin).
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
