//! Viewpoint generators: frontal grids for shelves, hemispheres for tabletops, the layout
//! choice from the scene, and reach filtering.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use imagine_tamp::geometry::{Pose, Scene, SupportSurface, pose::pose_from_position_rpy};
use imagine_tamp::render::viewpoints::{
    CameraMount, FrontalGrid, Hemisphere, IkReach, Viewpoint, ViewpointLayout, ViewpointOptions,
    filter_reachable, frontal_grid, hemisphere, scene_viewpoints, shelf_tier_under, target_point,
};
use imagine_tamp::render::{Camera, PreparedScene};
use nalgebra::{Point3, Vector3};

fn tier() -> SupportSurface {
    // A tier whose front faces world -x (the shelf turned by pi, as in the example scene).
    SupportSurface {
        name: "shelf.tier0".into(),
        pose: pose_from_position_rpy([0.7, 0.0, 0.5], [0.0, 0.0, std::f64::consts::PI]),
        half_extents: [0.175, 0.4],
        clearance: 0.36,
    }
}

/// The camera's forward axis points at the look-at point, and image-up has a positive
/// world-z component (the picture is not upside down).
fn assert_aimed(view: &Viewpoint) {
    let forward = view.pose.rotation * Vector3::z();
    let to_target = (view.look_at - view.eye).normalize();
    assert!((forward - to_target).norm() < 1e-9, "{view:?}");
    assert!((view.pose.translation.vector - view.eye.coords).norm() < 1e-12);
    let image_up = view.pose.rotation * -Vector3::y();
    assert!(image_up.z > 0.0, "{view:?}");
}

#[test]
fn frontal_grid_lies_in_a_vertical_plane_in_front_of_the_tier() {
    let target = Point3::new(0.72, 0.05, 0.56);
    let grid = FrontalGrid::default();
    let views = frontal_grid(&tier(), &target, &grid).unwrap();
    assert_eq!(views.len(), 25);
    // Front edge at world x = 0.7 - 0.175; the plane is `distance` in front of it.
    let plane_x = 0.7 - 0.175 - grid.distance;
    for view in &views {
        assert!((view.eye.x - plane_x).abs() < 1e-9, "{:?}", view.eye);
        assert_eq!(view.look_at, target);
        assert_aimed(view);
    }
    // Centred on the target; spans width x height; rows top to bottom, columns left to
    // right as seen from the cameras (facing +x, left is +y).
    let centre = &views[12];
    assert!((centre.eye.y - target.y).abs() < 1e-9 && (centre.eye.z - target.z).abs() < 1e-9);
    assert!((views[0].eye.z - (target.z + 0.15)).abs() < 1e-9);
    assert!((views[24].eye.z - (target.z - 0.15)).abs() < 1e-9);
    assert!((views[0].eye.y - (target.y + 0.2)).abs() < 1e-9);
    assert!((views[4].eye.y - (target.y - 0.2)).abs() < 1e-9);
    assert_eq!(
        frontal_grid(&tier(), &target, &grid).unwrap(),
        views,
        "deterministic"
    );
}

#[test]
fn frontal_grid_rejects_bad_parameters() {
    let target = Point3::new(0.72, 0.0, 0.56);
    let zero = FrontalGrid {
        rows: 0,
        ..FrontalGrid::default()
    };
    assert!(frontal_grid(&tier(), &target, &zero).is_err());
    let negative = FrontalGrid {
        distance: -1.0,
        ..FrontalGrid::default()
    };
    assert!(frontal_grid(&tier(), &target, &negative).is_err());
    let outside = Point3::new(-1.0, 0.0, 0.56); // in front of the camera plane
    assert!(frontal_grid(&tier(), &outside, &FrontalGrid::default()).is_err());
    let single = FrontalGrid {
        rows: 1,
        cols: 1,
        ..FrontalGrid::default()
    };
    let one = frontal_grid(&tier(), &target, &single).unwrap();
    assert_eq!(one.len(), 1);
    assert!((one[0].eye.z - target.z).abs() < 1e-12);
}

#[test]
fn hemisphere_views_cover_the_elevation_band_at_the_radius() {
    let centre = Point3::new(0.5, -0.2, 0.4);
    let spec = Hemisphere::default();
    let views = hemisphere(&centre, &spec).unwrap();
    assert_eq!(views.len(), spec.count);
    let mut azimuth_octants = [false; 8];
    for view in &views {
        let offset = view.eye - centre;
        assert!((offset.norm() - spec.radius).abs() < 1e-9);
        let elevation = (offset.z / offset.norm()).asin().to_degrees();
        assert!(
            elevation >= spec.min_elevation_deg - 1e-9
                && elevation <= spec.max_elevation_deg + 1e-9
        );
        let octant = ((offset.y.atan2(offset.x) + std::f64::consts::PI)
            / (std::f64::consts::PI / 4.0)) as usize;
        azimuth_octants[octant.min(7)] = true;
        assert_aimed(view);
    }
    assert!(
        azimuth_octants.iter().all(|&hit| hit),
        "views all around: {azimuth_octants:?}"
    );
    assert_eq!(hemisphere(&centre, &spec).unwrap(), views, "deterministic");
}

#[test]
fn hemisphere_pole_uses_the_fallback_up_and_bad_specs_fail() {
    let centre = Point3::origin();
    let pole = Hemisphere {
        count: 1,
        min_elevation_deg: 90.0,
        max_elevation_deg: 90.0,
        ..Hemisphere::default()
    };
    let views = hemisphere(&centre, &pole).unwrap();
    let forward = views[0].pose.rotation * Vector3::z();
    assert!((forward + Vector3::z()).norm() < 1e-9, "straight down");
    for bad in [
        Hemisphere {
            count: 0,
            ..Hemisphere::default()
        },
        Hemisphere {
            radius: 0.0,
            ..Hemisphere::default()
        },
        Hemisphere {
            min_elevation_deg: 60.0,
            max_elevation_deg: 30.0,
            ..Hemisphere::default()
        },
        Hemisphere {
            max_elevation_deg: f64::NAN,
            ..Hemisphere::default()
        },
    ] {
        assert!(hemisphere(&centre, &bad).is_err(), "{bad:?}");
    }
}

fn example(name: &str) -> Option<Scene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("problems/{name}/scene.toml"));
    if !path.exists() {
        eprintln!("skipping: problems/{name}/scene.toml not found");
        return None;
    }
    Some(Scene::load(&path).unwrap())
}

#[test]
fn layout_follows_the_fixture_under_the_target() {
    let Some(shelf) = example("shelf") else {
        return;
    };
    let target = target_point(&shelf).unwrap();
    assert!(shelf_tier_under(&shelf, &target).is_some());
    let (layout, views) = scene_viewpoints(&shelf, &target, &ViewpointOptions::default()).unwrap();
    assert!(matches!(layout, ViewpointLayout::FrontalGrid { ref tier } if tier == "shelf.tier0"));
    assert_eq!(views.len(), 25);
    // The shelf's cameras look into the shelf from outside it: the target must be in front of
    // every camera and no camera may sit inside a shelf part.
    let prepared = PreparedScene::new(&shelf).unwrap();
    for view in &views {
        let camera = view.camera(16, 16).unwrap();
        assert!(camera.project(&target).is_some());
        assert!(shelf.objects().all(|o| !o.aabb().contains_point(&view.eye)));
        let _ = prepared.count_target_pixels(&camera);
    }

    let Some(table) = example("tabletop") else {
        return;
    };
    let target = target_point(&table).unwrap();
    let (layout, views) = scene_viewpoints(&table, &target, &ViewpointOptions::default()).unwrap();
    assert_eq!(layout, ViewpointLayout::Hemisphere);
    assert_eq!(views.len(), Hemisphere::default().count);
}

#[test]
fn closure_filters_keep_order() {
    let views = hemisphere(&Point3::origin(), &Hemisphere::default()).unwrap();
    let kept = filter_reachable(views.clone(), &|v: &Viewpoint| v.eye.x > 0.0);
    let expected: Vec<_> = views.into_iter().filter(|v| v.eye.x > 0.0).collect();
    assert!(!expected.is_empty());
    assert_eq!(kept, expected);
}

#[test]
fn camera_mount_maps_camera_pose_to_link_pose() {
    let mount = CameraMount {
        link_from_camera: pose_from_position_rpy([0.05, 0.0, 0.04], [0.0, 0.0, 0.3]),
    };
    let camera = pose_from_position_rpy([0.4, 0.1, 0.6], [0.2, 1.0, -0.5]);
    let link = mount.link_pose(&camera);
    let back: Pose = link * mount.link_from_camera;
    assert!((back.translation.vector - camera.translation.vector).norm() < 1e-12);
    assert!(back.rotation.angle_to(&camera.rotation) < 1e-12);
}

#[test]
fn panda_reach_keeps_near_views_and_drops_far_ones() {
    let base = Pose::identity();
    let reach = IkReach::panda(CameraMount::default(), base, 7).unwrap();
    // In front of the robot at a comfortable height, looking forward and down.
    let near = Viewpoint::aimed(
        Point3::new(0.45, 0.0, 0.5),
        Point3::new(0.8, 0.0, 0.3),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap();
    // Two metres away: beyond the Panda's ~0.85 m reach.
    let far = Viewpoint::aimed(
        Point3::new(2.0, 0.0, 0.5),
        Point3::new(2.5, 0.0, 0.3),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap();
    let solution = reach
        .solve(&near)
        .expect("a view 0.45 m in front of the robot is reachable");
    assert!(solution.position_error <= 1e-3);
    let kept = filter_reachable(vec![far.clone(), near.clone(), far], &reach);
    assert_eq!(kept, vec![near.clone()]);
    // Deterministic: the same seed gives the same joint solution.
    assert_eq!(reach.solve(&near), Some(solution));
}

#[test]
fn viewpoint_cameras_render_the_target_at_the_image_centre() {
    let target = Point3::new(0.72, 0.05, 0.56);
    let views = frontal_grid(&tier(), &target, &FrontalGrid::default()).unwrap();
    for view in &views {
        let camera: Camera = view.camera(64, 48).unwrap();
        let (x, y, depth) = camera.project(&target).unwrap();
        assert!((x - 32.0).abs() < 1e-9 && (y - 24.0).abs() < 1e-9);
        assert!((depth - view.distance()).abs() < 1e-9);
    }
}
