//! One batched cost + gradient pass of the trajectory optimiser: 1,000 trajectories × 32
//! waypoints of the Panda's 64-sphere model against the shelf scene (16 bodies: 11 objects
//! and 5 shelf boards and walls) plus a floor, in f32 with rayon over trajectories. The
//! trajectories are the optimiser's own seeds for a reach into the shelf: the straight line
//! and 999 bent towards random configurations, so culling sees the mix it meets in practice.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::geometry::Scene;
use imagine_tamp::motion::bench::{generate_problems, process_cpu_time};
use imagine_tamp::motion::{
    MotionConfig, MotionPlanner, MotionRequest, MotionScene, OptimizerConfig, TrajectoryCost,
    TrajectoryOptimizer,
};
use imagine_tamp::robot::RobotModel;

const TRAJECTORIES: usize = 1000;

fn bench(c: &mut Criterion) {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/shelf/scene.toml"
    ));
    let Ok(scene) = Scene::load(path) else {
        eprintln!("skipping: cannot load {}", path.display());
        return;
    };
    let model = RobotModel::panda();
    let Ok(planner) =
        MotionPlanner::new(&model).and_then(|p| p.with_config(MotionConfig::default()))
    else {
        eprintln!("skipping: planner set-up failed");
        return;
    };
    let world = MotionScene::new(&scene).with_floor(0.0);
    // A reach from near the ready pose into the tier: the first such problem of the motion
    // benchmark's generator.
    let scenes = vec![("shelf".to_string(), world.clone(), scene.clone())];
    let problem = match generate_problems(&model, &planner, &scenes, 8, 0) {
        Ok(problems) => problems.into_iter().find(|p| !p.from_reach),
        Err(e) => {
            eprintln!("skipping: {e}");
            return;
        }
    };
    let Some(problem) = problem else {
        eprintln!("skipping: no reach from the ready pose");
        return;
    };
    let request = MotionRequest::new(&problem.start, &problem.goal);
    let cost: TrajectoryCost<f32> = match planner.trajectory_cost(&world, &request) {
        Ok(cost) => cost,
        Err(e) => {
            eprintln!("skipping: {e}");
            return;
        }
    };
    let Ok(optimizer) = TrajectoryOptimizer::new(OptimizerConfig {
        seeds: TRAJECTORIES,
        ..OptimizerConfig::default()
    }) else {
        return;
    };
    let xs: Vec<f64> = optimizer
        .initial_seeds(&cost, planner.planned_joints().limits(), 1)
        .concat();
    let mut grads = vec![0.0; xs.len()];
    let values = cost.evaluate_batch(&xs, &mut grads);
    let colliding = values.iter().filter(|v| v.collision > 0.0).count();
    eprintln!(
        "{} trajectories x {} waypoints, {} spheres, {} bodies + floor; {} with scene-collision \
         cost > 0, {} threads",
        values.len(),
        cost.waypoints(),
        cost.robot().spheres(),
        scene.objects().count(),
        colliding,
        rayon::current_num_threads()
    );
    // Processor time per pass (all threads): unlike wall-clock time it does not grow while
    // other processes share the cores, so it shows the work a pass costs.
    let passes = 10;
    let (cpu0, wall0) = (process_cpu_time(), std::time::Instant::now());
    for _ in 0..passes {
        black_box(cost.evaluate_batch(&xs, &mut grads));
    }
    let wall = wall0.elapsed().as_secs_f64() / passes as f64;
    if let (Some(a), Some(b)) = (cpu0, process_cpu_time()) {
        let cpu = b.saturating_sub(a).as_secs_f64() / passes as f64;
        eprintln!(
            "per pass: {:.1} ms processor time over all threads ({:.1} ms per core on 2 cores), \
             {:.1} ms wall-clock",
            1e3 * cpu,
            0.5e3 * cpu,
            1e3 * wall
        );
    }
    let mut group = c.benchmark_group("trajopt");
    group.sample_size(20);
    group.bench_function("cost_and_gradient_1000x32_f32", |b| {
        b.iter(|| cost.evaluate_batch(black_box(&xs), &mut grads).len())
    });
    let mut ws = cost.workspace();
    let one = &xs[..cost.variables()];
    let mut g = vec![0.0; cost.variables()];
    group.bench_function("cost_and_gradient_one_trajectory_f32", |b| {
        b.iter(|| cost.evaluate(black_box(one), Some(&mut g), &mut ws).total)
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
