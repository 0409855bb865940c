//! Built-in stream benchmarks on the shelf example (`problems/shelf/scene.toml`) with the
//! Panda at its ready configuration:
//!
//! * `sample_viewpoint/rank_25_views`: the Detect evaluation of the soup can: 25 frontal-grid
//!   viewpoints rendered as 64×64 target counts, scored by c_view and sorted;
//! * `sample_viewpoint/first_reachable`: that plus IK for the best reachable viewpoint (what
//!   refinement pays for the first output);
//! * `inverse_kinematics/batch_100`: 100 (object, pose, grasp) tuples, the ranked grasps of the
//!   spice jar and the tomato can, through `evaluate_batch` (collision and approach checks
//!   included; 28 of them have a solution, so most tuples spend their whole restart budget);
//! * `visibility_cost/single` and `visibility_cost/batch_25`: c_view of one viewpoint, and of
//!   the 25 grid viewpoints in one batch call.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::geometry::Scene;
use imagine_tamp::geometry::collision::CollisionWorld;
use imagine_tamp::robot::RobotModel;
use imagine_tamp::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use imagine_tamp::streams::builtin::{
    InverseKinematics, SampleGrasp, SampleViewpoint, VisibilityCost,
};
use imagine_tamp::streams::{
    RobotContext, Stream, StreamContext, StreamParams, Value, ViewpointValue,
};

fn benches(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shelf/scene.toml");
    let scene = Scene::load(&path).expect("the shelf example scene loads");
    let world = CollisionWorld::new(&scene);
    let model = RobotModel::panda();
    let tcp = model.require_link(PANDA_TCP_LINK).unwrap();
    let mut conf = PANDA_READY_ARM.to_vec();
    conf.push(0.04);
    let robot = RobotContext::new(model, tcp, *scene.robot_base(), conf).unwrap();
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 0)
        .with_scene(&scene, &world)
        .with_robot(&robot);
    let sym = |s: &str| Value::Symbol(s.into());
    let pose_of = |name: &str| Value::Pose(*scene.find(name).unwrap().pose());
    let target = [sym("soup_can"), pose_of("soup_can")];

    let viewpoints = SampleViewpoint::default();
    let mut group = c.benchmark_group("sample_viewpoint");
    group.bench_function("rank_25_views", |b| {
        b.iter(|| viewpoints.ranked(black_box(&target), &ctx).unwrap())
    });
    group.bench_function("first_reachable", |b| {
        b.iter(|| {
            let mut instance = viewpoints.instantiate(black_box(&target), &ctx).unwrap();
            instance.next(&ctx).unwrap()
        })
    });
    group.finish();

    let mut tuples = Vec::new();
    let sampler = SampleGrasp::default();
    for object in ["spice_jar", "tomato_can"] {
        let mut grasps = sampler.instantiate(&[sym(object)], &ctx).unwrap();
        while let Some(out) = grasps.next(&ctx).unwrap() {
            tuples.push(vec![sym(object), pose_of(object), out.values[0].clone()]);
        }
    }
    tuples.truncate(100);
    let ik = InverseKinematics::default();
    let solved = ik
        .evaluate_batch(&tuples, &ctx, 1)
        .iter()
        .filter(|r| r.is_ok())
        .count();
    eprintln!(
        "inverse_kinematics/batch_100: {solved} of {} tuples solved",
        tuples.len()
    );
    let mut group = c.benchmark_group("inverse_kinematics");
    group.sample_size(10);
    group.bench_function("batch_100", |b| {
        b.iter(|| ik.evaluate_batch(black_box(&tuples), &ctx, 1))
    });
    group.finish();

    let (_, ranked) = viewpoints.ranked(&target, &ctx).unwrap();
    let views: Vec<Vec<Value>> = ranked
        .iter()
        .map(|r| {
            let v = ViewpointValue {
                viewpoint: r.viewpoint.clone(),
                conf: Vec::new(),
            };
            vec![sym("soup_can"), pose_of("soup_can"), Value::Viewpoint(v)]
        })
        .collect();
    let mut group = c.benchmark_group("visibility_cost");
    group.bench_function("single", |b| {
        b.iter(|| VisibilityCost.evaluate(black_box(&views[0]), &ctx).unwrap())
    });
    group.bench_function("batch_25", |b| {
        b.iter(|| VisibilityCost.evaluate_batch(black_box(&views), &ctx, 1))
    });
    group.finish();
}

criterion_group!(builtin_streams, benches);
criterion_main!(builtin_streams);
