//! Plugin streams end to end: the example plugin and deliberately broken ones are built with
//! cargo, loaded from their shared libraries, bound from a stream file and called through a
//! `StreamSet`; an object search is solved with the example plugin's grasps; each binding
//! keeps its own time limit; a C plugin is built from the header; and the README's tutorial
//! is followed literally in a fresh folder.

// The helpers below are only called from tests; clippy's in-test allowance does not reach them.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use imagine_tamp::config::{ConfigOverride, RunConfig};
use imagine_tamp::geometry::collision::CollisionWorld;
use imagine_tamp::geometry::pose::pose_from_translation;
use imagine_tamp::geometry::{Scene, SceneObject, Shape};
use imagine_tamp::pddl::ast::StreamFile;
use imagine_tamp::pddl::{SourceFile, lower_stream};
use imagine_tamp::record::NullRecorder;
use imagine_tamp::runner::{Silent, TrialSetup, run_trial};
use imagine_tamp::scenario::{ScenarioKind, ScenarioSpec, generate};
use imagine_tamp::streams::plugin::{DEFAULT_TIMEOUT, PluginOptions, PluginResolver};
use imagine_tamp::streams::{
    BindError, Binding, BindingTable, GraspKind, StreamContext, StreamError, StreamOutput,
    StreamParams, StreamSet, Value, declarations,
};
use imagine_tamp_plugin_sdk::abi::ImtPluginDescriptor;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The fixture crates built for these tests (all workspace members).
const CRATES: &[&str] = &[
    "antipodal-grasp",
    "misbehaving",
    "trivial",
    "wrong-abi",
    "short-descriptor",
    "future-abi",
    "old-abi",
    "no-entry",
];

/// A cargo command that does not inherit what the outer cargo set for this test binary (the
/// user's own cargo settings, such as `CARGO_NET_OFFLINE`, pass through).
fn cargo() -> Command {
    let mut command = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    const SET_FOR_TESTS: &[&str] = &[
        "CARGO_PKG_",
        "CARGO_MANIFEST_",
        "CARGO_CRATE_",
        "CARGO_BIN_",
        "CARGO_PRIMARY_PACKAGE",
        "CARGO_TARGET_TMPDIR",
        "CARGO_RUSTC_CURRENT_DIR",
        "CARGO_TARGET_DIR",
    ];
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy().into_owned();
        if SET_FOR_TESTS.iter().any(|p| key.starts_with(p)) {
            command.env_remove(key);
        }
    }
    command
}

/// A folder of the outer build's target dir: a nested cargo must not share its lock.
fn scratch(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    // target/<profile>/deps/plugins-HASH → target
    let target = exe.ancestors().nth(3).unwrap().to_path_buf();
    target.join(name)
}

/// Builds every fixture crate once per test binary; returns the folder of the libraries.
fn built() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let target = scratch("plugin-tests");
        let mut command = cargo();
        command
            .current_dir(ROOT)
            .env("CARGO_TARGET_DIR", &target)
            .args(["build", "--quiet"]);
        for name in CRATES {
            command.args(["-p", name]);
        }
        let output = command.output().unwrap();
        assert!(
            output.status.success(),
            "building the plugin fixtures failed:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
        target.join("debug")
    })
}

fn library(name: &str) -> PathBuf {
    built().join(format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        name.replace('-', "_"),
        std::env::consts::DLL_SUFFIX
    ))
}

fn stream_file(name: &str, text: &str) -> StreamFile {
    let (file, _) = lower_stream(&SourceFile::new(name, text))
        .unwrap_or_else(|e| panic!("the test's stream file must lower:\n{e}"));
    file
}

/// A function stream `name` of one input and one output.
fn function_decl(name: &str) -> String {
    format!(
        "(:stream {name} :inputs (?x) :domain (thing ?x) :outputs (?y) :certified (made ?x ?y))\n"
    )
}

fn plugin(path: &Path, stream: &str) -> Binding {
    Binding::Plugin {
        library: path.to_path_buf(),
        stream: stream.into(),
    }
}

fn bind(
    declarations: &str,
    bindings: &[(&str, Binding)],
    resolver: &PluginResolver,
) -> Result<StreamSet, BindError> {
    let file = stream_file(
        "tests.pddl",
        &format!("(define (stream plugin-tests)\n{declarations})"),
    );
    let mut table = BindingTable::new();
    for (name, binding) in bindings {
        table.insert(*name, binding.clone());
    }
    StreamSet::bind(&file, &table, resolver)
}

fn shelf_scene() -> Scene {
    let mut scene = Scene::new("plugin-test");
    for (name, shape, at) in [
        ("soup-can", Shape::cylinder(0.066, 0.1), [0.6, 0.1, 0.55]),
        ("cereal", Shape::cuboid(0.06, 0.05, 0.2), [0.55, -0.1, 0.6]),
        ("crate", Shape::cuboid(0.3, 0.2, 0.2), [0.3, -0.4, 0.1]),
    ] {
        scene
            .insert(SceneObject::new(
                name,
                shape,
                pose_from_translation(at[0], at[1], at[2]),
            ))
            .unwrap();
    }
    scene
}

#[test]
fn the_example_plugin_samples_grasps_through_a_stream_set() {
    let path = library("antipodal-grasp");
    let resolver = PluginResolver::new(PluginOptions::default());
    let set = bind(
        &function_decl("sample-grasp"),
        &[("sample-grasp", plugin(&path, "sample-grasp-antipodal"))],
        &resolver,
    )
    .unwrap();
    let id = set.id("sample-grasp").unwrap();
    assert_eq!(
        set.get(id).unwrap().implementation.name(),
        "sample-grasp-antipodal"
    );

    let scene = shelf_scene();
    let collision = CollisionWorld::new(&scene);
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 7).with_scene(&scene, &collision);
    let can = [Value::Symbol("soup-can".into())];

    let grasps = set.call(id, &can, &ctx, 8).unwrap();
    assert_eq!(grasps.len(), 8);
    let mut kinds = Vec::new();
    for output in &grasps {
        let [Value::Grasp(g)] = output.values.as_slice() else {
            panic!("a grasp sampler gives one grasp per output, got {output:?}");
        };
        // A 66 mm can fits the Panda's 80 mm opening less 2 × 4 mm clearance.
        assert!(g.width > 0.05 && g.width <= 0.066 + 1e-9, "{g:?}");
        // The can stands upright, so the object frame is the world's: never from below.
        let approach = g.object_from_tcp.rotation * nalgebra::Vector3::z();
        assert!(approach.z <= 0.05 + 1e-9, "{g:?}");
        kinds.push(g.kind);
    }
    assert!(kinds.contains(&GraspKind::Top) || kinds.contains(&GraspKind::Side));

    // The same seed draws the same grasps; another seed others.
    assert_eq!(set.call(id, &can, &ctx, 8).unwrap(), grasps);
    assert_ne!(set.call(id, &can, &ctx.with_seed(8), 8).unwrap(), grasps);

    // A batch crosses the ABI once and draws what single calls draw.
    let tuples = vec![
        can.to_vec(),
        vec![Value::Symbol("cereal".into())],
        vec![Value::Symbol("crate".into())],
    ];
    let batch = set.call_batch(id, &tuples, &ctx, 4);
    assert_eq!(batch.len(), 3);
    assert_eq!(batch[0].as_ref().unwrap(), &grasps[..4].to_vec());
    assert_eq!(batch[1].as_ref().unwrap().len(), 4);
    let crate_error = StreamError::Failed {
        stream: "sample-grasp".into(),
        reason: format!(
            "plugin {} (its stream `sample-grasp-antipodal`): cannot grasp `crate`: the \
             object is 0.300 × 0.200 × 0.200 m; no pair of opposite contacts is closer than \
             the gripper's usable opening of 0.072 m",
            path.display()
        ),
    };
    assert_eq!(batch[2], Err(crate_error.clone()));
    assert_eq!(set.call(id, &tuples[2], &ctx, 4), Err(crate_error));

    // An object the scene does not have is a bad input, named with the plugin.
    let mug = set
        .call(id, &[Value::Symbol("mug".into())], &ctx, 1)
        .unwrap_err();
    assert_eq!(
        mug.to_string(),
        format!(
            "plugin {}: stream `sample-grasp`: its stream `sample-grasp-antipodal` rejected its \
             inputs: input 0 `mug` is not an object of the scene (objects: soup-can, cereal, \
             crate)",
            path.display()
        )
    );

    let stats = set.stats();
    let (_, s) = &stats[0];
    // 3 single calls + 3 batch tuples + crate + mug.
    assert_eq!((s.calls, s.successes, s.failures, s.errors), (8, 5, 2, 1));
}

#[test]
fn libraries_that_are_not_plugins_are_refused_naming_the_file() {
    let resolver = PluginResolver::new(PluginOptions::default());
    let refusal = |path: &Path, stream: &str| {
        bind(
            &function_decl("s"),
            &[("s", plugin(path, stream))],
            &resolver,
        )
        .unwrap_err()
    };
    let expect =
        |path: &Path, reason: &str| format!("plugin {}: stream `x`: {reason}", path.display());

    let missing = built().join("libnothing-here.so");
    assert_eq!(
        refusal(&missing, "x").to_string(),
        expect(
            &missing,
            "no such file (paths in a run config are relative to the config's folder)"
        )
    );

    let text = scratch("plugin-tests").join("notes.so");
    std::fs::write(&text, "not a library\n").unwrap();
    let message = refusal(&text, "x").to_string();
    assert!(
        message.starts_with(&expect(
            &text,
            "not a loadable shared library: dlopen failed: "
        )),
        "{message}"
    );

    assert_eq!(
        refusal(&library("no-entry"), "x").to_string(),
        expect(
            &library("no-entry"),
            "the library exports no `imagine_tamp_plugin_v2`; it is not an imagine-tamp \
             plugin (plugins define it with `imagine_tamp_plugin_sdk::export_plugin!`)"
        )
    );
    assert_eq!(
        refusal(&library("future-abi"), "x").to_string(),
        expect(
            &library("future-abi"),
            "the library exports no `imagine_tamp_plugin_v2`; it exports \
             `imagine_tamp_plugin_v3`, so it was built for plugin ABI version 3 while this \
             imagine-tamp speaks version 2"
        )
    );
    // A library built with the SDK of ABI version 1 is told to rebuild.
    assert_eq!(
        refusal(&library("old-abi"), "x").to_string(),
        expect(
            &library("old-abi"),
            "the library exports no `imagine_tamp_plugin_v2`; it exports \
             `imagine_tamp_plugin_v1`, so it was built for plugin ABI version 1, older than \
             the version 2 this imagine-tamp speaks: rebuild it against the current \
             imagine-tamp-plugin-sdk (or imagine_tamp_plugin.h)"
        )
    );
    assert_eq!(
        refusal(&library("wrong-abi"), "x").to_string(),
        expect(
            &library("wrong-abi"),
            "ABI version mismatch: the library was built for plugin ABI version 3, this \
             imagine-tamp speaks version 2; rebuild it against the matching \
             imagine-tamp-plugin-sdk or header"
        )
    );
    assert_eq!(
        refusal(&library("short-descriptor"), "x").to_string(),
        expect(
            &library("short-descriptor"),
            &format!(
                "struct_size mismatch: the descriptor says it is 16 bytes but plugin ABI \
                 version 2 needs at least {}; the library was built with a broken or foreign \
                 header",
                std::mem::size_of::<ImtPluginDescriptor>()
            )
        )
    );
    assert_eq!(
        refusal(&library("trivial"), "x").to_string(),
        expect(
            &library("trivial"),
            "exports no stream `x` (it exports: echo, echo-call)"
        )
    );
}

#[test]
fn streams_that_do_not_fit_their_declaration_are_refused_at_bind_time() {
    let resolver = PluginResolver::new(PluginOptions::default());
    let echo = library("trivial");
    let cost_decl = "(:function (a-cost ?x) (thing ?x))\n";
    let file = stream_file(
        "tests.pddl",
        &format!("(define (stream plugin-tests)\n{cost_decl})"),
    );
    let at = declarations(&file)[0].location.describe();
    assert_eq!(
        bind(cost_decl, &[("a-cost", plugin(&echo, "echo"))], &resolver)
            .unwrap_err()
            .to_string(),
        format!(
            "{at}: stream `a-cost` is declared as a cost but plugin {} (stream `echo`) is a \
             function",
            echo.display()
        )
    );
    let two = "(:stream two :inputs (?a ?b) :domain (and (thing ?a) (thing ?b)) :outputs (?c) :certified (made ?a ?c))\n";
    let file = stream_file(
        "tests.pddl",
        &format!("(define (stream plugin-tests)\n{two})"),
    );
    let at = declarations(&file)[0].location.describe();
    assert_eq!(
        bind(two, &[("two", plugin(&echo, "echo"))], &resolver)
            .unwrap_err()
            .to_string(),
        format!(
            "{at}: stream `two` declares 2 inputs and 1 outputs but plugin {} (stream `echo`) \
             takes 1 inputs and gives 1 outputs",
            echo.display()
        )
    );
}

/// `file:line:column` of the deliberate panic in the misbehaving fixture, as rustc reports it.
fn panic_location() -> String {
    let relative = "tests/plugins/misbehaving/src/lib.rs";
    let source = std::fs::read_to_string(Path::new(ROOT).join(relative)).unwrap();
    let (line, text) = source
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains("PANIC-HERE"))
        .unwrap();
    let column = text.find("panic!").unwrap() + 1;
    format!("{relative}:{}:{column}", line + 1)
}

const MISBEHAVING: &[&str] = &[
    "panics",
    "returns-nan",
    "fails",
    "rejects-input",
    "hangs",
    "wrong-output-count",
    "internal",
];

fn misbehaving_set(resolver: &PluginResolver) -> StreamSet {
    let broken = library("misbehaving");
    let mut decls: String = MISBEHAVING.iter().map(|n| function_decl(n)).collect();
    decls.push_str("(:function (negative-cost ?x) (thing ?x))\n");
    decls.push_str(&function_decl("echo"));
    let mut bindings: Vec<(&str, Binding)> = MISBEHAVING
        .iter()
        .map(|n| (*n, plugin(&broken, n)))
        .collect();
    bindings.push(("negative-cost", plugin(&broken, "negative-cost")));
    bindings.push(("echo", plugin(&library("trivial"), "echo")));
    decls.push_str(&function_decl("echo-call"));
    bindings.push(("echo-call", plugin(&library("trivial"), "echo-call")));
    bind(&decls, &bindings, resolver).unwrap()
}

#[test]
fn misbehaving_streams_are_errors_naming_the_plugin_and_the_caller_goes_on() {
    // A limit no well-behaved call comes near, even on a loaded machine printing a panic's
    // backtrace; the hang gets a short one below.
    let resolver = PluginResolver::new(PluginOptions {
        timeout: Some(Duration::from_secs(60)),
        ..PluginOptions::default()
    });
    let set = misbehaving_set(&resolver);
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 1);
    let input = [Value::Number(1.5)];
    let broken = library("misbehaving").display().to_string();
    let call = |name: &str| set.call(set.id(name).unwrap(), &input, &ctx, 1);
    let plugin_error = |stream: &str, reason: &str| StreamError::Plugin {
        plugin: broken.clone(),
        stream: stream.into(),
        reason: reason.into(),
    };

    assert_eq!(
        call("panics"),
        Err(plugin_error(
            "panics",
            &format!(
                "failed internally: panicked at {}: deliberate panic on input 1.5",
                panic_location()
            )
        ))
    );
    assert_eq!(
        call("returns-nan"),
        Err(plugin_error(
            "returns-nan",
            "returned an invalid output: output value 0: entry 0 of a number value is NaN, \
             not a finite number"
        ))
    );
    assert_eq!(
        call("fails"),
        Err(StreamError::Failed {
            stream: "fails".into(),
            reason: format!("plugin {broken}: nothing found for 1.5"),
        })
    );
    assert_eq!(
        call("rejects-input"),
        Err(plugin_error(
            "rejects-input",
            "rejected its inputs: input 0 should be a symbol, got a number"
        ))
    );
    assert_eq!(
        call("wrong-output-count"),
        Err(plugin_error(
            "wrong-output-count",
            "returned an invalid output: 2 values where the stream has 1 outputs"
        ))
    );
    assert_eq!(
        call("internal"),
        Err(plugin_error(
            "internal",
            "failed internally: an invariant of the plugin broke"
        ))
    );
    assert_eq!(
        set.cost(set.id("negative-cost").unwrap(), &input, &ctx),
        Err(plugin_error(
            "negative-cost",
            "returned an invalid output: cost -1 is not a finite non-negative number"
        ))
    );

    // A hang is abandoned at the limit; while it is stuck, the stream refuses further calls.
    let impatient = PluginResolver::new(PluginOptions {
        timeout: Some(Duration::from_millis(300)),
        max_hung_calls: 1,
        ..PluginOptions::default()
    });
    let impatient_set = misbehaving_set(&impatient);
    let call_impatient =
        |name: &str| impatient_set.call(impatient_set.id(name).unwrap(), &input, &ctx, 1);
    let hung = call_impatient("hangs").unwrap_err();
    assert_eq!(
        hung,
        StreamError::TimedOut {
            stream: format!("hangs` of plugin `{broken}"),
            seconds: 0.3,
        }
    );
    assert_eq!(
        hung.to_string(),
        format!("stream `hangs` of plugin `{broken}` timed out after 0.3 s")
    );
    assert_eq!(
        call_impatient("hangs"),
        Err(plugin_error(
            "hangs",
            "is refused: 1 earlier call(s) are still running past the 0.3 s time limit; \
             calls resume once one returns"
        ))
    );

    // The caller survived all of it, and other streams of the same plugin still work.
    assert_eq!(
        call("echo"),
        Ok(vec![StreamOutput::one(Value::Number(1.5))])
    );
    assert_eq!(
        call_impatient("echo"),
        Ok(vec![StreamOutput::one(Value::Number(1.5))])
    );
    assert!(call_impatient("fails").is_err());
    let stats: std::collections::HashMap<String, _> = set.stats().into_iter().collect();
    assert_eq!(stats["panics"].errors, 1);
    assert_eq!(stats["fails"].failures, 1);
    assert_eq!(stats["echo"].successes, 1);
    let stats: std::collections::HashMap<String, _> = impatient_set.stats().into_iter().collect();
    assert_eq!(stats["hangs"].errors, 2);
    assert_eq!(stats["fails"].failures, 1);
}

#[test]
fn each_plugin_binding_of_a_run_config_keeps_its_own_time_limit() {
    let broken = library("misbehaving");
    let text = format!(
        r#"[task]
domain = "domain.pddl"

[streams]
impatient = {{ plugin = "{broken}", stream = "sleeps", timeout_s = 0.05 }}
patient = {{ plugin = "{broken}", stream = "sleeps", timeout_s = 30.0 }}
echo = {{ plugin = "{trivial}", stream = "echo" }}
"#,
        broken = broken.display(),
        trivial = library("trivial").display(),
    );
    let config = RunConfig::from_toml_str(&text, "timeouts.toml", built(), &[]).unwrap();
    let options = PluginOptions::for_config(&config);
    assert_eq!(
        options.timeout_for("impatient"),
        Some(Duration::from_millis(50))
    );
    assert_eq!(
        options.timeout_for("patient"),
        Some(Duration::from_secs(30))
    );
    // A binding without `timeout_s` gets the default.
    assert_eq!(options.timeout_for("echo"), Some(DEFAULT_TIMEOUT));

    let resolver = PluginResolver::new(options);
    let declarations = ["impatient", "patient", "echo"].map(function_decl).concat();
    let file = stream_file(
        "timeouts.pddl",
        &format!("(define (stream plugin-tests)\n{declarations})"),
    );
    let set = StreamSet::bind(&file, &config.bindings, &resolver).unwrap();
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 1);
    // The same half-second call of the same plugin stream, under each binding's own limit:
    // far past the impatient one's, far within the patient one's.
    let nap = [Value::Number(0.5)];
    assert_eq!(
        set.call(set.id("impatient").unwrap(), &nap, &ctx, 1),
        Err(StreamError::TimedOut {
            stream: format!("impatient` of plugin `{}", broken.display()),
            seconds: 0.05,
        })
    );
    assert_eq!(
        set.call(set.id("patient").unwrap(), &nap, &ctx, 1),
        Ok(vec![StreamOutput::one(Value::Number(0.5))])
    );
    assert_eq!(
        set.call(set.id("echo").unwrap(), &nap, &ctx, 1),
        Ok(vec![StreamOutput::one(Value::Number(0.5))])
    );
    let stats: std::collections::HashMap<String, _> = set.stats().into_iter().collect();
    assert_eq!(
        (stats["impatient"].calls, stats["impatient"].errors),
        (1, 1)
    );
    assert_eq!((stats["patient"].calls, stats["patient"].successes), (1, 1));
}

#[test]
fn without_a_time_limit_calls_run_on_the_callers_thread_with_the_same_errors() {
    let resolver = PluginResolver::new(PluginOptions {
        timeout: None,
        ..PluginOptions::default()
    });
    let set = misbehaving_set(&resolver);
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 1);
    let input = [Value::Number(1.5)];
    let panicked = set
        .call(set.id("panics").unwrap(), &input, &ctx, 1)
        .unwrap_err();
    assert!(
        panicked.to_string().ends_with(&format!(
            "panicked at {}: deliberate panic on input 1.5",
            panic_location()
        )),
        "{panicked}"
    );
    assert_eq!(
        set.call(set.id("echo").unwrap(), &input, &ctx, 3),
        Ok(vec![StreamOutput::one(Value::Number(1.5))])
    );
    // Batches through the plugin's own batch entry answer tuple by tuple.
    let tuples = vec![vec![Value::Number(1.0)], vec![Value::Conf(vec![0.5, 0.25])]];
    let echoed = set.call_batch(set.id("echo").unwrap(), &tuples, &ctx, 2);
    assert_eq!(
        echoed,
        vec![
            Ok(vec![StreamOutput::one(Value::Number(1.0))]),
            Ok(vec![StreamOutput::one(Value::Conf(vec![0.5, 0.25]))]),
        ]
    );
    // A stream that answers in `Stream::call` gives the same, one call or a batch.
    let id = set.id("echo-call").unwrap();
    assert_eq!(
        set.call(id, &input, &ctx, 3),
        Ok(vec![StreamOutput::one(Value::Number(1.5))])
    );
    assert_eq!(set.call_batch(id, &tuples, &ctx, 2), echoed);
    // A tuple of the wrong width is answered alone; the others still cross together.
    let mixed = vec![vec![Value::Number(1.0)], vec![], vec![Value::Number(2.0)]];
    assert_eq!(
        set.call_batch(set.id("echo").unwrap(), &mixed, &ctx, 1),
        vec![
            Ok(vec![StreamOutput::one(Value::Number(1.0))]),
            Err(StreamError::bad_input(
                "echo",
                0,
                "given 0 inputs, declared 1"
            )),
            Ok(vec![StreamOutput::one(Value::Number(2.0))]),
        ]
    );
}

#[test]
fn a_library_is_loaded_once_and_relative_paths_start_at_the_base_folder() {
    let resolver = PluginResolver::new(PluginOptions {
        base_dir: Some(built().to_path_buf()),
        ..PluginOptions::default()
    });
    let relative = library("trivial").file_name().map(PathBuf::from).unwrap();
    let first = resolver.library(&relative).unwrap();
    let second = resolver.library(&library("trivial")).unwrap();
    assert!(Arc::ptr_eq(&first, &second));
    assert_eq!(first.name(), "trivial");
    assert_eq!(first.streams()[0].description, "gives back its input");
    assert_eq!(resolver.loaded().len(), 1);
}

fn c_compiler() -> Option<String> {
    ["cc", "gcc", "clang"]
        .into_iter()
        .map(String::from)
        .find(|cc| {
            Command::new(cc)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

#[test]
fn a_c_plugin_built_against_the_header_is_a_plugin_like_any_other() {
    let Some(cc) = c_compiler() else {
        println!("skipping: no C compiler found");
        return;
    };
    let out = scratch("plugin-tests").join(format!(
        "{}c_echo{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let compiled = Command::new(&cc)
        .args([
            "-shared", "-fPIC", "-std=c11", "-Wall", "-Wextra", "-Werror", "-I",
        ])
        .arg(Path::new(ROOT).join("plugins/sdk/include"))
        .arg(Path::new(ROOT).join("tests/plugins/c-echo/echo.c"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        compiled.status.success(),
        "{}",
        String::from_utf8_lossy(&compiled.stderr)
    );
    let resolver = PluginResolver::new(PluginOptions::default());
    let decls = format!("{}{}", function_decl("c-echo"), function_decl("c-scale"));
    let set = bind(
        &decls,
        &[
            ("c-echo", plugin(&out, "c-echo")),
            ("c-scale", plugin(&out, "c-scale")),
        ],
        &resolver,
    )
    .unwrap();
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 3);
    let conf = Value::Conf(vec![0.1, -0.2, 0.3]);
    assert_eq!(
        set.call(
            set.id("c-echo").unwrap(),
            std::slice::from_ref(&conf),
            &ctx,
            2
        ),
        Ok(vec![StreamOutput::one(conf)])
    );
    let scale = set.id("c-scale").unwrap();
    assert_eq!(
        set.call(scale, &[Value::Number(2.0)], &ctx, 1),
        Ok(vec![StreamOutput::one(Value::Number(4.0))])
    );
    assert_eq!(
        set.call(scale, &[Value::Symbol("two".into())], &ctx, 1),
        Err(StreamError::Plugin {
            plugin: out.display().to_string(),
            stream: "c-scale".into(),
            reason: "rejected its inputs: input 0 is too long or a symbol".into(),
        })
    );
    // No batch entry: the host evaluates tuple by tuple.
    let batch = set.call_batch(
        scale,
        &[vec![Value::Number(1.0)], vec![Value::Number(3.0)]],
        &ctx,
        1,
    );
    assert_eq!(
        batch,
        vec![
            Ok(vec![StreamOutput::one(Value::Number(2.0))]),
            Ok(vec![StreamOutput::one(Value::Number(6.0))]),
        ]
    );
}

/// One step of the tutorial: what the README marks with `<!-- tutorial: KIND ARG -->` before a
/// fenced block.
#[derive(Debug)]
enum Step {
    Run(String),
    File(String, String),
    StreamFile(String, String),
    RunConfig(String, String),
}

fn tutorial_steps(readme: &str) -> Vec<Step> {
    let mut steps = Vec::new();
    let mut lines = readme.lines();
    while let Some(line) = lines.next() {
        let Some(marker) = line
            .trim()
            .strip_prefix("<!-- tutorial:")
            .and_then(|m| m.strip_suffix("-->"))
        else {
            continue;
        };
        let fence = lines.next().unwrap_or_default();
        assert!(
            fence.starts_with("```"),
            "a tutorial marker must precede a code block"
        );
        let body: Vec<&str> = lines
            .by_ref()
            .take_while(|l| !l.starts_with("```"))
            .collect();
        let body = body.join("\n") + "\n";
        let mut parts = marker.split_whitespace();
        let kind = parts.next().unwrap_or_default();
        let arg = parts.next().unwrap_or_default().to_string();
        steps.push(match kind {
            "run" => Step::Run(body),
            "file" => Step::File(arg, body),
            "stream-file" => Step::StreamFile(arg, body),
            "run-config" => Step::RunConfig(arg, body),
            other => panic!("unknown tutorial step `{other}`"),
        });
    }
    steps
}

#[test]
fn the_tutorial_works_as_written_in_a_fresh_folder() {
    let readme =
        std::fs::read_to_string(Path::new(ROOT).join("plugins/examples/README.md")).unwrap();
    let steps = tutorial_steps(&readme);
    assert!(steps.len() >= 6, "the tutorial lost its steps: {steps:?}");

    // A fresh folder holding a "clone" called imagine-tamp, as the tutorial assumes; outside
    // this workspace, as a user's would be.
    let home = std::env::temp_dir().join(format!("imagine-tamp-tutorial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&home);
    std::fs::create_dir_all(&home).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(ROOT, home.join("imagine-tamp")).unwrap();
    #[cfg(not(unix))]
    {
        println!("skipping: the tutorial test links the clone, which needs a Unix system");
        return;
    }

    let mut cwd = home.clone();
    let mut stream_files = Vec::new();
    let mut run_config_path = None;
    for step in &steps {
        match step {
            Step::Run(commands) => {
                for command in commands.lines().map(str::trim).filter(|c| !c.is_empty()) {
                    if let Some(dir) = command.strip_prefix("cd ") {
                        cwd = cwd.join(dir);
                        continue;
                    }
                    let words: Vec<&str> = command.split_whitespace().collect();
                    let mut process = match words[0] {
                        "cargo" => cargo(),
                        // The tutorial's `imagine-tamp` is the user's installed binary.
                        "imagine-tamp" => Command::new(env!("CARGO_BIN_EXE_imagine-tamp")),
                        other => Command::new(other),
                    };
                    // The user's own crate, its own target folder, as the tutorial says.
                    let output = process
                        .args(&words[1..])
                        .current_dir(&cwd)
                        .env_remove("CARGO_TARGET_DIR")
                        .output()
                        .unwrap();
                    assert!(
                        output.status.success(),
                        "tutorial step `{command}` failed in {}:\n{}{}",
                        cwd.display(),
                        String::from_utf8_lossy(&output.stdout),
                        String::from_utf8_lossy(&output.stderr)
                    );
                }
            }
            Step::File(path, text) => std::fs::write(cwd.join(path), text).unwrap(),
            Step::StreamFile(path, text) => {
                std::fs::write(cwd.join(path), text).unwrap();
                stream_files.push(cwd.join(path));
            }
            Step::RunConfig(path, text) => {
                std::fs::write(cwd.join(path), text).unwrap();
                run_config_path = Some(cwd.join(path));
            }
        }
    }

    // The run config binds the domain's `effort` term to the plugin's stream; its last step
    // solved the task with it (each step's success is asserted above). Call the bound stream
    // as the planner does.
    let config_path = run_config_path.expect("the tutorial writes a run config");
    assert!(
        stream_files.is_empty(),
        "the tutorial uses the shipped stream file: {stream_files:?}"
    );
    let config = RunConfig::load(&config_path, &[]).unwrap();
    let resolver = PluginResolver::new(PluginOptions::for_config(&config));
    let setup = imagine_tamp::tamp::TampSetup::from_config(&config, &resolver).unwrap();
    let id = setup.streams.id("effort").unwrap();
    assert_eq!(
        setup.streams.get(id).unwrap().implementation.name(),
        "weighted-effort"
    );
    let params = StreamParams::default();
    let model = imagine_tamp::robot::RobotModel::panda();
    let state = imagine_tamp::exec::RobotState {
        joints: vec![0.0; model.dof()],
        gripper: imagine_tamp::exec::GripperState {
            opening: 0.08,
            holding: None,
        },
        base: imagine_tamp::geometry::Pose::identity(),
        tcp: imagine_tamp::geometry::Pose::identity(),
    };
    let robot = imagine_tamp::tamp::panda_context(&model, &state).unwrap();
    let ctx = StreamContext::symbolic(&params, 0).with_robot(&robot);
    let mut to = vec![0.0; model.dof()];
    for q in to.iter_mut().take(7) {
        *q = 0.1;
    }
    let cost = setup.streams.cost(id, &[Value::Conf(to)], &ctx).unwrap();
    // Two shoulder joints at weight 2, five at weight 1, the fingers at 0.
    assert!((cost - 0.9).abs() < 1e-12, "{cost}");
    let short = setup
        .streams
        .cost(id, &[Value::Conf(vec![0.0; 6])], &ctx)
        .unwrap_err();
    assert!(
        short
            .to_string()
            .contains("input 0 has 6 joints but the robot has"),
        "{short}"
    );
    let _ = std::fs::remove_dir_all(&home);
}

/// A generated shelf scene (6 occluders, seed 2: the soup can is found, an occluder moved and
/// the can picked within a few iterations) and its run config, with `sample-grasp` bound to
/// the example plugin's antipodal sampler.
fn plugin_scenario(dir: &Path, library: &Path) -> RunConfig {
    let _ = std::fs::remove_dir_all(dir);
    let spec = ScenarioSpec::new(ScenarioKind::Shelf, 6, 2).unwrap();
    generate(&spec).unwrap().write_to(dir, true).unwrap();
    let mut text = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(
        !text.contains("[streams]"),
        "the generated config binds its own streams:\n{text}"
    );
    text.push_str(&format!(
        "\n[streams]\nsample-grasp = {{ plugin = \"{}\", stream = \"sample-grasp-antipodal\" }}\n",
        library.display()
    ));
    let path = dir.join("config.toml");
    std::fs::write(&path, text).unwrap();
    let budget = ConfigOverride {
        key: "planner.replan_budget".into(),
        value: "4".into(),
    };
    RunConfig::load(&path, &[budget]).unwrap()
}

#[test]
fn the_example_plugin_samples_the_grasps_of_a_solved_object_search() {
    let path = library("antipodal-grasp");
    let dir = scratch("plugin-tests").join("object-search");
    let config = plugin_scenario(&dir, &path);
    let resolver = PluginResolver::new(PluginOptions::for_config(&config));
    let setup = TrialSetup::from_config(&config, &resolver).unwrap();
    let grasps = setup.streams.id("sample-grasp").unwrap();
    let bound = setup.streams.get(grasps).unwrap();
    assert_eq!(bound.implementation.name(), "sample-grasp-antipodal");
    assert_eq!(bound.binding, plugin(&path, "sample-grasp-antipodal"));
    assert_eq!(
        resolver
            .loaded()
            .iter()
            .map(|l| l.name().to_string())
            .collect::<Vec<_>>(),
        ["antipodal-grasp"]
    );

    let mut exec = setup.simulator(&config.executor).unwrap();
    let record = run_trial(&setup, &mut exec, &mut Silent, &mut NullRecorder).unwrap();
    let story: Vec<String> = record
        .iterations
        .iter()
        .map(|i| format!("{:?}: {}", i.chosen, i.outcome))
        .collect();
    assert!(
        record.success && record.detected && record.grasped,
        "{}: {story:#?}",
        record.ended
    );

    // Every grasp the plan executed came from the plugin, the target's among them.
    let target = setup.scene.target().unwrap().name().to_string();
    let picks: Vec<&str> = record
        .iterations
        .iter()
        .flat_map(|i| &i.executed)
        .filter(|a| a.primitive == "grasp")
        .map(|a| a.action.as_str())
        .collect();
    assert!(
        picks
            .iter()
            .any(|a| a.starts_with(&format!("(pick {target} "))),
        "{picks:?}"
    );
    let last = record.iterations.last().unwrap();
    assert!(
        last.outcome.starts_with(&format!("(pick {target} "))
            && last.outcome.ends_with("target grasped"),
        "{story:#?}"
    );
    let stats = &record
        .streams
        .iter()
        .find(|s| s.name == "sample-grasp")
        .unwrap()
        .stats;
    assert!(stats.calls > 0 && stats.successes > 0, "{stats:?}");
    assert_eq!(stats.errors, 0, "{stats:?}");
    assert!(
        !record
            .streams_never_succeeded
            .contains(&"sample-grasp".to_string())
    );
    let _ = std::fs::remove_dir_all(&dir);
}
