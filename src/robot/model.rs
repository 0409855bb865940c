//! The robot model: links, joints, configuration layout, limits and collision spheres.
//!
//! Links are stored in depth-first order from the root (a parent always precedes its
//! children), so [`LinkId`] doubles as the index into the pose arrays that forward
//! kinematics fills. Joints are ordered by their child link. The configuration vector
//! holds one value per *active* joint (revolute, continuous, prismatic; mimic joints
//! excluded), in that same chain order.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rand::Rng;

use super::collision_model::{LinkSphere, ordered_pair};
use super::error::{KinematicsError, RobotError};
use super::fk::FkPlan;
use super::link_geometry::{LinkGeometry, Shape};
use super::self_collision_table::SelfCollisionTable;

/// Handle of a link: its index in [`RobotModel::links`] and in pose arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LinkId(pub usize);

/// Handle of a joint: its index in [`RobotModel::joints`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointId(pub usize);

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rigid connection.
    Fixed,
    /// Rotation about the axis, within limits.
    Revolute,
    /// Unlimited rotation about the axis.
    Continuous,
    /// Translation along the axis, within limits.
    Prismatic,
}

impl JointKind {
    /// Whether the joint has a degree of freedom.
    pub fn is_movable(self) -> bool {
        !matches!(self, JointKind::Fixed)
    }
}

/// Position, velocity and effort limits of a joint (radians or metres; continuous joints
/// have infinite position limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest position.
    pub lower: f64,
    /// Highest position.
    pub upper: f64,
    /// Maximum speed (rad/s or m/s); 0 when the URDF gives none.
    pub velocity: f64,
    /// Maximum effort (N·m or N); 0 when the URDF gives none.
    pub effort: f64,
}

impl JointLimits {
    /// Limits that do not restrict the position.
    pub fn unbounded() -> Self {
        JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: 0.0,
            effort: 0.0,
        }
    }
}

/// A joint that copies another joint's value: `value = multiplier * source + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mimic {
    /// The joint that is copied.
    pub joint: JointId,
    /// Scale factor.
    pub multiplier: f64,
    /// Offset added after scaling.
    pub offset: f64,
}

/// A joint of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name from the URDF.
    pub name: String,
    /// Motion type.
    pub kind: JointKind,
    /// The link the joint hangs from.
    pub parent: LinkId,
    /// The link it moves.
    pub child: LinkId,
    /// Pose of the joint frame in the parent link frame (the URDF `<origin>`).
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits (unbounded for continuous and fixed joints).
    pub limits: JointLimits,
    /// Set when the joint copies another one.
    pub mimic: Option<Mimic>,
    /// Index in the configuration vector of the value that drives this joint: its own
    /// for active joints, its source's for mimic joints, `None` for fixed joints.
    pub variable: Option<usize>,
}

/// A link of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name from the URDF.
    pub name: String,
    /// The joint whose child this link is (`None` for the root).
    pub parent_joint: Option<JointId>,
    /// Joints whose parent this link is.
    pub child_joints: Vec<JointId>,
    /// Visual geometry in the link frame.
    pub visuals: Vec<LinkGeometry>,
    /// Collision geometry in the link frame.
    pub collisions: Vec<LinkGeometry>,
}

/// A link as handed to [`RobotModel::from_specs`].
#[derive(Debug, Clone, PartialEq)]
pub struct LinkSpec {
    /// Unique name.
    pub name: String,
    /// Visual geometry in the link frame.
    pub visuals: Vec<LinkGeometry>,
    /// Collision geometry in the link frame.
    pub collisions: Vec<LinkGeometry>,
}

/// A joint as handed to [`RobotModel::from_specs`].
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// Unique name.
    pub name: String,
    /// Motion type.
    pub kind: JointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Axis in the joint frame (normalised when the model is built).
    pub axis: Vector3<f64>,
    /// Limits; ignored (made unbounded) for continuous and fixed joints.
    pub limits: JointLimits,
    /// `(source joint name, multiplier, offset)` for mimic joints.
    pub mimic: Option<(String, f64, f64)>,
}

/// A kinematic tree with limits and a sphere collision model.
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    active_joints: Vec<JointId>,
    limits: Vec<(f64, f64)>,
    velocity_limits: Vec<f64>,
    spheres: Vec<LinkSphere>,
    ignore: Vec<(LinkId, LinkId)>,
    // Looked up by name on every finger opening the planner checks: a fast hasher.
    link_index: hashbrown::HashMap<String, LinkId>,
    joint_index: hashbrown::HashMap<String, JointId>,
    pub(crate) fk: FkPlan,
    /// [`RobotModel::self_collision_table`], computed on first use (every collision checker
    /// asks for it) and forgotten when the ignore list changes.
    sphere_pairs: std::sync::OnceLock<std::sync::Arc<SelfCollisionTable>>,
}

impl RobotModel {
    /// Builds and validates a model. `source` labels errors (normally the URDF path).
    ///
    /// Checks: at least one link, unique names, joints naming defined links, every link
    /// the child of at most one joint, exactly one root, no cycles, unit-able axes,
    /// ordered finite limits, mimic joints copying an active joint.
    pub fn from_specs(
        name: &str,
        link_specs: Vec<LinkSpec>,
        joint_specs: Vec<JointSpec>,
        source: &str,
    ) -> Result<RobotModel, RobotError> {
        let file = || source.to_string();
        if link_specs.is_empty() {
            return Err(RobotError::Empty { file: file() });
        }
        let mut file_index: HashMap<&str, usize> = HashMap::new();
        for (i, link) in link_specs.iter().enumerate() {
            if file_index.insert(link.name.as_str(), i).is_some() {
                return Err(RobotError::DuplicateName {
                    file: file(),
                    element: "link",
                    name: link.name.clone(),
                });
            }
        }
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        // parent_of[link] = joint index in joint_specs; children_of[link] = joint indices.
        let mut parent_of: Vec<Option<usize>> = vec![None; link_specs.len()];
        let mut children_of: Vec<Vec<usize>> = vec![Vec::new(); link_specs.len()];
        let mut endpoints = Vec::with_capacity(joint_specs.len());
        for (j, joint) in joint_specs.iter().enumerate() {
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                return Err(RobotError::DuplicateName {
                    file: file(),
                    element: "joint",
                    name: joint.name.clone(),
                });
            }
            let lookup = |role: &'static str, link: &str| {
                file_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| RobotError::MissingLink {
                        file: file(),
                        joint: joint.name.clone(),
                        role,
                        link: link.to_string(),
                    })
            };
            let parent = lookup("parent", &joint.parent)?;
            let child = lookup("child", &joint.child)?;
            if let Some(previous) = parent_of[child] {
                return Err(RobotError::MultipleParents {
                    file: file(),
                    link: joint.child.clone(),
                    first: joint_specs[previous].name.clone(),
                    second: joint.name.clone(),
                });
            }
            parent_of[child] = Some(j);
            children_of[parent].push(j);
            endpoints.push((parent, child));
        }
        let roots: Vec<usize> = (0..link_specs.len())
            .filter(|&l| parent_of[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [] => {
                return Err(RobotError::Cycle {
                    file: file(),
                    link: link_specs[0].name.clone(),
                });
            }
            [root] => *root,
            _ => {
                let names: Vec<&str> = roots.iter().map(|&l| link_specs[l].name.as_str()).collect();
                return Err(RobotError::MultipleRoots {
                    file: file(),
                    roots: names.join(", "),
                });
            }
        };
        // Depth-first preorder keeps every branch's joints contiguous ("chain order").
        let mut order = Vec::with_capacity(link_specs.len());
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            order.push(l);
            for &j in children_of[l].iter().rev() {
                stack.push(endpoints[j].1);
            }
        }
        if order.len() != link_specs.len() {
            let mut seen = vec![false; link_specs.len()];
            for &l in &order {
                seen[l] = true;
            }
            let stray = seen.iter().position(|s| !s).unwrap_or(0);
            return Err(RobotError::Cycle {
                file: file(),
                link: link_specs[stray].name.clone(),
            });
        }
        let mut new_link_of = vec![0usize; link_specs.len()];
        for (new, &old) in order.iter().enumerate() {
            new_link_of[old] = new;
        }
        // Joint k is the parent joint of link k+1 (every non-root link has exactly one).
        let mut joint_order: Vec<usize> = Vec::with_capacity(joint_specs.len());
        for &old in order.iter().skip(1) {
            if let Some(j) = parent_of[old] {
                joint_order.push(j);
            }
        }
        let mut new_joint_of = vec![0usize; joint_specs.len()];
        for (new, &old) in joint_order.iter().enumerate() {
            new_joint_of[old] = new;
        }

        let mut specs: Vec<Option<LinkSpec>> = link_specs.into_iter().map(Some).collect();
        let mut links: Vec<Link> = Vec::with_capacity(order.len());
        for &old in &order {
            let spec = specs[old]
                .take()
                .ok_or_else(|| RobotError::Empty { file: file() })?;
            links.push(Link {
                name: spec.name,
                parent_joint: parent_of[old].map(|j| JointId(new_joint_of[j])),
                child_joints: children_of[old]
                    .iter()
                    .map(|&j| JointId(new_joint_of[j]))
                    .collect(),
                visuals: spec.visuals,
                collisions: spec.collisions,
            });
        }

        let mut joints: Vec<Joint> = Vec::with_capacity(joint_order.len());
        for &old in &joint_order {
            let spec = &joint_specs[old];
            let (parent, child) = endpoints[old];
            joints.push(validate_joint(
                spec,
                LinkId(new_link_of[parent]),
                LinkId(new_link_of[child]),
                source,
            )?);
        }
        // Resolve mimics and assign configuration variables.
        let mut active_joints = Vec::new();
        for (j, spec_index) in joint_order.iter().enumerate() {
            if joints[j].kind.is_movable() && joint_specs[*spec_index].mimic.is_none() {
                joints[j].variable = Some(active_joints.len());
                active_joints.push(JointId(j));
            }
        }
        for (j, spec_index) in joint_order.iter().enumerate() {
            let Some((target, multiplier, offset)) = &joint_specs[*spec_index].mimic else {
                continue;
            };
            let invalid = |message: String| RobotError::InvalidJoint {
                file: file(),
                joint: joints[j].name.clone(),
                message,
            };
            if !joints[j].kind.is_movable() {
                return Err(invalid("a fixed joint cannot mimic another joint".into()));
            }
            let Some(&target_old) = joint_names.get(target.as_str()) else {
                return Err(invalid(format!(
                    "mimics joint `{target}`, which is not defined"
                )));
            };
            let target_id = JointId(new_joint_of[target_old]);
            let target_joint = &joints[target_id.0];
            if target_joint.variable.is_none() || target_joint.mimic.is_some() {
                return Err(invalid(format!(
                    "mimics joint `{target}`, which is not an active (movable, non-mimic) joint"
                )));
            }
            if !multiplier.is_finite() || !offset.is_finite() {
                return Err(invalid("mimic multiplier and offset must be finite".into()));
            }
            let variable = target_joint.variable;
            joints[j].mimic = Some(Mimic {
                joint: target_id,
                multiplier: *multiplier,
                offset: *offset,
            });
            joints[j].variable = variable;
        }

        let limits = active_joints
            .iter()
            .map(|j| (joints[j.0].limits.lower, joints[j.0].limits.upper))
            .collect();
        let velocity_limits = active_joints
            .iter()
            .map(|j| joints[j.0].limits.velocity)
            .collect();
        let spheres = spheres_from_collisions(&links);
        let ignore = adjacent_link_pairs(&links, &joints);
        let link_index = links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.clone(), LinkId(i)))
            .collect();
        let joint_index = joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.clone(), JointId(i)))
            .collect();
        let fk = FkPlan::new(&links, &joints);
        Ok(RobotModel {
            name: name.to_string(),
            links,
            joints,
            active_joints,
            limits,
            velocity_limits,
            spheres,
            ignore,
            link_index,
            joint_index,
            fk,
            sphere_pairs: std::sync::OnceLock::new(),
        })
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All links, indexed by [`LinkId`].
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// All joints, indexed by [`JointId`].
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The root link (always `LinkId(0)`).
    pub fn root(&self) -> LinkId {
        LinkId(0)
    }

    /// A link by handle.
    pub fn link(&self, id: LinkId) -> Option<&Link> {
        self.links.get(id.0)
    }

    /// A joint by handle.
    pub fn joint(&self, id: JointId) -> Option<&Joint> {
        self.joints.get(id.0)
    }

    /// Looks a link up by name.
    pub fn link_id(&self, name: &str) -> Option<LinkId> {
        self.link_index.get(name).copied()
    }

    /// Looks a joint up by name.
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joint_index.get(name).copied()
    }

    /// Looks a link up by name, as an error naming it when absent.
    pub fn require_link(&self, name: &str) -> Result<LinkId, KinematicsError> {
        self.link_id(name)
            .ok_or_else(|| KinematicsError::UnknownLink(name.to_string()))
    }

    /// Number of configuration values (active joints: movable, non-mimic).
    pub fn dof(&self) -> usize {
        self.active_joints.len()
    }

    /// The active joints, in configuration order.
    pub fn active_joints(&self) -> &[JointId] {
        &self.active_joints
    }

    /// Names of the active joints, in configuration order.
    pub fn active_joint_names(&self) -> Vec<&str> {
        self.active_joints
            .iter()
            .map(|j| self.joints[j.0].name.as_str())
            .collect()
    }

    /// `(lower, upper)` position limits per configuration value (infinite for continuous joints).
    pub fn joint_limits(&self) -> &[(f64, f64)] {
        &self.limits
    }

    /// Velocity limits per configuration value (0 where the URDF gives none).
    pub fn velocity_limits(&self) -> &[f64] {
        &self.velocity_limits
    }

    /// Collision spheres of all links (from `<collision>` sphere elements), centres in link frames.
    pub fn collision_spheres(&self) -> &[LinkSphere] {
        &self.spheres
    }

    /// Link pairs never checked against each other (each pair ordered, smaller id first, sorted).
    pub fn self_collision_ignore(&self) -> &[(LinkId, LinkId)] {
        &self.ignore
    }

    /// Whether a pair (in any order) is on the self-collision ignore list.
    pub fn is_self_collision_ignored(&self, a: LinkId, b: LinkId) -> bool {
        self.ignore.binary_search(&ordered_pair(a, b)).is_ok()
    }

    /// The collision-sphere pairs worth testing for self-collision, as indices into
    /// [`RobotModel::collision_spheres`] (`i < j`): spheres on different links whose link pair
    /// is not ignored (adjacent links touch by design), also grouped by link pair.
    pub fn self_collision_table(&self) -> std::sync::Arc<SelfCollisionTable> {
        self.sphere_pairs
            .get_or_init(|| {
                std::sync::Arc::new(SelfCollisionTable::new(&self.spheres, |a, b| {
                    self.is_self_collision_ignored(a, b)
                }))
            })
            .clone()
    }

    /// Adds link pairs to the self-collision ignore list (pairs naming unknown links are skipped
    /// and returned).
    pub fn add_self_collision_ignore<'a>(
        &mut self,
        pairs: &[(&'a str, &'a str)],
    ) -> Vec<(&'a str, &'a str)> {
        let mut unknown = Vec::new();
        for &(a, b) in pairs {
            match (self.link_id(a), self.link_id(b)) {
                (Some(x), Some(y)) if x != y => self.ignore.push(ordered_pair(x, y)),
                (Some(_), Some(_)) => {}
                _ => unknown.push((a, b)),
            }
        }
        self.ignore.sort_unstable();
        self.ignore.dedup();
        self.sphere_pairs = std::sync::OnceLock::new();
        unknown
    }

    /// Checks a configuration's length and finiteness.
    pub fn check_configuration(&self, q: &[f64]) -> Result<(), KinematicsError> {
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

    /// Whether every value lies within its limits (inclusive, with `tolerance`).
    pub fn within_limits(&self, q: &[f64], tolerance: f64) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(&self.limits)
                .all(|(v, (lo, hi))| *v >= lo - tolerance && *v <= hi + tolerance)
    }

    /// Clamps every value into its limits.
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        for (v, (lo, hi)) in q.iter_mut().zip(&self.limits) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// A configuration inside the limits: 0 where 0 is allowed, else the nearest limit.
    pub fn neutral_configuration(&self) -> Vec<f64> {
        self.limits
            .iter()
            .map(|(lo, hi)| 0.0_f64.clamp(*lo, *hi))
            .collect()
    }

    /// A configuration drawn uniformly within the limits (continuous joints: within ±π).
    pub fn random_configuration<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        self.limits
            .iter()
            .map(|&(lo, hi)| sample_in(rng, lo, hi))
            .collect()
    }

    /// World pose (root frame) of every link, indexed by `LinkId.0`.
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, KinematicsError> {
        let mut out = Vec::with_capacity(self.links.len());
        self.link_poses_into(q, &mut out)?;
        Ok(out)
    }

    /// Like [`RobotModel::link_poses`], reusing `out` (resized to the link count; no
    /// allocation once it has the capacity).
    pub fn link_poses_into(
        &self,
        q: &[f64],
        out: &mut Vec<Isometry3<f64>>,
    ) -> Result<(), KinematicsError> {
        self.check_configuration(q)?;
        out.resize(self.links.len(), Isometry3::identity());
        self.fk.compute(q, out);
        Ok(())
    }

    /// World pose of one link.
    pub fn link_pose(&self, q: &[f64], link: LinkId) -> Result<Isometry3<f64>, KinematicsError> {
        let poses = self.link_poses(q)?;
        poses
            .get(link.0)
            .copied()
            .ok_or_else(|| KinematicsError::UnknownLink(format!("#{}", link.0)))
    }

    /// World-frame centres of all collision spheres, in [`RobotModel::collision_spheres`] order,
    /// given link poses from [`RobotModel::link_poses`].
    pub fn sphere_centers_into(&self, link_poses: &[Isometry3<f64>], out: &mut Vec<Point3<f64>>) {
        out.clear();
        out.extend(self.spheres.iter().map(|s| {
            link_poses
                .get(s.link.0)
                .map_or(s.center, |pose| pose.transform_point(&s.center))
        }));
    }

    /// The chain of links from the root to `link` (root first, `link` last).
    pub fn path_from_root(&self, link: LinkId) -> Vec<LinkId> {
        let mut path = Vec::new();
        let mut current = Some(link);
        while let Some(l) = current {
            if l.0 >= self.links.len() {
                break;
            }
            path.push(l);
            current = self.links[l.0]
                .parent_joint
                .map(|j| self.joints[j.0].parent);
        }
        path.reverse();
        path
    }
}

pub(crate) fn sample_in<R: Rng + ?Sized>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    let lo = if lo.is_finite() {
        lo
    } else {
        -std::f64::consts::PI
    };
    let hi = if hi.is_finite() {
        hi
    } else {
        std::f64::consts::PI
    };
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

fn validate_joint(
    spec: &JointSpec,
    parent: LinkId,
    child: LinkId,
    source: &str,
) -> Result<Joint, RobotError> {
    let invalid = |message: &str| RobotError::InvalidJoint {
        file: source.to_string(),
        joint: spec.name.clone(),
        message: message.to_string(),
    };
    let finite_origin = spec.origin.translation.vector.iter().all(|v| v.is_finite())
        && spec.origin.rotation.coords.iter().all(|v| v.is_finite());
    if !finite_origin {
        return Err(invalid("origin is not finite"));
    }
    let axis = if spec.kind.is_movable() {
        let norm = spec.axis.norm();
        if !norm.is_finite() || norm < 1e-9 {
            return Err(invalid("axis must be a finite, non-zero vector"));
        }
        Unit::new_normalize(spec.axis)
    } else {
        Vector3::z_axis()
    };
    let limits = match spec.kind {
        JointKind::Revolute | JointKind::Prismatic => {
            let l = spec.limits;
            if !l.lower.is_finite() || !l.upper.is_finite() {
                return Err(invalid("limits must be finite"));
            }
            if l.lower > l.upper {
                return Err(invalid(&format!(
                    "lower limit {} exceeds upper limit {}",
                    l.lower, l.upper
                )));
            }
            l
        }
        JointKind::Continuous => JointLimits {
            velocity: spec.limits.velocity,
            effort: spec.limits.effort,
            ..JointLimits::unbounded()
        },
        JointKind::Fixed => JointLimits::unbounded(),
    };
    Ok(Joint {
        name: spec.name.clone(),
        kind: spec.kind,
        parent,
        child,
        origin: spec.origin,
        axis,
        limits,
        mimic: None,
        variable: None,
    })
}

fn spheres_from_collisions(links: &[Link]) -> Vec<LinkSphere> {
    let mut spheres = Vec::new();
    for (i, link) in links.iter().enumerate() {
        for geometry in &link.collisions {
            if let Shape::Sphere { radius } = geometry.shape {
                spheres.push(LinkSphere {
                    link: LinkId(i),
                    center: Point3::from(geometry.origin.translation.vector),
                    radius,
                });
            }
        }
    }
    spheres
}

/// Pairs that touch by construction: links welded together by fixed joints (one rigid
/// body), and rigid bodies joined by a single movable joint.
fn adjacent_link_pairs(links: &[Link], joints: &[Joint]) -> Vec<(LinkId, LinkId)> {
    // Rigid body of each link: links are in preorder, so a parent's body is known first.
    let mut body = vec![0usize; links.len()];
    for (i, link) in links.iter().enumerate() {
        body[i] = match link.parent_joint {
            Some(j) if joints[j.0].kind == JointKind::Fixed => body[joints[j.0].parent.0],
            _ => i,
        };
    }
    let mut body_pairs = Vec::new();
    for joint in joints {
        if joint.kind.is_movable() {
            body_pairs.push((body[joint.parent.0], body[joint.child.0]));
        }
    }
    let mut pairs = Vec::new();
    for a in 0..links.len() {
        for b in (a + 1)..links.len() {
            let (ba, bb) = (body[a], body[b]);
            if ba == bb || body_pairs.contains(&(ba, bb)) || body_pairs.contains(&(bb, ba)) {
                pairs.push((LinkId(a), LinkId(b)));
            }
        }
    }
    pairs
}
