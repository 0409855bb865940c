//! Imagination (Sec. IV-C) and determinization (Sec. IV-D) on simulated captures.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use imagine_tamp::belief::{
    BeliefConfig, ParticleBelief, SupportSelection, SupportSet, TargetModel,
};
use imagine_tamp::exec::sim::{CameraPlacement, SimConfig};
use imagine_tamp::exec::{CaptureSource, Executor, Observation, SimExecutor};
use imagine_tamp::geometry::pose::{pose_from_position_yaw, pose_from_translation};
use imagine_tamp::geometry::{CameraSettings, ObjectId, Scene, SceneObject, Shape};
use imagine_tamp::imagine::{
    Imagination, ImaginationInput, KnownGeometry, PrimitiveCompletion, PrimitiveCompletionConfig,
    Provenance, TargetIdentity, insert_ghost_target, insert_ghost_target_with_id,
};
use imagine_tamp::render::Viewpoint;
use imagine_tamp::scenario::{InitialView, ScenarioKind, ScenarioSpec, generate};
use nalgebra::{Point3, Vector3};

fn shipped_shelf() -> Scene {
    Scene::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/shelf/scene.toml"
    )))
    .unwrap()
}

/// One capture of `scene` from `eye` looking at `look_at` with a free camera of `size` pixels.
fn capture(scene: &Scene, eye: [f64; 3], look_at: [f64; 3], size: Option<u32>) -> Observation {
    let mut config = SimConfig::default();
    config.camera.placement = CameraPlacement::Free;
    if let Some(size) = size {
        config.camera.intrinsics = Some(CameraSettings {
            width: size,
            height: size,
            ..*scene.camera()
        });
    }
    let mut sim = SimExecutor::panda(scene.clone(), config).unwrap();
    let viewpoint = Viewpoint::aimed(
        Point3::from(eye),
        Point3::from(look_at),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap();
    sim.capture(&CaptureSource::Viewpoint(viewpoint)).unwrap()
}

fn initial_view(scene: &Scene) -> InitialView {
    let tier = scene
        .surfaces()
        .into_iter()
        .find(|s| s.name == "shelf.tier0")
        .unwrap();
    InitialView::in_front_of(&tier, 0.3, 0.15, 0.05)
}

fn visible_movable(scene: &Scene, observation: &Observation) -> Vec<ObjectId> {
    let segmentation = observation.segmentation.as_ref().unwrap();
    segmentation
        .visible_objects()
        .into_iter()
        .filter(|id| scene.object(*id).is_some_and(SceneObject::is_movable))
        .collect()
}

/// Known geometry from a scene's initial view: the hidden target is absent, every object with a
/// visible pixel is present (at its observed pose), objects never seen are absent.
fn check_initial_view(truth: &Scene, view: &InitialView) {
    let target = truth.target().unwrap();
    let identity = TargetIdentity::named(target.name());
    let observation = capture(truth, view.eye, view.look_at, None);
    assert!(
        observation.detected.is_none(),
        "the target is hidden from the initial view"
    );
    let mut imagination =
        KnownGeometry::new(truth.clone(), PrimitiveCompletionConfig::default()).unwrap();
    let imagined = imagination
        .imagine(&ImaginationInput {
            observation: &observation,
            prior: truth,
            target: &identity,
        })
        .unwrap();
    let scene = imagined.scene();
    assert!(scene.find(target.name()).is_none());
    assert!(scene.object(target.id()).is_none());
    assert!(scene.target().is_none());
    let visible = visible_movable(truth, &observation);
    let segmentation = observation.segmentation.as_ref().unwrap();
    for object in truth.movable_objects().filter(|o| o.id() != target.id()) {
        let pixels = segmentation.count(object.id());
        let imagined_object = scene.object(object.id());
        assert_eq!(
            imagined_object.is_some(),
            pixels > 0,
            "{} with {pixels} pixels",
            object.name()
        );
        if let Some(o) = imagined_object {
            assert_eq!(o.name(), object.name());
            assert_eq!(imagined.provenance(o.id()), Some(Provenance::Observed));
            let error = (o.pose().translation.vector - object.pose().translation.vector).norm();
            if pixels >= 30 {
                assert!(
                    error < 0.01,
                    "{} is {error} m off with {pixels} pixels",
                    object.name()
                );
            }
        }
    }
    assert_eq!(
        scene.movable_objects().count(),
        visible.iter().filter(|id| **id != target.id()).count()
    );
    // Fixtures, regions and the robot come from the prior.
    assert_eq!(scene.fixtures().len(), truth.fixtures().len());
    assert_eq!(scene.regions().len(), truth.regions().len());
    // Where the target hides is unobserved; the space in front of the clutter is observed.
    let space = imagined.unknown_space();
    assert!(space.is_unknown(&Point3::from(target.pose().translation.vector)));
    let front = scene
        .surfaces()
        .into_iter()
        .find(|s| s.name == "shelf.tier0")
        .unwrap();
    let front_point = front.pose * Point3::new(front.half_extents[0] - 0.01, 0.0, 0.02);
    assert!(space.covers(&front_point) && !space.is_unknown(&front_point));
    assert!(!space.unknown_boxes_outside(scene).is_empty());
}

#[test]
fn known_geometry_of_the_shipped_shelf_hides_the_target() {
    let truth = shipped_shelf();
    check_initial_view(&truth, &initial_view(&truth));
}

#[test]
fn known_geometry_of_generated_shelves_hides_the_target() {
    for seed in 0..3 {
        let generated =
            generate(&ScenarioSpec::new(ScenarioKind::Shelf, 8, seed).unwrap()).unwrap();
        check_initial_view(&generated.scene, &generated.truth.initial_view);
    }
}

#[test]
fn known_geometry_adds_the_target_once_detected_and_drops_what_is_gone() {
    let truth = shipped_shelf();
    let view = initial_view(&truth);
    let target = truth.target().unwrap().clone();
    let identity = TargetIdentity::named(target.name());
    let mut imagination =
        KnownGeometry::new(truth.clone(), PrimitiveCompletionConfig::default()).unwrap();
    let first = capture(&truth, view.eye, view.look_at, None);
    let input = ImaginationInput {
        observation: &first,
        prior: &truth,
        target: &identity,
    };
    let before = imagination.imagine(&input).unwrap();
    let cereal = truth.find("cereal_box").unwrap().id();
    assert!(before.scene().object(cereal).is_some());

    // The occluder is taken away (the robot removed it); the next look finds the target.
    let mut cleared = truth.clone();
    cleared.remove(cereal);
    cleared.set_target(Some(target.id())).unwrap();
    let second = capture(&cleared, view.eye, view.look_at, None);
    let detected = second
        .detected
        .expect("the target is visible once the cereal box is gone");
    let after = imagination
        .imagine(&ImaginationInput {
            observation: &second,
            prior: &cleared,
            target: &identity,
        })
        .unwrap();
    let scene = after.scene();
    let found = scene
        .target()
        .expect("the detected target is the scene's target");
    assert_eq!(found.id(), target.id());
    assert_eq!(found.name(), target.name());
    assert_eq!(*found.pose(), detected);
    assert_eq!(after.provenance(target.id()), Some(Provenance::Observed));
    assert!(scene.object(cereal).is_none(), "its place is seen empty");

    // Looking away: everything seen is remembered.
    let away = capture(&cleared, [0.0, 0.0, 1.5], [0.0, 2.0, 1.5], None);
    let remembered = imagination
        .imagine(&ImaginationInput {
            observation: &away,
            prior: &cleared,
            target: &identity,
        })
        .unwrap();
    assert_eq!(
        remembered.scene().movable_objects().count(),
        scene.movable_objects().count()
    );
    assert!(
        remembered
            .provenances()
            .all(|(_, p)| p == Provenance::Remembered)
    );
    assert_eq!(
        remembered.scene().target().map(SceneObject::id),
        Some(target.id())
    );
}

/// The shipped shelf's fixtures with only the given objects on the tier.
fn shelf_with(objects: Vec<SceneObject>) -> Scene {
    let shipped = shipped_shelf();
    let mut scene = Scene::new("completion");
    for fixture in shipped.fixtures() {
        scene.insert_fixture(fixture.clone()).unwrap();
    }
    for object in objects {
        scene.insert(object).unwrap();
    }
    // The search target stands far out of view.
    let target = scene
        .insert(SceneObject::new(
            "lost_can",
            Shape::cylinder(0.06, 0.1),
            pose_from_translation(-2.0, 0.0, 0.05),
        ))
        .unwrap();
    scene.set_target(Some(target)).unwrap();
    scene
}

fn complete(
    scene: &Scene,
    eye: [f64; 3],
    look_at: [f64; 3],
) -> imagine_tamp::imagine::ImaginedScene {
    let observation = capture(scene, eye, look_at, Some(256));
    let mut completion = PrimitiveCompletion::new(PrimitiveCompletionConfig::default()).unwrap();
    completion
        .imagine(&ImaginationInput {
            observation: &observation,
            prior: scene,
            target: &TargetIdentity::named("lost_can"),
        })
        .unwrap()
}

fn board_top(scene: &Scene) -> f64 {
    scene.find("shelf/board0").unwrap().aabb().maxs.z
}

#[test]
fn primitive_completion_recovers_a_cylinder_and_a_box_seen_from_the_front() {
    let can = SceneObject::new(
        "can",
        Shape::cylinder(0.07, 0.12),
        pose_from_translation(0.66, -0.1, 0.56),
    );
    let carton = SceneObject::new(
        "carton",
        Shape::cuboid(0.05, 0.08, 0.1),
        pose_from_position_yaw([0.68, 0.1, 0.55], 0.0),
    );
    let truth = shelf_with(vec![can, carton]);
    // From above (top faces seen), level with the carton's top (its side face seen), and
    // straight in front of it level with its top (only its front face seen).
    let views = [
        ([0.3, 0.0, 0.72], [0.7, 0.0, 0.55], true),
        ([0.3, 0.0, 0.6], [0.7, 0.0, 0.55], true),
        ([0.3, 0.1, 0.6], [0.7, 0.1, 0.55], false),
    ];
    for (eye, look_at, back_visible) in views {
        let imagined = complete(&truth, eye, look_at);
        let scene = imagined.scene();
        assert_eq!(scene.movable_objects().count(), 2);
        let fitted_can = scene.find("can").unwrap();
        assert_eq!(
            imagined.provenance(fitted_can.id()),
            Some(Provenance::CompletedPrimitive)
        );
        let Shape::Cylinder {
            radius,
            half_height,
        } = *fitted_can.shape()
        else {
            panic!("the can was completed as {:?}", fitted_can.shape());
        };
        assert!((radius - 0.035).abs() < 0.01, "radius {radius}");
        assert!(
            (2.0 * half_height - 0.12).abs() < 0.01,
            "height {}",
            2.0 * half_height
        );
        let offset = (fitted_can.pose().translation.vector - Vector3::new(0.66, -0.1, 0.56)).norm();
        assert!(offset < 0.015, "can centre {offset} m off");

        let fitted_carton = scene.find("carton").unwrap();
        let Shape::Box { half_extents } = *fitted_carton.shape() else {
            panic!("the carton was completed as {:?}", fitted_carton.shape());
        };
        // Its sides, in world x (depth, away from the camera) and y (width).
        let axes = fitted_carton.pose().rotation.to_rotation_matrix();
        let world = axes.matrix().abs() * half_extents * 2.0;
        assert!((world.y - 0.08).abs() < 0.01, "width {}", world.y);
        assert!((world.z - 0.1).abs() < 0.01, "height {}", world.z);
        if back_visible {
            assert!((world.x - 0.05).abs() < 0.01, "depth {}", world.x);
            let offset =
                (fitted_carton.pose().translation.vector - Vector3::new(0.68, 0.1, 0.55)).norm();
            assert!(offset < 0.015, "carton centre {offset} m off");
        } else {
            // Completed to at least its visible width, never thinner than what was seen.
            assert!(world.x >= 0.08 - 0.01, "depth {}", world.x);
            let front = fitted_carton.aabb().mins.x;
            assert!((front - 0.655).abs() < 0.01, "front face at {front}");
        }
        for object in scene.movable_objects() {
            assert!(
                object.aabb().mins.z >= board_top(scene) - 1e-9,
                "{} sinks into the board",
                object.name()
            );
        }
    }
}

#[test]
fn primitive_completion_never_places_the_target() {
    let truth = shipped_shelf();
    let target = truth.target().unwrap();
    // A view from the side of the clutter, which does not detect the target.
    let observation = capture(&truth, [0.3, 0.3, 0.7], [0.8, 0.0, 0.55], Some(128));
    let mut completion = PrimitiveCompletion::new(PrimitiveCompletionConfig::default()).unwrap();
    let imagined = completion
        .imagine(&ImaginationInput {
            observation: &observation,
            prior: &truth,
            target: &TargetIdentity::named(target.name()),
        })
        .unwrap();
    assert!(observation.detected.is_none());
    assert!(imagined.scene().object(target.id()).is_none());
    assert!(imagined.scene().find(target.name()).is_none());
    assert!(imagined.scene().movable_objects().count() > 0);
    for object in imagined.scene().movable_objects() {
        assert!(
            object.aabb().mins.z >= board_top(&truth) - 1e-9,
            "{} sinks into the board",
            object.name()
        );
        assert_eq!(
            truth.object(object.id()).map(SceneObject::name),
            Some(object.name())
        );
    }
}

#[test]
fn the_ghost_target_stands_at_the_most_likely_particle() {
    let truth = shipped_shelf();
    let model = TargetModel::from_scene(&truth).unwrap();
    let mut planning = truth.clone();
    planning.remove(truth.target().unwrap().id());
    let supports = SupportSet::from_scene(&planning, &SupportSelection::Surfaces, &model).unwrap();
    let rest = model.rest_height();
    let poses = [
        pose_from_translation(0.6, -0.2, 0.5 + rest),
        pose_from_translation(0.8, 0.05, 0.5 + rest),
        pose_from_translation(0.7, 0.3, 0.5 + rest),
    ];
    let belief = ParticleBelief::from_weighted_particles(
        model.clone(),
        supports,
        vec![(poses[0], 1.0), (poses[1], 3.0), (poses[2], 2.0)],
        BeliefConfig::default(),
        7,
    )
    .unwrap();
    let ghost = insert_ghost_target(&planning, &belief).unwrap();
    assert_eq!(ghost.pose, poses[1]);
    assert!((ghost.weight - 0.5).abs() < 1e-12);
    assert!(!ghost.detected);
    let placed = ghost.scene.target().unwrap();
    assert_eq!(placed.id(), ghost.id);
    assert_eq!(placed.name(), "soup_can");
    assert_eq!(placed.shape(), model.shape());
    assert_eq!(*placed.pose(), poses[1]);
    // Everything else keeps its id.
    for object in planning.objects() {
        assert_eq!(
            ghost.scene.object(object.id()).map(SceneObject::name),
            Some(object.name())
        );
    }
    // Re-determinizing replaces the earlier ghost instead of adding a second one.
    let mut detected = belief.clone();
    detected.observe_detection(poses[2]);
    let again = insert_ghost_target(&ghost.scene, &detected).unwrap();
    assert_eq!(again.id, ghost.id);
    assert_eq!(again.pose, poses[2]);
    assert!(again.detected && again.weight == 1.0);
    assert_eq!(again.scene.objects().len(), ghost.scene.objects().len());
    // The ghost can take the real target's id, but not another object's.
    let real = truth.target().unwrap().id();
    let with_id = insert_ghost_target_with_id(&planning, &belief, real).unwrap();
    assert_eq!(with_id.scene.target().unwrap().id(), real);
    let taken = planning.find("cereal_box").unwrap().id();
    assert!(insert_ghost_target_with_id(&planning, &belief, taken).is_err());
}
