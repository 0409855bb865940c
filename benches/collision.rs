//! Collision checking of a 61-sphere robot against the 16-body shelf scene (10 occluders,
//! the target and 5 shelf boxes; `problems/shelf/scene.toml`).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::geometry::Scene;
use imagine_tamp::geometry::collision::{BroadPhase, CollisionWorld, WorldSphere};
use imagine_tamp::robot::LinkId;
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// 61 spheres along an arm-like polyline from the base into the shelf, as a Panda reaching
/// for the tier would place them (the last few spheres enter the clutter).
fn reaching_arm(depth: f64) -> Vec<WorldSphere> {
    let waypoints = [
        Point3::new(0.0, 0.0, 0.05),
        Point3::new(0.0, 0.0, 0.33),
        Point3::new(0.1, 0.05, 0.65),
        Point3::new(0.35, 0.05, 0.7),
        Point3::new(depth, 0.02, 0.58),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..61)
        .map(|i| {
            let t = i as f64 / 60.0 * (waypoints.len() - 1) as f64;
            let k = (t.floor() as usize).min(waypoints.len() - 2);
            let f = t - k as f64;
            let c = waypoints[k] + (waypoints[k + 1] - waypoints[k]) * f;
            WorldSphere::new(c, rng.random_range(0.03..0.07), LinkId(i * 9 / 61))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/shelf/scene.toml"
    ));
    let Ok(scene) = Scene::load(path) else {
        eprintln!("skipping: cannot load {}", path.display());
        return;
    };
    let scan = CollisionWorld::new(&scene);
    let mut bvh = scan.clone();
    bvh.set_broad_phase(BroadPhase::Bvh);
    eprintln!(
        "{} bodies; scene ≈ {} B, collision world ≈ {} B (scan), {} B (bvh)",
        scan.len(),
        scene.memory_footprint(),
        scan.memory_footprint(),
        bvh.memory_footprint()
    );
    let free = reaching_arm(0.5);
    let hitting = reaching_arm(0.72);
    assert!(!scan.any_collision(&free, &[]) && scan.any_collision(&hitting, &[]));

    let mut group = c.benchmark_group("collision_61_spheres_shelf");
    for (name, world) in [("scan", &scan), ("bvh", &bvh)] {
        group.bench_function(format!("any_collision_free/{name}"), |b| {
            b.iter(|| world.any_collision(black_box(&free), &[]))
        });
        group.bench_function(format!("any_collision_hit/{name}"), |b| {
            b.iter(|| world.any_collision(black_box(&hitting), &[]))
        });
        let mut out = Vec::with_capacity(256);
        group.bench_function(format!("signed_distances_grad_cutoff_0.1/{name}"), |b| {
            b.iter(|| {
                world.signed_distances(black_box(&hitting), 0.1, &[], &mut out);
                out.len()
            })
        });
    }
    let mut out = Vec::with_capacity(256);
    group.bench_function("signed_distances_grad_all_pairs/scan", |b| {
        b.iter(|| {
            scan.signed_distances(black_box(&hitting), f64::INFINITY, &[], &mut out);
            out.len()
        })
    });
    group.bench_function("parry_distance_all_pairs_reference", |b| {
        use imagine_tamp::geometry::convert;
        let bodies: Vec<_> = scene
            .objects()
            .map(|o| {
                let p = convert::shape_to_parry(o.shape());
                let pose = p.world_pose(o.pose());
                (p, pose)
            })
            .collect();
        let balls: Vec<_> = hitting
            .iter()
            .map(|s| {
                (
                    parry3d::shape::Ball::new(s.radius as f32),
                    parry3d::math::Pose::from_translation(convert::point_to_parry(&s.center)),
                )
            })
            .collect();
        b.iter(|| {
            let mut sum = 0.0f32;
            for (ball, ball_pose) in &balls {
                for (body, pose) in &bodies {
                    sum += parry3d::query::distance(ball_pose, ball, pose, &*body.shape)
                        .map_or(0.0, |d| d.distance);
                }
            }
            sum
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
