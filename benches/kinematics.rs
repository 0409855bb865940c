//! Kinematics benchmarks on the shipped Panda: FK of all links, chain Jacobian, one
//! cold-start IK solve, and a parallel batch of 1,000 cold-start IK targets.
//!
//! Run: `cargo bench --bench kinematics`. The batch figure divided into 1,000 gives
//! valid solves per second (printed once with the success count).

#![allow(clippy::expect_used)] // test helpers outside #[test] functions

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::robot::{IkBatchStats, IkSolver, KinematicChain, RobotModel, ik::AcceptAll};
use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn targets(model: &RobotModel, count: usize) -> Vec<Isometry3<f64>> {
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    (0..count)
        .map(|_| {
            let q = model.random_configuration(&mut rng);
            model.link_pose(&q, tcp).expect("fk")
        })
        .collect()
}

fn kinematics(c: &mut Criterion) {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let q = vec![0.3, -0.5, 0.4, -1.9, 0.2, 2.1, -0.6, 0.03];
    let mut poses = Vec::with_capacity(model.links().len());

    c.bench_function("panda_fk_all_13_links", |b| {
        b.iter(|| {
            model
                .link_poses_into(black_box(&q), &mut poses)
                .expect("fk");
            black_box(&poses);
        })
    });

    let chain = KinematicChain::new(&model, model.root(), tcp).expect("chain");
    let arm = &q[..7];
    c.bench_function("panda_chain_tcp_pose", |b| {
        b.iter(|| black_box(chain.pose(black_box(arm)).expect("pose")))
    });
    c.bench_function("panda_jacobian_tcp", |b| {
        b.iter(|| black_box(chain.pose_and_jacobian(black_box(arm)).expect("jacobian")))
    });

    let solver = IkSolver::new(&model, tcp).expect("solver");
    let batch = targets(&model, 1000);
    let mut seed = 0u64;
    let mut index = 0usize;
    c.bench_function("panda_ik_single_cold", |b| {
        b.iter(|| {
            seed += 1;
            index = (index + 1) % batch.len();
            black_box(solver.solve(&batch[index], seed).ok())
        })
    });

    let start = Instant::now();
    let results = solver.solve_batch(&batch, 1, &AcceptAll);
    let elapsed = start.elapsed().as_secs_f64();
    let stats = IkBatchStats::of(&results);
    let attempts: usize = results.iter().flatten().map(|s| s.attempts).sum();
    let iterations: usize = results.iter().flatten().map(|s| s.iterations).sum();
    println!(
        "batch IK: {}/{} solved in {:.1} ms on {} threads = {:.0} valid solves/s \
         (mean {:.2} attempts, {:.1} iterations per solve)",
        stats.solved,
        stats.requested,
        elapsed * 1e3,
        rayon::current_num_threads(),
        stats.solved as f64 / elapsed,
        attempts as f64 / stats.solved.max(1) as f64,
        iterations as f64 / stats.solved.max(1) as f64,
    );
    let mut group = c.benchmark_group("panda_ik_batch");
    group.sample_size(10);
    group.bench_function("1000_targets_cold", |b| {
        b.iter(|| black_box(solver.solve_batch(black_box(&batch), 1, &AcceptAll)))
    });
    group.finish();
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
