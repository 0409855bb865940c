//! The robot as collision spheres on a kinematic tree, specialised for one motion request:
//! forward kinematics of the planned joints (the others folded into constant transforms),
//! world sphere centres, and the reverse pass that turns forces on spheres into joint-space
//! gradients.
//!
//! The reverse pass uses the structure of the sphere Jacobians instead of forming them: a
//! revolute joint with world axis `a` through `o` moves a sphere centre `c` at `a × (c − o)`,
//! so a force `v` on it contributes `v · (a × (c − o)) = a · (c × v − o × v)`. Summing
//! `F = Σ v` and `M = Σ c × v` over a link's subtree (children before parents) gives every
//! joint's gradient as `a · (M − o × F)` in one sweep, O(spheres + links).

use super::error::MotionError;
use super::held_object::HeldObject;
use super::planned_joints::PlannedJoints;
use super::real::Real;
use super::vector::{M3, V3};
use crate::geometry::Pose;
use crate::robot::{JointKind, KinematicsError, LinkId, RobotModel};

/// How a link moves relative to its joint frame.
#[derive(Clone, Copy, Debug, PartialEq)]
enum StepMotion<T> {
    Fixed,
    Rotate {
        axis: V3<T>,
        variable: usize,
        multiplier: T,
        offset: T,
        /// The axis is +z (every Panda joint): a cheaper product.
        about_z: bool,
    },
    Slide {
        axis: V3<T>,
        variable: usize,
        multiplier: T,
        offset: T,
    },
}

/// Places one link: parent index, fixed joint origin, motion.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Step<T> {
    parent: usize,
    rotation: M3<T>,
    translation: V3<T>,
    motion: StepMotion<T>,
}

/// Spheres of one link (or of the held object) with a ball around them for culling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereGroup<T> {
    /// The link carrying the spheres (index into link arrays).
    pub link: usize,
    /// First sphere index.
    pub start: usize,
    /// One past the last sphere index.
    pub end: usize,
    /// Centre of the bounding ball in the link frame.
    pub center: V3<T>,
    /// Radius of the bounding ball.
    pub radius: T,
    /// Whether these spheres cover the held object.
    pub held: bool,
    /// Whether a planned joint moves the link; spheres that never move cannot change any
    /// cost term, so the kernels skip them (the endpoints' exact check covers them).
    pub moves: bool,
}

/// The sphere pairs tested for self-collision between two groups.
#[derive(Clone, Debug, PartialEq)]
pub struct SelfPairBlock {
    /// First group.
    pub a: usize,
    /// Second group.
    pub b: usize,
    /// Sphere index pairs.
    pub pairs: Vec<(u32, u32)>,
}

/// World frames of every link for one configuration.
#[derive(Clone, Debug, Default)]
pub struct LinkFrames<T> {
    /// World rotation of each link.
    pub rotation: Vec<M3<T>>,
    /// World origin of each link.
    pub translation: Vec<V3<T>>,
}

impl<T: Real> LinkFrames<T> {
    /// Frames for `links` links.
    pub fn new(links: usize) -> Self {
        Self {
            rotation: vec![M3::identity(); links],
            translation: vec![V3::zero(); links],
        }
    }
}

/// World axes and origins of each link's joint for one configuration, as the reverse pass
/// needs them (the axis is zero where the joint is not planned).
#[derive(Debug)]
pub struct JointAxes<'a, T> {
    /// World axis per link.
    pub axis: &'a mut [V3<T>],
    /// World origin of the joint frame per link.
    pub origin: &'a mut [V3<T>],
}

/// A robot's collision spheres on its kinematic tree, for one set of planned joints and one
/// value of the others; the root stands at the scene's robot base.
#[derive(Clone, Debug)]
pub struct SphereRobot<T> {
    base_rotation: M3<T>,
    base_translation: V3<T>,
    steps: Vec<Step<T>>,
    dof: usize,
    sphere_link: Vec<u32>,
    sphere_local: Vec<V3<T>>,
    sphere_radius: Vec<T>,
    groups: Vec<SphereGroup<T>>,
    self_blocks: Vec<SelfPairBlock>,
}

impl<T: Real> SphereRobot<T> {
    /// The model's spheres (plus the held object's cover), planning `planned` and holding the
    /// other values at `template` (a full configuration), with the root at `base`.
    pub fn new(
        model: &RobotModel,
        planned: &PlannedJoints,
        template: &[f64],
        base: &Pose,
        held: Option<&HeldObject>,
    ) -> Result<Self, MotionError> {
        model.check_configuration(template)?;
        let links = model.links();
        let mut steps = Vec::with_capacity(links.len().saturating_sub(1));
        for (i, link) in links.iter().enumerate().skip(1) {
            let joint = link
                .parent_joint
                .and_then(|j| model.joint(j))
                .ok_or_else(|| KinematicsError::UnknownLink(link.name.clone()))?;
            let parent = joint.parent.0;
            if parent >= i {
                return Err(KinematicsError::UnknownLink(link.name.clone()).into());
            }
            let (multiplier, offset) = joint.mimic.map_or((1.0, 0.0), |m| (m.multiplier, m.offset));
            let mut origin = joint.origin;
            let axis = joint.axis.into_inner();
            let motion = match (joint.kind, joint.variable) {
                (JointKind::Fixed, _) | (_, None) => StepMotion::Fixed,
                (kind, Some(v)) => match planned.position(v) {
                    Some(variable) => {
                        let (axis, multiplier, offset) =
                            (V3::of(&axis), T::of(multiplier), T::of(offset));
                        if kind == JointKind::Prismatic {
                            StepMotion::Slide {
                                axis,
                                variable,
                                multiplier,
                                offset,
                            }
                        } else {
                            StepMotion::Rotate {
                                axis,
                                variable,
                                multiplier,
                                offset,
                                about_z: joint.axis.into_inner() == nalgebra::Vector3::z(),
                            }
                        }
                    }
                    None => {
                        // Not planned: fold the constant motion into the origin.
                        let value = multiplier * template[v] + offset;
                        let moved = if kind == JointKind::Prismatic {
                            Pose::from_parts(
                                nalgebra::Translation3::from(axis * value),
                                nalgebra::UnitQuaternion::identity(),
                            )
                        } else {
                            Pose::from_parts(
                                nalgebra::Translation3::identity(),
                                nalgebra::UnitQuaternion::from_axis_angle(&joint.axis, value),
                            )
                        };
                        origin *= moved;
                        StepMotion::Fixed
                    }
                },
            };
            steps.push(Step {
                parent,
                rotation: M3::of(origin.rotation.to_rotation_matrix().matrix()),
                translation: V3::of(&origin.translation.vector),
                motion,
            });
        }

        // Spheres sorted by link so each link's spheres are contiguous.
        let mut arm: Vec<(usize, V3<T>, T)> = model
            .collision_spheres()
            .iter()
            .map(|s| (s.link.0, V3::of_point(&s.center), T::of(s.radius)))
            .collect();
        arm.sort_by_key(|s| s.0);
        let arm_count = arm.len();
        let mut all = arm;
        if let Some(held) = held {
            if held.link().0 >= links.len() {
                return Err(KinematicsError::UnknownLink(format!("#{}", held.link().0)).into());
            }
            all.extend(
                held.sphere_cover()
                    .into_iter()
                    .map(|(c, r)| (held.link().0, V3::of_point(&c), T::of(r))),
            );
        }
        // A link moves when its own joint is planned or its parent moves (parents first).
        let mut moving = vec![false; links.len()];
        for (k, step) in steps.iter().enumerate() {
            moving[k + 1] = !matches!(step.motion, StepMotion::Fixed) || moving[step.parent];
        }
        let mut groups = Vec::new();
        let mut start = 0;
        while start < all.len() {
            let link = all[start].0;
            let held_group = start >= arm_count;
            let mut end = start + 1;
            while end < all.len() && all[end].0 == link && (end >= arm_count) == held_group {
                end += 1;
            }
            let mut group = bounding_group(&all[start..end], start, held_group);
            group.moves = moving.get(link).copied().unwrap_or(false);
            groups.push(group);
            start = end;
        }

        let group_of = |s: usize| groups.iter().position(|g| s >= g.start && s < g.end);
        let mut self_blocks: Vec<SelfPairBlock> = Vec::new();
        let push_pair = |a: usize, b: usize, blocks: &mut Vec<SelfPairBlock>| {
            let (Some(ga), Some(gb)) = (group_of(a), group_of(b)) else {
                return;
            };
            if !groups[ga].moves && !groups[gb].moves {
                return;
            }
            match blocks.iter_mut().find(|blk| blk.a == ga && blk.b == gb) {
                Some(block) => block.pairs.push((a as u32, b as u32)),
                None => blocks.push(SelfPairBlock {
                    a: ga,
                    b: gb,
                    pairs: vec![(a as u32, b as u32)],
                }),
            }
        };
        for a in 0..arm_count {
            for b in (a + 1)..arm_count {
                let (la, lb) = (all[a].0, all[b].0);
                if la != lb && !model.is_self_collision_ignored(LinkId(la), LinkId(lb)) {
                    push_pair(a, b, &mut self_blocks);
                }
            }
        }
        if let Some(held) = held {
            for b in arm_count..all.len() {
                for (a, sphere) in all[..arm_count].iter().enumerate() {
                    if !held.ignored_links().contains(&LinkId(sphere.0)) {
                        push_pair(a, b, &mut self_blocks);
                    }
                }
            }
        }

        let base_rotation = M3::of(base.rotation.to_rotation_matrix().matrix());
        Ok(Self {
            base_rotation,
            base_translation: V3::of(&base.translation.vector),
            steps,
            dof: planned.len(),
            sphere_link: all.iter().map(|s| s.0 as u32).collect(),
            sphere_local: all.iter().map(|s| s.1).collect(),
            sphere_radius: all.iter().map(|s| s.2).collect(),
            groups,
            self_blocks,
        })
    }

    /// Number of links (pose array length).
    pub fn links(&self) -> usize {
        self.steps.len() + 1
    }

    /// Number of planned values.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of spheres (arm and held object).
    pub fn spheres(&self) -> usize {
        self.sphere_radius.len()
    }

    /// Sphere radii.
    pub fn radii(&self) -> &[T] {
        &self.sphere_radius
    }

    /// The culling groups.
    pub fn groups(&self) -> &[SphereGroup<T>] {
        &self.groups
    }

    /// Self-collision sphere pairs, by group pair.
    pub fn self_blocks(&self) -> &[SelfPairBlock] {
        &self.self_blocks
    }

    /// Link frames and planned-joint axes for planned values `q` (length [`Self::dof`]);
    /// `joints` slices have [`Self::links`] entries.
    #[inline]
    pub fn forward(&self, q: &[T], frames: &mut LinkFrames<T>, joints: JointAxes<'_, T>) {
        frames.rotation[0] = self.base_rotation;
        frames.translation[0] = self.base_translation;
        for (k, step) in self.steps.iter().enumerate() {
            let i = k + 1;
            let pr = frames.rotation[step.parent];
            let pt = frames.translation[step.parent];
            let jr = pr.mul_mat(&step.rotation);
            let jt = pr.mul_vec(step.translation) + pt;
            joints.origin[i] = jt;
            match step.motion {
                StepMotion::Fixed => {
                    frames.rotation[i] = jr;
                    frames.translation[i] = jt;
                    joints.axis[i] = V3::zero();
                }
                StepMotion::Rotate {
                    axis,
                    variable,
                    multiplier,
                    offset,
                    about_z,
                } => {
                    let angle = multiplier * q[variable] + offset;
                    frames.rotation[i] = if about_z {
                        let (s, c) = angle.sin_cos();
                        jr.mul_rot_z(c, s)
                    } else {
                        jr.mul_mat(&M3::axis_angle(axis, angle))
                    };
                    frames.translation[i] = jt;
                    joints.axis[i] = jr.mul_vec(axis);
                }
                StepMotion::Slide {
                    axis,
                    variable,
                    multiplier,
                    offset,
                } => {
                    let world_axis = jr.mul_vec(axis);
                    let distance = multiplier * q[variable] + offset;
                    frames.rotation[i] = jr;
                    frames.translation[i] = jt + world_axis * distance;
                    joints.axis[i] = world_axis;
                }
            }
        }
    }

    /// World sphere centres (structure of arrays) from link frames.
    #[inline]
    pub fn sphere_centers(&self, frames: &LinkFrames<T>, x: &mut [T], y: &mut [T], z: &mut [T]) {
        for (s, (&link, local)) in self.sphere_link.iter().zip(&self.sphere_local).enumerate() {
            let l = link as usize;
            let c = frames.rotation[l].mul_vec(*local) + frames.translation[l];
            x[s] = c.x;
            y[s] = c.y;
            z[s] = c.z;
        }
    }

    /// World centres of the groups' bounding balls.
    #[inline]
    pub fn group_centers(&self, frames: &LinkFrames<T>, out: &mut [V3<T>]) {
        for (g, slot) in self.groups.iter().zip(out.iter_mut()) {
            *slot = frames.rotation[g.link].mul_vec(g.center) + frames.translation[g.link];
        }
    }

    /// Adds to `grad` (length [`Self::dof`]) the joint-space gradient of a cost whose
    /// gradient w.r.t. sphere centre `s` is `forces.s`; centres, joint axes and origins as
    /// [`Self::forward`] and [`Self::sphere_centers`] gave them for one configuration.
    /// `force`/`moment` are scratch of [`Self::links`] entries.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn accumulate_gradient(
        &self,
        axis: &[V3<T>],
        origin: &[V3<T>],
        centers: (&[T], &[T], &[T]),
        forces: (&[T], &[T], &[T]),
        force: &mut [V3<T>],
        moment: &mut [V3<T>],
        grad: &mut [f64],
    ) {
        force.iter_mut().for_each(|f| *f = V3::zero());
        moment.iter_mut().for_each(|m| *m = V3::zero());
        let (cx, cy, cz) = centers;
        let (gx, gy, gz) = forces;
        for (s, &link) in self.sphere_link.iter().enumerate() {
            // No test for a zero force: the branch costs more than the arithmetic it saves.
            let v = V3::new(gx[s], gy[s], gz[s]);
            let c = V3::new(cx[s], cy[s], cz[s]);
            let l = link as usize;
            force[l] += v;
            moment[l] += c.cross(v);
        }
        for (k, step) in self.steps.iter().enumerate().rev() {
            let i = k + 1;
            let (f, m) = (force[i], moment[i]);
            match step.motion {
                StepMotion::Fixed => {}
                StepMotion::Rotate {
                    variable,
                    multiplier,
                    ..
                } => {
                    let a = axis[i];
                    let o = origin[i];
                    grad[variable] += (multiplier * a.dot(m - o.cross(f))).to_f64();
                }
                StepMotion::Slide {
                    variable,
                    multiplier,
                    ..
                } => {
                    grad[variable] += (multiplier * axis[i].dot(f)).to_f64();
                }
            }
            force[step.parent] += f;
            moment[step.parent] += m;
        }
    }
}

fn bounding_group<T: Real>(
    spheres: &[(usize, V3<T>, T)],
    start: usize,
    held: bool,
) -> SphereGroup<T> {
    let n = T::of(spheres.len().max(1) as f64);
    let mut center = V3::zero();
    for s in spheres {
        center += s.1;
    }
    center = center * (T::ONE / n);
    let radius = spheres
        .iter()
        .map(|s| (s.1 - center).norm() + s.2)
        .fold(T::ZERO, |a, b| a.max(b));
    SphereGroup {
        link: spheres.first().map_or(0, |s| s.0),
        start,
        end: start + spheres.len(),
        center,
        radius,
        held,
        moves: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::collision::spheres_in_world;
    use crate::geometry::pose::pose_from_position_rpy;
    use crate::robot::panda::PANDA_READY_ARM;

    #[test]
    fn sphere_centres_match_the_model_forward_kinematics() {
        let model = RobotModel::panda();
        let planned = PlannedJoints::arm(&model).unwrap();
        let base = pose_from_position_rpy([0.1, -0.2, 0.05], [0.0, 0.0, 0.4]);
        let mut q_full = PANDA_READY_ARM.to_vec();
        q_full.push(0.03);
        q_full[2] = 0.5;
        let robot = SphereRobot::<f64>::new(&model, &planned, &q_full, &base, None).unwrap();
        let mut frames = LinkFrames::new(robot.links());
        let (mut axis, mut origin) = (
            vec![V3::zero(); robot.links()],
            vec![V3::zero(); robot.links()],
        );
        let joints = JointAxes {
            axis: &mut axis,
            origin: &mut origin,
        };
        robot.forward(&planned.extract(&q_full), &mut frames, joints);
        let n = robot.spheres();
        let (mut x, mut y, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        robot.sphere_centers(&frames, &mut x, &mut y, &mut z);
        let poses = model.link_poses(&q_full).unwrap();
        let mut reference = Vec::new();
        spheres_in_world(&base, &poses, model.collision_spheres(), &mut reference);
        assert_eq!(reference.len(), n);
        // Both lists are in link order; compare as multisets per link.
        for r in &reference {
            let found = (0..n).any(|s| {
                robot.sphere_link[s] as usize == r.link.0
                    && (V3::new(x[s], y[s], z[s]).to_vector() - r.center.coords).norm() < 1e-12
            });
            assert!(
                found,
                "sphere on link {} at {} not reproduced",
                r.link.0, r.center
            );
        }
    }
}
