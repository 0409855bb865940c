//! Parse, ground and search on blocksworld 6-0 and 8-0 (the top-K corpus), each stage alone
//! and as the whole pipeline, for `-k 1` and `-k 100`; plus the whole pipeline with `-k 1`
//! on a few IPC pairs. Skips the corpora when `../shared` is absent.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::pddl::ast::{Domain, Problem};
use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem, read_source};
use imagine_tamp::search::{SearchConfig, search};
use imagine_tamp::task::{GroundTask, ground};

fn corpora() -> Option<PathBuf> {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/corpora"));
    p.is_dir().then(|| p.to_path_buf())
}

/// Reads, lowers and cross-checks a domain and problem.
fn parse(domain: &Path, problem: &Path) -> (Domain, Problem) {
    let dfile = read_source(domain).expect("domain readable");
    let pfile = read_source(problem).expect("problem readable");
    let (d, _) = lower_domain(&dfile).expect("domain lowers");
    let (p, _) = lower_problem(&pfile).expect("problem lowers");
    check_problem(&d, &p).expect("problem fits domain");
    (d, p)
}

/// The `k` cheapest plans of `task`; returns how many were found.
fn plans(task: &GroundTask, k: usize) -> usize {
    search(task, &SearchConfig::top_k(k))
        .expect("search runs")
        .plans
        .len()
}

/// The whole pipeline from files to plans; returns the number of plans.
fn solve(domain: &Path, problem: &Path, k: usize) -> usize {
    let (d, p) = parse(domain, problem);
    plans(&ground(&d, &p).expect("grounds"), k)
}

fn bench_blocks(c: &mut Criterion, topk: &Path) {
    let domain = topk.join("domain.pddl");
    let mut group = c.benchmark_group("blocks");
    group.sample_size(10);
    for n in [6, 8] {
        let problem = topk.join(format!("probBLOCKS-{n}-0.pddl"));
        let (d, p) = parse(&domain, &problem);
        let task = ground(&d, &p).expect("grounds");
        group.bench_function(format!("{n}-0 parse"), |b| {
            b.iter(|| parse(black_box(&domain), black_box(&problem)))
        });
        group.bench_function(format!("{n}-0 ground"), |b| {
            b.iter(|| ground(black_box(&d), black_box(&p)).expect("grounds"))
        });
        for k in [1usize, 100] {
            group.bench_function(format!("{n}-0 search k={k}"), |b| {
                b.iter(|| plans(black_box(&task), k))
            });
            group.bench_function(format!("{n}-0 parse+ground+search k={k}"), |b| {
                b.iter(|| solve(&domain, &problem, k))
            });
        }
    }
    group.finish();
}

fn bench_ipc(c: &mut Criterion, ipc: &Path) {
    let mut group = c.benchmark_group("ipc");
    group.sample_size(10);
    for id in [
        "04-gripper-01",
        "12-grid-prob01",
        "22-snake-opt18-p04",
        "30-parcprinter-08-p01",
        "44-citycar-opt14-p2-2-2-1-2",
        "48-optical-telegraphs-p01",
    ] {
        let dir = ipc.join(id);
        group.bench_function(format!("{id} k=1"), |b| {
            b.iter(|| solve(&dir.join("domain.pddl"), &dir.join("problem.pddl"), 1))
        });
    }
    group.finish();
}

fn bench_search(c: &mut Criterion) {
    let Some(root) = corpora() else {
        println!("skipping: ../shared not found");
        return;
    };
    bench_blocks(c, &root.join("blocks-topk"));
    bench_ipc(c, &root.join("ipc"));
}

criterion_group!(benches, bench_search);
criterion_main!(benches);
