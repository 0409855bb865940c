//! Scene files: the shipped examples round-trip, and every bad value is reported with its key
//! path and position.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use imagine_tamp::geometry::{Scene, SceneError, Shape};

fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn load_error(file: &str) -> String {
    let path = manifest(&format!("tests/data/scenes/{file}"));
    match Scene::load(&path) {
        Ok(_) => panic!("{file} loaded but should be rejected"),
        Err(e) => {
            // Report positions relative to the data folder so expectations are machine-independent.
            let text = e.to_string();
            let prefix = format!("{}:", path.display());
            text.strip_prefix(&prefix)
                .map(|rest| format!("{file}:{rest}"))
                .unwrap_or(text)
        }
    }
}

fn assert_round_trip(rel: &str) {
    let scene = Scene::load(&manifest(rel)).unwrap();
    let text = scene.to_toml_string();
    let again = Scene::from_toml_str(&text, rel).unwrap();
    assert_eq!(again.name(), scene.name());
    let a: Vec<_> = scene.objects().collect();
    let b: Vec<_> = again.objects().collect();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.name(), y.name());
        assert_eq!(x.shape(), y.shape(), "{}", x.name());
        assert_eq!(x.label(), y.label());
        assert_eq!(x.colour(), y.colour());
        assert_eq!(x.is_movable(), y.is_movable());
        assert_eq!(x.fixture_name(), y.fixture_name());
        let (angle, distance) = imagine_tamp::geometry::pose::pose_difference(x.pose(), y.pose());
        assert!(angle < 1e-9 && distance < 1e-12, "{} moved", x.name());
    }
    assert_eq!(scene.regions().len(), again.regions().len());
    for (x, y) in scene.regions().iter().zip(again.regions()) {
        assert_eq!(
            (&x.name, &x.surface, x.half_extents, x.height_range),
            (&y.name, &y.surface, y.half_extents, y.height_range)
        );
        let (angle, distance) = imagine_tamp::geometry::pose::pose_difference(&x.pose, &y.pose);
        assert!(angle < 1e-9 && distance < 1e-12, "region {} moved", x.name);
    }
    assert_eq!(scene.camera(), again.camera());
    assert_eq!(
        scene.target().map(|t| t.name()),
        again.target().map(|t| t.name())
    );
    // Writing is stable: the re-read scene writes the same text.
    assert_eq!(text, again.to_toml_string());
}

#[test]
fn shelf_example_round_trips() {
    assert_round_trip("problems/shelf/scene.toml");
}

#[test]
fn tabletop_example_round_trips() {
    assert_round_trip("problems/tabletop/scene.toml");
}

#[test]
fn shelf_example_matches_the_paper_protocol() {
    let scene = Scene::load(&manifest("problems/shelf/scene.toml")).unwrap();
    let target = scene.target().unwrap();
    assert_eq!(target.label(), Some("soup can"));
    assert_eq!(
        target.shape(),
        &Shape::Cylinder {
            radius: 0.033,
            half_height: 0.05
        }
    );
    let occluders: Vec<_> = scene
        .movable_objects()
        .filter(|o| o.id() != target.id())
        .collect();
    assert_eq!(occluders.len(), 10);
    let tier = scene.region("shelf_tier").unwrap();
    assert!((tier.surface_height() - 0.5).abs() < 1e-9);
    assert!((tier.area() - 0.8 * 0.35).abs() < 1e-9);
    for o in occluders.iter().copied().chain([target]) {
        let aabb = o.aabb();
        let width = (aabb.maxs.y - aabb.mins.y).min(aabb.maxs.x - aabb.mins.x);
        let height = aabb.maxs.z - aabb.mins.z;
        assert!((0.04..=0.08).contains(&width), "{} width {width}", o.name());
        assert!(
            (0.08..=0.15 + 1e-9).contains(&height),
            "{} height {height}",
            o.name()
        );
        assert!(
            (aabb.mins.z - 0.5).abs() < 1e-9,
            "{} stands on the tier",
            o.name()
        );
        assert!(
            tier.contains_footprint(&aabb.center()),
            "{} on the tier",
            o.name()
        );
    }
    // Fixtures are expanded into static boxes in the same flat list.
    let board = scene.find("shelf/board0").unwrap();
    assert!(board.is_fixture() && !board.is_movable());
    assert_eq!(scene.objects().filter(|o| o.is_fixture()).count(), 5);
}

#[test]
fn mesh_objects_load_relative_to_the_scene_file() {
    let scene = Scene::load(&manifest("tests/data/scenes/mesh_ok.toml")).unwrap();
    let wedge = scene.find("wedge").unwrap();
    let Shape::ConvexMesh(mesh) = wedge.shape() else {
        panic!("not a mesh: {:?}", wedge.shape());
    };
    assert_eq!(
        mesh.vertices().len(),
        6,
        "the interior vertex is not on the hull"
    );
    // A 0.2 m wedge (scale 2): half of a 0.2 × 0.2 × 0.2 box.
    assert!((wedge.shape().volume() - 0.004).abs() < 1e-6);
    let again = Scene::from_toml_str(&scene.to_toml_string(), "again.toml").unwrap();
    assert_eq!(again.find("wedge").unwrap().shape(), wedge.shape());
}

#[test]
fn scene_edits_keep_ids_and_names_consistent() {
    let mut scene = Scene::load(&manifest("problems/shelf/scene.toml")).unwrap();
    let can = scene.find("soup_can").unwrap().id();
    let moved = imagine_tamp::geometry::pose::pose_from_translation(0.6, 0.3, 0.55);
    scene.set_pose(can, moved).unwrap();
    assert_eq!(scene.object(can).unwrap().pose(), &moved);
    let removed = scene.remove(can).unwrap();
    assert!(scene.target().is_none() && scene.find("soup_can").is_none());
    assert!(matches!(
        scene.set_pose(can, moved),
        Err(SceneError::UnknownObject(_))
    ));
    let new_id = scene.insert(removed.clone()).unwrap();
    assert_ne!(new_id, can, "ids are never reused");
    assert!(matches!(
        scene.insert(removed),
        Err(SceneError::DuplicateName(_))
    ));
}

#[test]
fn bad_values_name_their_key_path_and_position() {
    let cases = [
        (
            "negative_radius.toml",
            "negative_radius.toml:5:19: objects[0].size.radius: must be positive, found -0.02",
        ),
        (
            "zero_box_side.toml",
            "zero_box_side.toml:10:24: objects[1].size.y: must be positive, found 0",
        ),
        (
            "unknown_shape.toml",
            "unknown_shape.toml:3:9: objects[0].shape: unknown shape `cone`, expected one of box, cylinder, sphere, capsule, mesh",
        ),
        (
            "nan_position.toml",
            "nan_position.toml:5:22: objects[0].pose.position[0]: must be finite, found NaN",
        ),
        (
            "infinite_height.toml",
            "infinite_height.toml:4:34: objects[0].size.height: must be finite, found inf",
        ),
        (
            "unknown_field.toml",
            "unknown_field.toml:6:1: objects[0].colr: unknown field `colr`, expected one of `name`, `shape`, `label`, `colour`, `movable`, `mesh`, `scale`, `size`, `pose`",
        ),
        (
            "duplicate_name.toml",
            "duplicate_name.toml:14:8: objects[2].name: duplicate object name `can`, first used by objects[0]",
        ),
        (
            "zero_quaternion.toml",
            "zero_quaternion.toml:5:50: objects[0].pose.quaternion: cannot be normalised (norm 0), expected [x, y, z, w]",
        ),
        (
            "both_rotations.toml",
            "both_rotations.toml:5:8: objects[0].pose: give either `quaternion` or `rpy`, not both",
        ),
        (
            "missing_mesh.toml",
            "missing_mesh.toml:4:8: objects[0].mesh: mesh file `missing.obj` cannot be read: No such file or directory (os error 2)",
        ),
        (
            "colour_out_of_range.toml",
            "colour_out_of_range.toml:6:16: objects[0].colour[1]: must be in [0, 1], found 1.5",
        ),
        (
            "unknown_target.toml",
            "unknown_target.toml:8:10: target.object: no object named `soup_can`",
        ),
        (
            "unknown_surface.toml",
            "unknown_surface.toml:10:11: regions[0].surface: no support surface `table.tier0` (known: table.top)",
        ),
        (
            "unknown_fixture_type.toml",
            "unknown_fixture_type.toml:2:8: fixtures[0].type: unknown fixture type `desk`, expected one of shelf, table",
        ),
        (
            "size_key_of_other_shape.toml",
            "size_key_of_other_shape.toml:4:43: objects[0].size.x: not a size of a cylinder (expected radius, height)",
        ),
        (
            "missing_size_key.toml",
            "missing_size_key.toml:4:8: objects[0].size: missing `height` (a cylinder needs radius, height)",
        ),
        (
            "camera_fov.toml",
            "camera_fov.toml:2:11: camera.fov_deg: must be in (0, 180) degrees, found 200",
        ),
        (
            "shelf_tiers_descending.toml",
            "shelf_tiers_descending.toml:6:15: fixtures[0].tiers[1]: must be above the previous tier plus board_thickness, found 0.3",
        ),
    ];
    let mut failures = Vec::new();
    for (file, expected) in cases {
        let got = load_error(file);
        if got != expected {
            failures.push(format!("{file}\n  expected: {expected}\n       got: {got}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn syntax_errors_give_a_position() {
    let got = load_error("syntax_error.toml");
    assert!(
        got.starts_with("syntax_error.toml:4:"),
        "no line:column in {got}"
    );
}

#[test]
fn in_memory_text_is_named_by_its_origin() {
    let err = Scene::from_toml_str(
        "[[objects]]\nname = \"a\"\nshape = \"sphere\"\nsize = { radius = 0 }\n",
        "inline",
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "inline:4:19: objects[0].size.radius: must be positive, found 0"
    );
}
