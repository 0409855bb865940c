//! `inverse-kinematics`: a collision-free arm configuration holding object `o` with grasp `g`
//! when `o` is at pose `p`.
//!
//! The tool link must reach `p · g.object_from_tcp` (in the robot's base frame) within the
//! context's IK tolerances (1 mm and 1° by default). The first attempt starts from the
//! current configuration, so the answer tends to be the nearest arm posture (the one the
//! paper's effort term d̄_opt rewards); later attempts restart from configurations drawn from
//! the call's seed. A solution is kept only if
//! - it lies within the joint limits,
//! - the arm is free of the scene and of itself, with the fingers opened around the object
//!   (`g.width` plus the gripper's clearance) and with the fingers as the configuration has
//!   them; the grasped object's own body is ignored (the fingers straddle it), and
//! - the approach pose, backed off by `g.approach_distance` along the tool's approach axis,
//!   is reachable from it by IK and collision-free too.
//!
//! Before any IK is run, the hand is checked where the grasp and the approach put it: the
//! links carried by the arm's last joint (hand and fingers, at both finger settings) are
//! rigid with the tool link, so their collision spheres stand wherever the tool is. A sphere
//! that is within the world's margin of a body even after shrinking it by the IK tolerances'
//! worst displacement of its centre (the position tolerance plus the angle tolerance times
//! its distance from the tool point) collides at every configuration IK could return, so
//! the tuple fails at once, exactly as the 50 rejected attempts would have failed it.
//!
//! Values outside the arm's chain (the fingers) are copied from the current configuration,
//! so consecutive configurations differ only in the arm joints a motion planner moves.
//! Batches run the same per-tuple solve on rayon; every tuple's seed is derived from the
//! context's seed and its own inputs, so batch and single calls agree exactly.

use nalgebra::Translation3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::gripper::ParallelGripper;
use super::hand_check::HandModels;
use super::inputs;
use super::seeding::call_seed;
use crate::geometry::Pose;
use crate::geometry::collision::RobotCollisionChecker;
use crate::robot::{IkConfig, IkError};
use crate::streams::context::{RobotContext, StreamContext};
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{Stream, StreamInstance};
use crate::streams::value::Value;

/// The built-in's name.
pub const NAME: &str = "inverse-kinematics";

/// Collision-free IK for a grasp of an object at a pose.
#[derive(Debug, Clone)]
pub struct InverseKinematics {
    gripper: ParallelGripper,
    hand_check: bool,
}

impl Default for InverseKinematics {
    /// The Panda hand, with the hand check before IK.
    fn default() -> Self {
        InverseKinematics::new(ParallelGripper::default())
    }
}

/// A solved grasp: the configuration and its approach configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspConfiguration {
    /// The configuration at the grasp (the stream's output).
    pub q: Vec<f64>,
    /// A configuration at the approach pose, reached from `q` by IK.
    pub approach: Vec<f64>,
}

impl InverseKinematics {
    /// IK for `gripper` (its finger joint and clearance set the opening checked).
    pub fn new(gripper: ParallelGripper) -> Self {
        InverseKinematics {
            gripper,
            hand_check: true,
        }
    }

    /// The same stream without the hand check before IK (see the module docs): every tuple
    /// runs the full solve. Outputs are the same; failures only take longer.
    pub fn without_hand_check(mut self) -> Self {
        self.hand_check = false;
        self
    }

    /// Solves one `(object, pose, grasp)` tuple.
    pub fn solve(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<GraspConfiguration, StreamError> {
        self.solve_with_hands(inputs, ctx, &HandModels::default())
    }

    /// [`InverseKinematics::solve`] with the hand models of `ctx`'s robot taken from (and
    /// added to) `hands`.
    fn solve_with_hands(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        hands: &HandModels,
    ) -> Result<GraspConfiguration, StreamError> {
        let scene = inputs::scene(NAME, ctx)?;
        let robot = inputs::robot(NAME, ctx)?;
        let object = inputs::scene_object(NAME, scene, inputs, 0)?;
        let pose = inputs::pose(NAME, inputs, 1)?;
        let grasp = inputs::grasp(NAME, inputs, 2)?;
        if !(grasp.approach_distance.is_finite() && grasp.approach_distance >= 0.0) {
            return Err(StreamError::bad_input(
                NAME,
                2,
                "has a negative approach distance",
            ));
        }
        let world = inputs::collision_world(NAME, ctx)?;
        let base_from_world = robot.world_from_base.inverse();
        let tcp = pose * grasp.object_from_tcp;
        let target = base_from_world * tcp;
        let approach_target =
            base_from_world * (tcp * Translation3::new(0.0, 0.0, -grasp.approach_distance));
        let opening = grasp.width + 2.0 * self.gripper.clearance;
        // Checked first: most tuples it refuses never need the checker or the solvers.
        let opened = self
            .gripper
            .with_opening(&robot.model, &robot.conf, opening);
        let hand_blocked = self.hand_check
            && [robot.conf.as_slice(), opened.as_slice()].iter().any(|q| {
                let hand = hands.at(robot, q);
                [&target, &approach_target]
                    .iter()
                    .any(|tool| hand.blocked_at(robot, &world, &[object.id()], tool))
            });
        if hand_blocked {
            return Err(StreamError::failed(
                NAME,
                format!(
                    "the hand collides grasping `{}` with the tool at ({:.3}, {:.3}, {:.3}) or \
                     at its approach, whatever the arm configuration",
                    object.name(),
                    tcp.translation.vector.x,
                    tcp.translation.vector.y,
                    tcp.translation.vector.z
                ),
            ));
        }

        let checker = RobotCollisionChecker::new(&robot.model, &world, robot.world_from_base)
            .ignoring_objects([object.id()]);
        let usable = |q: &[f64]| {
            robot.model.within_limits(q, 1e-9)
                && checker.is_free_both(q, &self.gripper.with_opening(&robot.model, q, opening))
        };

        // The approach is solved from the grasp configuration only: a nearby posture of the
        // same arm branch, so the straight retreat between them stays short.
        let approach_solver = robot.ik.clone().with_config(IkConfig {
            max_attempts: 1,
            ..*robot.ik.config()
        });
        let solve_approach = |q: &[f64]| -> Option<Vec<f64>> {
            // One attempt from `q`: the generator is never drawn from.
            let mut unused = ChaCha8Rng::seed_from_u64(0);
            approach_solver
                .solve_with(&approach_target, Some(q), &usable, &mut unused)
                .ok()
                .map(|s| s.q)
        };
        // The approach found while accepting a configuration is the one returned with it.
        let approach_of_accepted = std::sync::Mutex::new(None);
        let accept = |q: &[f64]| {
            if !usable(q) {
                return false;
            }
            let approach = solve_approach(q);
            let found = approach.is_some();
            if found && let Ok(mut slot) = approach_of_accepted.lock() {
                *slot = approach;
            }
            found
        };

        let mut rng = ChaCha8Rng::seed_from_u64(call_seed(ctx.seed, NAME, inputs));
        match robot
            .ik
            .solve_with(&target, Some(&robot.conf), &accept, &mut rng)
        {
            Ok(solution) => {
                let approach = approach_of_accepted
                    .into_inner()
                    .ok()
                    .flatten()
                    .or_else(|| solve_approach(&solution.q))
                    .ok_or_else(|| {
                        StreamError::failed(NAME, "the approach pose became unreachable")
                    })?;
                Ok(GraspConfiguration {
                    q: solution.q,
                    approach,
                })
            }
            Err(error) => Err(self.describe_failure(robot, object.name(), &tcp, error)),
        }
    }

    fn describe_failure(
        &self,
        robot: &RobotContext,
        object: &str,
        tcp: &Pose,
        error: IkError,
    ) -> StreamError {
        let t = tcp.translation.vector;
        match error {
            IkError::NonFiniteTarget => StreamError::bad_input(NAME, 1, "gives a non-finite pose"),
            IkError::Kinematics(e) => StreamError::MissingContext {
                stream: NAME.into(),
                what: if matches!(e, crate::robot::KinematicsError::WrongDof { .. }) {
                    "a current configuration of the robot model's length"
                } else {
                    "a valid robot model and IK chain"
                },
            },
            IkError::NoSolution { .. } | IkError::OutOfReach { .. } => StreamError::failed(
                NAME,
                format!(
                    "no collision-free configuration of `{}` grasps `{object}` with the tool at \
                     ({:.3}, {:.3}, {:.3}): {error}",
                    robot.model.name(),
                    t.x,
                    t.y,
                    t.z
                ),
            ),
        }
    }

    fn outputs(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
        hands: &HandModels,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        if max_outputs == 0 {
            return Ok(Vec::new());
        }
        let solved = self.solve_with_hands(inputs, ctx, hands)?;
        Ok(vec![StreamOutput::one(Value::Conf(solved.q))])
    }
}

struct IkInstance<'s> {
    stream: &'s InverseKinematics,
    inputs: Option<Vec<Value>>,
}

impl StreamInstance for IkInstance<'_> {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        match self.inputs.take() {
            Some(inputs) => Ok(self
                .stream
                .outputs(&inputs, ctx, 1, &HandModels::default())?
                .pop()),
            None => Ok(None),
        }
    }
}

impl Stream for InverseKinematics {
    fn name(&self) -> &str {
        NAME
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Function
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(3, 1)
    }

    fn description(&self) -> &str {
        "collision-free arm configuration for a grasp of an object at a pose, approach checked"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        _ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        Ok(Box::new(IkInstance {
            stream: self,
            inputs: Some(inputs.to_vec()),
        }))
    }

    /// Solves the tuples in parallel, building each hand model once for all of them; each
    /// tuple's result equals a single call's.
    fn evaluate_batch(
        &self,
        inputs: &[Vec<Value>],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Vec<Result<Vec<StreamOutput>, StreamError>> {
        let hands = HandModels::default();
        inputs
            .par_iter()
            .map(|tuple| self.outputs(tuple, ctx, max_outputs, &hands))
            .collect()
    }
}
