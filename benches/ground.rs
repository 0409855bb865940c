//! Grounding time (lowered domain + problem → GroundTask) of the larger IPC corpus pairs,
//! and optimistic instantiation plus grounding of PDDLStream's examples with the problems in
//! `problems/pddlstream/` (issue 24's target: continuous_tamp in ≤ 50 ms). Needs
//! `../shared/corpora`; prints a skip message without it.

#![allow(clippy::expect_used)] // a benchmark over fixed corpus files: failing loudly is right

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::pddl::{
    check_problem, declare_implicit_predicates, lower_domain, lower_problem, lower_stream,
    read_source,
};
use imagine_tamp::task::ground;
use imagine_tamp::task::optimistic::{OptimisticOptions, instantiate};

/// PDDLStream examples: corpus folder, domain file, stream file, problem folder here.
const PDDLSTREAM: [(&str, &str, &str, &str); 3] = [
    (
        "continuous_tamp",
        "domain.pddl",
        "stream.pddl",
        "continuous_tamp",
    ),
    (
        "discrete_tamp",
        "domain.pddl",
        "stream.pddl",
        "discrete_tamp",
    ),
    ("pybullet/kuka", "domain.pddl", "stream.pddl", "kuka"),
];

const PAIRS: [&str; 9] = [
    "12-grid-prob01",
    "22-snake-opt18-p04",
    "31-pegsol-08-p01",
    "32-sokoban-opt08-p01",
    "33-nomystery-opt11-p01",
    "44-citycar-opt14-p2-2-2-1-2",
    "45-rubiks-cube-opt23-p03",
    "46-psr-middle-p01",
    "48-optical-telegraphs-p01",
];

fn grounding(c: &mut Criterion) {
    let ipc = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/corpora/ipc"
    ));
    if !ipc.exists() {
        println!("skipping: ../shared not found");
        return;
    }
    let mut group = c.benchmark_group("ground");
    group.sample_size(10);
    for name in PAIRS {
        let dir = ipc.join(name);
        let domain_file = read_source(&dir.join("domain.pddl")).expect("domain readable");
        let problem_file = read_source(&dir.join("problem.pddl")).expect("problem readable");
        let (domain, _) = lower_domain(&domain_file).expect("domain lowers");
        let (problem, _) = lower_problem(&problem_file).expect("problem lowers");
        check_problem(&domain, &problem).expect("problem fits domain");
        let task = ground(&domain, &problem).expect("grounds");
        println!(
            "{name}: {} atoms, {} actions, {} axioms",
            task.atoms.len(),
            task.actions.len(),
            task.axiom_layers.iter().map(Vec::len).sum::<usize>()
        );
        group.bench_function(name, |b| {
            b.iter(|| ground(black_box(&domain), black_box(&problem)).expect("grounds"))
        });
    }
    group.finish();
}

fn optimistic_grounding(c: &mut Criterion) {
    let examples = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/corpora/pddlstream/examples"
    ));
    if !examples.exists() {
        println!("skipping: ../shared not found");
        return;
    }
    let mut group = c.benchmark_group("optimistic_ground");
    group.sample_size(20);
    for (folder, domain, streams, problem) in PDDLSTREAM {
        let dir = examples.join(folder);
        let (mut domain, _) =
            lower_domain(&read_source(&dir.join(domain)).expect("readable")).expect("lowers");
        let (streams, _) =
            lower_stream(&read_source(&dir.join(streams)).expect("readable")).expect("lowers");
        let problem_path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems/pddlstream")
            .join(problem)
            .join("problem.pddl");
        let (problem, _) =
            lower_problem(&read_source(&problem_path).expect("readable")).expect("lowers");
        declare_implicit_predicates(&mut domain, &[&streams], Some(&problem)).expect("fits");
        check_problem(&domain, &problem).expect("problem fits domain");
        let run = || {
            let optimistic =
                instantiate(&domain, &problem, &streams, &OptimisticOptions::default())
                    .expect("instantiates");
            ground(&domain, &optimistic.problem).expect("grounds")
        };
        let task = run();
        println!(
            "{folder}: {} atoms, {} actions, {} axioms",
            task.atoms.len(),
            task.actions.len(),
            task.axiom_layers.iter().map(Vec::len).sum::<usize>()
        );
        group.bench_function(folder.replace('/', "-"), |b| b.iter(|| black_box(run())));
    }
    group.finish();
}

criterion_group!(benches, grounding, optimistic_grounding);
criterion_main!(benches);
