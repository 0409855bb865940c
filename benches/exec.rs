//! Simulator executor benchmarks on the shelf example (`problems/shelf/scene.toml`: one tier,
//! ten occluders, the soup can):
//!
//! * `settle_placed_object`: releasing a held occluder 2 cm above the tier and letting rapier
//!   settle it (world build, stepping to rest, write-back);
//! * `capture_64x64`: one capture from a frontal viewpoint: segmentation, depth, shaded RGB
//!   and the detection test.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::f64::consts::FRAC_PI_2;
use std::hint::black_box;
use std::path::Path;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use imagine_tamp::exec::sim::CameraPlacement;
use imagine_tamp::exec::{CaptureSource, Executor, SimConfig, SimExecutor};
use imagine_tamp::geometry::{Pose, Scene};
use imagine_tamp::render::viewpoints::{ViewpointOptions, scene_viewpoints, target_point};
use imagine_tamp::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use imagine_tamp::robot::{AcceptAll, IkSolver, RobotModel};

fn shelf_scene() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shelf/scene.toml");
    Scene::load(&path).expect("the shelf example scene loads")
}

/// The simulator holding the frontmost occluder it can grasp from the front (the tier above
/// leaves no room for a top-down grasp), lifted 2 cm above the tier.
fn holding_above_tier() -> SimExecutor {
    let model = RobotModel::panda();
    let tcp = model.require_link(PANDA_TCP_LINK).unwrap();
    let solver = IkSolver::new(&model, tcp).unwrap();
    let scene = shelf_scene();
    let target = scene.target().map(|t| t.id());
    let mut candidates: Vec<_> = scene
        .movable_objects()
        .filter(|o| Some(o.id()) != target)
        .map(|o| (o.id(), *o.pose()))
        .collect();
    candidates.sort_by(|a, b| a.1.translation.x.total_cmp(&b.1.translation.x));
    let mut guess: Vec<f64> = PANDA_READY_ARM.to_vec();
    guess.push(0.04);
    // Approach along +x (into the shelf), fingers closing along y.
    let side = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2);
    for (id, pose) in candidates {
        let mut lifted = pose;
        lifted.translation.vector.z += 0.02;
        let grip = Pose::from_parts(Translation3::from(lifted.translation.vector), side);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let Ok(solution) = solver.solve_with(&grip, Some(&guess), &AcceptAll, &mut rng) else {
            continue;
        };
        let mut scene = scene.clone();
        scene.set_pose(id, lifted).unwrap();
        let config = SimConfig {
            initial_configuration: Some(solution.q),
            ..SimConfig::default()
        };
        let Ok(mut sim) = SimExecutor::new(scene, model.clone(), config) else {
            continue;
        };
        if sim.grasp(id).is_ok() {
            return sim;
        }
    }
    panic!("no occluder of the shelf example can be held from the front");
}

fn bench_settle(c: &mut Criterion) {
    let holding = holding_above_tier();
    c.bench_function("settle_placed_object", |b| {
        b.iter_batched(
            || holding.clone(),
            |mut sim| black_box(sim.release().unwrap()),
            BatchSize::SmallInput,
        )
    });
}

fn bench_capture(c: &mut Criterion) {
    let scene = shelf_scene();
    let target = target_point(&scene).unwrap();
    let (_, views) = scene_viewpoints(&scene, &target, &ViewpointOptions::default()).unwrap();
    let view = views
        .get(views.len() / 2)
        .cloned()
        .expect("the shelf has frontal viewpoints");
    let mut config = SimConfig::default();
    config.camera.placement = CameraPlacement::Free;
    let mut sim = SimExecutor::panda(scene, config).unwrap();
    let source = CaptureSource::Viewpoint(view);
    c.bench_function("capture_64x64", |b| {
        b.iter(|| black_box(sim.capture(&source).unwrap()))
    });
}

criterion_group!(benches, bench_settle, bench_capture);
criterion_main!(benches);
