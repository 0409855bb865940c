//! The simulator executor end to end: carrying and placing an object, refusing colliding
//! motions, detection with a clear, blocked and averted view, and determinism.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::f64::consts::PI;

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use imagine_tamp::exec::sim::CameraPlacement;
use imagine_tamp::exec::{
    CaptureSource, Contact, ExecError, Executor, ReleaseReport, SimConfig, SimExecutor,
};
use imagine_tamp::geometry::collision::{CollisionWorld, RobotCollisionChecker};
use imagine_tamp::geometry::pose::pose_from_position_yaw;
use imagine_tamp::geometry::{
    Colour, Fixture, FixtureKind, ObjectId, Pose, Scene, SceneObject, Shape, Shelf,
};
use imagine_tamp::render::viewpoints::{CameraMount, IkReach, Viewpoint};
use imagine_tamp::robot::panda::PANDA_TCP_LINK;
use imagine_tamp::robot::{AcceptAll, IkSolver, JointTrajectory, RobotModel};

/// Height of the shelf tier's top surface.
const TIER: f64 = 0.5;
/// The block: 5 × 5 × 10 cm.
const BLOCK: [f64; 3] = [0.05, 0.05, 0.10];

/// One open-topped shelf tier 0.5 m high in front of the robot (the board spans x 0.375–0.725,
/// y ±0.4).
fn shelf() -> Fixture {
    Fixture {
        name: "shelf".into(),
        pose: pose_from_position_yaw([0.55, 0.0, 0.0], PI),
        colour: Colour::WOOD,
        kind: FixtureKind::Shelf(Shelf {
            width: 0.8,
            depth: 0.35,
            tiers: vec![TIER],
            board_thickness: 0.02,
            wall_thickness: 0.02,
            side_walls: true,
            back_wall: true,
            height: 0.6,
        }),
    }
}

/// The shelf with the block standing on it at (0.45, 0.12).
fn block_scene() -> (Scene, ObjectId) {
    let mut scene = Scene::new("carry");
    scene.insert_fixture(shelf()).unwrap();
    let block = scene
        .insert(SceneObject::new(
            "block",
            Shape::cuboid(BLOCK[0], BLOCK[1], BLOCK[2]),
            pose_from_position_yaw([0.45, 0.12, TIER + BLOCK[2] / 2.0], 0.0),
        ))
        .unwrap();
    (scene, block)
}

/// A tool-centre-point pose pointing straight down (fingers closing along world y).
fn top_down(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    )
}

/// A straight-line tool path from the robot's configuration `start` to `goal`, solved by IK
/// seeded with the previous configuration, timed at 0.5 rad/s on the fastest joint.
fn cartesian_path(model: &RobotModel, start: &[f64], goal: &Pose, steps: usize) -> JointTrajectory {
    let tcp = model.require_link(PANDA_TCP_LINK).unwrap();
    let solver = IkSolver::new(model, tcp).unwrap();
    let from = model.link_pose(start, tcp).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut waypoints = vec![start.to_vec()];
    let mut times = vec![0.0];
    for k in 1..=steps {
        let s = k as f64 / steps as f64;
        let target = Pose::from_parts(
            Translation3::from(
                from.translation.vector + s * (goal.translation.vector - from.translation.vector),
            ),
            from.rotation.slerp(&goal.rotation, s),
        );
        let previous = waypoints.last().unwrap().clone();
        let q = solver
            .solve_with(&target, Some(&previous), &AcceptAll, &mut rng)
            .unwrap()
            .q;
        let jump = q
            .iter()
            .zip(&previous)
            .take(7)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(jump < 0.3, "IK jumped {jump} rad at step {k}");
        times.push(times.last().unwrap() + (jump / 0.5).max(0.02));
        waypoints.push(q);
    }
    JointTrajectory::new(waypoints, times).unwrap()
}

/// Moves the tool in a straight line to `goal`.
fn move_to(sim: &mut SimExecutor, goal: Pose, allowed: &[ObjectId]) {
    let model = sim.model().clone();
    let start = sim.configuration().to_vec();
    let trajectory = cartesian_path(&model, &start, &goal, 20);
    sim.execute_trajectory(&trajectory, allowed)
        .unwrap_or_else(|e| panic!("motion to {:?} refused: {e}", goal.translation.vector));
}

/// Picks the block top-down, carries it 24 cm to the right and lets it go 2 cm above the
/// tier; returns the release report.
fn carry_and_place(sim: &mut SimExecutor, block: ObjectId, drop_height: f64) -> ReleaseReport {
    let up = 0.7;
    let tcp = sim.tcp_pose().unwrap().translation.vector;
    // The TCP grips the block 3 cm below its top.
    let grip = TIER + BLOCK[2] - 0.03;
    move_to(sim, top_down(tcp.x, tcp.y, up), &[]);
    move_to(sim, top_down(0.45, 0.12, up), &[]);
    move_to(sim, top_down(0.45, 0.12, grip), &[block]);
    let grasp = sim.grasp(block).unwrap();
    // IK leaves the hand within 1° of top-down, so the width across the fingers is 5 cm
    // to well within a millimetre.
    assert!((grasp.opening - BLOCK[1]).abs() < 1e-3, "{}", grasp.opening);
    move_to(sim, top_down(0.45, 0.12, up), &[]);
    move_to(sim, top_down(0.45, -0.12, up), &[]);
    move_to(sim, top_down(0.45, -0.12, grip + drop_height), &[]);
    let report = sim.release().unwrap();
    // The fingers withdraw from around the block they just let go of.
    move_to(sim, top_down(0.45, -0.12, up), &[]);
    report
}

#[test]
fn carried_block_settles_on_the_tier_without_interpenetration() {
    let (scene, block) = block_scene();
    let mut sim = SimExecutor::panda(scene, SimConfig::default()).unwrap();
    let report = carry_and_place(&mut sim, block, 0.02);
    let released_z = report.released_pose.translation.vector.z;
    assert!(
        (released_z - (TIER + BLOCK[2] / 2.0 + 0.02)).abs() < 3e-3,
        "released at z = {released_z}"
    );
    let settled = report
        .settled
        .expect("the simulator knows where it settled");
    assert!(
        settled.at_rest,
        "still moving after {} steps",
        settled.steps
    );
    assert!(!settled.on_floor);
    let shelf_board = sim.scene().find("shelf/board0").unwrap().id();
    assert_eq!(
        settled.touching.first(),
        Some(&shelf_board),
        "{:?}",
        settled.touching
    );
    assert!(settled.disturbed.is_empty());

    let pose = *sim.scene().object(block).unwrap().pose();
    assert_eq!(pose, settled.pose, "the settled pose is written back");
    let bottom = pose.translation.vector.z - BLOCK[2] / 2.0;
    assert!(
        (TIER..TIER + 4e-3).contains(&bottom),
        "bottom {bottom} is not resting on the tier at {TIER}"
    );
    let p = pose.translation.vector;
    assert!(
        (p.x - 0.45).abs() < 5e-3 && (p.y + 0.12).abs() < 5e-3,
        "{p:?}"
    );
    assert!(pose.rotation.angle_to(&UnitQuaternion::identity()) < 2f64.to_radians());
    let world = CollisionWorld::new(sim.scene());
    let shape = sim.scene().object(block).unwrap().shape().clone();
    assert!(
        world.shape_contacts(&shape, &pose, &[block]).is_empty(),
        "the settled block interpenetrates something"
    );
    assert!(sim.held().is_none());
    let state = sim.robot_state().unwrap();
    assert!((state.gripper.opening - 0.08).abs() < 1e-12);
}

#[test]
fn settling_is_deterministic() {
    let run = || {
        let (scene, block) = block_scene();
        let mut sim = SimExecutor::panda(scene, SimConfig::default()).unwrap();
        // A higher drop, so the block bounces and slides before it rests.
        let report = carry_and_place(&mut sim, block, 0.06);
        let poses: Vec<Pose> = sim.scene().objects().map(|o| *o.pose()).collect();
        (report.settled.unwrap(), poses, sim.configuration().to_vec())
    };
    let (a, poses_a, q_a) = run();
    let (b, poses_b, q_b) = run();
    assert_eq!(a, b);
    assert_eq!(poses_a, poses_b);
    assert_eq!(q_a, q_b);
}

#[test]
fn a_released_block_lands_on_and_pushes_what_is_below() {
    let (mut scene, block) = block_scene();
    // A second block right under the drop point, lying on its side.
    let below = scene
        .insert(SceneObject::new(
            "below",
            Shape::cuboid(0.12, 0.12, 0.04),
            pose_from_position_yaw([0.45, -0.12, TIER + 0.02], 0.0),
        ))
        .unwrap();
    let mut sim = SimExecutor::panda(scene, SimConfig::default()).unwrap();
    let up = 0.7;
    let tcp = sim.tcp_pose().unwrap().translation.vector;
    let grip = TIER + BLOCK[2] - 0.03;
    move_to(&mut sim, top_down(tcp.x, tcp.y, up), &[]);
    move_to(&mut sim, top_down(0.45, 0.12, up), &[]);
    move_to(&mut sim, top_down(0.45, 0.12, grip), &[block]);
    sim.grasp(block).unwrap();
    move_to(&mut sim, top_down(0.45, 0.12, up), &[]);
    move_to(&mut sim, top_down(0.45, -0.12, up), &[]);
    move_to(&mut sim, top_down(0.45, -0.12, grip + 0.04 + 0.02), &[]);
    let settled = sim.release().unwrap().settled.unwrap();
    assert_eq!(
        settled.touching.first(),
        Some(&below),
        "{:?}",
        settled.touching
    );
    // The lower block took part in the simulation and its new pose is written back.
    let pushed = settled
        .disturbed
        .iter()
        .find(|(id, _)| *id == below)
        .map(|(_, pose)| *pose)
        .expect("the lower block was woken by the impact");
    assert_eq!(*sim.scene().object(below).unwrap().pose(), pushed);
    let bottom = settled.pose.translation.vector.z - BLOCK[2] / 2.0;
    assert!(
        (TIER + 0.04..TIER + 0.04 + 6e-3).contains(&bottom),
        "bottom at {bottom}, expected on top of the lower block"
    );
}

#[test]
fn a_trajectory_through_a_wall_is_refused_at_the_first_colliding_waypoint() {
    let mut scene = Scene::new("wall");
    let wall = scene
        .insert(
            SceneObject::new(
                "wall",
                Shape::cuboid(0.02, 0.6, 1.0),
                pose_from_position_yaw([0.5, 0.0, 0.5], 0.0),
            )
            .with_movable(false),
        )
        .unwrap();
    let mut sim = SimExecutor::panda(scene.clone(), SimConfig::default()).unwrap();
    let model = sim.model().clone();
    let start = sim.configuration().to_vec();
    let tcp = sim.tcp_pose().unwrap();
    let goal = Pose::from_parts(
        Translation3::new(0.65, tcp.translation.vector.y, tcp.translation.vector.z),
        tcp.rotation,
    );
    let trajectory = cartesian_path(&model, &start, &goal, 15);
    let err = sim.execute_trajectory(&trajectory, &[]).unwrap_err();
    let ExecError::Collision {
        waypoint,
        fraction,
        contacts,
    } = &err
    else {
        panic!("expected a collision, got {err}");
    };
    assert!(contacts.iter().any(
        |c| matches!(c, Contact::ArmScene { object, object_name, .. } if *object == wall && object_name == "wall")
    ), "{err}");
    assert!(err.to_string().contains("wall"), "{err}");
    // Check the claim independently: every waypoint before the reported one is free, and the
    // reported configuration is not.
    let world = CollisionWorld::new(&scene);
    let checker = RobotCollisionChecker::new(&model, &world, *scene.robot_base());
    let opened = |q: &[f64]| {
        let mut q = q.to_vec();
        q[7] = 0.04;
        q
    };
    assert!(*waypoint >= 1 && *waypoint < trajectory.len(), "{waypoint}");
    for q in &trajectory.waypoints[..*waypoint] {
        assert!(checker.is_free(&opened(q)));
    }
    let a = &trajectory.waypoints[waypoint - 1];
    let b = &trajectory.waypoints[*waypoint];
    let at: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| x + fraction * (y - x))
        .collect();
    assert!(!checker.is_free(&opened(&at)));
    assert!(*fraction > 0.0 && *fraction <= 1.0);
    // Nothing moved.
    assert_eq!(sim.configuration(), start.as_slice());
}

#[test]
fn carrying_the_block_into_a_low_object_is_refused() {
    let (mut scene, block) = block_scene();
    // Lower than the fingertips, so only the carried block can hit it.
    let low = scene
        .insert(SceneObject::new(
            "low_box",
            Shape::cuboid(0.1, 0.1, 0.03),
            pose_from_position_yaw([0.45, 0.3, TIER + 0.015], 0.0),
        ))
        .unwrap();
    let mut sim = SimExecutor::panda(scene, SimConfig::default()).unwrap();
    let tcp = sim.tcp_pose().unwrap().translation.vector;
    let grip = TIER + BLOCK[2] - 0.03;
    move_to(&mut sim, top_down(tcp.x, tcp.y, 0.7), &[]);
    move_to(&mut sim, top_down(0.45, 0.12, 0.7), &[]);
    move_to(&mut sim, top_down(0.45, 0.12, grip), &[block]);
    sim.grasp(block).unwrap();
    let before = *sim.scene().object(block).unwrap().pose();
    let before_q = sim.configuration().to_vec();
    // Slide it along the tier towards the low box.
    let model = sim.model().clone();
    let trajectory = cartesian_path(&model, &before_q, &top_down(0.45, 0.3, grip), 20);
    let err = sim.execute_trajectory(&trajectory, &[]).unwrap_err();
    match &err {
        ExecError::Collision { contacts, .. } => {
            assert!(
                contacts
                    .iter()
                    .any(|c| matches!(c, Contact::HeldScene { held, object, .. }
                    if *held == block && *object == low)),
                "{err}"
            );
            assert!(
                !contacts
                    .iter()
                    .any(|c| matches!(c, Contact::ArmScene { object, .. } if *object == low)),
                "{err}"
            );
        }
        other => panic!("expected a collision, got {other}"),
    }
    assert_eq!(*sim.scene().object(block).unwrap().pose(), before);
    assert_eq!(sim.configuration(), before_q.as_slice());
    assert_eq!(sim.held(), Some(block));
    // Allowed contacts are not checked (the arm moves kinematically and pushes nothing), so
    // the same slide passes when the low box is allowed, and the block travels with the hand.
    sim.execute_trajectory(&trajectory, &[low]).unwrap();
    let after = sim.scene().object(block).unwrap().pose().translation.vector;
    assert!((after.y - 0.3).abs() < 3e-3, "{after:?}");
}

#[test]
fn malformed_or_unsafe_trajectories_are_refused() {
    let (scene, block) = block_scene();
    let mut sim = SimExecutor::panda(scene, SimConfig::default()).unwrap();
    let q = sim.configuration().to_vec();
    let wrong_size = JointTrajectory {
        waypoints: vec![q[..7].to_vec()],
        times: vec![0.0],
    };
    assert!(matches!(
        sim.execute_trajectory(&wrong_size, &[]),
        Err(ExecError::InvalidTrajectory { .. })
    ));
    let mut elsewhere = q.clone();
    elsewhere[0] += 0.3;
    let jump = JointTrajectory::new(vec![elsewhere.clone()], vec![0.0]).unwrap();
    assert!(matches!(
        sim.execute_trajectory(&jump, &[]),
        Err(ExecError::StartMismatch { joint, .. }) if joint == "panda_joint1"
    ));
    let fast = JointTrajectory::new(vec![q.clone(), elsewhere], vec![0.0, 0.01]).unwrap();
    assert!(matches!(
        sim.execute_trajectory(&fast, &[]),
        Err(ExecError::VelocityLimit { waypoint: 1, .. })
    ));
    let mut beyond = q.clone();
    beyond[3] = 0.5;
    let limit = JointTrajectory::new(vec![q.clone(), beyond], vec![0.0, 10.0]).unwrap();
    assert!(matches!(
        sim.execute_trajectory(&limit, &[]),
        Err(ExecError::JointLimit { waypoint: 1, joint, .. }) if joint == "panda_joint4"
    ));
    assert!(matches!(
        sim.execute_trajectory(
            &JointTrajectory::new(vec![q.clone()], vec![0.0]).unwrap(),
            &[unknown_id()]
        ),
        Err(ExecError::UnknownObject(_))
    ));
    // Grasping from afar, grasping a fixture and releasing nothing are refused too.
    assert!(matches!(
        sim.grasp(block),
        Err(ExecError::OutOfReach { .. })
    ));
    let board = sim.scene().find("shelf/board0").unwrap().id();
    assert!(matches!(
        sim.grasp(board),
        Err(ExecError::NotMovable { .. })
    ));
    assert!(matches!(sim.release(), Err(ExecError::NotHolding)));
    assert_eq!(sim.configuration(), q.as_slice());
}

/// The shelf with the soup can 0.62 m in front of the robot, optionally behind a box.
fn search_scene(occluded: bool) -> (Scene, ObjectId, Option<ObjectId>) {
    let mut scene = Scene::new("search");
    scene.insert_fixture(shelf()).unwrap();
    let can = scene
        .insert(
            SceneObject::new(
                "soup_can",
                Shape::cylinder(0.066, 0.10),
                pose_from_position_yaw([0.62, 0.0, TIER + 0.05], 0.0),
            )
            .with_label("soup can")
            .with_colour(Colour::new(0.8, 0.1, 0.1)),
        )
        .unwrap();
    scene.set_target(Some(can)).unwrap();
    let occluder = occluded.then(|| {
        scene
            .insert(
                SceneObject::new(
                    "cereal_box",
                    Shape::cuboid(0.06, 0.14, 0.16),
                    pose_from_position_yaw([0.5, 0.0, TIER + 0.08], 0.0),
                )
                .with_label("cereal box"),
            )
            .unwrap()
    });
    (scene, can, occluder)
}

fn front_view() -> Viewpoint {
    Viewpoint::aimed(
        Point3::new(0.25, 0.0, 0.6),
        Point3::new(0.62, 0.0, TIER + 0.05),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap()
}

fn free_camera() -> SimConfig {
    let mut config = SimConfig::default();
    config.camera.placement = CameraPlacement::Free;
    config
}

#[test]
fn a_clear_view_detects_the_target() {
    let (scene, can, _) = search_scene(false);
    let truth = *scene.object(can).unwrap().pose();
    let mut sim = SimExecutor::panda(scene, free_camera()).unwrap();
    let observation = sim
        .capture(&CaptureSource::Viewpoint(front_view()))
        .unwrap();
    let verdict = observation.verdict.clone().unwrap();
    assert!(
        verdict.in_field_of_view && verdict.line_of_sight_clear,
        "{verdict:?}"
    );
    let segmentation = observation.segmentation.as_ref().unwrap();
    assert_eq!(verdict.target_pixels, segmentation.count(can));
    assert!(verdict.target_pixels >= 20, "{verdict:?}");
    assert_eq!(observation.detected, Some(truth));
    assert_eq!(
        (observation.rgb.width(), observation.rgb.height()),
        (64, 64)
    );
    assert_eq!(observation.depth.as_slice().len(), 64 * 64);
    // The can's centre pixel is red and about 0.42 m away.
    let (x, y, depth) = observation
        .camera
        .project(&Point3::new(0.62, 0.0, TIER + 0.05))
        .unwrap();
    let (u, v) = (x as u32, y as u32);
    assert_eq!(segmentation.label(u, v), Some(can));
    let [r, g, b] = observation.rgb.pixel(u, v).unwrap();
    assert!(r > 2 * g && r > 2 * b, "{:?}", [r, g, b]);
    let d = f64::from(observation.depth.depth(u, v).unwrap());
    assert!(
        (d - (depth - 0.033)).abs() < 0.02,
        "{d} vs centre depth {depth}"
    );
    assert_eq!(observation.sequence, 0);

    // Asking for more pixels than the image has makes the same view a miss.
    let (scene, _, _) = search_scene(false);
    let mut config = free_camera();
    config.detection.min_target_pixels = 64 * 64 + 1;
    let mut strict = SimExecutor::panda(scene, config).unwrap();
    let observation = strict
        .capture(&CaptureSource::Viewpoint(front_view()))
        .unwrap();
    assert!(observation.detected.is_none());
    assert!(observation.verdict.unwrap().line_of_sight_clear);
}

#[test]
fn an_occluder_on_the_line_of_sight_blocks_detection() {
    let (scene, can, occluder) = search_scene(true);
    let mut sim = SimExecutor::panda(scene, free_camera()).unwrap();
    let observation = sim
        .capture(&CaptureSource::Viewpoint(front_view()))
        .unwrap();
    let verdict = observation.verdict.unwrap();
    assert!(verdict.in_field_of_view);
    assert!(!verdict.line_of_sight_clear);
    assert_eq!(verdict.blocked_by, occluder);
    assert!(observation.detected.is_none());
    let segmentation = observation.segmentation.unwrap();
    assert_eq!(segmentation.count(can), verdict.target_pixels);
    assert!(segmentation.count(occluder.unwrap()) > 100);
}

#[test]
fn a_target_outside_the_field_of_view_is_not_detected() {
    let (scene, can, _) = search_scene(false);
    let mut sim = SimExecutor::panda(scene, free_camera()).unwrap();
    // From the same eye, looking 90° to the left of the can.
    let sideways = Viewpoint::aimed(
        Point3::new(0.25, 0.0, 0.6),
        Point3::new(0.25, 1.0, 0.6),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap();
    let observation = sim.capture(&CaptureSource::Viewpoint(sideways)).unwrap();
    let verdict = observation.verdict.unwrap();
    assert!(!verdict.in_field_of_view);
    assert_eq!(verdict.target_pixels, 0);
    assert!(observation.detected.is_none());
    assert_eq!(observation.segmentation.unwrap().count(can), 0);
    // Just inside the 60° cone (25° off axis) it is seen again.
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 25f64.to_radians());
    let eye = Point3::new(0.25, 0.0, 0.6);
    let look = eye + turn * (Point3::new(0.62, 0.0, TIER + 0.05) - eye);
    let aside = Viewpoint::aimed(eye, look, &Vector3::z(), &Vector3::x()).unwrap();
    let observation = sim.capture(&CaptureSource::Viewpoint(aside)).unwrap();
    assert!(observation.verdict.unwrap().in_field_of_view);
    assert!(observation.detected.is_some());
}

#[test]
fn the_mounted_camera_sees_from_where_the_arm_put_it() {
    let (scene, can, _) = search_scene(false);
    let view = front_view();
    let reach = IkReach::panda(CameraMount::default(), *scene.robot_base(), 3).unwrap();
    let q = reach.solve(&view).expect("the front view is reachable").q;
    let config = SimConfig {
        initial_configuration: Some(q),
        ..SimConfig::default()
    };
    let mut sim = SimExecutor::panda(scene, config).unwrap();
    let (angle, distance) =
        imagine_tamp::geometry::pose::pose_difference(&sim.camera_pose().unwrap(), &view.pose);
    assert!(distance < 2e-3 && angle < 2f64.to_radians());
    let mounted = sim.capture(&CaptureSource::Mounted).unwrap();
    assert!(mounted.detected.is_some(), "{:?}", mounted.verdict);
    let at_view = sim.capture(&CaptureSource::Viewpoint(view)).unwrap();
    assert_eq!(at_view.camera.pose(), mounted.camera.pose());
    assert_eq!(
        at_view.segmentation.unwrap().count(can),
        mounted.verdict.unwrap().target_pixels
    );
    assert_eq!(at_view.sequence, 1);
    // A viewpoint the arm has not moved to is refused, not faked.
    let elsewhere = Viewpoint::aimed(
        Point3::new(0.3, 0.3, 0.7),
        Point3::new(0.62, 0.0, TIER + 0.05),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap();
    assert!(matches!(
        sim.capture(&CaptureSource::Viewpoint(elsewhere)),
        Err(ExecError::CameraNotAtViewpoint { .. })
    ));
}

#[test]
fn detection_noise_is_seeded() {
    let observe = |seed: u64| {
        let (scene, _, _) = search_scene(false);
        let mut config = free_camera();
        config.detection.position_noise = 0.01;
        config.detection.yaw_noise = 0.05;
        config.seed = seed;
        let mut sim = SimExecutor::panda(scene, config).unwrap();
        sim.capture(&CaptureSource::Viewpoint(front_view()))
            .unwrap()
            .detected
            .unwrap()
    };
    assert_eq!(observe(4), observe(4));
    assert_ne!(observe(4), observe(5));
    let offset = observe(4).translation.vector - Vector3::new(0.62, 0.0, TIER + 0.05);
    assert!(offset.norm() > 0.0 && offset.norm() < 0.06, "{offset:?}");
}

#[test]
fn a_start_in_collision_is_refused() {
    let mut scene = Scene::new("clash");
    scene
        .insert(SceneObject::new(
            "block",
            Shape::cuboid(0.3, 0.3, 0.3),
            pose_from_position_yaw([0.3, 0.0, 0.5], 0.0),
        ))
        .unwrap();
    let err = SimExecutor::panda(scene, SimConfig::default()).unwrap_err();
    assert!(matches!(err, ExecError::StartsInCollision { .. }), "{err}");
    let mut config = SimConfig::default();
    config.physics.max_steps = 0;
    let err = SimExecutor::panda(Scene::new("empty"), config).unwrap_err();
    assert!(err.to_string().contains("physics.max_steps"), "{err}");
}

/// An id that none of the scenes in these tests has.
fn unknown_id() -> ObjectId {
    let mut scene = Scene::new("ids");
    for i in 0..100 {
        scene
            .insert(SceneObject::new(
                format!("o{i}"),
                Shape::Sphere { radius: 0.01 },
                Pose::identity(),
            ))
            .unwrap();
    }
    scene.find("o99").unwrap().id()
}

/// The block scene plus a lower 5 × 5 × 8 cm block `neighbour` (the hand passes above it,
/// the fingertips beside it) standing `gap` metres (centre to centre, across the fingers)
/// beyond where the first is put down.
fn scene_with_neighbour(gap: f64) -> (Scene, ObjectId, ObjectId) {
    const HEIGHT: f64 = 0.08;
    let (mut scene, block) = block_scene();
    let neighbour = scene
        .insert(SceneObject::new(
            "neighbour",
            Shape::cuboid(BLOCK[0], BLOCK[1], HEIGHT),
            pose_from_position_yaw([0.45, -0.12 - gap, TIER + HEIGHT / 2.0], 0.0),
        ))
        .unwrap();
    (scene, block, neighbour)
}

/// Carries the block next to the neighbour and releases it there; `Some(sim)` when every
/// motion was accepted and the opened fingers ended pressed against the neighbour.
fn released_against_neighbour(gap: f64) -> Option<(SimExecutor, ObjectId)> {
    let (scene, block, neighbour) = scene_with_neighbour(gap);
    let mut sim = SimExecutor::panda(scene, SimConfig::default()).ok()?;
    let model = sim.model().clone();
    let grip = TIER + BLOCK[2] - 0.03;
    let tcp = sim.tcp_pose().unwrap().translation.vector;
    let steps = [
        (top_down(tcp.x, tcp.y, 0.7), vec![]),
        (top_down(0.45, 0.12, 0.7), vec![]),
        (top_down(0.45, 0.12, grip), vec![block]),
    ];
    for (goal, allowed) in &steps {
        let start = sim.configuration().to_vec();
        sim.execute_trajectory(&cartesian_path(&model, &start, goal, 20), allowed)
            .ok()?;
    }
    sim.grasp(block).ok()?;
    for goal in [
        top_down(0.45, 0.12, 0.7),
        top_down(0.45, -0.12, 0.7),
        top_down(0.45, -0.12, grip + 0.005),
    ] {
        let start = sim.configuration().to_vec();
        sim.execute_trajectory(&cartesian_path(&model, &start, &goal, 20), &[])
            .ok()?;
    }
    sim.release().ok()?;
    let touching = sim
        .contacts()
        .unwrap()
        .iter()
        .any(|c| matches!(c, Contact::ArmScene { object, .. } if *object == neighbour));
    touching.then_some((sim, neighbour))
}

#[test]
fn fingers_opened_against_a_neighbour_may_withdraw_but_not_press_on() {
    // Opening the fingers at a release is not a checked motion: they can end pressed a
    // fraction of a millimetre into a neighbour. Every later motion used to be refused at
    // its first waypoint, so the robot was stuck for the rest of the run.
    let found = (0..60)
        .map(|i| 0.05 + 0.001 * f64::from(i))
        .find_map(|gap| released_against_neighbour(gap).map(|r| (gap, r)));
    let Some((gap, (mut sim, neighbour))) = found else {
        panic!("no gap left the opened fingers pressed against the neighbour");
    };
    let model = sim.model().clone();
    let start = sim.configuration().to_vec();
    let grip = TIER + BLOCK[2] - 0.03 + 0.005;
    // Pressing on towards the neighbour is still refused, naming it.
    let on = cartesian_path(&model, &start, &top_down(0.45, -0.12 - 0.01, grip), 10);
    match sim.execute_trajectory(&on, &[]) {
        Err(ExecError::Collision { contacts, .. }) => assert!(
            contacts
                .iter()
                .any(|c| matches!(c, Contact::ArmScene { object, .. } if *object == neighbour)),
            "gap {gap}: {contacts:?}"
        ),
        other => panic!("gap {gap}: pressing on was not refused: {other:?}"),
    }
    // Withdrawing straight up leaves the contact and is accepted.
    let up = cartesian_path(&model, &start, &top_down(0.45, -0.12, 0.7), 20);
    sim.execute_trajectory(&up, &[])
        .unwrap_or_else(|e| panic!("gap {gap}: withdrawing was refused: {e}"));
    assert!(sim.contacts().unwrap().is_empty(), "gap {gap}");
}
