//! The cost of the plugin boundary: the trivial `echo` stream (one number in, the same number
//! out) built in versus loaded from a plugin library, called through a `StreamSet` as the
//! planner calls streams.
//!
//! - `one_call/*`: one call = instantiate + next + destroy, as `StreamSet::call` does it.
//! - `batch_1000/*`: one `StreamSet::call_batch` over 1,000 input tuples (throughput is per
//!   tuple), which crosses the ABI once.
//! - `direct` runs plugin calls on the caller's thread (no time limit); `time-limited` is the
//!   default, which hands each call to a worker thread so a hang can be abandoned.
//! - `plugin-direct-call` is `direct` on `echo-call`, the same stream answering in
//!   `Stream::call` instead of through a boxed instance (what the SDK suggests for functions).
//!
//! The plugin is built in release mode with cargo into `target/plugin-bench` on first run.

// A benchmark over fixed fixtures: failing loudly is right.
#![allow(missing_docs, clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

use imagine_tamp::pddl::{SourceFile, lower_stream};
use imagine_tamp::streams::plugin::{PluginOptions, PluginResolver};
use imagine_tamp::streams::{
    Binding, OneShotStream, StreamArity, StreamContext, StreamKind, StreamOutput, StreamParams,
    StreamSet, Value, declarations,
};

const STREAMS: &str = "(define (stream bench)
  (:stream echo :inputs (?x) :domain (thing ?x) :outputs (?y) :certified (same ?x ?y)))";

fn plugin_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    // target/release/deps/stream_call-HASH → target
    let target = exe
        .ancestors()
        .nth(3)
        .map(|p| p.join("plugin-bench"))
        .unwrap_or_else(|| PathBuf::from("target/plugin-bench"));
    let mut cargo = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy().into_owned();
        if key.starts_with("CARGO_PKG_") || key.starts_with("CARGO_MANIFEST_") {
            cargo.env_remove(key);
        }
    }
    let status = cargo
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("CARGO_TARGET_DIR", &target)
        .args(["build", "--release", "--quiet", "-p", "trivial"])
        .status()
        .unwrap_or_else(|e| panic!("cannot run cargo: {e}"));
    assert!(status.success(), "building the trivial plugin failed");
    target.join("release").join(format!(
        "{}trivial{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ))
}

fn builtin_echo() -> OneShotStream {
    OneShotStream::new(
        "echo",
        StreamKind::Function,
        StreamArity::new(1, 1),
        |inputs, _ctx| Ok(inputs.first().cloned().map(StreamOutput::one)),
    )
}

/// One set with the built-in echo, one per plugin call mode.
fn sets() -> Vec<(&'static str, StreamSet)> {
    let (file, _) =
        lower_stream(&SourceFile::new("bench.pddl", STREAMS)).unwrap_or_else(|e| panic!("{e}"));
    let declaration = declarations(&file).remove(0);
    let library = plugin_library();
    let mut out = Vec::new();
    let mut builtin = StreamSet::default();
    builtin.push(
        declaration.clone(),
        Binding::Builtin("echo".into()),
        Arc::new(builtin_echo()),
    );
    out.push(("builtin", builtin));
    for (label, name, timeout) in [
        ("plugin-direct", "echo", None),
        ("plugin-direct-call", "echo-call", None),
        ("plugin-time-limited", "echo", Some(Duration::from_secs(10))),
    ] {
        let resolver = PluginResolver::new(PluginOptions {
            timeout,
            ..PluginOptions::default()
        });
        let stream = resolver
            .plugin_stream("echo", &library, name)
            .unwrap_or_else(|e| panic!("{e}"));
        let mut set = StreamSet::default();
        set.push(
            declaration.clone(),
            Binding::Plugin {
                library: library.clone(),
                stream: name.into(),
            },
            Arc::new(stream),
        );
        out.push((label, set));
    }
    out
}

fn stream_call(c: &mut Criterion) {
    let sets = sets();
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 1);
    let input = [Value::Number(1.5)];

    let mut one = c.benchmark_group("stream_call/one_call");
    for (label, set) in &sets {
        let id = set.id("echo").unwrap_or_else(|| panic!("echo is bound"));
        one.bench_function(*label, |b| {
            b.iter(|| black_box(set.call(id, black_box(&input), &ctx, 1)))
        });
    }
    one.finish();

    let tuples: Vec<Vec<Value>> = (0..1000).map(|i| vec![Value::Number(i as f64)]).collect();
    let mut batch = c.benchmark_group("stream_call/batch_1000");
    batch.throughput(Throughput::Elements(tuples.len() as u64));
    for (label, set) in &sets {
        let id = set.id("echo").unwrap_or_else(|| panic!("echo is bound"));
        batch.bench_function(*label, |b| {
            b.iter(|| black_box(set.call_batch(id, black_box(&tuples), &ctx, 1)))
        });
    }
    batch.finish();
}

criterion_group!(benches, stream_call);
criterion_main!(benches);
