//! Particle-belief benchmarks on the shelf example (`problems/shelf/scene.toml`), 1,000
//! particles on the tier, one 64×64 view from in front of the shelf:
//!
//! * `failed_detection_update_1000`: `update_failed_detection` — ν of every particle by
//!   rendering, the weight update, normalisation and (here always) systematic resampling
//!   with jitter;
//! * `visibilities_1000`: ν of every particle only (the rendering part of the update);
//! * `semantic_shaping_1000`: ℓ_sem over the occlusion cones and the shaping;
//! * `sensing_view`: preparing the view (known-scene depth, collision world, cones);
//! * `initialise_1000`: drawing 1,000 free supported locations.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::Path;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use imagine_tamp::belief::{
    BeliefConfig, ParticleBelief, SemanticAnswer, SemanticShaping, SensingView, SupportSelection,
};
use imagine_tamp::geometry::Scene;
use imagine_tamp::render::Viewpoint;
use nalgebra::{Point3, Vector3};

fn shelf_scene() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shelf/scene.toml");
    Scene::load(&path).expect("the shelf example scene loads")
}

fn front_viewpoint() -> Viewpoint {
    Viewpoint::aimed(
        Point3::new(0.25, 0.0, 0.68),
        Point3::new(0.7, 0.0, 0.55),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap()
}

fn config() -> BeliefConfig {
    BeliefConfig {
        num_particles: 1000,
        // Resample on every update, so the benchmark includes the whole update.
        resample_threshold: 1.0,
        supports: SupportSelection::Named(vec!["shelf.tier0".into()]),
        ..BeliefConfig::default()
    }
}

fn belief(c: &mut Criterion) {
    let scene = shelf_scene();
    let viewpoint = front_viewpoint();
    let view = SensingView::from_viewpoint(&scene, &viewpoint).unwrap();
    let prior = ParticleBelief::for_scene_target(&scene, config(), 0).unwrap();

    c.bench_function("failed_detection_update_1000", |b| {
        b.iter_batched(
            || prior.clone(),
            |mut belief| {
                black_box(belief.update_failed_detection(&view, 0.95).unwrap());
                belief
            },
            BatchSize::SmallInput,
        )
    });
    c.bench_function("visibilities_1000", |b| {
        b.iter(|| black_box(prior.visibilities(&view).unwrap()))
    });
    let shaping =
        SemanticShaping::new(&SemanticAnswer::ranked(["cereal_box", "tea_box"]), 2.0).unwrap();
    c.bench_function("semantic_shaping_1000", |b| {
        b.iter_batched(
            || prior.clone(),
            |mut belief| {
                black_box(belief.shape_semantically(&view, &shaping).unwrap());
                belief
            },
            BatchSize::SmallInput,
        )
    });
    c.bench_function("sensing_view", |b| {
        b.iter(|| black_box(SensingView::from_viewpoint(&scene, &viewpoint).unwrap()))
    });
    c.bench_function("initialise_1000", |b| {
        b.iter(|| black_box(ParticleBelief::for_scene_target(&scene, config(), 1).unwrap()))
    });
}

criterion_group!(benches, belief);
criterion_main!(benches);
