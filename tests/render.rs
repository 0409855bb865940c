//! Renderer against an independent brute-force reference, target-pixel counting against the
//! full segmentation, filters, batches and PNG export.
//!
//! The reference intersects every pixel ray with every object in `f64`, using formulas
//! deliberately different from the renderer's: each box face, cylinder cap and capsule
//! piece is intersected on its own and its hit kept only if it lies on the face. It knows
//! nothing of culling, bounds or tie-breaks beyond "nearest hit, earlier object on a tie".
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use imagine_tamp::geometry::{
    Colour, ConvexMesh, ObjectId, Pose, Scene, SceneObject, Shape, pose::pose_from_position_rpy,
};
use imagine_tamp::render::{
    Camera, Execution, PreparedScene, RenderFilter, Segmentation, segmentation_image, shaded_image,
};
use nalgebra::{Point3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------- reference ray casting

/// Every parameter `t` at which the local ray `o + t d` crosses the shape's boundary,
/// with dimensions grown by `grow` (negative shrinks).
fn boundary_crossings(shape: &Shape, o: &Vector3<f64>, d: &Vector3<f64>, grow: f64) -> Vec<f64> {
    let mut hits = Vec::new();
    match shape {
        Shape::Box { half_extents } => {
            let h = half_extents.add_scalar(grow);
            for axis in 0..3 {
                for side in [-1.0, 1.0] {
                    if d[axis] == 0.0 {
                        continue;
                    }
                    let t = (side * h[axis] - o[axis]) / d[axis];
                    let p = o + d * t;
                    let on_face = (0..3).filter(|&a| a != axis).all(|a| p[a].abs() <= h[a]);
                    if on_face {
                        hits.push(t);
                    }
                }
            }
        }
        Shape::Sphere { radius } => sphere_roots(o, d, radius + grow, &mut hits, |_| true),
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            let (r, h) = (radius + grow, half_height + grow);
            side_roots(o, d, r, &mut hits, |p| p.z.abs() <= h);
            cap_hits(o, d, r, h, &mut hits);
        }
        Shape::Capsule {
            radius,
            half_height,
        } => {
            let (r, h) = (radius + grow, *half_height);
            side_roots(o, d, r, &mut hits, |p| p.z.abs() <= h);
            let up = Vector3::new(0.0, 0.0, h);
            sphere_roots(&(o - up), d, r, &mut hits, |p| p.z >= 0.0);
            sphere_roots(&(o + up), d, r, &mut hits, |p| p.z <= 0.0);
        }
        Shape::ConvexMesh(mesh) => {
            // Möller–Trumbore against every hull triangle, grown along the vertex directions.
            let v = |i: u32| mesh.vertices()[i as usize].coords * (1.0 + grow);
            for tri in mesh.triangles() {
                if let Some(t) = ray_triangle(o, d, &v(tri[0]), &v(tri[1]), &v(tri[2])) {
                    hits.push(t);
                }
            }
        }
    }
    hits
}

fn sphere_roots(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    r: f64,
    hits: &mut Vec<f64>,
    keep: impl Fn(&Vector3<f64>) -> bool,
) {
    let a = d.dot(d);
    let b = 2.0 * o.dot(d);
    let c = o.dot(o) - r * r;
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return;
    }
    for t in [
        (-b - disc.sqrt()) / (2.0 * a),
        (-b + disc.sqrt()) / (2.0 * a),
    ] {
        if keep(&(o + d * t)) {
            hits.push(t);
        }
    }
}

fn side_roots(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    r: f64,
    hits: &mut Vec<f64>,
    keep: impl Fn(&Vector3<f64>) -> bool,
) {
    let a = d.x * d.x + d.y * d.y;
    if a == 0.0 {
        return;
    }
    let b = 2.0 * (o.x * d.x + o.y * d.y);
    let c = o.x * o.x + o.y * o.y - r * r;
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return;
    }
    for t in [
        (-b - disc.sqrt()) / (2.0 * a),
        (-b + disc.sqrt()) / (2.0 * a),
    ] {
        if keep(&(o + d * t)) {
            hits.push(t);
        }
    }
}

fn cap_hits(o: &Vector3<f64>, d: &Vector3<f64>, r: f64, h: f64, hits: &mut Vec<f64>) {
    if d.z == 0.0 {
        return;
    }
    for z in [-h, h] {
        let t = (z - o.z) / d.z;
        let p = o + d * t;
        if p.x * p.x + p.y * p.y <= r * r {
            hits.push(t);
        }
    }
}

fn ray_triangle(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = o - a;
    let u = s.dot(&p) / det;
    let q = s.cross(&e1);
    let v = d.dot(&q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0).then(|| e2.dot(&q) / det)
}

/// Reference label of one pixel: nearest visible crossing over all objects (earlier object
/// on an exact tie), and the depth gap to the runner-up (`INFINITY` when there is none).
fn reference_pixel(
    scene: &Scene,
    camera: &Camera,
    u: u32,
    v: u32,
    grow: f64,
) -> (Option<(ObjectId, f64)>, f64) {
    let (eye, direction) = camera.pixel_ray(u, v);
    let mut hits: Vec<(f64, ObjectId)> = Vec::new();
    for object in scene.objects() {
        let inv = object.pose().inverse();
        let o = (inv * eye).coords;
        let d = inv.rotation * direction;
        let first = boundary_crossings(object.shape(), &o, &d, grow)
            .into_iter()
            .filter(|&t| t >= camera.near() && t <= camera.far())
            .fold(f64::INFINITY, f64::min);
        if first.is_finite() {
            hits.push((first, object.id()));
        }
    }
    hits.sort_by(|a, b| a.0.total_cmp(&b.0));
    let gap = match hits.as_slice() {
        [a, b, ..] => b.0 - a.0,
        _ => f64::INFINITY,
    };
    (hits.first().map(|&(t, id)| (id, t)), gap)
}

// ---------------------------------------------------------------- random scenes

fn random_pose(rng: &mut ChaCha8Rng) -> Pose {
    let position = [
        rng.random_range(-0.4..0.4),
        rng.random_range(-0.4..0.4),
        rng.random_range(0.0..0.6),
    ];
    let rpy = [
        rng.random_range(-3.1..3.1),
        rng.random_range(-1.5..1.5),
        rng.random_range(-3.1..3.1),
    ];
    pose_from_position_rpy(position, rpy)
}

fn random_shape(rng: &mut ChaCha8Rng, with_meshes: bool) -> Shape {
    let kinds = if with_meshes { 5 } else { 4 };
    match rng.random_range(0..kinds) {
        0 => Shape::Box {
            half_extents: Vector3::new(
                rng.random_range(0.01..0.15),
                rng.random_range(0.01..0.15),
                rng.random_range(0.01..0.15),
            ),
        },
        1 => Shape::Cylinder {
            radius: rng.random_range(0.01..0.1),
            half_height: rng.random_range(0.01..0.15),
        },
        2 => Shape::Sphere {
            radius: rng.random_range(0.01..0.12),
        },
        3 => Shape::Capsule {
            radius: rng.random_range(0.01..0.08),
            half_height: rng.random_range(0.0..0.12),
        },
        _ => {
            let points: Vec<Point3<f64>> = (0..12)
                .map(|_| {
                    Point3::new(
                        rng.random_range(-0.1..0.1),
                        rng.random_range(-0.1..0.1),
                        rng.random_range(-0.1..0.1),
                    )
                })
                .collect();
            Shape::ConvexMesh(ConvexMesh::from_points(&points).unwrap())
        }
    }
}

fn random_scene(rng: &mut ChaCha8Rng, objects: usize, with_meshes: bool) -> Scene {
    let mut scene = Scene::new("random");
    let mut first = None;
    for i in 0..objects {
        let shape = random_shape(rng, with_meshes);
        let object = SceneObject::new(format!("o{i}"), shape, random_pose(rng))
            .with_colour(Colour::new(rng.random(), rng.random(), rng.random()));
        let id = scene.insert(object).unwrap();
        first.get_or_insert(id);
    }
    scene.set_target(first).unwrap();
    scene
}

fn random_camera(rng: &mut ChaCha8Rng, width: u32, height: u32) -> Camera {
    let direction = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-0.3..1.0),
    )
    .normalize();
    let distance = rng.random_range(0.5..1.5);
    let look_at = Point3::new(
        rng.random_range(-0.2..0.2),
        rng.random_range(-0.2..0.2),
        rng.random_range(0.1..0.4),
    );
    Camera::look_at(
        &(look_at + direction * distance),
        &look_at,
        &Vector3::z(),
        width,
        height,
    )
    .unwrap()
    .with_vertical_fov_degrees(rng.random_range(40.0..80.0))
    .unwrap()
}

// ---------------------------------------------------------------- tests

/// Compares a render with the reference. Returns (robust pixels, ambiguous pixels).
///
/// A pixel is robust when the reference gives the same label with every shape grown and
/// shrunk by `DELTA`, and the runner-up is more than `10 DELTA` farther: there the ray is
/// clearly inside or outside each silhouette and clearly in front, so `f32` rounding cannot
/// matter and the renderer must agree exactly. Elsewhere it must pick one of the labels the
/// perturbed references give.
fn compare_with_reference(scene: &Scene, camera: &Camera, image: &Segmentation) -> (usize, usize) {
    const DELTA: f64 = 1e-5;
    let (mut robust, mut ambiguous) = (0, 0);
    for v in 0..camera.height() {
        for u in 0..camera.width() {
            let (exact, gap) = reference_pixel(scene, camera, u, v, 0.0);
            let (grown, _) = reference_pixel(scene, camera, u, v, DELTA);
            let (shrunk, _) = reference_pixel(scene, camera, u, v, -DELTA);
            let label = |r: Option<(ObjectId, f64)>| r.map(|(id, _)| id);
            let got = image.label(u, v);
            if label(exact) == label(grown) && label(exact) == label(shrunk) && gap > 10.0 * DELTA {
                robust += 1;
                assert_eq!(got, label(exact), "pixel ({u}, {v}) of {camera:?}");
                if let Some((_, t)) = exact {
                    let depth = f64::from(image.depth(u, v).unwrap());
                    assert!(
                        (depth - t).abs() <= 1e-4 * t.max(1.0),
                        "depth {depth} vs {t}"
                    );
                }
            } else {
                ambiguous += 1;
                let candidates = [label(exact), label(grown), label(shrunk)];
                // With a near-tie in depth, the runner-up is also acceptable.
                if gap > 10.0 * DELTA {
                    assert!(candidates.contains(&got), "pixel ({u}, {v}): {got:?}");
                }
            }
        }
    }
    (robust, ambiguous)
}

#[test]
fn segmentation_matches_brute_force_reference_on_random_scenes() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    let (mut robust, mut ambiguous, mut foreground) = (0, 0, 0);
    for _ in 0..24 {
        let n = rng.random_range(1..16);
        let scene = random_scene(&mut rng, n, false);
        let prepared = PreparedScene::new(&scene).unwrap();
        let camera = random_camera(&mut rng, 48, 40);
        let image = prepared.segment(&camera);
        let (r, a) = compare_with_reference(&scene, &camera, &image);
        robust += r;
        ambiguous += a;
        foreground += image.foreground_count();
    }
    // The scenes must actually show objects, and ambiguity must be the rare exception.
    eprintln!("{robust} robust, {ambiguous} ambiguous, {foreground} foreground pixels");
    assert!(foreground > 5_000, "only {foreground} foreground pixels");
    assert!(
        ambiguous * 200 < robust,
        "{ambiguous} ambiguous vs {robust} robust pixels"
    );
}

#[test]
fn convex_meshes_match_the_triangle_reference() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut foreground = 0;
    for _ in 0..8 {
        let scene = random_scene(&mut rng, 6, true);
        let prepared = PreparedScene::new(&scene).unwrap();
        let camera = random_camera(&mut rng, 40, 40);
        let image = prepared.segment(&camera);
        compare_with_reference(&scene, &camera, &image);
        foreground += image.foreground_count();
    }
    assert!(foreground > 1_000);
}

#[test]
fn camera_inside_an_object_and_near_plane_clipping_match_reference() {
    let mut scene = Scene::new("inside");
    let shell = scene
        .insert(SceneObject::new(
            "shell",
            Shape::Box {
                half_extents: Vector3::new(0.5, 0.5, 0.5),
            },
            Pose::identity(),
        ))
        .unwrap();
    scene
        .insert(SceneObject::new(
            "ball",
            Shape::Sphere { radius: 0.1 },
            pose_from_position_rpy([0.3, 0.0, 0.0], [0.0; 3]),
        ))
        .unwrap();
    let camera = Camera::look_at(
        &Point3::new(-0.2, 0.05, 0.0),
        &Point3::new(1.0, 0.0, 0.0),
        &Vector3::z(),
        32,
        32,
    )
    .unwrap()
    .with_near(0.05)
    .unwrap();
    let prepared = PreparedScene::new(&scene).unwrap();
    let image = prepared.segment(&camera);
    compare_with_reference(&scene, &camera, &image);
    // Seen from inside, the shell's far wall fills everything the ball does not cover.
    assert_eq!(image.foreground_count(), 32 * 32);
    assert!(image.count(shell) > 0 && image.count(shell) < 32 * 32);
}

#[test]
fn far_plane_clips_distant_objects() {
    let mut scene = Scene::new("far");
    scene
        .insert(SceneObject::new(
            "ball",
            Shape::Sphere { radius: 0.5 },
            pose_from_position_rpy([2.0, 0.0, 0.0], [0.0; 3]),
        ))
        .unwrap();
    let camera = Camera::look_at(
        &Point3::origin(),
        &Point3::new(1.0, 0.0, 0.0),
        &Vector3::z(),
        16,
        16,
    )
    .unwrap();
    let prepared = PreparedScene::new(&scene).unwrap();
    assert!(prepared.segment(&camera).foreground_count() > 0);
    // The ball's front is at 1.5 m: a far plane at 1.4 m removes it.
    let clipped = camera.with_far(1.4).unwrap();
    assert_eq!(prepared.segment(&clipped).foreground_count(), 0);
}

#[test]
fn target_pixel_count_equals_target_pixels_of_full_segmentation() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut visible_cases = 0;
    let mut partly_hidden_cases = 0;
    for _ in 0..200 {
        let n = rng.random_range(1..16);
        let meshes = rng.random_bool(0.3);
        let scene = random_scene(&mut rng, n, meshes);
        let prepared = PreparedScene::new(&scene).unwrap();
        let camera = random_camera(&mut rng, 64, 64);
        let target = scene.target().unwrap().id();
        let image = prepared.segment(&camera);
        let count = prepared.count_target_pixels(&camera);
        assert_eq!(count, image.count(target));
        // Every other object's count agrees as well.
        for object in scene.objects() {
            assert_eq!(
                prepared.count_object_pixels(object.id(), &camera),
                image.count(object.id())
            );
        }
        let alone = PreparedScene::new(&{
            let mut s = Scene::new("alone");
            let t = scene.target().unwrap().clone();
            let id = s.insert(t).unwrap();
            s.set_target(Some(id)).unwrap();
            s
        })
        .unwrap()
        .count_target_pixels(&camera);
        if count > 0 {
            visible_cases += 1;
        }
        if count > 0 && count < alone {
            partly_hidden_cases += 1;
        }
    }
    assert!(
        visible_cases > 40 && partly_hidden_cases > 10,
        "{visible_cases} {partly_hidden_cases}"
    );
}

#[test]
fn covering_pixels_equal_the_segmentation_labels_over_the_target_alone() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut covered_cases = 0;
    for _ in 0..200 {
        let n = rng.random_range(2..16);
        let meshes = rng.random_bool(0.3);
        let scene = random_scene(&mut rng, n, meshes);
        let prepared = PreparedScene::new(&scene).unwrap();
        let camera = random_camera(&mut rng, 64, 64);
        let target = scene.target().unwrap();
        let mut alone = Scene::new("alone");
        let alone_id = alone.insert(target.clone()).unwrap();
        let target_only = PreparedScene::new(&alone).unwrap().segment(&camera);
        let seen = prepared.segment(&camera);
        let mut expected: std::collections::BTreeMap<ObjectId, usize> = Default::default();
        for (ghost, label) in target_only.labels().zip(seen.labels()) {
            if ghost == Some(alone_id)
                && let Some(id) = label
                && id != target.id()
            {
                *expected.entry(id).or_default() += 1;
            }
        }
        let actual: std::collections::BTreeMap<ObjectId, usize> = prepared
            .covering_pixels(target.id(), &camera)
            .into_iter()
            .collect();
        assert_eq!(actual, expected);
        if !expected.is_empty() {
            covered_cases += 1;
        }
    }
    assert!(covered_cases > 10, "{covered_cases}");
}

fn two_box_scene() -> (Scene, ObjectId, ObjectId) {
    let mut scene = Scene::new("occlusion");
    let target = scene
        .insert(SceneObject::new(
            "target",
            Shape::cuboid(0.1, 0.1, 0.1),
            pose_from_position_rpy([1.0, 0.0, 0.0], [0.0; 3]),
        ))
        .unwrap();
    let occluder = scene
        .insert(SceneObject::new(
            "occluder",
            Shape::cuboid(0.05, 0.4, 0.4),
            pose_from_position_rpy([0.6, 0.0, 0.0], [0.0; 3]),
        ))
        .unwrap();
    scene.set_target(Some(target)).unwrap();
    (scene, target, occluder)
}

fn front_camera() -> Camera {
    Camera::look_at(
        &Point3::origin(),
        &Point3::new(1.0, 0.0, 0.0),
        &Vector3::z(),
        64,
        64,
    )
    .unwrap()
}

#[test]
fn hidden_target_and_excluded_objects_are_not_rendered() {
    let (scene, target, occluder) = two_box_scene();
    let camera = front_camera();
    let full = PreparedScene::new(&scene).unwrap();
    assert_eq!(
        full.count_target_pixels(&camera),
        0,
        "occluder hides the target"
    );
    assert!(full.segment(&camera).count(occluder) > 0);

    // The imagined scene without the occluder exposes the target.
    let cleared =
        PreparedScene::with_filter(&scene, &RenderFilter::all().exclude(occluder)).unwrap();
    let exposed = cleared.count_target_pixels(&camera);
    // A 10 cm cube at 1 m spans about 6 x 6 pixels of a 60° 64-pixel image.
    assert!(exposed > 20, "{exposed}");
    assert_eq!(cleared.segment(&camera).count(occluder), 0);
    assert_eq!(full.without(occluder).count_target_pixels(&camera), exposed);

    // Hiding the target leaves only background where it was.
    let hidden = PreparedScene::with_filter(
        &scene,
        &RenderFilter::all().hide_target(true).exclude(occluder),
    )
    .unwrap();
    assert_eq!(hidden.target(), Some(target));
    assert!(!hidden.contains(target));
    assert_eq!(hidden.count_target_pixels(&camera), 0);
    assert_eq!(hidden.segment(&camera).foreground_count(), 0);
}

#[test]
fn pixel_rays_go_through_pixel_centres() {
    // A sphere so small that it covers one pixel centre: the one it projects into.
    let mut scene = Scene::new("dot");
    let point = Point3::new(1.0, 0.123, -0.071);
    scene
        .insert(SceneObject::new(
            "dot",
            Shape::Sphere { radius: 1e-4 },
            Pose::from_parts(point.coords.into(), UnitQuaternion::identity()),
        ))
        .unwrap();
    let camera0 = front_camera();
    let (x, y, _) = camera0.project(&point).unwrap();
    // Aim the camera so the dot projects exactly onto a pixel centre.
    let (u, v) = (x.floor() as u32, y.floor() as u32);
    let f = camera0.focal_length_pixels();
    let shift = camera0.pose().rotation
        * Vector3::new(
            (x - (f64::from(u) + 0.5)) / f,
            (y - (f64::from(v) + 0.5)) / f,
            0.0,
        );
    let camera = camera0.clone().with_pose(Pose::from_parts(
        (camera0.eye().coords + shift * (point - camera0.eye()).norm()).into(),
        camera0.pose().rotation,
    ));
    let image = PreparedScene::new(&scene).unwrap().segment(&camera);
    assert_eq!(image.foreground_count(), 1);
    let (x2, y2, _) = camera.project(&point).unwrap();
    assert!(image.label(x2.floor() as u32, y2.floor() as u32).is_some());
}

#[test]
fn batches_agree_with_single_renders_in_camera_order() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let scene = random_scene(&mut rng, 12, false);
    let prepared = PreparedScene::new(&scene).unwrap();
    let cameras: Vec<Camera> = (0..25).map(|_| random_camera(&mut rng, 64, 64)).collect();
    let singles: Vec<Segmentation> = cameras.iter().map(|c| prepared.segment(c)).collect();
    assert_eq!(
        prepared.segment_many(&cameras, Execution::Parallel),
        singles
    );
    assert_eq!(
        prepared.segment_many(&cameras, Execution::Sequential),
        singles
    );
    let counts: Vec<usize> = cameras
        .iter()
        .map(|c| prepared.count_target_pixels(c))
        .collect();
    assert_eq!(
        prepared.count_target_pixels_many(&cameras, Execution::Parallel),
        counts
    );
    assert_eq!(
        prepared.count_target_pixels_many(&cameras, Execution::Sequential),
        counts
    );
    assert!(counts.iter().any(|&c| c > 0));
}

#[test]
fn segment_into_reuses_and_resizes_buffers() {
    let (scene, _, _) = two_box_scene();
    let prepared = PreparedScene::new(&scene).unwrap();
    let mut image = Segmentation::background(3, 3);
    let camera = front_camera();
    prepared.segment_into(&camera, &mut image);
    assert_eq!(image, prepared.segment(&camera));
}

#[test]
fn invalid_shapes_are_rejected_with_the_object_name() {
    let mut scene = Scene::new("bad");
    scene
        .insert(SceneObject::new(
            "flat",
            Shape::Sphere { radius: -1.0 },
            Pose::identity(),
        ))
        .unwrap();
    let err = PreparedScene::new(&scene).unwrap_err().to_string();
    assert!(err.contains("flat") && err.contains("radius"), "{err}");
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imagine-tamp-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn read_png(path: &PathBuf) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn png_exports_round_trip_with_distinct_label_colours_and_shading() {
    let (scene, target, occluder) = two_box_scene();
    let prepared = PreparedScene::new(&scene).unwrap();
    let camera = Camera::look_at(
        &Point3::new(0.0, 0.6, 0.3),
        &Point3::new(0.9, 0.0, 0.0),
        &Vector3::z(),
        80,
        60,
    )
    .unwrap();
    let image = prepared.segment(&camera);
    assert!(image.count(target) > 0 && image.count(occluder) > 0);

    let segmentation = segmentation_image(&image);
    let path = temp_path("segmentation.png");
    segmentation.write_png(&path).unwrap();
    let (w, h, bytes) = read_png(&path);
    assert_eq!((w, h), (80, 60));
    assert_eq!(bytes, segmentation.as_bytes());
    let colour_of = |id| {
        let i = image.labels().position(|l| l == Some(id)).unwrap();
        segmentation.pixel(i as u32 % 80, i as u32 / 80).unwrap()
    };
    assert_ne!(colour_of(target), colour_of(occluder));

    let shaded = shaded_image(&prepared, &camera, &image);
    let path = temp_path("shaded.png");
    shaded.write_png(&path).unwrap();
    assert_eq!(read_png(&path).2, shaded.as_bytes());
    // Lambert shading: the occluder's faces turned differently get different brightness.
    let mut occluder_shades: Vec<[u8; 3]> = image
        .labels()
        .enumerate()
        .filter(|(_, l)| *l == Some(occluder))
        .map(|(i, _)| shaded.pixel(i as u32 % 80, i as u32 / 80).unwrap())
        .collect();
    occluder_shades.sort_unstable();
    occluder_shades.dedup();
    assert!(occluder_shades.len() >= 2, "{occluder_shades:?}");

    let missing = temp_path("no-such-dir").join("x").join("out.png");
    assert!(shaded.write_png(&missing).is_err());
    // The only test writing there: leave nothing behind in the temporary folder.
    let _ = std::fs::remove_dir_all(temp_path(""));
}

#[test]
fn shelf_example_counts_agree_and_occluders_hide_the_target() {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/shelf/scene.toml"
    ));
    if !path.exists() {
        eprintln!("skipping: problems/shelf/scene.toml not found");
        return;
    }
    let scene = Scene::load(&path).unwrap();
    let target = imagine_tamp::render::viewpoints::target_point(&scene).unwrap();
    let (_, views) =
        imagine_tamp::render::viewpoints::scene_viewpoints(&scene, &target, &Default::default())
            .unwrap();
    let prepared = PreparedScene::new(&scene).unwrap();
    let cameras: Vec<Camera> = views.iter().map(|v| v.camera(64, 64).unwrap()).collect();
    let counts = prepared.count_target_pixels_many(&cameras, Execution::Sequential);
    let segmentations = prepared.segment_many(&cameras, Execution::Sequential);
    let target_id = scene.target().unwrap().id();
    for (count, image) in counts.iter().zip(&segmentations) {
        assert_eq!(*count, image.count(target_id));
    }
    // Without occluders the target is seen from every view.
    let mut bare = Scene::new("bare");
    let id = bare.insert(scene.target().unwrap().clone()).unwrap();
    bare.set_target(Some(id)).unwrap();
    let bare = PreparedScene::new(&bare).unwrap();
    let bare_counts: Vec<usize> = cameras
        .iter()
        .map(|c| bare.count_target_pixels(c))
        .collect();
    assert!(bare_counts.iter().all(|&c| c > 0), "{bare_counts:?}");
    // With them, the occluders hide at least part of it from some view.
    assert!(
        counts.iter().zip(&bare_counts).any(|(c, b)| c < b),
        "{counts:?}"
    );
}
