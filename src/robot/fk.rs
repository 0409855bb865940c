//! Forward kinematics over the whole tree.
//!
//! The plan is built once per model: one step per link with the parent index, the
//! joint's fixed origin and its motion. Evaluating it is a single pass in link order
//! (parents first) that writes into a caller-owned buffer, so a call allocates nothing.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use super::model::{Joint, JointKind, Link};

/// How a link moves relative to its joint frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Motion {
    /// Rigidly attached.
    Fixed,
    /// Rotates by `multiplier * q[variable] + offset` about `axis`.
    Rotate {
        axis: Unit<Vector3<f64>>,
        variable: usize,
        multiplier: f64,
        offset: f64,
    },
    /// Slides by `multiplier * q[variable] + offset` along `axis`.
    Slide {
        axis: Unit<Vector3<f64>>,
        variable: usize,
        multiplier: f64,
        offset: f64,
    },
}

impl Motion {
    pub(crate) fn of(joint: &Joint) -> Motion {
        let (multiplier, offset) = joint.mimic.map_or((1.0, 0.0), |m| (m.multiplier, m.offset));
        match (joint.kind, joint.variable) {
            (JointKind::Revolute | JointKind::Continuous, Some(variable)) => Motion::Rotate {
                axis: joint.axis,
                variable,
                multiplier,
                offset,
            },
            (JointKind::Prismatic, Some(variable)) => Motion::Slide {
                axis: joint.axis,
                variable,
                multiplier,
                offset,
            },
            _ => Motion::Fixed,
        }
    }

    /// The joint's transform for configuration `q` (`q` has been length-checked).
    #[inline]
    pub(crate) fn transform(&self, q: &[f64]) -> Option<Isometry3<f64>> {
        match *self {
            Motion::Fixed => None,
            Motion::Rotate {
                axis,
                variable,
                multiplier,
                offset,
            } => {
                let angle = multiplier * q[variable] + offset;
                Some(Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&axis, angle),
                ))
            }
            Motion::Slide {
                axis,
                variable,
                multiplier,
                offset,
            } => {
                let distance = multiplier * q[variable] + offset;
                Some(Isometry3::from_parts(
                    Translation3::from(axis.into_inner() * distance),
                    UnitQuaternion::identity(),
                ))
            }
        }
    }
}

#[derive(Debug, Clone)]
struct FkStep {
    parent: usize,
    origin: Isometry3<f64>,
    motion: Motion,
}

/// Precomputed forward-kinematics plan of a model.
#[derive(Debug, Clone)]
pub(crate) struct FkPlan {
    /// `steps[i]` places link `i + 1` (link 0 is the root, at the identity).
    steps: Vec<FkStep>,
}

impl FkPlan {
    pub(crate) fn new(links: &[Link], joints: &[Joint]) -> FkPlan {
        let steps = links
            .iter()
            .skip(1)
            .filter_map(|link| link.parent_joint)
            .map(|j| {
                let joint = &joints[j.0];
                FkStep {
                    parent: joint.parent.0,
                    origin: joint.origin,
                    motion: Motion::of(joint),
                }
            })
            .collect();
        FkPlan { steps }
    }

    /// Fills `out` (length = link count) with root-frame link poses. `q` must have been
    /// checked against the model's dof.
    #[inline]
    pub(crate) fn compute(&self, q: &[f64], out: &mut [Isometry3<f64>]) {
        if out.is_empty() {
            return;
        }
        out[0] = Isometry3::identity();
        for (i, step) in self.steps.iter().enumerate() {
            let parent = out[step.parent];
            let joint_frame = parent * step.origin;
            out[i + 1] = match step.motion.transform(q) {
                Some(motion) => joint_frame * motion,
                None => joint_frame,
            };
        }
    }
}
