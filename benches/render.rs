//! Renderer benchmarks on the shelf example (`problems/shelf/scene.toml`, 16 objects: five
//! shelf boards/walls, ten occluders, the target), 64×64 like the visibility evaluator:
//!
//! * `segment_64x64`: full segmentation with the project's tracer;
//! * `parry_bvh_segment_64x64/{tight,loosened}`: the same image by parry's `Bvh` ray cast
//!   over the objects' parry shapes, the alternative the tracer was chosen over;
//! * `count_target_pixels_64x64`: `n_vis` only;
//! * `evaluate_25_views/{sequential,parallel}`: the Detect evaluation, 25 frontal-grid counts;
//! * `prepare_scene`: flattening the scene once per hypothesis.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::geometry::Scene;
use imagine_tamp::geometry::convert::{
    ParryShape, point_to_parry, shape_to_parry, vector_to_parry,
};
use imagine_tamp::render::viewpoints::{ViewpointOptions, scene_viewpoints, target_point};
use imagine_tamp::render::{Camera, Execution, PreparedScene};
use parry3d::bounding_volume::BoundingVolume;
use parry3d::math::Pose as ParryPose;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::query::Ray;

fn shelf_scene() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shelf/scene.toml");
    Scene::load(&path).expect("the shelf example scene loads")
}

fn shelf_cameras(scene: &Scene) -> Vec<Camera> {
    let target = target_point(scene).expect("the shelf example has a target");
    let (_, views) = scene_viewpoints(scene, &target, &ViewpointOptions::default()).unwrap();
    views.iter().map(|v| v.camera(64, 64).unwrap()).collect()
}

/// The parry alternative: one BVH over the objects' world AABBs, shapes cast in world space.
struct ParryScene {
    bvh: Bvh,
    shapes: Vec<(ParryShape, ParryPose)>,
}

impl ParryScene {
    fn new(scene: &Scene, loosen: f32) -> Self {
        let shapes: Vec<(ParryShape, ParryPose)> = scene
            .objects()
            .map(|o| {
                let shape = shape_to_parry(o.shape());
                let pose = shape.world_pose(o.pose());
                (shape, pose)
            })
            .collect();
        let leaves = shapes
            .iter()
            .enumerate()
            .map(|(i, (s, pose))| (i, s.shape.compute_aabb(pose).loosened(loosen)));
        Self {
            bvh: Bvh::from_iter(BvhBuildStrategy::Binned, leaves),
            shapes,
        }
    }

    fn segment(&self, camera: &Camera, labels: &mut Vec<u32>) {
        labels.clear();
        for v in 0..camera.height() {
            for u in 0..camera.width() {
                let (origin, direction) = camera.pixel_ray(u, v);
                let ray = Ray::new(point_to_parry(&origin), vector_to_parry(&direction));
                let hit = self.bvh.cast_ray(&ray, f32::MAX, |i, best| {
                    let (shape, pose) = self.shapes.get(i as usize)?;
                    shape.shape.cast_ray(pose, &ray, best, true)
                });
                labels.push(hit.map_or(u32::MAX, |(i, _)| i));
            }
        }
    }
}

fn benches(c: &mut Criterion) {
    let scene = shelf_scene();
    let cameras = shelf_cameras(&scene);
    let centre = &cameras[cameras.len() / 2];
    let prepared = PreparedScene::new(&scene).unwrap();
    let target = scene.target().unwrap().id();

    // How often parry's answer differs from ours on the benchmark images (silhouettes).
    for (name, loosen) in [("tight", 0.0), ("loosened", 1e-3)] {
        let parry = ParryScene::new(&scene, loosen);
        let mut labels = Vec::new();
        let ids: Vec<_> = scene.objects().map(|o| o.id()).collect();
        let mut differing = 0;
        for camera in &cameras {
            parry.segment(camera, &mut labels);
            let ours = prepared.segment(camera);
            differing += ours
                .labels()
                .zip(&labels)
                .filter(|(a, b)| *a != ids.get(**b as usize).copied())
                .count();
        }
        eprintln!(
            "parry {name}: {differing} of {} pixels differ from the tracer over {} views",
            cameras.len() * 64 * 64,
            cameras.len()
        );
    }

    c.bench_function("prepare_scene", |b| {
        b.iter(|| PreparedScene::new(black_box(&scene)).unwrap())
    });
    c.bench_function("segment_64x64", |b| {
        b.iter(|| prepared.segment(black_box(centre)))
    });
    let mut group = c.benchmark_group("parry_bvh_segment_64x64");
    for (name, loosen) in [("tight", 0.0), ("loosened", 1e-3)] {
        let parry = ParryScene::new(&scene, loosen);
        let mut labels = Vec::with_capacity(64 * 64);
        group.bench_function(name, |b| {
            b.iter(|| {
                parry.segment(black_box(centre), &mut labels);
                labels.len()
            })
        });
    }
    group.finish();
    c.bench_function("count_target_pixels_64x64", |b| {
        b.iter(|| prepared.count_object_pixels(target, black_box(centre)))
    });
    let mut group = c.benchmark_group("evaluate_25_views");
    for (name, execution) in [
        ("sequential", Execution::Sequential),
        ("parallel", Execution::Parallel),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| prepared.count_target_pixels_many(black_box(&cameras), execution))
        });
    }
    group.finish();
    c.bench_function("segment_25_views_parallel", |b| {
        b.iter(|| prepared.segment_many(black_box(&cameras), Execution::Parallel))
    });
}

criterion_group!(render, benches);
criterion_main!(render);
