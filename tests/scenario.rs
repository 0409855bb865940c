//! The scene generator (`imagine_tamp::scenario`, `imagine-tamp generate`): physical
//! validity, the hidden target, reachability, determinism and the written folder.
//!
//! Every check runs on the scene as read back from the written `scene.toml`, so what is
//! verified is what a user gets.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::path::{Path, PathBuf};
use std::process::Command;

use imagine_tamp::config::{RunConfig, TaskFiles};
use imagine_tamp::geometry::collision::CollisionWorld;
use imagine_tamp::geometry::{Aabb, Pose, Scene, SceneObject, Shape};
use imagine_tamp::render::{Camera, PreparedScene, RenderFilter, Viewpoint};
use imagine_tamp::scenario::{
    GeneratedScenario, ReachChecker, ScenarioKind, ScenarioSpec, ScenarioTruth, generate,
};
use nalgebra::{Point3, Translation3, Vector3};

/// A fresh, empty folder under the system's temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let path = std::env::temp_dir().join(format!(
            "imagine-tamp-scenario-{tag}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&path);
        TempDir(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The scene camera at the initial view recorded in the truth, built directly from the
/// renderer's API.
fn initial_camera(scene: &Scene, truth: &ScenarioTruth) -> Camera {
    let settings = scene.camera();
    Viewpoint::aimed(
        Point3::from(truth.initial_view.eye),
        Point3::from(truth.initial_view.look_at),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap()
    .camera(settings.width, settings.height)
    .unwrap()
    .with_vertical_fov_degrees(settings.fov_deg)
    .unwrap()
    .with_near(settings.near)
    .unwrap()
    .with_far(settings.far)
    .unwrap()
}

fn in_image(camera: &Camera, aabb: &Aabb) -> bool {
    let (w, h) = (f64::from(camera.width()), f64::from(camera.height()));
    (0..8).all(|i| {
        let c = Point3::new(
            if i & 1 == 0 { aabb.mins.x } else { aabb.maxs.x },
            if i & 2 == 0 { aabb.mins.y } else { aabb.maxs.y },
            if i & 4 == 0 { aabb.mins.z } else { aabb.maxs.z },
        );
        camera
            .project(&c)
            .is_some_and(|(x, y, _)| (0.0..=w).contains(&x) && (0.0..=h).contains(&y))
    })
}

/// Writes the scenario, reads every file back and checks everything a generated scene
/// promises. Returns the scene as read back.
fn check_written(scenario: &GeneratedScenario, dir: &Path) -> (Scene, ScenarioTruth) {
    let label = scenario.spec.command_line();
    scenario.write_to(dir, false).unwrap();
    let scene = Scene::load(&dir.join("scene.toml")).unwrap_or_else(|e| panic!("{label}: {e}"));
    let truth = ScenarioTruth::load(&dir.join("truth.toml")).unwrap();
    assert_eq!(truth, scenario.truth, "{label}: truth.toml round trip");

    // The run config loads, names the folder's files, and its domain and streams parse.
    let config = RunConfig::load(&dir.join("config.toml"), &[]).unwrap();
    assert_eq!(
        config.scene.as_deref(),
        Some(dir.join("scene.toml").as_path())
    );
    assert_eq!(config.planner.seed, scenario.spec.seed);
    TaskFiles::load(&config.domain, &config.streams).unwrap_or_else(|e| panic!("{label}: {e}"));

    let movable: Vec<&SceneObject> = scene.movable_objects().collect();
    assert_eq!(
        movable.len(),
        scenario.spec.occluders + 1,
        "{label}: occluders + target"
    );
    let target = scene
        .target()
        .unwrap_or_else(|| panic!("{label}: no target"));
    assert_eq!(target.name(), truth.target);
    assert!(
        movable
            .iter()
            .any(|o| o.name() == truth.hiding_occluder && o.id() != target.id()),
        "{label}: the hiding occluder is one of the occluders"
    );
    assert!(!truth.place_regions.is_empty());
    for region in &truth.place_regions {
        assert!(scene.region(region).is_some(), "{label}: region {region}");
    }

    // No interpenetration: each object lifted 1 mm off its support touches nothing (parry).
    let world = CollisionWorld::new(&scene);
    for o in &movable {
        let lifted =
            Pose::from_parts(Translation3::new(0.0, 0.0, 1e-3), Default::default()) * o.pose();
        let contacts = world.shape_contacts(o.shape(), &lifted, &[o.id()]);
        let names: Vec<_> = contacts
            .iter()
            .filter_map(|id| scene.object(*id).map(|b| b.name().to_owned()))
            .collect();
        assert!(names.is_empty(), "{label}: {} touches {names:?}", o.name());
    }

    // Everything rests on a support surface: bottom at its height, footprint inside it.
    let surfaces = scene.surfaces();
    for o in &movable {
        let aabb = o.aabb();
        let on = surfaces.iter().any(|s| {
            let z = s.pose.translation.z;
            let inside = [aabb.mins, aabb.maxs].iter().all(|p| {
                let local = s.pose.inverse_transform_point(&Point3::new(p.x, p.y, z));
                local.x.abs() <= s.half_extents[0] + 1e-9
                    && local.y.abs() <= s.half_extents[1] + 1e-9
            });
            (aabb.mins.z - z).abs() <= 1e-3 && inside
        });
        assert!(on, "{label}: {} does not rest on a surface", o.name());
        assert!(
            (o.pose().rotation * Vector3::z()).z > 1.0 - 1e-9,
            "{label}: upright"
        );
    }

    // The target is invisible from the initial view, but in its frame and hidden only by the
    // clutter (with the occluders gone, the view shows it).
    let camera = initial_camera(&scene, &truth);
    let visible = PreparedScene::new(&scene)
        .unwrap()
        .count_target_pixels(&camera);
    assert_eq!(visible, 0, "{label}: target pixels from the initial view");
    assert!(
        in_image(&camera, &target.aabb()),
        "{label}: target in the view's frame"
    );
    let no_clutter = movable
        .iter()
        .filter(|o| o.id() != target.id())
        .fold(RenderFilter::all(), |f, o| f.exclude(o.id()));
    let exposed = PreparedScene::with_filter(&scene, &no_clutter)
        .unwrap()
        .count_target_pixels(&camera);
    assert!(
        exposed > 0,
        "{label}: without the clutter the target would be seen"
    );

    // Every object has a grasp the Panda reaches: the IK configuration really puts the TCP
    // at the grasp, within limits, and the grasp is at the object.
    let reach = ReachChecker::panda(&scene).unwrap();
    let model = reach.model();
    let tcp = model.require_link(reach.tcp_link()).unwrap();
    for o in &movable {
        let grasp = reach
            .grasp(o)
            .unwrap_or_else(|| panic!("{label}: {} is out of reach", o.name()));
        assert!(model.within_limits(&grasp.configuration, 1e-9));
        let reached = reach.base() * model.link_pose(&grasp.configuration, tcp).unwrap();
        let error = (reached.translation.vector - grasp.tcp_pose.translation.vector).norm();
        assert!(error < 1.5e-3, "{label}: {} IK error {error}", o.name());
        assert!(reached.rotation.angle_to(&grasp.tcp_pose.rotation) < 1.5f64.to_radians());
        let offset = grasp.tcp_pose.translation.vector - o.pose().translation.vector;
        assert!(
            offset.norm() <= o.shape().bounding_radius(),
            "{label}: grasp at the object"
        );
    }
    (scene, truth)
}

fn check_kind(kind: ScenarioKind, seeds: std::ops::Range<u64>, occluders: impl Fn(u64) -> usize) {
    for seed in seeds {
        let spec = ScenarioSpec::new(kind, occluders(seed), seed).unwrap();
        let scenario = generate(&spec).unwrap_or_else(|e| panic!("{}: {e}", spec.command_line()));
        let dir = TempDir::new(&format!("{kind}-{seed}"));
        let (scene, truth) = check_written(&scenario, &dir.0);
        if kind == ScenarioKind::Clusters {
            check_clusters(&scene, &truth, &spec.command_line());
        }
        // Same seed: byte-identical files; the next seed: a different scene.
        let again = generate(&spec).unwrap();
        assert_eq!(
            again.scene_toml(),
            scenario.scene_toml(),
            "{}",
            spec.command_line()
        );
        assert_eq!(again.truth_toml(), scenario.truth_toml());
        let written = std::fs::read_to_string(dir.0.join("scene.toml")).unwrap();
        assert_eq!(written, scenario.scene_toml());
        if seed % 5 == 0 {
            let other = ScenarioSpec::new(kind, spec.occluders, seed + 1000).unwrap();
            assert_ne!(
                generate(&other).unwrap().scene_toml(),
                scenario.scene_toml()
            );
        }
    }
}

#[test]
fn shelf_scenes_with_12_to_15_occluders_are_valid_for_seeds_0_to_19() {
    check_kind(ScenarioKind::Shelf, 0..20, |seed| 12 + (seed % 4) as usize);
}

#[test]
fn tabletop_scenes_with_12_to_15_occluders_are_valid_for_seeds_0_to_19() {
    check_kind(ScenarioKind::Tabletop, 0..20, |seed| {
        12 + (seed % 4) as usize
    });
}

#[test]
fn sparse_shelf_and_tabletop_scenes_hide_the_target_too() {
    check_kind(ScenarioKind::Shelf, 100..104, |_| 5);
    check_kind(ScenarioKind::Tabletop, 100..104, |_| 5);
}

#[test]
fn cluster_scenes_with_6_to_15_occluders_are_valid() {
    check_kind(ScenarioKind::Clusters, 0..10, |seed| 6 + seed as usize);
}

fn shape_family(shape: &Shape) -> &'static str {
    match shape {
        Shape::Cylinder { .. } => "cylinder",
        Shape::Box { half_extents }
            if (half_extents.x - half_extents.z).abs() < 1e-9
                && (half_extents.y - half_extents.z).abs() < 1e-9 =>
        {
            "cube"
        }
        Shape::ConvexMesh(m) if m.vertices().len() == 5 => "pyramid",
        _ => "other",
    }
}

fn check_clusters(scene: &Scene, truth: &ScenarioTruth, label: &str) {
    let names: Vec<&str> = truth.clusters.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["left", "middle", "right"], "{label}");
    let mut shapes: Vec<&str> = truth.clusters.iter().map(|c| c.shape.as_str()).collect();
    shapes.sort_unstable();
    assert_eq!(
        shapes,
        ["cube", "cylinder", "pyramid"],
        "{label}: one cluster per shape"
    );
    let target = scene.target().unwrap();
    let true_cluster = truth
        .true_cluster()
        .unwrap_or_else(|| panic!("{label}: true cluster"));
    assert_eq!(
        shape_family(target.shape()),
        true_cluster.shape,
        "{label}: target shape"
    );
    let member_count: usize = truth.clusters.iter().map(|c| c.members.len()).sum();
    assert_eq!(
        member_count, truth.occluders,
        "{label}: every occluder is in a cluster"
    );
    let camera = initial_camera(scene, truth);
    let centroid = |c: &imagine_tamp::scenario::ClusterTruth| {
        let members: Vec<_> = c.members.iter().map(|m| scene.find(m).unwrap()).collect();
        for m in &members {
            assert_eq!(
                shape_family(m.shape()),
                c.shape,
                "{label}: {} in {}",
                m.name(),
                c.name
            );
            assert!(
                in_image(&camera, &m.aabb()),
                "{label}: {} in the overview",
                m.name()
            );
        }
        members
            .iter()
            .map(|m| m.pose().translation.vector)
            .sum::<Vector3<f64>>()
            / members.len() as f64
    };
    let centroids: Vec<Vector3<f64>> = truth.clusters.iter().map(centroid).collect();
    // Left to right as the camera sees it: world y decreases.
    assert!(
        centroids[0].y > centroids[1].y && centroids[1].y > centroids[2].y,
        "{label}"
    );
    // The target sits in its own cluster: nearest to that cluster's centroid.
    let t = target.pose().translation.vector;
    let nearest = truth
        .clusters
        .iter()
        .zip(&centroids)
        .min_by(|a, b| (a.1 - t).xy().norm().total_cmp(&(b.1 - t).xy().norm()))
        .map(|(c, _)| c.name.as_str());
    assert_eq!(
        nearest,
        Some(true_cluster.name.as_str()),
        "{label}: target in its cluster"
    );
    // Clusters are spatially separated: at least 3 cm of table between any two objects of
    // different clusters (box gaps never exceed the true gaps).
    let of = |name: &str| scene.find(name).unwrap().aabb();
    let gap = |a: &Aabb, b: &Aabb| {
        let dx = (b.mins.x - a.maxs.x).max(a.mins.x - b.maxs.x).max(0.0);
        let dy = (b.mins.y - a.maxs.y).max(a.mins.y - b.maxs.y).max(0.0);
        dx.hypot(dy)
    };
    for (i, a) in truth.clusters.iter().enumerate() {
        let mut a_boxes: Vec<Aabb> = a.members.iter().map(|m| of(m)).collect();
        if a.name == true_cluster.name {
            a_boxes.push(target.aabb());
        }
        for b in &truth.clusters[i + 1..] {
            let mut b_boxes: Vec<Aabb> = b.members.iter().map(|m| of(m)).collect();
            if b.name == true_cluster.name {
                b_boxes.push(target.aabb());
            }
            for x in &a_boxes {
                for y in &b_boxes {
                    assert!(
                        gap(x, y) >= 0.03,
                        "{label}: {} and {} touch",
                        a.name,
                        b.name
                    );
                }
            }
        }
    }
}

#[test]
fn removed_occluders_have_a_reachable_place() {
    for kind in ScenarioKind::ALL {
        let layout = imagine_tamp::scenario::Layout::of(kind).unwrap();
        let reach = ReachChecker::panda(&layout.scene).unwrap();
        for name in ["side_table", "left_table"] {
            let region = layout.scene.region(name).unwrap();
            let shape = Shape::cylinder(0.066, 0.1);
            let mut pose = region.pose;
            pose.translation.vector.z += 0.05;
            assert!(
                reach.grasp_shape(&shape, &pose, 1).is_some(),
                "{kind}: {name}"
            );
        }
    }
}

#[test]
fn a_non_empty_folder_is_refused_unless_forced() {
    let spec = ScenarioSpec::new(ScenarioKind::Shelf, 5, 7).unwrap();
    let scenario = generate(&spec).unwrap();
    let dir = TempDir::new("refuse");
    std::fs::create_dir_all(&dir.0).unwrap();
    std::fs::write(dir.0.join("notes.txt"), "mine").unwrap();
    let err = scenario.write_to(&dir.0, false).unwrap_err().to_string();
    assert!(err.contains("--force"), "{err}");
    assert!(!dir.0.join("scene.toml").exists());
    scenario.write_to(&dir.0, true).unwrap();
    assert!(dir.0.join("scene.toml").exists());
    assert_eq!(
        std::fs::read_to_string(dir.0.join("notes.txt")).unwrap(),
        "mine"
    );
    let file = dir.0.join("notes.txt");
    assert!(
        scenario.write_to(&file, true).is_err(),
        "a file is not a folder"
    );
}

#[test]
fn occluder_counts_outside_the_protocol_are_rejected() {
    assert!(ScenarioSpec::new(ScenarioKind::Shelf, 4, 0).is_err());
    assert!(ScenarioSpec::new(ScenarioKind::Tabletop, 16, 0).is_err());
    assert!(ScenarioSpec::new(ScenarioKind::Clusters, 5, 0).is_err());
    let bypass = ScenarioSpec {
        kind: ScenarioKind::Shelf,
        occluders: 100,
        seed: 0,
    };
    assert!(generate(&bypass).is_err(), "generate validates too");
}

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_imagine-tamp"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn cli_generates_a_folder_that_matches_the_library() {
    let dir = TempDir::new("cli");
    let out = dir.0.to_str().unwrap();
    let run = cli(&[
        "generate",
        "shelf",
        "--occluders",
        "12",
        "--seed",
        "5",
        "--out",
        out,
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("soup_can"), "{stdout}");
    let expected = generate(&ScenarioSpec::new(ScenarioKind::Shelf, 12, 5).unwrap()).unwrap();
    for (name, text) in expected.files() {
        assert_eq!(
            std::fs::read_to_string(dir.0.join(name)).unwrap(),
            text,
            "{name}"
        );
    }
    // A second run into the same folder is refused; --force overwrites.
    let again = cli(&[
        "generate",
        "shelf",
        "--occluders",
        "12",
        "--seed",
        "5",
        "--out",
        out,
    ]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    let forced = cli(&["generate", "shelf", "--seed", "6", "--out", out, "--force"]);
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
}

#[test]
fn cli_rejects_bad_occluder_counts_with_exit_2() {
    let dir = TempDir::new("cli-bad");
    let out = dir.0.to_str().unwrap();
    for (kind, n, expected) in [
        ("shelf", "40", "5 to 15"),
        ("tabletop", "0", "5 to 15"),
        ("clusters", "5", "6 to 15"),
        ("shelf", "many", "many"),
        ("shelf", "-3", "-3"),
    ] {
        let run = cli(&["generate", kind, "--occluders", n, "--out", out]);
        assert_eq!(run.status.code(), Some(2), "{kind} {n}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(stderr.contains(expected), "{kind} {n}: {stderr}");
        assert!(!dir.0.exists(), "nothing is written on bad input");
    }
    let run = cli(&["generate", "kitchen", "--out", out]);
    assert_eq!(run.status.code(), Some(2));
}

/// `scene` with every movable object but the target removed.
fn without_clutter(scene: &Scene) -> Scene {
    let mut bare = scene.clone();
    let target = bare.target().unwrap().id();
    let others: Vec<_> = bare
        .movable_objects()
        .map(|o| o.id())
        .filter(|&id| id != target)
        .collect();
    for id in others {
        bare.remove(id);
    }
    bare
}

#[test]
fn a_target_hidden_from_every_view_shows_once_the_clutter_is_gone() {
    use imagine_tamp::render::viewpoints::ViewpointOptions;
    use imagine_tamp::scenario::visibility::hidden_from_every_view;
    let options = ViewpointOptions::default();
    let mut hidden = 0;
    for seed in 0..12 {
        let spec = ScenarioSpec::new(ScenarioKind::Shelf, 15, seed).unwrap();
        let generated = generate(&spec).unwrap();
        let view = &generated.truth.initial_view;
        if !hidden_from_every_view(&generated.scene, view, &options, 20).unwrap() {
            continue;
        }
        hidden += 1;
        let bare = without_clutter(&generated.scene);
        assert!(
            !hidden_from_every_view(&bare, view, &options, 20).unwrap(),
            "seed {seed}: only the clutter hides it"
        );
    }
    assert!(
        hidden > 0,
        "some crowded shelf hides its target from every view"
    );
}

/// Seeds `0..n` of `kind` with `occluders`: how many hide the target from every view.
fn hidden_from_every_view_count(kind: ScenarioKind, occluders: usize, n: u64) -> usize {
    use imagine_tamp::render::viewpoints::ViewpointOptions;
    use imagine_tamp::scenario::visibility::hidden_from_every_view;
    let options = ViewpointOptions::default();
    (0..n)
        .filter(|&seed| {
            let spec = ScenarioSpec::new(kind, occluders, seed).unwrap();
            let generated = generate(&spec).unwrap();
            hidden_from_every_view(
                &generated.scene,
                &generated.truth.initial_view,
                &options,
                20,
            )
            .unwrap()
        })
        .count()
}

#[test]
fn shelf_scenes_are_viewpoint_constrained_and_tabletop_scenes_are_not() {
    // The paper's shelf benchmark: a frontal grid of views often cannot see past the
    // clutter, and more clutter makes that more likely; the tabletop's hemisphere can.
    let crowded = hidden_from_every_view_count(ScenarioKind::Shelf, 15, 24);
    let sparse = hidden_from_every_view_count(ScenarioKind::Shelf, 5, 24);
    assert!(
        crowded >= 6,
        "{crowded} of 24 crowded shelves hide the target from every frontal view"
    );
    assert!(sparse < crowded, "sparse {sparse} vs crowded {crowded}");
    assert_eq!(
        hidden_from_every_view_count(ScenarioKind::Tabletop, 15, 8),
        0
    );
}

#[test]
fn shelf_clutter_crowds_around_the_target() {
    use imagine_tamp::scenario::SHELF_CLUTTER_HALF_WIDTH;
    for seed in 0..6 {
        let spec = ScenarioSpec::new(ScenarioKind::Shelf, 12, seed).unwrap();
        let generated = generate(&spec).unwrap();
        let scene = &generated.scene;
        let target_y = scene.target().unwrap().pose().translation.y;
        for o in scene.movable_objects() {
            // The shelf faces the robot: across it is world y.
            let off = (o.pose().translation.y - target_y).abs();
            assert!(
                off <= SHELF_CLUTTER_HALF_WIDTH + 0.1 + 1e-9,
                "seed {seed}: {} stands {off:.3} m across from the target",
                o.name()
            );
        }
    }
}

#[test]
fn generated_targets_are_pickable_by_the_engine_once_the_clutter_is_gone() {
    // The generator's reach check is the fixtures' question only; the planner picks with its
    // own grasp and IK streams, which refused some targets the check let through (session
    // 20: detected, never grasped).
    use imagine_tamp::scenario::pick_check::PickCheck;
    // The first three shelves put the target where the streams found no grasp before.
    for (kind, occluders, seed) in [
        (ScenarioKind::Shelf, 14, 1_581_361_928),
        (ScenarioKind::Shelf, 12, 1_728_446_335),
        (ScenarioKind::Shelf, 9, 3_715_281_652),
        (ScenarioKind::Shelf, 12, 0),
        (ScenarioKind::Tabletop, 12, 2),
    ] {
        let spec = ScenarioSpec::new(kind, occluders, seed).unwrap();
        let generated = generate(&spec).unwrap();
        let bare = without_clutter(&generated.scene);
        let picker = PickCheck::panda(&bare).unwrap();
        assert!(
            picker
                .pickable(&bare, &generated.truth.target, spec.seed)
                .unwrap(),
            "{}",
            spec.command_line()
        );
    }
}
