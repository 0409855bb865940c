//! A serial kinematic chain from a base link to a tip link, with fixed joints folded
//! into the moving joints' origins so evaluation touches only the moving joints.

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::error::KinematicsError;
use super::model::{JointKind, LinkId, RobotModel};

/// Whether a chain joint rotates or slides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainJointKind {
    /// Revolute or continuous.
    Rotate,
    /// Prismatic.
    Slide,
}

/// One moving joint of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// Pose of the joint frame relative to the previous moving joint's moved frame (or the base).
    pub origin: Isometry3<f64>,
    /// Rotation or translation.
    pub kind: ChainJointKind,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Index into the chain's configuration (see [`KinematicChain::variables`]).
    pub variable: usize,
    /// Joint value = `multiplier * q[variable] + offset` (1 and 0 unless a mimic joint).
    pub multiplier: f64,
    /// See `multiplier`.
    pub offset: f64,
}

/// The moving joints between two links, ready for FK, Jacobians and IK.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicChain {
    base: LinkId,
    tip: LinkId,
    joints: Vec<ChainJoint>,
    tip_offset: Isometry3<f64>,
    variables: Vec<usize>,
    limits: Vec<(f64, f64)>,
    /// The joints' fixed origins and axes as matrices, for the Jacobian's inner loop.
    pub(crate) frames: Vec<FixedFrame>,
    /// The tip offset as a matrix and a translation.
    pub(crate) tip_frame: FixedFrame,
}

/// A joint's origin as a rotation matrix and a translation, and its axis: quaternion
/// products cost about three times the matrix arithmetic the Jacobian needs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FixedFrame {
    pub(crate) rotation: Matrix3<f64>,
    pub(crate) translation: Vector3<f64>,
    pub(crate) axis: Vector3<f64>,
    /// The axis is exactly +z, so a rotation about it mixes two columns only.
    pub(crate) z_axis: bool,
}

impl FixedFrame {
    fn new(origin: &Isometry3<f64>, axis: &Vector3<f64>) -> Self {
        FixedFrame {
            rotation: origin.rotation.to_rotation_matrix().into_inner(),
            translation: origin.translation.vector,
            axis: *axis,
            z_axis: *axis == Vector3::z(),
        }
    }
}

impl KinematicChain {
    /// The chain from `base` to `tip`; `base` must be `tip` or one of its ancestors.
    pub fn new(model: &RobotModel, base: LinkId, tip: LinkId) -> Result<Self, KinematicsError> {
        let name = |l: LinkId| {
            model
                .link(l)
                .map_or_else(|| format!("#{}", l.0), |link| link.name.clone())
        };
        if model.link(tip).is_none() {
            return Err(KinematicsError::UnknownLink(name(tip)));
        }
        let path = model.path_from_root(tip);
        let start =
            path.iter()
                .position(|&l| l == base)
                .ok_or_else(|| KinematicsError::NotAncestor {
                    base: name(base),
                    tip: name(tip),
                })?;
        let mut joints = Vec::new();
        let mut variables: Vec<usize> = Vec::new();
        let mut accumulated = Isometry3::identity();
        for &link in &path[start + 1..] {
            let Some(joint) = model
                .link(link)
                .and_then(|l| l.parent_joint)
                .and_then(|j| model.joint(j))
            else {
                continue;
            };
            let joint_frame = accumulated * joint.origin;
            match (joint.kind, joint.variable) {
                (JointKind::Fixed, _) | (_, None) => accumulated = joint_frame,
                (kind, Some(model_variable)) => {
                    let variable = match variables.iter().position(|&v| v == model_variable) {
                        Some(v) => v,
                        None => {
                            variables.push(model_variable);
                            variables.len() - 1
                        }
                    };
                    let (multiplier, offset) =
                        joint.mimic.map_or((1.0, 0.0), |m| (m.multiplier, m.offset));
                    joints.push(ChainJoint {
                        origin: joint_frame,
                        kind: if kind == JointKind::Prismatic {
                            ChainJointKind::Slide
                        } else {
                            ChainJointKind::Rotate
                        },
                        axis: joint.axis,
                        variable,
                        multiplier,
                        offset,
                    });
                    accumulated = Isometry3::identity();
                }
            }
        }
        let model_limits = model.joint_limits();
        let limits = variables
            .iter()
            .map(|&v| {
                model_limits
                    .get(v)
                    .copied()
                    .unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
            })
            .collect();
        let frames = joints
            .iter()
            .map(|j| FixedFrame::new(&j.origin, &j.axis))
            .collect();
        Ok(KinematicChain {
            base,
            tip,
            joints,
            tip_frame: FixedFrame::new(&accumulated, &Vector3::z()),
            tip_offset: accumulated,
            variables,
            limits,
            frames,
        })
    }

    /// The base link (poses are expressed in its frame).
    pub fn base(&self) -> LinkId {
        self.base
    }

    /// The tip link.
    pub fn tip(&self) -> LinkId {
        self.tip
    }

    /// Number of chain configuration values.
    pub fn dof(&self) -> usize {
        self.variables.len()
    }

    /// For each chain configuration value, its index in the model's configuration.
    pub fn variables(&self) -> &[usize] {
        &self.variables
    }

    /// The moving joints, base to tip.
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    /// The fixed transform from the last moving joint's frame to the tip link.
    pub fn tip_offset(&self) -> &Isometry3<f64> {
        &self.tip_offset
    }

    /// Position limits of the chain values.
    pub fn limits(&self) -> &[(f64, f64)] {
        &self.limits
    }

    /// Picks the chain's values out of a full model configuration.
    pub fn extract(&self, q_model: &[f64]) -> Result<Vec<f64>, KinematicsError> {
        self.variables
            .iter()
            .map(|&v| {
                q_model.get(v).copied().ok_or(KinematicsError::WrongDof {
                    expected: v + 1,
                    got: q_model.len(),
                })
            })
            .collect()
    }

    /// Writes the chain's values into a full model configuration.
    pub fn scatter(&self, q_chain: &[f64], q_model: &mut [f64]) {
        for (&v, value) in self.variables.iter().zip(q_chain) {
            if let Some(slot) = q_model.get_mut(v) {
                *slot = *value;
            }
        }
    }

    /// Tip pose in the base frame.
    pub fn pose(&self, q: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        self.check(q)?;
        Ok(self.pose_unchecked(q))
    }

    pub(crate) fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::WrongDof {
                expected: self.dof(),
                got: q.len(),
            });
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(KinematicsError::NonFinite { index }),
            None => Ok(()),
        }
    }

    /// Tip pose; `q.len()` must equal `dof()`.
    #[inline]
    pub(crate) fn pose_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        let mut frame = Isometry3::identity();
        for joint in &self.joints {
            frame *= joint.origin;
            frame *= joint.motion(q[joint.variable]);
        }
        frame * self.tip_offset
    }
}

impl ChainJoint {
    /// The joint's own transform for chain value `value`.
    #[inline]
    pub fn motion(&self, value: f64) -> Isometry3<f64> {
        let x = self.multiplier * value + self.offset;
        match self.kind {
            ChainJointKind::Rotate => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, x),
            ),
            ChainJointKind::Slide => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * x),
                UnitQuaternion::identity(),
            ),
        }
    }
}
