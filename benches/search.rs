//! Parse + ground + search: `-k 1` and `-k 100` on blocksworld 6-0 (the top-K corpus) and
//! `-k 1` on a few IPC pairs. Skips the corpora when `../shared` is absent.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem, read_source};
use imagine_tamp::search::{SearchConfig, search};
use imagine_tamp::task::ground;

fn corpora() -> Option<PathBuf> {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/corpora"));
    p.is_dir().then(|| p.to_path_buf())
}

/// The whole pipeline from files to plans; returns the number of plans.
fn solve(domain: &Path, problem: &Path, k: usize) -> usize {
    let dfile = read_source(domain).expect("domain readable");
    let pfile = read_source(problem).expect("problem readable");
    let (d, _) = lower_domain(&dfile).expect("domain lowers");
    let (p, _) = lower_problem(&pfile).expect("problem lowers");
    check_problem(&d, &p).expect("problem fits domain");
    let task = ground(&d, &p).expect("grounds");
    search(&task, &SearchConfig::top_k(k))
        .expect("search runs")
        .plans
        .len()
}

fn bench_search(c: &mut Criterion) {
    let Some(root) = corpora() else {
        println!("skipping: ../shared not found");
        return;
    };
    let topk = root.join("blocks-topk");
    let mut group = c.benchmark_group("search");
    group.sample_size(10);
    for k in [1usize, 100] {
        group.bench_function(format!("blocks-6-0 k={k}"), |b| {
            b.iter(|| {
                solve(
                    &topk.join("domain.pddl"),
                    &topk.join("probBLOCKS-6-0.pddl"),
                    k,
                )
            })
        });
    }
    group.bench_function("blocks-8-0 k=100", |b| {
        b.iter(|| {
            solve(
                &topk.join("domain.pddl"),
                &topk.join("probBLOCKS-8-0.pddl"),
                100,
            )
        })
    });
    let ipc = root.join("ipc");
    for id in [
        "04-gripper-01",
        "12-grid-prob01",
        "22-snake-opt18-p04",
        "30-parcprinter-08-p01",
        "44-citycar-opt14-p2-2-2-1-2",
    ] {
        let dir = ipc.join(id);
        group.bench_function(format!("{id} k=1"), |b| {
            b.iter(|| solve(&dir.join("domain.pddl"), &dir.join("problem.pddl"), 1))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_search);
criterion_main!(benches);
