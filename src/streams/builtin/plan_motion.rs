//! `plan-motion`: a collision-free arm trajectory from `q1` to `q2`, given where objects
//! rest and what the hand holds.
//!
//! The planning scene is the context's scene with the `at-pose` fluents applied (each object
//! moved to its pose) and, for a `holding (o, g)` fluent, `o` taken out of the scene and
//! carried by the tool link with grasp `g`. The motion itself comes from
//! [`crate::motion::MotionPlanner`]: the straight joint line when it is free, else the
//! batched trajectory optimiser, else RRT-Connect, every path checked densely at
//! [`StreamParams::collision_resolution`] and timed within the joint limits.
//!
//! Contacts that the actions themselves make are allowed: movable objects that the fingers
//! touch at `q1` or `q2` (the object about to be grasped or just released), and
//! bodies the held object touches at either end (its support when it is picked up or put
//! down), which it may rest against along the way but not sink into by more than
//! [`HELD_TOUCH_DEPTH`] (so a carry cannot drag it through a shelf board). Only the arm's
//! joints are planned; when `q2`'s other values (the fingers) differ from `q1`'s, the
//! trajectory ends with a final segment moving only them, checked too.
//!
//! [`StreamParams::collision_resolution`]: crate::streams::StreamParams::collision_resolution

use super::gripper::ParallelGripper;
use super::inputs;
use super::seeding::call_seed;
use crate::geometry::collision::{CollisionWorld, RobotCollisionChecker, robot_spheres_at};
use crate::geometry::{Aabb, KeepOutBox, ObjectId, Pose, Scene, SceneObject, Shape};
use crate::motion::{
    Endpoint, HeldObject, MotionConfig, MotionError, MotionPlanner, MotionRequest, MotionScene,
};
use crate::robot::{JointTrajectory, LinkId};
use crate::streams::context::{FluentFact, RobotContext, StreamContext};
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{Stream, StreamInstance};
use crate::streams::value::{Grasp, Value};

/// The built-in's name.
pub const NAME: &str = "plan-motion";

/// The fluent naming where an object rests.
const AT_POSE: &str = "at-pose";
/// The fluent naming what the hand holds.
const HOLDING: &str = "holding";

/// Collision-free motions through [`crate::motion::MotionPlanner`].
#[derive(Debug, Clone, Default)]
pub struct PlanMotion {
    gripper: ParallelGripper,
    motion: MotionConfig,
}

/// The object the hand carries during a motion.
struct Carried {
    id: ObjectId,
    shape: crate::geometry::Shape,
    grasp: Grasp,
}

impl PlanMotion {
    /// Motions for a robot with `gripper` (its hand links may touch what they grasp),
    /// planned with `motion` (its `seed` and `dense_resolution` are set per call from the
    /// context).
    pub fn new(gripper: ParallelGripper, motion: MotionConfig) -> Self {
        PlanMotion { gripper, motion }
    }

    /// Plans the motion for `(q1, q2)`.
    pub fn plan(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<JointTrajectory, StreamError> {
        let scene = inputs::scene(NAME, ctx)?;
        let robot = inputs::robot(NAME, ctx)?;
        let q1 = inputs::conf(NAME, inputs, 0, robot)?;
        let q2 = inputs::conf(NAME, inputs, 1, robot)?;
        let (mut planning_scene, carried) = apply_fluents(scene, robot, ctx.fluents)?;
        if !ctx.params.keep_out.is_empty() {
            add_keep_out(
                &mut planning_scene,
                robot,
                carried.as_ref(),
                &ctx.params.keep_out,
                &[q1, q2],
            )
            .map_err(|e| bad_conf(&e))?;
        }
        let motion_scene =
            MotionScene::new(&planning_scene).with_floor(robot.world_from_base.translation.z);
        let hand = self.gripper.hand_link_ids(&robot.model);
        let held = carried.as_ref().map(|c| {
            HeldObject::new(
                c.shape.clone(),
                robot.tool_link,
                c.grasp.object_from_tcp.inverse(),
            )
            .ignoring_links(hand.iter().copied())
        });
        let held = match held {
            Some(h) => {
                let touched =
                    held_contacts(robot, &motion_scene, &h, &[q1, q2]).map_err(|e| bad_conf(&e))?;
                Some(h.touching(touched, HELD_TOUCH_DEPTH))
            }
            None => None,
        };
        let fingers = self.gripper.finger_link_ids(&robot.model);
        let ignore = finger_contacts(robot, &planning_scene, &motion_scene, &fingers, &[q1, q2])
            .map_err(|e| bad_conf(&e))?;

        let planner = MotionPlanner::new(&robot.model)
            .and_then(|p| {
                p.with_config(MotionConfig {
                    seed: call_seed(ctx.seed, NAME, inputs),
                    dense_resolution: ctx.params.collision_resolution,
                    ..self.motion
                })
            })
            .map_err(|e| StreamError::MissingContext {
                stream: NAME.into(),
                what: match e {
                    MotionError::InvalidConfig { .. } => {
                        "a finite, positive `collision_resolution` parameter"
                    }
                    _ => "a robot model the motion planner supports",
                },
            })?;
        let planned = planner.planned_joints();
        // The arm moves first; the other values (fingers) follow at the end.
        let mut arm_goal = q1.to_vec();
        for &v in planned.variables() {
            if let (Some(slot), Some(&value)) = (arm_goal.get_mut(v), q2.get(v)) {
                *slot = value;
            }
        }
        let mut request = MotionRequest::new(q1, &arm_goal)
            .ignoring(&ignore)
            .with_seed(call_seed(ctx.seed, NAME, inputs));
        if let Some(h) = &held {
            request = request.holding(h);
        }
        let plan = planner
            .plan_request(&motion_scene, &request)
            .map_err(|e| motion_failure(&e))?;
        let mut trajectory = plan.trajectory;
        if arm_goal.as_slice() != q2 {
            self.append_unplanned(
                robot,
                &motion_scene,
                held.as_ref(),
                &ignore,
                &mut trajectory,
                q2,
                ctx,
            )?;
        }
        Ok(trajectory)
    }

    /// Appends the move of the unplanned values from the trajectory's end to `q2`, after
    /// checking it densely.
    #[allow(clippy::too_many_arguments)]
    fn append_unplanned(
        &self,
        robot: &RobotContext,
        motion_scene: &MotionScene,
        held: Option<&HeldObject>,
        ignore: &[ObjectId],
        trajectory: &mut JointTrajectory,
        q2: &[f64],
        ctx: &StreamContext<'_>,
    ) -> Result<(), StreamError> {
        let Some(end) = trajectory.end().map(<[f64]>::to_vec) else {
            return Err(StreamError::failed(
                NAME,
                "the planner returned an empty trajectory",
            ));
        };
        let mut checker = RobotCollisionChecker::new(
            &robot.model,
            motion_scene.collision_world(),
            robot.world_from_base,
        )
        .ignoring_objects(ignore.iter().copied());
        if let Some(h) = held {
            checker = checker.with_attached(h.attached_object());
        }
        let segment = JointTrajectory {
            waypoints: vec![end.clone(), q2.to_vec()],
            times: vec![0.0, 1.0],
        };
        if let Some(bad) = segment
            .densified(ctx.params.collision_resolution)
            .iter()
            .position(|q| !checker.is_free(q))
        {
            return Err(StreamError::failed(
                NAME,
                format!("moving the fingers to the goal's opening collides (step {bad})"),
            ));
        }
        // As fast as the slowest moving value allows.
        let limits = robot.model.velocity_limits();
        let duration = end
            .iter()
            .zip(q2)
            .zip(limits)
            .map(|((a, b), &v)| {
                let v = if v.is_finite() && v > 0.0 { v } else { 1.0 };
                (b - a).abs() / v
            })
            .fold(1e-3, f64::max);
        let t_end = trajectory.duration();
        trajectory.waypoints.push(q2.to_vec());
        trajectory.times.push(t_end + duration);
        trajectory
            .validate()
            .map_err(|e| StreamError::failed(NAME, format!("invalid trajectory: {e}")))
    }
}

/// The scene with the `at-pose` fluents applied and the held object taken out.
fn apply_fluents(
    scene: &Scene,
    robot: &RobotContext,
    fluents: &[FluentFact],
) -> Result<(Scene, Option<Carried>), StreamError> {
    let malformed = |what: &'static str| StreamError::MissingContext {
        stream: NAME.into(),
        what,
    };
    let mut planning = scene.clone();
    planning.set_robot_base(robot.world_from_base);
    let mut carried = None;
    for fact in fluents {
        match fact.predicate.as_str() {
            AT_POSE => {
                let (Some(Value::Symbol(name)), Some(Value::Pose(pose))) =
                    (fact.args.first(), fact.args.get(1))
                else {
                    return Err(malformed("`at-pose` fluents of an object name and a pose"));
                };
                let id = object_id(scene, name)
                    .ok_or_else(|| malformed("`at-pose` fluents naming objects of the scene"))?;
                planning
                    .set_pose(id, *pose)
                    .map_err(|_| malformed("`at-pose` fluents naming objects of the scene"))?;
            }
            HOLDING => {
                let (Some(Value::Symbol(name)), Some(Value::Grasp(grasp))) =
                    (fact.args.first(), fact.args.get(1))
                else {
                    return Err(malformed("`holding` fluents of an object name and a grasp"));
                };
                let object = scene
                    .find(name)
                    .ok_or_else(|| malformed("`holding` fluents naming objects of the scene"))?;
                if carried.is_some() {
                    return Err(malformed("at most one `holding` fluent"));
                }
                carried = Some(Carried {
                    id: object.id(),
                    shape: object.shape().clone(),
                    grasp: grasp.clone(),
                });
            }
            _ => {}
        }
    }
    if let Some(c) = &carried {
        planning.remove(c.id);
    }
    Ok((planning, carried))
}

/// Keep-out boxes closer than this to the arm or the held object at an end of a motion are
/// left out, metres: the motion starts or ends there, so it may pass through them.
const KEEP_OUT_ENDPOINT_MARGIN: f64 = 0.01;

/// Configurations sampled on the joint-space line between a motion's ends to bound where it
/// goes.
const KEEP_OUT_LINE_SAMPLES: usize = 8;
/// How far beyond the arm's spheres along that line a keep-out box still counts, metres: a
/// detour the planner takes around known obstacles rarely strays farther, and each box left
/// out makes every collision check of the motion cheaper.
const KEEP_OUT_REACH: f64 = 0.15;

/// Adds to `planning`, as fixed obstacles, the keep-out boxes near the arm's straight-line
/// motion between the ends `confs[0]` and `confs[1]` (within [`KEEP_OUT_REACH`]) that
/// neither the arm nor the held object reaches into (within [`KEEP_OUT_ENDPOINT_MARGIN`]) at
/// either end.
fn add_keep_out(
    planning: &mut Scene,
    robot: &RobotContext,
    carried: Option<&Carried>,
    boxes: &[KeepOutBox],
    confs: &[&[f64]; 2],
) -> Result<(), crate::robot::KinematicsError> {
    let [a, b] = *confs;
    let mut swept: Option<Aabb> = None;
    for s in 0..=KEEP_OUT_LINE_SAMPLES {
        let t = s as f64 / KEEP_OUT_LINE_SAMPLES as f64;
        let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect();
        let (spheres, _) = robot_spheres_at(&robot.model, &robot.world_from_base, &q)?;
        for sphere in &spheres {
            let r = sphere.radius + KEEP_OUT_REACH;
            let around = Aabb::new(
                sphere.center - nalgebra::Vector3::repeat(r),
                sphere.center + nalgebra::Vector3::repeat(r),
            );
            swept = Some(swept.map_or(around, |w| w.merged(&around)));
        }
    }
    let Some(swept) = swept else {
        return Ok(());
    };
    let boxes: Vec<&KeepOutBox> = boxes
        .iter()
        .filter(|b| b.shape().aabb(&b.pose).intersects(&swept))
        .collect();
    let mut alone = Scene::new("keep-out");
    let mut ids = Vec::with_capacity(boxes.len());
    for (i, b) in boxes.iter().enumerate() {
        let inflated = Shape::Box {
            half_extents: b.half_extents.add_scalar(KEEP_OUT_ENDPOINT_MARGIN),
        };
        let object =
            SceneObject::new(format!("keep-out-{i}"), inflated, b.pose).with_movable(false);
        // Names are unique, so insertion cannot fail.
        ids.push(alone.insert(object).ok());
    }
    let world = CollisionWorld::new(&alone);
    let mut reached: Vec<ObjectId> = Vec::new();
    for q in confs {
        let (spheres, _) = robot_spheres_at(&robot.model, &robot.world_from_base, q)?;
        reached.extend(world.bodies_hit(&spheres, &[]));
        if let Some(c) = carried {
            let tool = robot.world_from_base * robot.model.link_pose(q, robot.tool_link)?;
            let pose = tool * c.grasp.object_from_tcp.inverse();
            reached.extend(world.shape_contacts(&c.shape, &pose, &[]));
        }
    }
    for (i, (b, id)) in boxes.iter().zip(ids).enumerate() {
        if id.is_some_and(|id| reached.contains(&id)) {
            continue;
        }
        let object =
            SceneObject::new(format!("keep-out-{i}"), b.shape(), b.pose).with_movable(false);
        // A scene object already named so is the user's: its keep-out box is left out.
        let _ = planning.insert(object);
    }
    Ok(())
}

fn object_id(scene: &Scene, name: &str) -> Option<ObjectId> {
    scene.find(name).map(|o| o.id())
}

/// How deep a held object may sink into what it rests on at either end of a motion, metres:
/// a settled object already penetrates its support by up to about a millimetre, and the
/// simulator refuses more than 2 mm.
pub const HELD_TOUCH_DEPTH: f64 = 1.5e-3;

/// Movable objects that the finger links touch at any of `confs`.
fn finger_contacts(
    robot: &RobotContext,
    scene: &Scene,
    motion_scene: &MotionScene,
    fingers: &[LinkId],
    confs: &[&[f64]],
) -> Result<Vec<ObjectId>, crate::robot::KinematicsError> {
    let checker = RobotCollisionChecker::new(
        &robot.model,
        motion_scene.collision_world(),
        robot.world_from_base,
    );
    let spheres = robot.model.collision_spheres();
    let mut out: Vec<ObjectId> = Vec::new();
    for q in confs {
        for contact in checker.report(q)?.scene {
            let on_finger = spheres
                .get(contact.sphere)
                .is_some_and(|s| fingers.contains(&s.link));
            let movable = scene.object(contact.object).is_some_and(|o| o.is_movable());
            if on_finger && movable && !out.contains(&contact.object) {
                out.push(contact.object);
            }
        }
    }
    out.sort_unstable();
    Ok(out)
}

/// Bodies the held object touches at any of `confs`.
fn held_contacts(
    robot: &RobotContext,
    motion_scene: &MotionScene,
    held: &HeldObject,
    confs: &[&[f64]],
) -> Result<Vec<ObjectId>, crate::robot::KinematicsError> {
    let mut out: Vec<ObjectId> = Vec::new();
    for q in confs {
        let link: Pose = robot.world_from_base * robot.model.link_pose(q, held.link())?;
        let pose = link * held.grasp();
        for id in motion_scene
            .collision_world()
            .shape_contacts(held.shape(), &pose, &[])
        {
            if !out.contains(&id) {
                out.push(id);
            }
        }
    }
    out.sort_unstable();
    Ok(out)
}

fn bad_conf(error: &crate::robot::KinematicsError) -> StreamError {
    StreamError::bad_input(
        NAME,
        0,
        format!("is not a configuration of the robot: {error}"),
    )
}

fn motion_failure(error: &MotionError) -> StreamError {
    let index = |endpoint: &Endpoint| match endpoint {
        Endpoint::Start => 0,
        Endpoint::Goal => 1,
    };
    match error {
        MotionError::InvalidConfiguration { endpoint, .. }
        | MotionError::OutOfLimits { endpoint, .. } => {
            StreamError::bad_input(NAME, index(endpoint), error.to_string())
        }
        _ => StreamError::failed(NAME, error.to_string()),
    }
}

struct MotionInstance<'s> {
    stream: &'s PlanMotion,
    inputs: Option<Vec<Value>>,
}

impl StreamInstance for MotionInstance<'_> {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        match self.inputs.take() {
            Some(inputs) => Ok(Some(StreamOutput::one(Value::Trajectory(
                self.stream.plan(&inputs, ctx)?,
            )))),
            None => Ok(None),
        }
    }
}

impl Stream for PlanMotion {
    fn name(&self) -> &str {
        NAME
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Function
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(2, 1)
    }

    fn description(&self) -> &str {
        "collision-free arm trajectory between two configurations (optimiser, RRT-Connect)"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        _ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        Ok(Box::new(MotionInstance {
            stream: self,
            inputs: Some(inputs.to_vec()),
        }))
    }
}
