//! Run configs: the shipped example, every validation error naming its key and position, and
//! command-line overrides.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::path::{Path, PathBuf};

use imagine_tamp::config::{
    ConfigOverride, DistinctSkeletons, ExecutorConfig, Method, RunConfig, SemanticConfig,
};
use imagine_tamp::search::HeuristicChoice;
use imagine_tamp::streams::Binding;

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/object-search/shelf.toml")
}

fn parse(text: &str) -> Result<RunConfig, String> {
    RunConfig::from_toml_str(text, "run.toml", Path::new("/base"), &[]).map_err(|e| e.to_string())
}

#[test]
fn the_shipped_example_loads_and_its_paths_exist() {
    let config = RunConfig::load(&example(), &[]).unwrap();
    assert!(config.domain.exists(), "{}", config.domain.display());
    assert!(config.streams.iter().all(|p| p.exists()));
    assert!(config.scene.as_ref().is_some_and(|p| p.exists()));
    assert_eq!(config.planner.method, Method::Mc);
    assert_eq!(config.planner.k, 10);
    assert_eq!(config.planner.lambda_vis, 2.5);
    assert!(matches!(config.executor, ExecutorConfig::Sim(_)));
    assert_eq!(config.semantic, SemanticConfig::None);
    assert_eq!(
        config.bindings.get("sample-grasp"),
        Some(&Binding::Builtin("sample-grasp".into()))
    );
}

#[test]
fn overrides_replace_file_values_and_are_validated() {
    let overrides = [
        ConfigOverride::parse("planner.method=uc").unwrap(),
        ConfigOverride::parse("planner.seed=7").unwrap(),
        ConfigOverride::parse("planner.search_heuristic=auto").unwrap(),
        ConfigOverride::parse("planner.distinct_skeletons=sequences").unwrap(),
        ConfigOverride::parse("semantic.scorer=simulated").unwrap(),
        ConfigOverride::parse("semantic.accuracy=0.8").unwrap(),
    ];
    let config = RunConfig::load(&example(), &overrides).unwrap();
    assert_eq!(config.planner.method, Method::Uc);
    assert_eq!(config.planner.seed, 7);
    assert_eq!(config.planner.search_heuristic, HeuristicChoice::Auto);
    assert_eq!(
        config.planner.distinct_skeletons,
        DistinctSkeletons::Sequences
    );
    assert_eq!(config.semantic, SemanticConfig::Simulated { accuracy: 0.8 });

    let err =
        RunConfig::load(&example(), &[ConfigOverride::parse("planner.k=0").unwrap()]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "command-line override `planner.k`: 0 is not an integer in [1, 10000]"
    );
    let err = RunConfig::load(
        &example(),
        &[ConfigOverride::parse("planner.kk=3").unwrap()],
    )
    .unwrap_err();
    assert!(err.to_string().contains("unknown field `kk`"), "{err}");
}

#[test]
fn plugin_bindings_resolve_against_the_config_folder() {
    let config = parse(
        "[task]\ndomain = \"d.pddl\"\n[streams]\nprior = { plugin = \"lib/libp.so\", timeout_s = 0.5 }\n",
    )
    .unwrap();
    assert_eq!(
        config.bindings.get("prior"),
        Some(&Binding::Plugin {
            library: PathBuf::from("/base/lib/libp.so"),
            stream: "prior".into()
        })
    );
    assert_eq!(config.stream_timeouts.get("prior"), Some(&0.5));
    assert_eq!(config.domain, PathBuf::from("/base/d.pddl"));
}

/// Each bad config, the exact message it must give.
const BAD: &[(&str, &str)] = &[
    // Regressions: counts too large to be meant failed only at run time, without the key.
    (
        "[task]\ndomain = \"d\"\n[planner]\nparticles = 1000000000\n",
        "run.toml:4:13: `planner.particles`: 1000000000 is not an integer in [1, 1000000]",
    ),
    (
        "[task]\ndomain = \"d\"\n[executor.sim]\nimage_size = 100000\n",
        "run.toml:4:14: `executor.sim.image_size`: 100000 is not an integer in [8, 4096]",
    ),
    // Regressions: a timeout of 1e300 s became 10 s for a plugin and panicked for the VLM
    // client (`Duration::from_secs_f64`).
    (
        "[task]\ndomain = \"d\"\n[streams]\nprior = { plugin = \"p.so\", timeout_s = 1e300 }\n",
        "run.toml:4:40: `streams.prior.timeout_s`: 1e300 is not a number of seconds in (0, 86400]",
    ),
    (
        "[task]\ndomain = \"d\"\n[semantic]\nscorer = \"openai\"\nendpoint = \"http://x\"\nmodel = \"m\"\ntimeout_s = 1e300\n",
        "run.toml:7:13: `semantic.timeout_s`: 1e300 is not a number of seconds in (0, 86400]",
    ),
    (
        "[task]\ndomain = \"d\"\n[executor]\nkind = \"hardware\"\n[executor.hardware]\naddress = \"h:1\"\ncommand_timeout_s = 1e20\n",
        "run.toml:7:21: `executor.hardware.command_timeout_s`: 1e20 is not a number of seconds in (0, 86400]",
    ),
    (
        "[task]\n",
        "run.toml:1:1: `task.domain`: the run config needs `task.domain`",
    ),
    (
        "[task]\ndomain = \"d\"\nbogus = 1\n",
        "run.toml:3:1: `task.bogus`: unknown field `bogus`, expected one of `domain`, `streams`, `problem`, `scene`",
    ),
    (
        "[task]\ndomain = \"d\"\n[planner]\nmethod = \"best\"\n",
        "run.toml:4:10: `planner.method`: unknown method `best`; expected uc, effort or mc",
    ),
    (
        "[task]\ndomain = \"d\"\n[planner]\nsearch_heuristic = \"greedy\"\n",
        "run.toml:4:20: `planner.search_heuristic`: unknown heuristic `greedy`; expected auto, lmcut, hmax, blind",
    ),
    (
        "[task]\ndomain = \"d\"\n[planner]\ndistinct_skeletons = \"orders\"\n",
        "run.toml:4:22: `planner.distinct_skeletons`: unknown value `orders`; expected first-observation or observations or sequences",
    ),
    (
        "[task]\ndomain = \"d\"\n[planner]\nk = -2\n",
        "run.toml:4:5: `planner.k`: -2 is not an integer in [1, 10000]",
    ),
    (
        "[task]\ndomain = \"d\"\n[planner]\np_det = 1.5\n",
        "run.toml:4:9: `planner.p_det`: 1.5 is not a probability in [0, 1]",
    ),
    (
        "[task]\ndomain = \"d\"\n[planner]\nsigma_pix = 0.0\n",
        "run.toml:4:13: `planner.sigma_pix`: 0 is not a positive number",
    ),
    (
        "[task]\ndomain = \"d\"\n[planner]\nlambda_vis = 0.0\nlambda_effort = 0.0\n",
        "run.toml:5:17: `planner.lambda_effort`: lambda_vis + lambda_effort must be positive (c_view divides by it)",
    ),
    (
        "[task]\ndomain = \"d\"\n[planner]\nseed = \"x\"\n",
        "run.toml:4:8: `planner.seed`: invalid type: string \"x\", expected i64",
    ),
    (
        "[task]\ndomain = \"d\"\n[executor]\nkind = \"robot\"\n",
        "run.toml:4:8: `executor.kind`: unknown executor `robot`; expected \"sim\" or \"hardware\"",
    ),
    (
        "[task]\ndomain = \"d\"\n[executor]\nkind = \"hardware\"\n",
        "run.toml:3:1: `executor.hardware`: executor.kind is \"hardware\" but there is no [executor.hardware] table",
    ),
    (
        "[task]\ndomain = \"d\"\n[executor]\nkind = \"hardware\"\n[executor.hardware]\nconnect_timeout_s = 1.0\n",
        "run.toml:5:1: `executor.hardware.address`: the robot's address is required",
    ),
    (
        "[task]\ndomain = \"d\"\n[streams]\nsample-grasp = \"sample-grasp\"\n",
        "run.toml:4:16: `streams.sample-grasp`: `sample-grasp` is not a binding: write \"builtin:NAME\" or { plugin = \"path/to/lib.so\", stream = \"NAME\" }",
    ),
    (
        "[task]\ndomain = \"d\"\n[semantic]\nscorer = \"simulated\"\n",
        "run.toml:3:1: `semantic.accuracy`: the simulated scorer needs `accuracy` in [0, 1]",
    ),
    (
        "[task]\ndomain = \"d\"\n[semantic]\nscorer = \"openai\"\nendpoint = \"http://x\"\n",
        "run.toml:3:1: `semantic.model`: the openai scorer needs `model`",
    ),
    (
        "[task]\ndomain = \"d\"\n[imagination]\nkind = \"dream\"\n",
        "run.toml:4:8: `imagination.kind`: unknown imagination `dream`; expected known-geometry or primitive-completion",
    ),
    ("[task\n", "run.toml:1:6: unclosed table, expected `]`"),
];

#[test]
fn every_bad_value_names_its_key_and_position() {
    for (text, expected) in BAD {
        let err = parse(text).expect_err(text);
        assert_eq!(&err, expected, "for config:\n{text}");
    }
}
