//! Task-level decision time (issue "the loop": goal median ≤ 5 ms on the shelf with 15
//! occluders, K = 10, 25 viewpoints): what the loop counts as one decision, i.e. choosing the
//! objects to offer (occluders of the ghost and what blocks grasping it or them) and then the
//! iteration's problem, optimistic instantiation, top-K search and evaluation, as `decide`
//! runs them in `solve`. The scene is a generated shelf (seed 0, 15 occluders) with the ghost
//! target at the target's true pose and the robot at the configuration that takes the first
//! look; occluders are judged, as in the loop, from the initial view and every fourth
//! candidate viewpoint. The grasp-blocker finder keeps its per-object cache across
//! iterations, as it does across a trial's decisions. Both parts run on the rayon pool, as
//! the loop runs them. `mc-posed-again` is the `mc` decision of a replan that poses the same
//! problem again, whose instantiation, grounding and skeletons come from the trial's memo.

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

// The allocator the `imagine-tamp` binary runs with, so the bench times what `solve` does.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group};
use imagine_tamp::config::{Method, RunConfig};
use imagine_tamp::exec::Executor;
use imagine_tamp::render::Viewpoint;
use imagine_tamp::render::viewpoints::scene_viewpoints;
use imagine_tamp::robot::RobotModel;
use imagine_tamp::runner::blockers::GraspBlockers;
use imagine_tamp::runner::occluders::occluders_of_target;
use imagine_tamp::runner::trial::{MAX_OCCLUDERS, MAX_OFFERED};
use imagine_tamp::runner::{
    DecisionInput, SymbolicMemo, TrialSetup, decide, on_pool, panda_context, stream_params,
};
use imagine_tamp::scenario::{ScenarioKind, ScenarioSpec, generate};
use imagine_tamp::streams::BuiltinResolver;
use nalgebra::{Point3, Vector3};

fn decision(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!(
        "imagine-tamp-bench-decision-{}",
        std::process::id()
    ));
    let spec = ScenarioSpec::new(ScenarioKind::Shelf, 15, 0).unwrap();
    let scenario = generate(&spec).unwrap();
    scenario.write_to(&dir, true).unwrap();
    let config = RunConfig::load(&dir.join("config.toml"), &[]).unwrap();
    let setup = TrialSetup::from_config(&config, &BuiltinResolver).unwrap();
    let mut exec = setup.simulator(&config.executor).unwrap();
    let robot = panda_context(&RobotModel::panda(), &exec.robot_state().unwrap()).unwrap();
    let view = scenario.truth.initial_view;
    let camera = Viewpoint::aimed(
        Point3::from(view.eye),
        Point3::from(view.look_at),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap()
    .camera(64, 64)
    .unwrap();
    let stream_params = stream_params(&setup.params);
    let target = setup.scene.target().unwrap();
    let centre = target.pose().translation.vector;
    let (_, views) = scene_viewpoints(
        &setup.scene,
        &Point3::from(centre),
        &stream_params.viewpoints,
    )
    .unwrap();
    let mut cameras = vec![camera];
    cameras.extend(views.iter().step_by(4).map(|v| {
        v.camera(stream_params.render_size, stream_params.render_size)
            .unwrap()
    }));
    let target_name = target.name().to_string();
    let mut blockers = GraspBlockers::new(&setup.streams, &stream_params).unwrap();
    let offer = |blockers: &mut GraspBlockers| {
        let occluders = occluders_of_target(&setup.scene, &cameras, MAX_OCCLUDERS);
        blockers.obstructions(&setup.scene, &robot, &target_name, &occluders, MAX_OFFERED)
    };
    let obstructions = on_pool(|| offer(&mut blockers));
    let mut group = c.benchmark_group("decision/shelf-15");
    group.sample_size(20);
    for method in [Method::Uc, Method::Effort, Method::Mc] {
        let mut params = setup.params.clone();
        params.method = method;
        let input = DecisionInput {
            domain: &setup.domain,
            stream_file: &setup.stream_file,
            streams: &setup.streams,
            scene: &setup.scene,
            robot: &robot,
            params: &params,
            stream_params: &stream_params,
            target_located: false,
            held: None,
            cameras: &cameras,
            max_occluders: MAX_OCCLUDERS,
            offered: Some(&obstructions.offered),
            grasp_options: &obstructions.options,
            seed: 1,
            // Every iteration decides afresh: the bench measures a decision that grounds.
            memo: None,
        };
        setup.streams.reset_stats();
        let first = decide(&input).unwrap();
        println!(
            "{}: {} skeletons, offered {:?}, {:.2} ms",
            method.name(),
            first.skeletons().len(),
            obstructions,
            first.time_s * 1e3
        );
        for (skeleton, estimate) in first.skeletons().iter().zip(&first.estimates) {
            let costs: Vec<String> = estimate
                .actions
                .iter()
                .map(|a| format!("{:.4}/{}", a.cost, a.candidates))
                .collect();
            println!(
                "  {:.4} {} [{}]",
                estimate.total,
                skeleton.outline(),
                costs.join(", ")
            );
        }
        for (name, stats) in setup.streams.stats() {
            if stats.calls > 0 {
                println!(
                    "  {name}: {} calls ({} ok), {:.2} ms",
                    stats.calls,
                    stats.successes,
                    stats.total_time_s * 1e3
                );
            }
        }
        group.bench_function(method.name(), |b| {
            b.iter(|| {
                black_box(on_pool(|| offer(&mut blockers)));
                black_box(decide(black_box(&input)).unwrap().order.len())
            })
        });
        if method == Method::Mc {
            // The loop's replans that pose the same problem again: the symbolic half comes
            // from the trial's memo (its eager tests evaluated again), as in `solve`.
            let memo = SymbolicMemo::new();
            let again = DecisionInput {
                memo: Some(&memo),
                ..input
            };
            decide(&again).unwrap();
            group.bench_function("mc-posed-again", |b| {
                b.iter(|| {
                    black_box(on_pool(|| offer(&mut blockers)));
                    black_box(decide(black_box(&again)).unwrap().order.len());
                })
            });
        }
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, decision);

// `criterion_main!` with the binary's first step before it, so the bench times what `solve`
// does.
fn main() {
    imagine_tamp::runner::avoid_transparent_huge_pages();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
