//! The built-in streams on the shipped shelf scene (problems/shelf/scene.toml) with the
//! Panda: validity of every output, determinism per seed, failure modes, and binding the
//! object-search stream file to the built-ins.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::sync::Arc;

use imagine_tamp::evaluate::{
    normalized_joint_distance, view_cost, viewpoint_reach_effort, visibility_cost,
};
use imagine_tamp::geometry::collision::{CollisionWorld, RobotCollisionChecker};
use imagine_tamp::geometry::{KeepOutBox, Pose, Scene, SceneObject};
use imagine_tamp::pddl::source::SourceFile;
use imagine_tamp::pddl::stream_file::lower_stream;
use imagine_tamp::render::PreparedScene;
use imagine_tamp::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use imagine_tamp::robot::{JointTrajectory, RobotModel};
use imagine_tamp::scenario::{ScenarioKind, ScenarioSpec, generate};
use imagine_tamp::streams::builtin::{
    InverseKinematics, ParallelGripper, SampleGrasp, SamplePlacement, SampleViewpoint,
    VisibilityCost,
};
use imagine_tamp::streams::{
    BindingTable, BuiltinResolver, FluentFact, Grasp, GraspKind, RobotContext, Stream,
    StreamContext, StreamError, StreamOutput, StreamParams, StreamSet, Value, ViewpointOrder,
    ViewpointValue, builtin, declarations,
};
use nalgebra::{Point3, Translation3, Vector3};

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/shelf/scene.toml");
const STREAMS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/streams/object-search.pddl");

struct Fixture {
    scene: Scene,
    world: CollisionWorld,
    robot: RobotContext,
    params: StreamParams,
}

impl Fixture {
    fn new() -> Self {
        Fixture::of(Scene::load(Path::new(SCENE)).unwrap())
    }

    /// The generated shelf the decision bench uses (seed 0, 15 occluders).
    fn generated_shelf() -> Self {
        Self::generated_shelf_of_seed(0)
    }

    fn generated_shelf_of_seed(seed: u64) -> Self {
        let spec = ScenarioSpec::new(ScenarioKind::Shelf, 15, seed).unwrap();
        Fixture::of(generate(&spec).unwrap().scene)
    }

    fn of(scene: Scene) -> Self {
        let world = CollisionWorld::new(&scene);
        let model = RobotModel::panda();
        let tcp = model.require_link(PANDA_TCP_LINK).unwrap();
        let mut conf = PANDA_READY_ARM.to_vec();
        conf.push(0.04);
        let robot = RobotContext::new(model, tcp, *scene.robot_base(), conf).unwrap();
        Fixture {
            scene,
            world,
            robot,
            params: StreamParams::default(),
        }
    }

    fn ctx(&self, seed: u64) -> StreamContext<'_> {
        StreamContext::symbolic(&self.params, seed)
            .with_scene(&self.scene, &self.world)
            .with_robot(&self.robot)
    }

    fn pose_of(&self, name: &str) -> Pose {
        *self.scene.find(name).unwrap().pose()
    }

    /// World pose of the tool link at `q`.
    fn tcp_at(&self, q: &[f64]) -> Pose {
        self.robot.world_from_base * self.robot.model.link_pose(q, self.robot.tool_link).unwrap()
    }
}

fn sym(name: &str) -> Value {
    Value::Symbol(name.into())
}

fn draw(
    stream: &dyn Stream,
    inputs: &[Value],
    ctx: &StreamContext<'_>,
    n: usize,
) -> Result<Vec<StreamOutput>, StreamError> {
    let mut instance = stream.instantiate(inputs, ctx)?;
    let mut out = Vec::new();
    while out.len() < n {
        match instance.next(ctx)? {
            Some(o) => out.push(o),
            None => break,
        }
    }
    Ok(out)
}

fn grasps_of(f: &Fixture, object: &str, seed: u64) -> Vec<Grasp> {
    draw(&SampleGrasp::default(), &[sym(object)], &f.ctx(seed), 100)
        .unwrap()
        .into_iter()
        .map(|o| o.values[0].as_grasp().unwrap().clone())
        .collect()
}

fn assert_bad_input(result: Result<impl std::fmt::Debug, StreamError>, index: usize) {
    match result {
        Err(StreamError::BadInput { index: i, .. }) => assert_eq!(i, index),
        other => panic!("expected BadInput at {index}, got {other:?}"),
    }
}

#[test]
fn grasps_fit_the_gripper_and_the_first_faces_the_robot() {
    let f = Fixture::new();
    let grasps = grasps_of(&f, "soup_can", 1);
    assert!(grasps.iter().any(|g| g.kind == GraspKind::Top));
    assert!(grasps.iter().any(|g| g.kind == GraspKind::Side));
    for g in &grasps {
        // The soup can is 6.6 cm wide whichever way it is grasped; the Panda opens 8 cm.
        assert!((g.width - 0.066).abs() < 1e-9, "{g:?}");
        assert!(g.width <= 0.08);
        assert!(g.approach_distance > 0.0);
    }
    // The robot stands at the origin facing +x; the best grasp comes from the front, so its
    // approach axis points away from the robot.
    let approach =
        f.pose_of("soup_can").rotation * grasps[0].object_from_tcp.rotation * Vector3::z();
    assert_eq!(grasps[0].kind, GraspKind::Side);
    assert!(approach.x > 0.9, "{approach:?}");
    // The cereal box is 5 × 8 cm: only the 5 cm side fits between the fingers.
    for g in grasps_of(&f, "cereal_box", 1) {
        assert!((g.width - 0.05).abs() < 1e-9, "{g:?}");
    }
    // An 8 cm coffee can does not fit at all.
    let coffee = draw(&SampleGrasp::default(), &[sym("coffee_can")], &f.ctx(1), 1);
    assert!(
        matches!(coffee, Err(StreamError::Failed { .. })),
        "{coffee:?}"
    );
}

#[test]
fn grasps_are_deterministic_per_seed() {
    let f = Fixture::new();
    assert_eq!(grasps_of(&f, "soup_can", 4), grasps_of(&f, "soup_can", 4));
    assert_ne!(grasps_of(&f, "soup_can", 4), grasps_of(&f, "soup_can", 5));
    // Boxes have a fixed set of grasps.
    assert_eq!(grasps_of(&f, "tea_box", 4), grasps_of(&f, "tea_box", 5));
}

#[test]
fn a_grasp_call_gives_what_an_instance_gives_first() {
    // `call` tests palms only until it has enough free grasps; the grasps and their order
    // must still be the instance's, whose palm-blocked grasps all come last.
    let f = Fixture::new();
    let stream = SampleGrasp::default();
    let world = &f.world;
    let mut saw_blocked_first_cut = false;
    for object in [
        "soup_can",
        "cereal_box",
        "tea_box",
        "tomato_can",
        "spice_jar",
    ] {
        for seed in 0..3 {
            let ctx = f.ctx(seed);
            let all = draw(&stream, &[sym(object)], &ctx, usize::MAX).unwrap();
            for n in [1, 3, 8, all.len(), all.len() + 5] {
                let called = stream.call(&[sym(object)], &ctx, n).unwrap();
                assert_eq!(
                    called,
                    all[..n.min(all.len())],
                    "{object} seed {seed} n {n}"
                );
            }
            // Some object has palm-blocked grasps, so the partition was exercised.
            let id = f.scene.find(object).unwrap().id();
            let pose = f.pose_of(object);
            let blocked = |o: &StreamOutput| {
                let g = o.values[0].as_grasp().unwrap();
                let tcp = pose * g.object_from_tcp;
                let backed_off = tcp * Translation3::new(0.0, 0.0, -g.approach_distance);
                [tcp, backed_off].iter().any(|hand| {
                    let (palm, at) = ParallelGripper::panda().palm_at(hand);
                    world.shape_collides(&palm, &at, &[id])
                })
            };
            let first_blocked = all.iter().position(blocked);
            if let Some(k) = first_blocked {
                saw_blocked_first_cut = true;
                assert!(
                    all[k..].iter().all(blocked),
                    "{object}: a free grasp after a blocked one"
                );
            }
        }
    }
    assert!(
        saw_blocked_first_cut,
        "no object on the shelf had a palm-blocked grasp"
    );
}

#[test]
fn grasp_of_an_unknown_object_is_a_bad_input() {
    let f = Fixture::new();
    assert_bad_input(
        draw(&SampleGrasp::default(), &[sym("teapot")], &f.ctx(0), 1),
        0,
    );
    assert_bad_input(
        draw(&SampleGrasp::default(), &[Value::Number(1.0)], &f.ctx(0), 1),
        0,
    );
    let params = StreamParams::default();
    let missing = draw(
        &SampleGrasp::default(),
        &[sym("soup_can")],
        &StreamContext::symbolic(&params, 0),
        1,
    );
    assert!(matches!(missing, Err(StreamError::MissingContext { .. })));
}

fn placements(f: &Fixture, object: &str, region: &str, seed: u64, n: usize) -> Vec<Pose> {
    draw(
        &SamplePlacement::default(),
        &[sym(object), sym(region)],
        &f.ctx(seed),
        n,
    )
    .unwrap()
    .into_iter()
    .map(|o| *o.values[0].as_pose().unwrap())
    .collect()
}

#[test]
fn placements_rest_inside_the_region_clear_of_everything() {
    let f = Fixture::new();
    let region = f.scene.region("shelf_left").unwrap();
    let object = f.scene.find("cereal_box").unwrap();
    let poses = placements(&f, "cereal_box", "shelf_left", 3, 6);
    assert_eq!(poses.len(), 6);
    for pose in &poses {
        // Every corner of the footprint lies inside the rectangle.
        let aabb = object.shape().aabb(&(region.pose.inverse() * pose));
        assert!(aabb.mins.x >= -region.half_extents[0] && aabb.maxs.x <= region.half_extents[0]);
        assert!(aabb.mins.y >= -region.half_extents[1] && aabb.maxs.y <= region.half_extents[1]);
        // Resting on the surface (1 mm above it), upright.
        assert!((aabb.mins.z - 0.001).abs() < 1e-9, "{aabb:?}");
        assert!(((pose.rotation * Vector3::z()) - Vector3::z()).norm() < 1e-9);
        // Clear of every other body of the scene, fixtures included.
        assert!(
            !f.world.shape_collides(object.shape(), pose, &[object.id()]),
            "{pose:?}"
        );
        for other in f.scene.objects().filter(|o| o.id() != object.id()) {
            assert_eq!(
                builtin::shapes_intersect(object.shape(), pose, other.shape(), other.pose()),
                Some(false),
                "{} at {pose:?}",
                other.name()
            );
        }
    }
    assert_eq!(poses, placements(&f, "cereal_box", "shelf_left", 3, 6));
    assert_ne!(poses, placements(&f, "cereal_box", "shelf_left", 4, 6));
}

#[test]
fn placement_failures() {
    let f = Fixture::new();
    let sampler = SamplePlacement::default();
    assert_bad_input(
        draw(&sampler, &[sym("cereal_box"), sym("attic")], &f.ctx(0), 1),
        1,
    );
    assert_bad_input(
        draw(&sampler, &[sym("teapot"), sym("shelf_left")], &f.ctx(0), 1),
        0,
    );
    // A margin wider than the region leaves no room.
    let cramped = SamplePlacement {
        margin: 0.3,
        ..SamplePlacement::default()
    };
    let result = draw(
        &cramped,
        &[sym("cereal_box"), sym("shelf_left")],
        &f.ctx(0),
        1,
    );
    assert!(
        matches!(result, Err(StreamError::Failed { .. })),
        "{result:?}"
    );
}

/// The first of `object`'s ranked grasps that has an IK solution, with it.
fn first_kinematic_grasp(f: &Fixture, object: &str) -> (Grasp, Vec<f64>) {
    let pose = f.pose_of(object);
    let ik = InverseKinematics::default();
    for grasp in grasps_of(f, object, 0).into_iter().take(12) {
        let inputs = [sym(object), Value::Pose(pose), Value::Grasp(grasp.clone())];
        if let Ok(out) = draw(&ik, &inputs, &f.ctx(0), 1) {
            return (grasp, out[0].values[0].as_conf().unwrap().to_vec());
        }
    }
    panic!("no grasp of {object} has an IK solution");
}

#[test]
fn ik_reaches_the_grasp_within_a_millimetre_without_collisions() {
    let f = Fixture::new();
    let object = f.scene.find("spice_jar").unwrap();
    let (grasp, q) = first_kinematic_grasp(&f, "spice_jar");
    assert!(f.robot.model.within_limits(&q, 0.0), "{q:?}");
    let wanted = object.pose() * grasp.object_from_tcp;
    let reached = f.tcp_at(&q);
    let error = (reached.translation.vector - wanted.translation.vector).norm();
    assert!(error <= 1e-3, "{error}");
    assert!(reached.rotation.angle_to(&wanted.rotation) <= 1f64.to_radians() + 1e-9);
    let checker = RobotCollisionChecker::new(&f.robot.model, &f.world, f.robot.world_from_base)
        .ignoring_objects([object.id()]);
    assert!(checker.is_free(&q));
    // The finger keeps the current configuration's value.
    assert_eq!(q[7], f.robot.conf[7]);
    // The approach pose, backed off along the tool's z, is reachable too.
    let solved = InverseKinematics::default()
        .solve(
            &[
                sym("spice_jar"),
                Value::Pose(*object.pose()),
                Value::Grasp(grasp.clone()),
            ],
            &f.ctx(0),
        )
        .unwrap();
    let back = f.tcp_at(&solved.approach);
    let wanted_back = wanted * Translation3::new(0.0, 0.0, -grasp.approach_distance);
    assert!((back.translation.vector - wanted_back.translation.vector).norm() <= 1e-3);
    assert!(checker.is_free(&solved.approach));
}

#[test]
fn ik_batches_equal_single_calls_and_repeat_per_seed() {
    let f = Fixture::new();
    let ik = InverseKinematics::default();
    let pose = f.pose_of("spice_jar");
    let tuples: Vec<Vec<Value>> = grasps_of(&f, "spice_jar", 0)
        .into_iter()
        .take(6)
        .map(|g| vec![sym("spice_jar"), Value::Pose(pose), Value::Grasp(g)])
        .collect();
    let ctx = f.ctx(11);
    let batch = ik.evaluate_batch(&tuples, &ctx, 1);
    assert_eq!(batch.len(), tuples.len());
    assert!(batch.iter().any(Result::is_ok));
    for (tuple, result) in tuples.iter().zip(&batch) {
        assert_eq!(&draw(&ik, tuple, &ctx, 1), result);
    }
    assert_eq!(ik.evaluate_batch(&tuples, &ctx, 1), batch);
}

#[test]
fn the_hand_check_before_ik_changes_no_outcome() {
    // Every grasp of every object on the shipped shelf, solved with and without the check
    // that fails a tuple at once when the hand collides wherever IK could put it: the same
    // configurations, the same failures; and the check does fire on some of them.
    let f = Fixture::new();
    let checked = InverseKinematics::default();
    let unchecked = InverseKinematics::default().without_hand_check();
    let mut fired = 0;
    let mut solved = 0;
    for object in ["spice_jar", "cereal_box", "soup_can"] {
        let pose = f.pose_of(object);
        for grasp in grasps_of(&f, object, 0).into_iter().step_by(2).take(10) {
            let inputs = [sym(object), Value::Pose(pose), Value::Grasp(grasp)];
            let fast = draw(&checked, &inputs, &f.ctx(3), 1);
            let full = draw(&unchecked, &inputs, &f.ctx(3), 1);
            assert_eq!(fast.as_ref().ok(), full.as_ref().ok(), "{object}");
            if let Err(StreamError::Failed { reason, .. }) = &fast
                && reason.contains("the hand collides")
            {
                fired += 1;
            }
            solved += usize::from(fast.is_ok());
        }
    }
    assert!(fired > 0, "the hand check never fired");
    assert!(solved > 0, "no tuple was solved");
}

#[test]
fn ik_of_an_unreachable_pose_fails() {
    let f = Fixture::new();
    let grasp = grasps_of(&f, "spice_jar", 0).remove(0);
    // Three metres in front of the robot: beyond the Panda's reach.
    let far = Pose::translation(3.0, 0.0, 0.55);
    let result = draw(
        &InverseKinematics::default(),
        &[
            sym("spice_jar"),
            Value::Pose(far),
            Value::Grasp(grasp.clone()),
        ],
        &f.ctx(0),
        1,
    );
    assert!(
        matches!(result, Err(StreamError::Failed { .. })),
        "{result:?}"
    );
    assert_bad_input(
        draw(
            &InverseKinematics::default(),
            &[sym("teapot"), Value::Pose(far), Value::Grasp(grasp)],
            &f.ctx(0),
            1,
        ),
        0,
    );
}

fn viewpoints(f: &Fixture, seed: u64, n: usize) -> Vec<ViewpointValue> {
    let inputs = [sym("soup_can"), Value::Pose(f.pose_of("soup_can"))];
    draw(&SampleViewpoint::default(), &inputs, &f.ctx(seed), n)
        .unwrap()
        .into_iter()
        .map(|o| o.values[0].as_viewpoint().unwrap().clone())
        .collect()
}

fn view_cost_of(f: &Fixture, pose: &Pose, v: &ViewpointValue) -> f64 {
    VisibilityCost
        .evaluate(
            &[
                sym("soup_can"),
                Value::Pose(*pose),
                Value::Viewpoint(v.clone()),
            ],
            &f.ctx(0),
        )
        .unwrap()
}

#[test]
fn a_viewpoint_call_gives_what_an_instance_gives_first() {
    // `call` solves IK for several candidates at once; the viewpoints, their configurations
    // and their order must still be the instance's.
    let f = Fixture::new();
    let mut saw_unreachable = false;
    for (object, seed) in [
        ("soup_can", 0),
        ("soup_can", 3),
        ("tea_box", 1),
        ("cereal_box", 2),
    ] {
        let inputs = [sym(object), Value::Pose(f.pose_of(object))];
        let ctx = f.ctx(seed);
        let all = draw(&SampleViewpoint::default(), &inputs, &ctx, usize::MAX).unwrap();
        let (_, ranked) = SampleViewpoint::default().ranked(&inputs, &ctx).unwrap();
        saw_unreachable |= all.len() < ranked.len();
        for n in [1, 2, 5, 8, all.len(), all.len() + 3] {
            let called = SampleViewpoint::default().call(&inputs, &ctx, n).unwrap();
            assert_eq!(
                called,
                all[..n.min(all.len())],
                "{object} seed {seed} n {n}"
            );
        }
    }
    assert!(
        saw_unreachable,
        "every candidate viewpoint was reachable: rounds untested"
    );
}

#[test]
fn the_hand_check_before_viewpoint_ik_changes_no_outcome() {
    // Every viewpoint on objects of the shipped and of a generated shelf, drawn with and
    // without the check that skips a candidate at once when the hand collides wherever IK
    // could put the arm: the same viewpoints and configurations; and the check does fire.
    let checked = SampleViewpoint::default();
    let unchecked = SampleViewpoint::default().without_hand_check();
    let mut fired = 0;
    let shipped = Fixture::new();
    let generated = Fixture::generated_shelf();
    let other: Vec<Fixture> = (1..4).map(Fixture::generated_shelf_of_seed).collect();
    let mut cases = vec![
        (&shipped, "soup_can", 0),
        (&shipped, "tea_box", 1),
        (&shipped, "cereal_box", 2),
        (&generated, "soup_can", 0),
        (&generated, "soup_can", 5),
    ];
    cases.extend(other.iter().map(|f| (f, "soup_can", 0)));
    for (f, object, seed) in cases {
        let inputs = [sym(object), Value::Pose(f.pose_of(object))];
        let ctx = f.ctx(seed);
        let fast = draw(&checked, &inputs, &ctx, usize::MAX);
        let full = draw(&unchecked, &inputs, &ctx, usize::MAX);
        assert_eq!(fast, full, "{object}");
        assert_eq!(
            checked.call(&inputs, &ctx, 8),
            unchecked.call(&inputs, &ctx, 8),
            "{object}"
        );
        let blocked = checked.hand_blocked(&inputs, &ctx).unwrap();
        fired += blocked.len();
        // A blocked candidate is never among the reachable ones.
        let (_, ranked) = checked.ranked(&inputs, &ctx).unwrap();
        for output in fast.unwrap_or_default() {
            let v = output.values[0].as_viewpoint().unwrap();
            let index = ranked
                .iter()
                .find(|c| c.viewpoint == v.viewpoint)
                .unwrap()
                .layout_index;
            assert!(!blocked.contains(&index), "{object}: {index}");
        }
    }
    assert!(fired > 0, "the hand check never fired");
}

#[test]
fn viewpoints_are_reachable_and_sorted_by_view_cost() {
    let f = Fixture::new();
    let pose = f.pose_of("soup_can");
    let views = viewpoints(&f, 2, 5);
    assert!(views.len() >= 2, "{}", views.len());
    let costs: Vec<f64> = views.iter().map(|v| view_cost_of(&f, &pose, v)).collect();
    for pair in costs.windows(2) {
        assert!(pair[0] <= pair[1], "{costs:?}");
    }
    let checker = RobotCollisionChecker::new(&f.robot.model, &f.world, f.robot.world_from_base);
    for v in &views {
        // The camera (on the tool link, default mount) sits at the viewpoint.
        let camera = f.tcp_at(&v.conf) * f.robot.camera_mount.link_from_camera;
        assert!((camera.translation.vector - v.viewpoint.eye.coords).norm() <= 1e-3);
        assert!(camera.rotation.angle_to(&v.viewpoint.pose.rotation) <= 1f64.to_radians() + 1e-9);
        assert!(f.robot.model.within_limits(&v.conf, 0.0));
        assert!(checker.is_free(&v.conf));
        // Aimed at the can's centre.
        assert!(
            (v.viewpoint.look_at - f.scene.find("soup_can").unwrap().aabb().center()).norm() < 1e-9
        );
    }
    // The full ranking is sorted, and the outputs follow it, skipping unreachable views.
    let (_, ranked) = SampleViewpoint::default()
        .ranked(&[sym("soup_can"), Value::Pose(pose)], &f.ctx(2))
        .unwrap();
    assert_eq!(ranked.len(), 25, "a 5 x 5 frontal grid on the shelf");
    for pair in ranked.windows(2) {
        assert!(pair[0].terms.c_view <= pair[1].terms.c_view);
    }
    let mut position = 0;
    for v in &views {
        let found = ranked[position..]
            .iter()
            .position(|r| r.viewpoint == v.viewpoint)
            .unwrap();
        position += found + 1;
    }
    assert_eq!(views, viewpoints(&f, 2, 5), "deterministic per seed");
}

#[test]
fn sampled_viewpoints_come_shuffled_by_their_seed_not_ranked() {
    // The baselines' order: every candidate once, in a seeded shuffle of the layout, so
    // neither the most visible nor the nearest view comes first by design.
    let f = Fixture::new();
    let inputs = [sym("soup_can"), Value::Pose(f.pose_of("soup_can"))];
    let with_order = |order: ViewpointOrder| StreamParams {
        viewpoint_order: order,
        ..StreamParams::default()
    };
    let ranked_by = |params: &StreamParams| {
        let ctx = StreamContext::symbolic(params, 2)
            .with_scene(&f.scene, &f.world)
            .with_robot(&f.robot);
        SampleViewpoint::default()
            .ranked(&inputs, &ctx)
            .unwrap()
            .1
            .into_iter()
            .map(|v| v.layout_index)
            .collect::<Vec<usize>>()
    };
    let best_first = ranked_by(&with_order(ViewpointOrder::BestFirst));
    let sampled = ranked_by(&with_order(ViewpointOrder::Sampled { seed: 7 }));
    let mut same_views = sampled.clone();
    same_views.sort_unstable();
    assert_eq!(same_views, (0..best_first.len()).collect::<Vec<_>>());
    assert_ne!(sampled, best_first);
    assert_eq!(
        sampled,
        ranked_by(&with_order(ViewpointOrder::Sampled { seed: 7 }))
    );
    assert_ne!(
        sampled,
        ranked_by(&with_order(ViewpointOrder::Sampled { seed: 8 }))
    );
}

#[test]
fn best_first_viewpoints_that_cannot_see_the_target_are_not_offered() {
    // Session 20: Motion-Cost chose a look from which the ghost showed 0 of 60 pixels, ten
    // times in a row, because a blind look was only dearer, never infeasible.
    let f = Fixture::new();
    let hidden = [sym("soup_can"), Value::Pose(f.pose_of("soup_can"))];
    let exposed = [
        sym("soup_can"),
        Value::Pose(Pose::translation(0.565, -0.18, 0.55)),
    ];
    let ranked = |min: usize, order: ViewpointOrder, inputs: &[Value]| {
        let params = StreamParams {
            min_view_pixels: min,
            viewpoint_order: order,
            ..StreamParams::default()
        };
        let ctx = StreamContext::symbolic(&params, 2)
            .with_scene(&f.scene, &f.world)
            .with_robot(&f.robot);
        SampleViewpoint::default()
            .ranked(inputs, &ctx)
            .map(|(_, r)| r.iter().map(|v| v.terms.n_vis).collect::<Vec<usize>>())
    };
    let all = ranked(0, ViewpointOrder::BestFirst, &exposed).unwrap();
    let mut sorted = all.clone();
    sorted.sort_unstable();
    let (fewest, threshold) = (sorted[0], sorted[sorted.len() / 2]);
    assert!(
        fewest < threshold,
        "the views differ in what they show: {all:?}"
    );
    let visible = all.iter().filter(|&&n| n >= threshold).count();
    let kept = ranked(threshold, ViewpointOrder::BestFirst, &exposed).unwrap();
    assert_eq!(kept.len(), visible);
    assert!(kept.len() < all.len());
    assert!(kept.iter().all(|&n| n >= threshold), "{kept:?}");
    // A target no view shows: the stream fails, saying why.
    let most = ranked(0, ViewpointOrder::BestFirst, &hidden)
        .unwrap()
        .into_iter()
        .max()
        .unwrap();
    let err = ranked(most + 1, ViewpointOrder::BestFirst, &hidden).unwrap_err();
    assert!(err.to_string().contains("none of the"), "{err}");
    // The baselines' sampled order does not know visibility and keeps every view.
    let sampled = ranked(most + 1, ViewpointOrder::Sampled { seed: 3 }, &hidden).unwrap();
    assert_eq!(sampled.len(), all.len());
}

#[test]
fn exposure_lowers_the_visibility_cost() {
    let f = Fixture::new();
    let hidden = f.pose_of("soup_can");
    // An open spot at the front of the tier, clear of the other objects.
    let exposed = Pose::translation(0.565, -0.18, 0.55);
    let sum = |pose: &Pose| -> (usize, f64) {
        let (_, ranked) = SampleViewpoint::default()
            .ranked(&[sym("soup_can"), Value::Pose(*pose)], &f.ctx(0))
            .unwrap();
        (
            ranked.iter().map(|r| r.terms.n_vis).sum(),
            ranked.iter().map(|r| r.terms.c_vis).sum(),
        )
    };
    let (n_hidden, c_hidden) = sum(&hidden);
    let (n_exposed, c_exposed) = sum(&exposed);
    assert!(n_exposed > n_hidden, "{n_exposed} vs {n_hidden}");
    assert!(c_exposed < c_hidden, "{c_exposed} vs {c_hidden}");
}

#[test]
fn visibility_cost_follows_the_paper_formula() {
    let f = Fixture::new();
    let object = f.scene.find("soup_can").unwrap();
    let pose = Pose::translation(0.565, -0.18, 0.55);
    let (_, ranked) = SampleViewpoint::default()
        .ranked(&[sym("soup_can"), Value::Pose(pose)], &f.ctx(0))
        .unwrap();
    // An independent count: a full segmentation of the scene with the can moved.
    let mut moved = f.scene.clone();
    moved.set_pose(object.id(), pose).unwrap();
    let prepared = PreparedScene::new(&moved).unwrap();
    let p_current = f.tcp_at(&f.robot.conf).translation.vector;
    let p = &f.params;
    for r in ranked.iter().step_by(6) {
        let settings = f.scene.camera();
        let camera = r
            .viewpoint
            .camera(64, 64)
            .unwrap()
            .with_vertical_fov_degrees(settings.fov_deg)
            .unwrap()
            .with_near(settings.near)
            .unwrap()
            .with_far(settings.far)
            .unwrap();
        let n_vis = prepared.segment(&camera).count(object.id());
        let c_vis = (-(n_vis as f64) / p.sigma_pix).exp();
        let c_effort = (p_current - r.viewpoint.eye.coords).norm() / p.d_max;
        let expected =
            (p.lambda_vis * c_vis + p.lambda_effort * c_effort) / (p.lambda_vis + p.lambda_effort);
        let value = ViewpointValue {
            viewpoint: r.viewpoint.clone(),
            conf: Vec::new(),
        };
        let got = view_cost_of(&f, &pose, &value);
        assert!((got - expected).abs() < 1e-12, "{got} vs {expected}");
        assert!((0.0..=1.0).contains(&got));
        // The library's pure functions agree.
        let c_vis_fn = visibility_cost(n_vis, p.sigma_pix).unwrap();
        let c_effort_fn =
            viewpoint_reach_effort(&Point3::from(p_current), &r.viewpoint.eye, p.d_max).unwrap();
        assert!(
            (view_cost(c_vis_fn, c_effort_fn, p.lambda_vis, p.lambda_effort).unwrap() - expected)
                .abs()
                < 1e-12
        );
        assert_eq!(r.terms.n_vis, n_vis);
    }
    assert!(
        ranked.iter().any(|r| r.terms.n_vis > 0),
        "the exposed can is seen"
    );
}

#[test]
fn visibility_cost_batches_equal_single_calls() {
    let f = Fixture::new();
    let hidden = f.pose_of("soup_can");
    let exposed = Pose::translation(0.565, -0.18, 0.55);
    let (_, ranked) = SampleViewpoint::default()
        .ranked(&[sym("soup_can"), Value::Pose(hidden)], &f.ctx(0))
        .unwrap();
    let mut tuples = Vec::new();
    for (i, r) in ranked.iter().enumerate().take(8) {
        let pose = if i % 2 == 0 { hidden } else { exposed };
        let v = ViewpointValue {
            viewpoint: r.viewpoint.clone(),
            conf: Vec::new(),
        };
        tuples.push(vec![
            sym("soup_can"),
            Value::Pose(pose),
            Value::Viewpoint(v),
        ]);
    }
    tuples.push(vec![
        sym("teapot"),
        Value::Pose(hidden),
        tuples[0][2].clone(),
    ]);
    let ctx = f.ctx(0);
    let batch = VisibilityCost.evaluate_batch(&tuples, &ctx, 1);
    for (tuple, result) in tuples.iter().zip(&batch) {
        assert_eq!(&draw(&VisibilityCost, tuple, &ctx, 1), result);
    }
    assert!(matches!(
        batch.last(),
        Some(Err(StreamError::BadInput { .. }))
    ));
}

#[test]
fn effort_is_the_normalised_arm_displacement() {
    let f = Fixture::new();
    let effort = builtin::create("effort-cost").unwrap();
    let cost = |q: Vec<f64>| -> f64 {
        draw(effort.as_ref(), &[Value::Conf(q)], &f.ctx(0), 1).unwrap()[0]
            .cost
            .unwrap()
    };
    assert_eq!(cost(f.robot.conf.clone()), 0.0);
    // Joint 1 turned by 0.5 rad over its 5.7946 rad range; D = 7 arm joints.
    let mut q = f.robot.conf.clone();
    q[0] += 0.5;
    let expected = ((0.5f64 / (2.0 * 2.8973)).powi(2) / 7.0).sqrt();
    assert!((cost(q.clone()) - expected).abs() < 1e-12);
    let limits: Vec<(f64, f64)> = f.robot.model.joint_limits()[..7].to_vec();
    assert!(
        (normalized_joint_distance(&f.robot.conf[..7], &q[..7], &limits).unwrap() - expected).abs()
            < 1e-12
    );
    // The finger is not an arm joint.
    let mut fingers = f.robot.conf.clone();
    fingers[7] = 0.0;
    assert_eq!(cost(fingers), 0.0);
    assert_bad_input(
        draw(effort.as_ref(), &[Value::Conf(vec![0.0; 3])], &f.ctx(0), 1),
        0,
    );
}

#[test]
fn cfree_tests_pairs_of_placed_objects() {
    let f = Fixture::new();
    let cfree = builtin::create("test-cfree").unwrap();
    let holds = |a: &str, pa: Pose, b: &str, pb: Pose| -> bool {
        !draw(
            cfree.as_ref(),
            &[sym(a), Value::Pose(pa), sym(b), Value::Pose(pb)],
            &f.ctx(0),
            1,
        )
        .unwrap()
        .is_empty()
    };
    let can = f.pose_of("soup_can");
    let cereal = f.pose_of("cereal_box");
    assert!(holds("soup_can", can, "cereal_box", cereal));
    assert!(!holds("soup_can", cereal, "cereal_box", cereal));
    // 2.5 cm half depth + 3.3 cm radius: 5.7 cm apart still touches, 6 cm apart is clear.
    let beside = |dx: f64| cereal * Translation3::new(dx, 0.0, -0.025);
    assert!(!holds("soup_can", beside(0.057), "cereal_box", cereal));
    assert!(holds("soup_can", beside(0.06), "cereal_box", cereal));
    assert!(
        holds("soup_can", cereal, "soup_can", cereal),
        "an object never blocks itself"
    );
    assert_bad_input(
        draw(
            cfree.as_ref(),
            &[
                sym("soup_can"),
                Value::Pose(can),
                sym("teapot"),
                Value::Pose(can),
            ],
            &f.ctx(0),
            1,
        ),
        2,
    );
}

fn motion(
    f: &Fixture,
    q1: &[f64],
    q2: &[f64],
    fluents: &[FluentFact],
    seed: u64,
) -> Result<JointTrajectory, StreamError> {
    let plan = builtin::create("plan-motion").unwrap();
    let ctx = f.ctx(seed).with_fluents(fluents);
    let out = draw(
        plan.as_ref(),
        &[Value::Conf(q1.to_vec()), Value::Conf(q2.to_vec())],
        &ctx,
        1,
    )?;
    Ok(out[0].values[0].as_trajectory().unwrap().clone())
}

fn assert_dense_free(f: &Fixture, trajectory: &JointTrajectory, scene: &Scene) {
    let world = CollisionWorld::new(scene);
    let checker = RobotCollisionChecker::new(&f.robot.model, &world, f.robot.world_from_base);
    for q in trajectory.densified(f.params.collision_resolution) {
        assert!(checker.is_free(&q), "{q:?}");
        assert!(f.robot.model.within_limits(&q, 1e-9));
    }
}

#[test]
fn motions_connect_the_configurations_without_collisions() {
    let f = Fixture::new();
    let q1 = f.robot.conf.clone();
    let mut q2 = q1.clone();
    q2[0] += 0.4;
    q2[3] += 0.3;
    let trajectory = motion(&f, &q1, &q2, &[], 0).unwrap();
    assert_eq!(trajectory.start().unwrap(), q1.as_slice());
    assert_eq!(trajectory.end().unwrap(), q2.as_slice());
    trajectory.validate().unwrap();
    assert_dense_free(&f, &trajectory, &f.scene);
    assert_eq!(
        motion(&f, &q1, &q2, &[], 0).unwrap(),
        trajectory,
        "deterministic"
    );
    // A finger change at the goal is appended after the arm motion.
    let mut q3 = q2.clone();
    q3[7] = 0.01;
    let with_fingers = motion(&f, &q1, &q3, &[], 0).unwrap();
    assert_eq!(with_fingers.end().unwrap(), q3.as_slice());
    assert_eq!(with_fingers.waypoints[with_fingers.len() - 2], q2);
}

#[test]
fn motions_respect_the_fluents() {
    let f = Fixture::new();
    let q1 = f.robot.conf.clone();
    let mut q2 = q1.clone();
    q2[0] += 0.4;
    // The cereal box moved to where the hand ends: the goal collides.
    let hand = f.tcp_at(&q2) * Translation3::new(0.0, 0.0, -0.07);
    let in_the_way = vec![FluentFact {
        predicate: "at-pose".into(),
        args: vec![sym("cereal_box"), Value::Pose(hand)],
    }];
    let blocked = motion(&f, &q1, &q2, &in_the_way, 0);
    assert!(
        matches!(blocked, Err(StreamError::Failed { .. })),
        "{blocked:?}"
    );
    // Holding the tea box: it travels with the hand and is checked along the way.
    let grasp = grasps_of(&f, "tea_box", 0).remove(0);
    let holding = vec![FluentFact {
        predicate: "holding".into(),
        args: vec![sym("tea_box"), Value::Grasp(grasp.clone())],
    }];
    let carried = motion(&f, &q1, &q2, &holding, 0).unwrap();
    let tea = f.scene.find("tea_box").unwrap();
    let mut without_tea = f.scene.clone();
    without_tea.remove(tea.id());
    let world = CollisionWorld::new(&without_tea);
    for q in carried.densified(f.params.collision_resolution) {
        let object = f.tcp_at(&q) * grasp.object_from_tcp.inverse();
        assert!(!world.shape_collides(tea.shape(), &object, &[]), "{q:?}");
    }
    assert_dense_free(&f, &carried, &without_tea);
}

#[test]
fn motions_keep_out_of_unobserved_space_except_at_their_ends() {
    let mut f = Fixture::new();
    let q1 = f.robot.conf.clone();
    let mut q2 = q1.clone();
    q2[0] += 1.0;
    let mut mid = q1.clone();
    for (m, (a, b)) in mid.iter_mut().zip(q1.iter().zip(&q2)) {
        *m = 0.5 * (a + b);
    }
    let cube = |at: Pose| KeepOutBox {
        pose: Pose::from_parts(at.translation, nalgebra::UnitQuaternion::identity()),
        half_extents: nalgebra::Vector3::repeat(0.03),
    };
    let straight = motion(&f, &q1, &q2, &[], 0).unwrap();
    // Unseen space where the hand would pass halfway: the motion goes around it.
    let in_the_way = cube(f.tcp_at(&mid));
    f.params.keep_out = Arc::from(vec![in_the_way.clone()]);
    let around = motion(&f, &q1, &q2, &[], 0).unwrap();
    assert_ne!(around, straight, "the straight line crosses the box");
    let mut boxed = f.scene.clone();
    boxed
        .insert(SceneObject::new("unseen", in_the_way.shape(), in_the_way.pose).with_movable(false))
        .unwrap();
    assert_dense_free(&f, &around, &boxed);
    // Unseen space the hand ends in (a grasp reaching behind what was seen): left out.
    f.params.keep_out = Arc::from(vec![cube(f.tcp_at(&q2))]);
    assert_eq!(motion(&f, &q1, &q2, &[], 0).unwrap(), straight);
}

#[test]
fn motion_into_an_obstacle_fails() {
    let f = Fixture::new();
    // A configuration with the hand inside the shelf's tier board.
    let board = Pose::translation(0.58, 0.2, 0.5)
        * nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
    let target = f.robot.world_from_base.inverse() * board;
    let q2 = f.robot.ik.solve(&target, 0).unwrap().q;
    let mut q2 = q2;
    q2[7] = f.robot.conf[7];
    let result = motion(&f, &f.robot.conf, &q2, &[], 0);
    assert!(
        matches!(result, Err(StreamError::Failed { .. })),
        "{result:?}"
    );
    // A configuration of the wrong length is a bad input.
    assert_bad_input(motion(&f, &f.robot.conf, &[0.0; 3], &[], 0), 1);
}

#[test]
fn the_object_search_stream_file_binds_to_the_builtins() {
    let text = std::fs::read_to_string(STREAMS).unwrap();
    let source = SourceFile::new(STREAMS, text);
    let (file, _) = lower_stream(&source).unwrap();
    let set = StreamSet::bind(&file, &BindingTable::new(), &BuiltinResolver).unwrap();
    let declared = declarations(&file);
    assert_eq!(set.len(), declared.len());
    for d in &declared {
        assert!(set.id(&d.name).is_some(), "{} is bound", d.name);
    }
    // Calls through the runtime's checked boundary work.
    let f = Fixture::new();
    let ctx = f.ctx(0);
    let grasp = set.id("sample-grasp").unwrap();
    let out = set.call(grasp, &[sym("soup_can")], &ctx, 3).unwrap();
    assert_eq!(out.len(), 3);
    let effort = set.id("effort").unwrap();
    assert_eq!(
        set.cost(effort, &[Value::Conf(f.robot.conf.clone())], &ctx)
            .unwrap(),
        0.0
    );
    let cfree = set.id("test-cfree").unwrap();
    let can = Value::Pose(f.pose_of("soup_can"));
    let out = set
        .call(
            cfree,
            &[
                sym("soup_can"),
                can.clone(),
                sym("cereal_box"),
                Value::Pose(f.pose_of("cereal_box")),
            ],
            &ctx,
            1,
        )
        .unwrap();
    assert_eq!(out, vec![StreamOutput::holds()]);
    let stats = set.stats();
    assert!(
        stats
            .iter()
            .any(|(name, s)| name == "sample-grasp" && s.successes == 1)
    );
}

/// Regression: with nothing moved, the planner re-captured from the camera pose of its last
/// failed look forever, since that view cost no reach; such views are now skipped.
#[test]
fn viewpoints_the_scene_was_already_captured_from_are_skipped() {
    let mut f = Fixture::new();
    let all = viewpoints(&f, 2, 4);
    assert!(all.len() >= 3, "{}", all.len());
    let seen = all[0].viewpoint.pose;
    f.params.exhausted_views = vec![seen];
    assert!(f.params.is_exhausted(&seen));
    let rest = viewpoints(&f, 2, 3);
    assert!(
        rest.iter()
            .all(|v| !f.params.is_exhausted(&v.viewpoint.pose))
    );
    assert_eq!(
        rest.iter().map(|v| v.viewpoint.pose).collect::<Vec<_>>(),
        all[1..]
            .iter()
            .map(|v| v.viewpoint.pose)
            .collect::<Vec<_>>(),
        "the others keep their order"
    );
    // A camera a few centimetres away is a different view.
    let moved = seen * nalgebra::Translation3::new(0.03, 0.0, 0.0);
    assert!(!f.params.is_exhausted(&moved));
    // With every view of the layout had, the stream says so.
    let inputs = [sym("soup_can"), Value::Pose(f.pose_of("soup_can"))];
    let (_, layout) = imagine_tamp::render::viewpoints::scene_viewpoints(
        &f.scene,
        &f.scene.find("soup_can").unwrap().aabb().center(),
        &f.params.viewpoints,
    )
    .unwrap();
    f.params.exhausted_views = layout.iter().map(|v| v.pose).collect();
    let err = draw(&SampleViewpoint::default(), &inputs, &f.ctx(2), 1).unwrap_err();
    assert!(
        err.to_string().contains("repeat views already captured"),
        "{err}"
    );
}
