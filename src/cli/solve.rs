//! `imagine-tamp solve [CONFIG | DIR] [--method uc|effort|mc] [--semantic none|simulated:ACC|openai]
//! [--seed S] [--record run.mcap] [--json] [--executor sim|hardware] [--connect HOST:PORT]`:
//! a run config that names a problem file (`task.problem`) is solved by the TAMP engine and
//! judged on the world; one without is an object-search trial. Either runs on the simulator
//! or on a robot behind the protocol.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use imagine_tamp::config::{ConfigOverride, ExecutorConfig, RunConfig};
use imagine_tamp::record::{McapRecorder, NullRecorder, Recorder};
use imagine_tamp::runner::{Narrator, Silent, TrialRecord, TrialSetup, run_trial};
use imagine_tamp::tamp::{TampError, TampRecord, TampSetup};

use super::{EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, default_config, stream_resolver};

/// Arguments of `solve`.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {
    /// A run config, or a folder written by `generate` (holding `config.toml`). Default: the
    /// shipped shelf, problems/object-search/shelf.toml.
    input: Option<PathBuf>,
    /// Skeleton evaluator: uc (unit cost), effort (effort only) or mc (effort + visibility).
    #[arg(long, value_name = "METHOD")]
    method: Option<String>,
    /// Semantic scorer: none, simulated:ACCURACY (e.g. simulated:0.8) or openai (configure
    /// its endpoint in the config's [semantic] section).
    #[arg(long, value_name = "SCORER")]
    semantic: Option<String>,
    /// Seed of every random choice.
    #[arg(long, value_parser = super::parse_seed)]
    seed: Option<u64>,
    /// Write a run log (MCAP) viewable in Foxglove.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
    /// Print the per-trial record as one JSON object instead of narrating.
    #[arg(long)]
    json: bool,
    /// Override a config value, e.g. `--set planner.k=20`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Where plans run: sim (the built-in simulator) or hardware (a robot-side server,
    /// `docs/protocol.md`); overrides `executor.kind`.
    #[arg(long, value_name = "KIND")]
    executor: Option<String>,
    /// The robot-side server's `HOST:PORT` (implies `--executor hardware`); overrides
    /// `executor.hardware.address`.
    #[arg(long, value_name = "HOST:PORT")]
    connect: Option<String>,
    /// Shared token the robot-side server requires (else `IMAGINE_TAMP_ROBOT_TOKEN`).
    #[arg(long, value_name = "TOKEN")]
    token: Option<String>,
}

/// The environment variable `solve` reads the robot's token from when `--token` is absent.
const TOKEN_ENV: &str = "IMAGINE_TAMP_ROBOT_TOKEN";

struct Stdout;

impl Narrator for Stdout {
    fn say(&mut self, line: &str) {
        println!("{line}");
    }
}

/// The config file `input` stands for.
fn config_path(input: Option<PathBuf>) -> Result<PathBuf, String> {
    let Some(input) = input else {
        return Ok(default_config());
    };
    if input.is_dir() {
        let config = input.join("config.toml");
        if config.exists() {
            return Ok(config);
        }
        return Err(format!(
            "{}: no config.toml in this folder (a problem folder or one written by `generate` has one)",
            input.display()
        ));
    }
    if input.extension().is_some_and(|e| e == "pddl") {
        return Err(format!(
            "{}: solve takes a run config (TOML) or a folder holding `config.toml`; the config names the domain, streams, scene and problem (`task.problem`, see docs/tamp.md); `plan` solves a PDDL problem symbolically",
            input.display()
        ));
    }
    Ok(input)
}

/// The overrides the flags stand for.
fn flag_overrides(args: &SolveArgs) -> Result<Vec<ConfigOverride>, String> {
    let mut overrides = Vec::new();
    for text in &args.set {
        overrides.push(
            ConfigOverride::parse(text)
                .ok_or_else(|| format!("--set expects KEY=VALUE, got `{text}`"))?,
        );
    }
    let mut push = |key: &str, value: String| {
        overrides.push(ConfigOverride {
            key: key.into(),
            value,
        });
    };
    if let Some(m) = &args.method {
        push("planner.method", m.clone());
    }
    if let Some(s) = args.seed {
        push("planner.seed", s.to_string());
    }
    match (args.executor.as_deref(), &args.connect) {
        (Some("sim"), Some(_)) => {
            return Err("--connect names a robot; it does not go with --executor sim".into());
        }
        (Some(kind @ ("sim" | "hardware")), None) => push("executor.kind", kind.into()),
        (None | Some("hardware"), Some(address)) => {
            push("executor.kind", "hardware".into());
            push("executor.hardware.address", address.clone());
        }
        (None, None) => {}
        (Some(other), _) => {
            return Err(format!(
                "--executor: unknown executor `{other}` (expected sim or hardware)"
            ));
        }
    }
    if let Some(s) = &args.semantic {
        match s.split_once(':') {
            Some(("simulated", acc)) => {
                push("semantic.scorer", "simulated".into());
                push("semantic.accuracy", acc.into());
            }
            Some((other, _)) => {
                return Err(format!(
                    "--semantic: unknown scorer `{other}` (expected none, simulated:ACCURACY or openai)"
                ));
            }
            None => push("semantic.scorer", s.clone()),
        }
    }
    Ok(overrides)
}

/// Runs `solve`.
pub fn run(args: SolveArgs) -> anyhow::Result<ExitCode> {
    stop_on_signals();
    let bad = |message: String| {
        eprintln!("error: {message}");
        Ok(ExitCode::from(EXIT_BAD_INPUT))
    };
    let overrides = match flag_overrides(&args) {
        Ok(o) => o,
        Err(e) => return bad(e),
    };
    let path = match config_path(args.input.clone()) {
        Ok(p) => p,
        Err(e) => return bad(e),
    };
    let mut config = match RunConfig::load(&path, &overrides) {
        Ok(c) => c,
        Err(e) => return bad(e.to_string()),
    };
    if let ExecutorConfig::Hardware(hw) = &mut config.executor {
        hw.token = args
            .token
            .clone()
            .or_else(|| std::env::var(TOKEN_ENV).ok().filter(|t| !t.is_empty()));
    }
    if config.problem.is_some() {
        return run_tamp(&args, &config, &path);
    }
    let resolver = stream_resolver(&config);
    let setup = match TrialSetup::from_config(&config, resolver.as_ref()) {
        Ok(s) => s,
        Err(e) => return bad(e.to_string()),
    };
    let mut exec = match setup.executor(&config.executor) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_FAILED));
        }
    };
    let mut recorder = match open_log(args.record.as_deref(), &config) {
        Ok(r) => r,
        Err(e) => return bad(e),
    };
    if !args.json {
        println!(
            "solving {} with {} (seed {}) on the {}",
            display(&path),
            config.planner.method.name(),
            config.planner.seed,
            exec.name()
        );
    }
    let mut stdout = Stdout;
    let mut silent = Silent;
    let narrator: &mut dyn Narrator = if args.json { &mut silent } else { &mut stdout };
    let outcome = run_trial(&setup, exec.as_mut(), narrator, recorder.as_mut());
    // The log is closed whatever happened, so a failed run can be looked at too.
    let log = recorder.finish();
    let record = match outcome {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_FAILED));
        }
    };
    if let Err(code) = say_log(log, args.json) {
        return Ok(code);
    }
    report(args.json, &record, (record.success, &record.ended), summary)
}

/// The run log `--record` asks for (none without it), or the error to report; a path that
/// names one of the run's input files is refused.
fn open_log(path: Option<&Path>, config: &RunConfig) -> Result<Box<dyn Recorder>, String> {
    if let Some(log) = path.and_then(|p| std::fs::canonicalize(p).ok()) {
        let inputs = config
            .source
            .iter()
            .chain(std::iter::once(&config.domain))
            .chain(&config.streams)
            .chain(config.problem.iter())
            .chain(config.scene.iter());
        for input in inputs {
            if std::fs::canonicalize(input).is_ok_and(|i| i == log) {
                return Err(format!(
                    "--record {}: that is an input of this run ({}); it would be overwritten",
                    log.display(),
                    input.display()
                ));
            }
        }
    }
    match path {
        Some(path) => McapRecorder::create(path)
            .map(|r| Box::new(r) as Box<dyn Recorder>)
            .map_err(|e| format!("--record: {e}")),
        None => Ok(Box::new(NullRecorder)),
    }
}

/// Says where the finished run log is; a log that could not be finished is an error.
fn say_log(
    log: Result<imagine_tamp::record::RecordSummary, imagine_tamp::record::RecordError>,
    json: bool,
) -> Result<(), ExitCode> {
    match log {
        Ok(summary) => {
            if let Some(path) = &summary.path
                && !json
            {
                println!(
                    "run log: {} ({} messages, {} bytes)",
                    path.display(),
                    summary.total_messages(),
                    summary.bytes
                );
            }
            Ok(())
        }
        Err(e) => {
            eprintln!("error: run log: {e}");
            Err(ExitCode::from(EXIT_FAILED))
        }
    }
}

/// Solves the config's own problem file with the TAMP engine.
fn run_tamp(args: &SolveArgs, config: &RunConfig, path: &Path) -> anyhow::Result<ExitCode> {
    let bad = |message: String| {
        eprintln!("error: {message}");
        Ok(ExitCode::from(EXIT_BAD_INPUT))
    };
    if args.semantic.is_some() {
        return bad("--semantic: a task.problem run has no semantic scorer".into());
    }
    let resolver = stream_resolver(config);
    let setup = match TampSetup::from_config(config, resolver.as_ref()) {
        Ok(s) => s,
        Err(e) => return bad(e.to_string()),
    };
    let mut exec = match imagine_tamp::runner::setup::executor_for(
        &setup.scene,
        None,
        &config.planner,
        &config.executor,
    ) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_FAILED));
        }
    };
    if !args.json {
        println!(
            "solving {} ({}) with {} (seed {}) on the {}",
            display(path),
            setup.problem_path.display(),
            config.planner.method.name(),
            config.planner.seed,
            exec.name()
        );
    }
    let mut recorder = match open_log(args.record.as_deref(), config) {
        Ok(r) => r,
        Err(e) => return bad(e),
    };
    let mut stdout = Stdout;
    let mut silent = Silent;
    let narrator: &mut dyn Narrator = if args.json { &mut silent } else { &mut stdout };
    let outcome =
        imagine_tamp::tamp::solve_recorded(&setup, exec.as_mut(), narrator, recorder.as_mut());
    // The log is closed whatever happened, so a failed run can be looked at too.
    let log = recorder.finish();
    let record = match outcome {
        Ok(r) => r,
        Err(TampError::BadInput(e)) => return bad(e),
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_FAILED));
        }
    };
    if let Err(code) = say_log(log, args.json) {
        return Ok(code);
    }
    report(
        args.json,
        &record,
        (record.success, &record.ended),
        tamp_summary,
    )
}

/// Prints `record` as JSON or through `summary`, and the exit code its verdict gives.
fn report<R: serde::Serialize>(
    json: bool,
    record: &R,
    (success, ended): (bool, &str),
    summary: fn(&R),
) -> anyhow::Result<ExitCode> {
    // A lost robot link is an error as well as an outcome: say it where errors go.
    if ended.starts_with(imagine_tamp::tamp::LINK_LOST) {
        eprintln!("error: {ended}");
    }
    if json {
        println!("{}", serde_json::to_string_pretty(record)?);
    } else {
        summary(record);
    }
    // Interrupted: the shell's convention, 128 + the signal (130 for SIGINT, 143 for SIGTERM).
    if let Some(signal) = imagine_tamp::tamp::interrupt::requested() {
        return Ok(ExitCode::from(
            u8::try_from(128 + signal.clamp(1, 127)).unwrap_or(EXIT_FAILED),
        ));
    }
    Ok(ExitCode::from(if success { EXIT_OK } else { EXIT_FAILED }))
}

/// SIGINT and SIGTERM ask the run to stop ([`imagine_tamp::tamp::interrupt`]): the loop ends
/// at its next check and the records and run log are finished; a second signal ends the
/// program at once.
#[cfg(unix)]
fn stop_on_signals() {
    extern "C" fn on_signal(signal: libc::c_int) {
        if imagine_tamp::tamp::interrupt::requested().is_some() {
            // SAFETY: `_exit` is async-signal-safe; the user asked twice.
            unsafe { libc::_exit(128 + signal) };
        }
        imagine_tamp::tamp::interrupt::request(signal);
    }
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only performs an atomic store (or `_exit`), both
    // async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

#[cfg(not(unix))]
fn stop_on_signals() {}

fn tamp_summary(r: &TampRecord) {
    println!(
        "{}: {} after {} replans; {} actions executed; {} skeletons tried; {:.2} s (planning {:.2} s, execution {:.2} s)",
        if r.success { "success" } else { "failure" },
        r.ended,
        r.replans,
        r.plan.len(),
        r.skeletons_tried,
        r.times.total_s,
        r.times.instantiation_s
            + r.times.grounding_s
            + r.times.search_s
            + r.times.pricing_s
            + r.times.refinement_s,
        r.times.execution_s
    );
    for g in &r.goal_atoms {
        println!(
            "  goal {} is {} on the final state",
            g.atom,
            if g.holds { "true" } else { "false" }
        );
    }
    if !r.stream_plan.is_empty() {
        println!("stream plan:");
        for s in &r.stream_plan {
            println!(
                "  {} = {}({}) ({})",
                s.output,
                s.stream,
                s.inputs.join(", "),
                s.kind
            );
        }
    }
    if !r.success {
        for s in r
            .streams
            .iter()
            .filter(|s| r.streams_never_succeeded.contains(&s.name))
        {
            println!(
                "stream {} never produced ({} calls){}",
                s.name,
                s.stats.calls,
                s.first_errors
                    .first()
                    .map_or_else(String::new, |e| format!(": {e}"))
            );
        }
    }
}

fn display(path: &Path) -> String {
    path.display().to_string()
}

fn summary(r: &TrialRecord) {
    println!(
        "{}: {} after {} replans; {} occluders moved; trajectory {:.2} m; decisions {:.1} ms total (median {:.1} ms); refinement {:.2} s",
        if r.success { "success" } else { "failure" },
        r.ended,
        r.replans,
        r.occluders_removed,
        r.trajectory_length_m,
        r.decision_time_s * 1e3,
        r.median_decision_time_s * 1e3,
        r.refinement_time_s
    );
    if !r.success && !r.streams_never_succeeded.is_empty() {
        println!(
            "streams that never succeeded: {}",
            r.streams_never_succeeded.join(", ")
        );
    }
}
