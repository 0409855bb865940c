//! Checking a trajectory before the simulated arm follows it: start, joint limits, velocity
//! limits, and dense collision checking of arm, self and held object along every segment.

use crate::exec::{Contact, ExecError};
use crate::geometry::collision::{
    CollisionWorld, RobotCollisionChecker, SelfContact, SphereContact, WorldSphere,
    signed_distance_local,
};
use crate::geometry::convert::ParryShape;
use crate::geometry::{ObjectId, Pose, Shape};
use crate::robot::{JointTrajectory, RobotModel};

use super::config::MotionCheckConfig;
use super::gripper::GripperModel;
use super::primitives::ScenePrimitives;

/// Most interpolated configurations checked on one segment (bounds the work a huge jump in a
/// user's trajectory can cause).
const MAX_STEPS_PER_SEGMENT: usize = 1 << 16;

/// How much deeper than at a motion's start the arm may press into an object it starts in
/// contact with while it withdraws, metres: the interpolation between checked states.
pub(crate) const WITHDRAW_TOLERANCE: f64 = 1e-3;

/// An object the arm touches at a motion's start and may keep touching, without a break and
/// no deeper than `limit`, while it moves away: the motion leaves a contact it did not make.
#[derive(Clone, Copy, Debug)]
struct Withdrawing {
    object: ObjectId,
    /// Deepest penetration allowed, metres (unbounded for the object just released, which
    /// the opened fingers still surround).
    limit: f64,
}

/// An object between the fingers.
#[derive(Clone, Debug)]
pub(crate) struct HeldObject {
    pub(crate) id: ObjectId,
    pub(crate) shape: Shape,
    pub(crate) parry: ParryShape,
    /// Its pose in the TCP frame.
    pub(crate) object_in_tcp: Pose,
}

/// Everything a motion is checked against.
pub(crate) struct MotionScene<'a> {
    pub(crate) model: &'a RobotModel,
    pub(crate) world: &'a CollisionWorld,
    pub(crate) primitives: &'a ScenePrimitives,
    pub(crate) base: Pose,
    pub(crate) gripper: &'a GripperModel,
    pub(crate) held: Option<&'a HeldObject>,
    /// The gripper opening every checked configuration is given.
    pub(crate) opening: f64,
    pub(crate) config: &'a MotionCheckConfig,
}

/// A trajectory found safe to follow.
#[derive(Clone, Debug)]
pub(crate) struct CheckedMotion {
    /// The last configuration (gripper values from the gripper).
    pub(crate) final_q: Vec<f64>,
    pub(crate) checked_states: usize,
    pub(crate) joint_path_length: f64,
    pub(crate) tcp_path_length: f64,
    /// Whether the arm still touches the just-released object at the end.
    pub(crate) still_touching_released: bool,
}

impl MotionScene<'_> {
    /// Checks `trajectory` from the configuration `current`. `allowed` may be touched by arm
    /// and held object. An object the arm already touches at the first configuration may be
    /// touched as long as it is touched without interruption from there on: the arm
    /// withdraws from a contact it starts in (fingers opened against a neighbour, say) but
    /// may not press more than [`WITHDRAW_TOLERANCE`] deeper into it; `released` (the object
    /// just let go of) may be touched at any depth, so the fingers can withdraw from around
    /// it.
    pub(crate) fn check(
        &self,
        trajectory: &JointTrajectory,
        current: &[f64],
        allowed: &[ObjectId],
        released: Option<ObjectId>,
    ) -> Result<CheckedMotion, ExecError> {
        check_shape(trajectory, self.model.dof())?;
        let states: Vec<Vec<f64>> = trajectory
            .waypoints
            .iter()
            .map(|w| {
                let mut q = w.clone();
                self.gripper.set_opening(self.model, &mut q, self.opening);
                q
            })
            .collect();
        let Some(first) = states.first() else {
            return Err(ExecError::InvalidTrajectory {
                reason: "a trajectory needs at least one waypoint".into(),
            });
        };
        self.check_start(first, current)?;
        self.check_limits(&states)?;
        if self.config.check_velocity_limits {
            self.check_velocities(&states, &trajectory.times)?;
        }
        self.check_collisions(&states, allowed, released)
    }

    fn joint_name(&self, index: usize) -> String {
        self.model
            .active_joint_names()
            .get(index)
            .map_or_else(|| format!("#{index}"), |s| (*s).to_owned())
    }

    fn check_start(&self, first: &[f64], current: &[f64]) -> Result<(), ExecError> {
        let worst = self
            .gripper
            .arm_joints
            .iter()
            .map(|&i| {
                let a = first.get(i).copied().unwrap_or(f64::NAN);
                let b = current.get(i).copied().unwrap_or(f64::NAN);
                (i, (a - b).abs())
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((i, difference))
                if difference.is_nan() || difference > self.config.start_tolerance =>
            {
                Err(ExecError::StartMismatch {
                    joint: self.joint_name(i),
                    difference,
                    tolerance: self.config.start_tolerance,
                })
            }
            _ => Ok(()),
        }
    }

    fn check_limits(&self, states: &[Vec<f64>]) -> Result<(), ExecError> {
        let tolerance = self.config.limit_tolerance;
        let limits = self.model.joint_limits();
        for (waypoint, q) in states.iter().enumerate() {
            for &i in &self.gripper.arm_joints {
                let (Some(&value), Some(&(lower, upper))) = (q.get(i), limits.get(i)) else {
                    continue;
                };
                if value < lower - tolerance || value > upper + tolerance {
                    return Err(ExecError::JointLimit {
                        waypoint,
                        joint: self.joint_name(i),
                        value,
                        lower,
                        upper,
                    });
                }
            }
        }
        Ok(())
    }

    fn check_velocities(&self, states: &[Vec<f64>], times: &[f64]) -> Result<(), ExecError> {
        let limits = self.model.velocity_limits();
        let slack = 1.0 + self.config.velocity_tolerance;
        for (segment, (pair, t)) in states.windows(2).zip(times.windows(2)).enumerate() {
            let (Some(a), Some(b), Some(t0), Some(t1)) =
                (pair.first(), pair.get(1), t.first(), t.get(1))
            else {
                continue;
            };
            let dt = t1 - t0;
            for &i in &self.gripper.arm_joints {
                let (Some(x), Some(y), Some(&limit)) = (a.get(i), b.get(i), limits.get(i)) else {
                    continue;
                };
                // A zero limit means the model states none.
                if limit <= 0.0 {
                    continue;
                }
                let velocity = (y - x).abs() / dt;
                if velocity > limit * slack {
                    return Err(ExecError::VelocityLimit {
                        waypoint: segment + 1,
                        joint: self.joint_name(i),
                        velocity,
                        limit,
                    });
                }
            }
        }
        Ok(())
    }

    fn check_collisions(
        &self,
        states: &[Vec<f64>],
        allowed: &[ObjectId],
        released: Option<ObjectId>,
    ) -> Result<CheckedMotion, ExecError> {
        let checker = RobotCollisionChecker::new(self.model, self.world, self.base);
        let mut scratch = Scratch::default();
        let Some(first) = states.first() else {
            return Err(ExecError::InvalidTrajectory {
                reason: "a trajectory needs at least one waypoint".into(),
            });
        };
        let mut withdrawing =
            self.start_contacts(&checker, first, allowed, released, &mut scratch)?;
        let mut checked_states = 0;
        let mut tcp_path_length = 0.0;
        let mut last_tcp: Option<Pose> = None;
        let mut visit = |q: &[f64],
                         waypoint: usize,
                         fraction: f64,
                         withdrawing: &mut Vec<Withdrawing>|
         -> Result<(), ExecError> {
            checked_states += 1;
            let (contacts, tcp) =
                self.contacts_at(&checker, q, allowed, withdrawing, &mut scratch)?;
            if !contacts.is_empty() {
                return Err(ExecError::Collision {
                    waypoint,
                    fraction,
                    contacts,
                });
            }
            if let Some(previous) = last_tcp {
                tcp_path_length += (tcp.translation.vector - previous.translation.vector).norm();
            }
            last_tcp = Some(tcp);
            Ok(())
        };
        visit(first, 0, 1.0, &mut withdrawing)?;
        let mut joint_path_length = 0.0;
        let mut q = first.clone();
        for (segment, pair) in states.windows(2).enumerate() {
            let (Some(a), Some(b)) = (pair.first(), pair.get(1)) else {
                continue;
            };
            let span = self
                .gripper
                .arm_joints
                .iter()
                .map(|&i| (b[i] - a[i]).abs())
                .fold(0.0, f64::max);
            joint_path_length += self
                .gripper
                .arm_joints
                .iter()
                .map(|&i| (b[i] - a[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let steps =
                ((span / self.config.resolution).ceil() as usize).clamp(1, MAX_STEPS_PER_SEGMENT);
            for k in 1..=steps {
                let s = k as f64 / steps as f64;
                for ((v, x), y) in q.iter_mut().zip(a).zip(b) {
                    *v = x + s * (y - x);
                }
                visit(&q, segment + 1, s, &mut withdrawing)?;
            }
        }
        let final_q = states.last().cloned().unwrap_or_else(|| first.clone());
        Ok(CheckedMotion {
            final_q,
            checked_states,
            joint_path_length,
            tcp_path_length,
            still_touching_released: released
                .is_some_and(|id| withdrawing.iter().any(|w| w.object == id)),
        })
    }

    /// The objects the arm touches at `first` (besides `allowed` and the held object), each
    /// allowed its depth there plus [`WITHDRAW_TOLERANCE`]; `released` at any depth.
    fn start_contacts(
        &self,
        checker: &RobotCollisionChecker<'_>,
        first: &[f64],
        allowed: &[ObjectId],
        released: Option<ObjectId>,
        scratch: &mut Scratch,
    ) -> Result<Vec<Withdrawing>, ExecError> {
        let (spheres, _) = checker.spheres_at(first)?;
        scratch.ignore.clear();
        scratch.ignore.extend_from_slice(allowed);
        scratch.ignore.extend(self.held.map(|h| h.id));
        self.world
            .colliding_pairs(&spheres, &scratch.ignore, &mut scratch.pairs);
        let mut withdrawing: Vec<Withdrawing> = released
            .map(|object| Withdrawing {
                object,
                limit: f64::INFINITY,
            })
            .into_iter()
            .collect();
        for pair in &scratch.pairs {
            let depth = -pair.distance + WITHDRAW_TOLERANCE;
            match withdrawing.iter_mut().find(|w| w.object == pair.object) {
                Some(w) => w.limit = w.limit.max(depth),
                None => withdrawing.push(Withdrawing {
                    object: pair.object,
                    limit: depth,
                }),
            }
        }
        Ok(withdrawing)
    }

    /// Everything in collision at `q`, and the TCP's world pose there. An object in
    /// `withdrawing` that the arm no longer touches leaves it for good; one it touches within
    /// its limit is no contact.
    fn contacts_at(
        &self,
        checker: &RobotCollisionChecker<'_>,
        q: &[f64],
        allowed: &[ObjectId],
        withdrawing: &mut Vec<Withdrawing>,
        scratch: &mut Scratch,
    ) -> Result<(Vec<Contact>, Pose), ExecError> {
        let (spheres, poses) = checker.spheres_at(q)?;
        let tcp = poses
            .get(self.gripper.tcp.0)
            .map(|p| self.base * p)
            .unwrap_or(self.base);
        let margin = self.world.margin();
        scratch.ignore.clear();
        scratch.ignore.extend_from_slice(allowed);
        scratch.ignore.extend(self.held.map(|h| h.id));
        withdrawing.retain(|w| {
            let depth = spheres
                .iter()
                .filter_map(|s| self.world.sphere_distance(&s.center, s.radius, w.object))
                .map(|(d, _)| -d)
                .fold(f64::NEG_INFINITY, f64::max);
            let touching = -depth < margin;
            if touching && depth <= w.limit {
                scratch.ignore.push(w.object);
            }
            touching
        });
        let mut contacts = Vec::new();
        self.world
            .colliding_pairs(&spheres, &scratch.ignore, &mut scratch.pairs);
        self.arm_contacts(&spheres, &scratch.pairs, &mut contacts);
        checker
            .self_pairs()
            .contacts(&spheres, 0.0, &mut scratch.self_contacts);
        self.self_contacts(&spheres, &scratch.self_contacts, &mut contacts);
        if let Some(held) = self.held {
            self.held_contacts(held, &spheres, &tcp, allowed, &mut contacts);
        }
        Ok((contacts, tcp))
    }

    /// The robot's contacts at one configuration (for the initial-state check).
    pub(crate) fn contacts(&self, q: &[f64]) -> Result<Vec<Contact>, ExecError> {
        let checker = RobotCollisionChecker::new(self.model, self.world, self.base);
        let (contacts, _) =
            self.contacts_at(&checker, q, &[], &mut Vec::new(), &mut Scratch::default())?;
        Ok(contacts)
    }

    fn link_name(&self, sphere: Option<&WorldSphere>) -> String {
        sphere
            .and_then(|s| self.model.link(s.link))
            .map_or_else(|| "?".to_owned(), |l| l.name.clone())
    }

    fn arm_contacts(
        &self,
        spheres: &[WorldSphere],
        pairs: &[SphereContact],
        out: &mut Vec<Contact>,
    ) {
        for pair in pairs {
            let link = self.link_name(spheres.get(pair.sphere));
            let depth = -pair.distance;
            let existing = out.iter_mut().find_map(|c| match c {
                Contact::ArmScene {
                    link: l,
                    object,
                    depth: d,
                    ..
                } if *l == link && *object == pair.object => Some(d),
                _ => None,
            });
            match existing {
                Some(d) => *d = d.max(depth),
                None => out.push(Contact::ArmScene {
                    link,
                    object: pair.object,
                    object_name: self.primitives.name(pair.object).to_owned(),
                    depth,
                }),
            }
        }
    }

    fn self_contacts(
        &self,
        spheres: &[WorldSphere],
        pairs: &[SelfContact],
        out: &mut Vec<Contact>,
    ) {
        for pair in pairs {
            let link_a = self.link_name(spheres.get(pair.a));
            let link_b = self.link_name(spheres.get(pair.b));
            let depth = -pair.distance;
            let existing = out.iter_mut().find_map(|c| match c {
                Contact::SelfCollision {
                    link_a: a,
                    link_b: b,
                    depth: d,
                } if *a == link_a && *b == link_b => Some(d),
                _ => None,
            });
            match existing {
                Some(d) => *d = d.max(depth),
                None => out.push(Contact::SelfCollision {
                    link_a,
                    link_b,
                    depth,
                }),
            }
        }
    }

    fn held_contacts(
        &self,
        held: &HeldObject,
        spheres: &[WorldSphere],
        tcp: &Pose,
        allowed: &[ObjectId],
        out: &mut Vec<Contact>,
    ) {
        let pose = tcp * held.object_in_tcp;
        let mut ignore = allowed.to_vec();
        ignore.push(held.id);
        for (object, depth) in self.primitives.penetrations(
            &held.shape,
            &held.parry,
            &pose,
            &ignore,
            self.config.held_penetration_tolerance,
        ) {
            out.push(Contact::HeldScene {
                held: held.id,
                object,
                object_name: self.primitives.name(object).to_owned(),
                depth,
            });
        }
        let aabb = held.shape.aabb(&pose);
        let mut links_hit: Vec<String> = Vec::new();
        for s in spheres {
            if self.gripper.hand_links.contains(&s.link)
                || aabb.distance_squared_to_point(&s.center) > s.radius * s.radius
            {
                continue;
            }
            let local = pose.inverse_transform_point(&s.center);
            if signed_distance_local(&held.shape, &local).0 < s.radius {
                let link = self.link_name(Some(s));
                if !links_hit.contains(&link) {
                    links_hit.push(link);
                }
            }
        }
        out.extend(links_hit.into_iter().map(|link| Contact::HeldArm {
            held: held.id,
            link,
        }));
    }
}

/// Buffers reused across the configurations of one check.
#[derive(Default)]
struct Scratch {
    ignore: Vec<ObjectId>,
    pairs: Vec<SphereContact>,
    self_contacts: Vec<SelfContact>,
}

/// Checks that `trajectory` is well formed (times and waypoints agree, see
/// [`JointTrajectory::validate`]) and that every waypoint has `dof` values.
pub(crate) fn check_shape(trajectory: &JointTrajectory, dof: usize) -> Result<(), ExecError> {
    trajectory
        .validate()
        .map_err(|e| ExecError::InvalidTrajectory {
            reason: e.to_string(),
        })?;
    if let Some(bad) = trajectory.waypoints.iter().position(|w| w.len() != dof) {
        return Err(ExecError::InvalidTrajectory {
            reason: format!(
                "waypoint {bad} has {} values; the robot has {dof}",
                trajectory.waypoints.get(bad).map_or(0, Vec::len)
            ),
        });
    }
    Ok(())
}
