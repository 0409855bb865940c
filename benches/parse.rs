//! Reading PDDL: S-expression parse + typed lowering of a domain and a problem, and binding
//! them (`check_problem`), on corpus files. Skips with a message when `../shared` is absent.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use imagine_tamp::pddl::{SourceFile, check_problem, lower_domain, lower_problem, read_source};

fn shared() -> Option<PathBuf> {
    let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/corpora"));
    path.is_dir().then_some(path)
}

/// (label, domain file, problem file)
fn pairs(root: &Path) -> Vec<(&'static str, PathBuf, PathBuf)> {
    let ipc = |id: &str| {
        (
            root.join("ipc").join(id).join("domain.pddl"),
            root.join("ipc").join(id).join("problem.pddl"),
        )
    };
    let mut out = Vec::new();
    let blocks = root.join("blocks-topk");
    if blocks.is_dir() {
        out.push((
            "blocks-6-0",
            blocks.join("domain.pddl"),
            blocks.join("probBLOCKS-6-0.pddl"),
        ));
    }
    for (label, id) in [
        ("logistics-4-0", "05-logistics00-4-0"),
        ("sokoban-opt08-p01", "32-sokoban-opt08-p01"),
        ("nomystery-opt11-p01", "33-nomystery-opt11-p01"),
        ("airport-adl-p01", "43-airport-adl-p01"),
        ("optical-telegraphs-p01", "48-optical-telegraphs-p01"),
    ] {
        let (d, p) = ipc(id);
        if d.is_file() && p.is_file() {
            out.push((label, d, p));
        }
    }
    out
}

fn load(path: &Path) -> Option<Arc<SourceFile>> {
    read_source(path).ok()
}

fn bench_parse(c: &mut Criterion) {
    let Some(root) = shared() else {
        println!("skipping: ../shared not found");
        return;
    };
    let mut group = c.benchmark_group("pddl");
    for (label, domain_path, problem_path) in pairs(&root) {
        let (Some(domain_file), Some(problem_file)) = (load(&domain_path), load(&problem_path))
        else {
            continue;
        };
        group.bench_function(format!("{label}/lower_domain"), |b| {
            b.iter(|| lower_domain(std::hint::black_box(&domain_file)).is_ok())
        });
        group.bench_function(format!("{label}/lower_problem"), |b| {
            b.iter(|| lower_problem(std::hint::black_box(&problem_file)).is_ok())
        });
        let Ok((domain, _)) = lower_domain(&domain_file) else {
            continue;
        };
        let Ok((problem, _)) = lower_problem(&problem_file) else {
            continue;
        };
        group.bench_function(format!("{label}/check_problem"), |b| {
            b.iter(|| check_problem(&domain, std::hint::black_box(&problem)).is_ok())
        });
        group.bench_function(format!("{label}/all"), |b| {
            b.iter(|| {
                let (d, _) = lower_domain(&domain_file).ok()?;
                let (p, _) = lower_problem(&problem_file).ok()?;
                check_problem(&d, &p).ok()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_parse);
criterion_main!(benches);
