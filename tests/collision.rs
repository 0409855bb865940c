//! Collision queries: analytic distances, sphere chains against a wall, self-collision ignore
//! lists, held objects and signed-distance gradients.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::f64::consts::FRAC_PI_2;

use imagine_tamp::geometry::collision::{
    AttachedObject, BroadPhase, CollisionWorld, SelfCollisionPairs, WorldSphere,
};
use imagine_tamp::geometry::pose::{pose_from_position_rpy, pose_from_translation};
use imagine_tamp::geometry::{ObjectId, Pose, Scene, SceneObject, Shape};
use imagine_tamp::robot::{LinkId, LinkSphere};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn single(shape: Shape, pose: Pose) -> (CollisionWorld, ObjectId) {
    let mut scene = Scene::new("single");
    let id = scene.insert(SceneObject::new("body", shape, pose)).unwrap();
    (CollisionWorld::new(&scene), id)
}

fn distance(world: &CollisionWorld, id: ObjectId, c: [f64; 3], r: f64) -> f64 {
    world
        .sphere_distance(&Point3::new(c[0], c[1], c[2]), r, id)
        .unwrap()
        .0
}

fn close(got: f64, want: f64) {
    assert!((got - want).abs() < 1e-9, "got {got}, want {want}");
}

#[test]
fn sphere_to_box_distances_are_analytic() {
    // A 0.4 × 0.2 × 0.1 box turned 90° about z and moved: its world half extents are
    // (0.1, 0.2, 0.05) around (1, 0, 0.5).
    let pose = pose_from_position_rpy([1.0, 0.0, 0.5], [0.0, 0.0, FRAC_PI_2]);
    let (world, id) = single(Shape::cuboid(0.4, 0.2, 0.1), pose);
    close(distance(&world, id, [1.3, 0.0, 0.5], 0.05), 0.15); // face
    close(distance(&world, id, [1.4, 0.6, 0.5], 0.0), 0.5); // edge: 3-4-5
    let corner = (0.1f64.powi(2) * 3.0).sqrt();
    close(distance(&world, id, [1.2, 0.3, 0.65], 0.01), corner - 0.01); // corner
    close(distance(&world, id, [1.0, 0.15, 0.5], 0.02), -0.05 - 0.02); // inside, nearest face y
}

#[test]
fn sphere_to_cylinder_distances_are_analytic() {
    // Radius 0.05, height 0.2, lying along world x (turned 90° about y).
    let pose = pose_from_position_rpy([0.0, 0.0, 1.0], [0.0, FRAC_PI_2, 0.0]);
    let (world, id) = single(Shape::cylinder(0.1, 0.2), pose);
    close(distance(&world, id, [0.0, 0.3, 1.0], 0.05), 0.2); // radial
    close(distance(&world, id, [0.5, 0.0, 1.0], 0.1), 0.3); // cap
    close(distance(&world, id, [0.13, 0.0, 1.09], 0.0), 0.05); // rim: (0.03, 0.04)
    close(distance(&world, id, [0.05, 0.0, 1.01], 0.0), -0.04); // inside, nearest the side
    close(distance(&world, id, [0.095, 0.0, 1.0], 0.0), -0.005); // inside, nearest the cap
}

#[test]
fn sphere_to_sphere_and_capsule_distances_are_analytic() {
    let (world, id) = single(
        Shape::Sphere { radius: 0.1 },
        pose_from_translation(1.0, 1.0, 1.0),
    );
    close(distance(&world, id, [1.0, 1.5, 1.0], 0.1), 0.3);
    close(distance(&world, id, [1.0, 1.0, 1.05], 0.02), -0.07);

    let capsule = Shape::Capsule {
        radius: 0.05,
        half_height: 0.2,
    };
    let (world, id) = single(capsule, pose_from_translation(0.0, 0.0, 0.0));
    close(distance(&world, id, [0.3, 0.0, 0.1], 0.05), 0.2); // beside the core
    close(distance(&world, id, [0.0, 0.0, 0.6], 0.05), 0.3); // beyond the cap
    close(
        distance(&world, id, [0.03, 0.04, 0.25], 0.0),
        0.05 * 2f64.sqrt() - 0.05,
    ); // cap side
}

#[test]
fn closed_form_distances_agree_with_parry() {
    use imagine_tamp::geometry::convert;
    let shapes = [
        Shape::cuboid(0.3, 0.2, 0.1),
        Shape::cylinder(0.1, 0.3),
        Shape::Sphere { radius: 0.07 },
        Shape::Capsule {
            radius: 0.04,
            half_height: 0.1,
        },
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for shape in shapes {
        let pose = pose_from_position_rpy([0.2, -0.1, 0.4], [0.3, -0.7, 1.1]);
        let (world, id) = single(shape.clone(), pose);
        let parry = convert::shape_to_parry(&shape);
        let parry_pose = parry.world_pose(&pose);
        for _ in 0..200 {
            let p = Point3::new(
                rng.random_range(-0.2..0.6),
                rng.random_range(-0.5..0.3),
                rng.random_range(0.0..0.8),
            );
            let ours = world.sphere_distance(&p, 0.0, id).unwrap().0;
            let projection =
                parry
                    .shape
                    .project_point(&parry_pose, convert::point_to_parry(&p), false);
            let unsigned = (p - convert::point_from_parry(&projection.point)).norm();
            let theirs = if projection.is_inside {
                -unsigned
            } else {
                unsigned
            };
            assert!(
                (ours - theirs).abs() < 1e-5,
                "{} at {p}: ours {ours}, parry {theirs}",
                shape.kind_name()
            );
        }
    }
}

/// A wall 2 cm thick at x ∈ [0.49, 0.51], 1 m wide and tall.
fn wall_world() -> (CollisionWorld, ObjectId) {
    single(
        Shape::cuboid(0.02, 1.0, 1.0),
        pose_from_translation(0.5, 0.0, 0.5),
    )
}

/// Four 5 cm spheres on successive links along +x from the origin, reaching `reach`.
fn chain(reach: f64) -> Vec<WorldSphere> {
    (0..4)
        .map(|i| {
            let t = (i as f64 + 1.0) / 4.0;
            WorldSphere::new(Point3::new(reach * t - 0.05, 0.0, 0.5), 0.05, LinkId(i))
        })
        .collect()
}

#[test]
fn sphere_chain_hits_a_wall_only_when_it_reaches_it() {
    let (world, wall) = wall_world();
    assert!(
        !world.any_collision(&chain(0.47), &[]),
        "2 cm short of the wall"
    );
    let reaching = chain(0.51);
    assert!(world.any_collision(&reaching, &[]));
    let mut pairs = Vec::new();
    world.colliding_pairs(&reaching, &[], &mut pairs);
    assert_eq!(pairs.len(), 1);
    assert_eq!((pairs[0].sphere, pairs[0].object), (3, wall));
    close(pairs[0].distance, -0.02);
    // Ignoring the wall, nothing collides; a margin makes near misses count.
    assert!(!world.any_collision(&reaching, &[wall]));
    let mut with_margin = world.clone();
    with_margin.set_margin(0.03);
    assert!(with_margin.any_collision(&chain(0.47), &[]));
    assert!(!with_margin.any_collision(&chain(0.45), &[]));
}

/// The shelf scene shipped in `problems/`.
fn shipped_shelf() -> Scene {
    Scene::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/shelf/scene.toml"
    )))
    .unwrap()
}

/// A sphere of radius up to `max_radius` somewhere in and around the shipped shelf.
fn sphere_near_the_shelf(rng: &mut ChaCha8Rng, max_radius: f64, link: LinkId) -> WorldSphere {
    let c = Point3::new(
        rng.random_range(0.4..0.95),
        rng.random_range(-0.5..0.5),
        rng.random_range(0.3..1.0),
    );
    WorldSphere::new(c, rng.random_range(0.01..max_radius), link)
}

#[test]
fn both_broad_phases_find_the_same_pairs() {
    let scene = shipped_shelf();
    let scan = CollisionWorld::new(&scene);
    let mut bvh = scan.clone();
    bvh.set_broad_phase(BroadPhase::Bvh);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let spheres: Vec<_> = (0..500)
        .map(|i| sphere_near_the_shelf(&mut rng, 0.06, LinkId(i % 9)))
        .collect();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    scan.signed_distances(&spheres, 0.05, &[], &mut a);
    bvh.signed_distances(&spheres, 0.05, &[], &mut b);
    let key = |v: &mut Vec<imagine_tamp::geometry::collision::SphereDistance>| {
        v.sort_by_key(|d| (d.sphere, d.object));
        v.iter().map(|d| (d.sphere, d.object)).collect::<Vec<_>>()
    };
    assert!(!a.is_empty());
    assert_eq!(key(&mut a), key(&mut b));
    assert_eq!(
        scan.any_collision(&spheres, &[]),
        bvh.any_collision(&spheres, &[])
    );
}

#[test]
fn self_collision_respects_the_ignore_list() {
    // Links 0, 1, 2 in a row; spheres of 0 and 1 overlap (adjacent), 1 and 2 overlap too,
    // and the sphere of link 3 folds back onto link 0.
    let local = |link: usize, x: f64| LinkSphere {
        link: LinkId(link),
        center: Point3::new(x, 0.0, 0.0),
        radius: 0.05,
    };
    let spheres = [
        local(0, 0.0),
        local(1, 0.08),
        local(2, 0.16),
        local(3, 0.02),
    ];
    let world: Vec<_> = spheres
        .iter()
        .map(|s| WorldSphere::new(s.center, s.radius, s.link))
        .collect();
    let adjacent = |a: LinkId, b: LinkId| a.0.abs_diff(b.0) == 1;
    let pairs = SelfCollisionPairs::new(&spheres, adjacent);
    assert_eq!(pairs.len(), 3, "0-2, 0-3, 1-3 are tested");
    let mut contacts = Vec::new();
    pairs.contacts(&world, 0.0, &mut contacts);
    let found: Vec<_> = contacts.iter().map(|c| (c.a, c.b)).collect();
    assert_eq!(found, [(0, 3), (1, 3)]);
    assert!(pairs.collides(&world, 0.0));
    // Ignoring everything involving link 3 leaves only 0-2, which is 6 cm apart.
    let pairs = SelfCollisionPairs::new(&spheres, |a, b| adjacent(a, b) || a.0 == 3 || b.0 == 3);
    assert!(!pairs.collides(&world, 0.0));
    assert!(pairs.collides(&world, 0.07));
}

#[test]
fn held_object_hits_the_shelf_wall_when_moved_into_it() {
    let scene = shipped_shelf();
    let world = CollisionWorld::new(&scene);
    let left_wall = scene.find("shelf/left_wall").unwrap();
    let wall_y = left_wall.aabb().mins.y; // inner face (the shelf is turned by π)
    let can = scene.find("soup_can").unwrap();
    let tier = scene.find("shelf/board0").unwrap().id();
    // Held 10 cm below the hand link, upright.
    let held = AttachedObject::new(
        can.shape().clone(),
        LinkId(7),
        pose_from_translation(0.0, 0.0, -0.1),
    )
    .ignoring_objects([can.id(), tier]);
    let hand_at = |y: f64| pose_from_translation(0.7, y, 0.66);
    assert!(
        !held.collides_with_scene(&world, &hand_at(0.35)),
        "free inside the shelf"
    );
    // Moving towards the wall: the can's side (r = 3.3 cm) reaches the wall's inner face.
    let touching = hand_at(wall_y - 0.02);
    assert!(held.collides_with_scene(&world, &touching));
    assert_eq!(held.scene_contacts(&world, &touching), [left_wall.id()]);
    // A robot sphere on another link inside the can is a collision; on the holding link it is not.
    let inside = Point3::new(0.7, 0.35, 0.56);
    let on_other = [WorldSphere::new(inside, 0.01, LinkId(3))];
    let on_hand = [WorldSphere::new(inside, 0.01, LinkId(7))];
    assert!(held.collides_with_robot(&on_other, &hand_at(0.35)));
    assert!(!held.collides_with_robot(&on_hand, &hand_at(0.35)));
}

#[test]
fn signed_distance_gradients_match_finite_differences() {
    let shapes = [
        Shape::cuboid(0.3, 0.2, 0.1),
        Shape::cylinder(0.1, 0.3),
        Shape::Sphere { radius: 0.07 },
        Shape::Capsule {
            radius: 0.04,
            half_height: 0.1,
        },
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let h = 1e-6;
    for shape in shapes {
        let pose = pose_from_position_rpy([0.1, 0.2, 0.3], [0.4, 0.2, -0.9]);
        let (world, id) = single(shape.clone(), pose);
        let mut checked = 0;
        for _ in 0..300 {
            let p = Point3::new(
                rng.random_range(-0.2..0.4),
                rng.random_range(-0.1..0.5),
                rng.random_range(0.0..0.6),
            );
            let (_, gradient) = world.sphere_distance(&p, 0.02, id).unwrap();
            let mut fd = Vector3::zeros();
            for axis in 0..3 {
                let mut e = Vector3::zeros();
                e[axis] = h;
                let plus = world.sphere_distance(&(p + e), 0.02, id).unwrap().0;
                let minus = world.sphere_distance(&(p - e), 0.02, id).unwrap().0;
                fd[axis] = (plus - minus) / (2.0 * h);
            }
            // Skip points on the medial axis, where the distance has a kink.
            if (fd.norm() - 1.0).abs() > 1e-4 {
                continue;
            }
            checked += 1;
            assert!(
                (fd - gradient).norm() < 1e-5,
                "{} at {p}: analytic {gradient}, finite differences {fd}",
                shape.kind_name()
            );
        }
        assert!(
            checked > 250,
            "{}: only {checked} points checked",
            shape.kind_name()
        );
    }
}

#[test]
fn batched_signed_distances_match_single_queries() {
    let scene = shipped_shelf();
    let world = CollisionWorld::new(&scene);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let spheres: Vec<_> = (0..61)
        .map(|i| {
            let c = Point3::new(
                rng.random_range(0.3..0.9),
                rng.random_range(-0.45..0.45),
                rng.random_range(0.2..1.0),
            );
            WorldSphere::new(c, 0.04, LinkId(i % 9))
        })
        .collect();
    let cutoff = 0.1;
    let mut batch = Vec::new();
    world.signed_distances(&spheres, cutoff, &[], &mut batch);
    let mut closest = Vec::new();
    world.closest_distances(&spheres, cutoff, &[], &mut closest);
    for (i, s) in spheres.iter().enumerate() {
        let mut expected: Vec<(ObjectId, f64)> = scene
            .objects()
            .map(|o| {
                (
                    o.id(),
                    world
                        .sphere_distance(&s.center, s.radius, o.id())
                        .unwrap()
                        .0,
                )
            })
            .filter(|(_, d)| *d < cutoff)
            .collect();
        expected.sort_by_key(|(id, _)| *id);
        let mut got: Vec<(ObjectId, f64)> = batch
            .iter()
            .filter(|d| d.sphere == i)
            .map(|d| (d.object, d.distance))
            .collect();
        got.sort_by_key(|(id, _)| *id);
        assert_eq!(got, expected, "sphere {i}");
        let nearest = expected
            .iter()
            .map(|(_, d)| *d)
            .fold(f64::INFINITY, f64::min);
        match closest[i] {
            Some(c) => close(c.distance, nearest),
            None => assert!(expected.is_empty()),
        }
    }
    assert!(
        batch.iter().any(|d| d.distance < 0.0),
        "some spheres are inside bodies"
    );
}

#[test]
fn convex_mesh_distance_is_exact_inside_and_outside() {
    let scene = Scene::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/scenes/mesh_ok.toml"
    )))
    .unwrap();
    let wedge = scene.find("wedge").unwrap();
    let world = CollisionWorld::new(&scene);
    // In the wedge's frame (scaled ×2) its faces are x = 0, y = 0, z = 0, z = 0.2 and
    // x + y = 0.2. The pose turns it by 90° about z and moves it to (0.5, 0, 0.6).
    let to_world = |x: f64, y: f64, z: f64| wedge.pose() * Point3::new(x, y, z);
    let id = wedge.id();
    let d = |p: Point3<f64>| world.sphere_distance(&p, 0.0, id).unwrap().0;
    assert!(
        (d(to_world(0.02, 0.05, 0.1)) + 0.02).abs() < 1e-9,
        "inside, nearest x = 0"
    );
    assert!(
        (d(to_world(-0.1, 0.05, 0.1)) - 0.1).abs() < 1e-5,
        "outside beyond x = 0"
    );
    assert!(
        (d(to_world(0.05, 0.05, 0.5)) - 0.3).abs() < 1e-5,
        "above the top"
    );
}

/// Regression: a held object was allowed to touch its support anywhere along a carry, so
/// plans dragged it 3 mm through the shelf board and the simulator refused them.
#[test]
fn a_held_object_may_rest_on_its_support_but_not_sink_into_it() {
    let mut scene = Scene::new("board");
    let board = scene
        .insert(
            SceneObject::new(
                "board",
                Shape::cuboid(0.4, 0.4, 0.02),
                pose_from_translation(0.0, 0.0, -0.01),
            )
            .with_movable(false),
        )
        .unwrap();
    let world = CollisionWorld::new(&scene);
    // A 10 cm cube held with its centre 5 cm below the link: resting on the board when the
    // link is at z = 0.1.
    let held = AttachedObject::new(
        Shape::cuboid(0.1, 0.1, 0.1),
        LinkId(7),
        pose_from_translation(0.0, 0.0, -0.05),
    )
    .touching([board], 1.5e-3);
    let link_at = |z: f64| pose_from_translation(0.0, 0.0, z);
    assert!(
        !held.collides_with_scene(&world, &link_at(0.1005)),
        "just above"
    );
    assert!(
        !held.collides_with_scene(&world, &link_at(0.0995)),
        "0.5 mm in"
    );
    assert!(held.collides_with_scene(&world, &link_at(0.097)), "3 mm in");
    assert_eq!(held.scene_contacts(&world, &link_at(0.097)), [board]);
    assert!(held.scene_contacts(&world, &link_at(0.0995)).is_empty());
    // Ignoring the board entirely is what let the carry through.
    let ignoring = AttachedObject::new(
        Shape::cuboid(0.1, 0.1, 0.1),
        LinkId(7),
        pose_from_translation(0.0, 0.0, -0.05),
    )
    .ignoring_objects([board]);
    assert!(!ignoring.collides_with_scene(&world, &link_at(0.097)));
}

#[test]
fn checking_a_configuration_and_a_variant_together_agrees_with_two_checks() {
    use imagine_tamp::geometry::collision::RobotCollisionChecker;
    use imagine_tamp::robot::RobotModel;
    let scene = shipped_shelf();
    let world = CollisionWorld::new(&scene);
    let model = RobotModel::panda();
    let can = scene.find("soup_can").unwrap().id();
    let checker =
        RobotCollisionChecker::new(&model, &world, *scene.robot_base()).ignoring_objects([can]);
    let limits = model.joint_limits().to_vec();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut outcomes = [0usize; 4];
    for _ in 0..2000 {
        let q: Vec<f64> = limits
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        // The variant turns the wrist and moves the fingers: only the hand's links move.
        let mut variant = q.clone();
        for i in [limits.len() - 2, limits.len() - 1] {
            let (lo, hi) = limits[i];
            variant[i] = rng.random_range(lo..=hi);
        }
        let separate = (checker.is_free(&q), checker.is_free(&variant));
        assert_eq!(
            checker.is_free_both(&q, &variant),
            separate.0 && separate.1,
            "{q:?} / {variant:?}"
        );
        outcomes[usize::from(separate.0) * 2 + usize::from(separate.1)] += 1;
    }
    assert!(outcomes.iter().all(|&n| n > 0), "{outcomes:?}");
}

#[test]
fn the_grouped_check_agrees_with_the_full_contact_report() {
    // `is_free` skips links whose bounding balls are clear of a body or of another link;
    // `report` lists every contact pair by pair. Configurations near the shelf exercise
    // scene hits, self-hits and free postures.
    use imagine_tamp::geometry::collision::RobotCollisionChecker;
    use imagine_tamp::robot::RobotModel;
    let scene = shipped_shelf();
    let world = CollisionWorld::new(&scene);
    let model = RobotModel::panda();
    let checker = RobotCollisionChecker::new(&model, &world, *scene.robot_base());
    let limits = model.joint_limits().to_vec();
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let (mut scene_hits, mut self_hits, mut free) = (0, 0, 0);
    for _ in 0..3000 {
        let q: Vec<f64> = limits
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        let report = checker.report(&q).unwrap();
        assert_eq!(checker.is_free(&q), report.is_free(), "{q:?}: {report:?}");
        // The bodies hit, found through the same balls, are those of the contact pairs.
        let mut expected: Vec<ObjectId> = report.scene.iter().map(|c| c.object).collect();
        expected.sort();
        expected.dedup();
        let mut hit = checker.scene_bodies_hit(&q).unwrap();
        hit.sort();
        assert_eq!(hit, expected, "{q:?}");
        scene_hits += usize::from(!report.scene.is_empty());
        self_hits += usize::from(!report.self_contacts.is_empty());
        free += usize::from(report.is_free());
    }
    assert!(
        scene_hits > 50 && self_hits > 50 && free > 50,
        "{scene_hits} scene, {self_hits} self, {free} free"
    );
}

#[test]
fn bodies_hit_are_the_bodies_of_the_colliding_pairs() {
    let scene = shipped_shelf();
    let world = CollisionWorld::new(&scene);
    let ignore = [scene.find("soup_can").unwrap().id()];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut sizes = std::collections::BTreeSet::new();
    for _ in 0..300 {
        let n = rng.random_range(0..12);
        let spheres: Vec<_> = (0..n)
            .map(|i| sphere_near_the_shelf(&mut rng, 0.08, LinkId(i % 9)))
            .collect();
        let mut pairs = Vec::new();
        world.colliding_pairs(&spheres, &ignore, &mut pairs);
        let mut expected: Vec<ObjectId> = pairs.iter().map(|c| c.object).collect();
        expected.sort();
        expected.dedup();
        let mut hit = world.bodies_hit(&spheres, &ignore);
        hit.sort();
        assert_eq!(hit, expected);
        sizes.insert(hit.len());
    }
    assert!(sizes.len() >= 3, "{sizes:?}");
}
