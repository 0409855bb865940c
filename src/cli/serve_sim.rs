//! `imagine-tamp serve-sim [--listen 127.0.0.1:PORT] [SCENE | CONFIG | DIR]`: the simulator
//! served behind the robot protocol (`docs/protocol.md`), so `solve --executor hardware`
//! can be run end to end over a real socket.

use std::net::{SocketAddr, TcpListener, ToSocketAddrs};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use imagine_tamp::config::{ConfigOverride, RunConfig};
use imagine_tamp::exec::hardware::{RobotServer, ServerOptions};
use imagine_tamp::exec::{SimConfig, SimExecutor};
use imagine_tamp::geometry::Scene;
use imagine_tamp::runner::setup::simulator_for_config;

use super::{EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, default_config};

/// Arguments of `serve-sim`.
#[derive(Debug, clap::Args)]
pub struct ServeSimArgs {
    /// A scene file, a run config, or a folder written by `generate`. Default: the shipped
    /// shelf, problems/object-search/shelf.toml.
    input: Option<PathBuf>,
    /// Address to listen on; port 0 picks a free port (the bound address is printed).
    #[arg(long, value_name = "HOST:PORT", default_value = "127.0.0.1:7878")]
    listen: String,
    /// Shared token clients must present; required to listen on a non-loopback address.
    #[arg(long, value_name = "TOKEN")]
    token: Option<String>,
    /// Seed of the simulator (a config's planner.seed otherwise), as `solve --seed`.
    #[arg(long, value_parser = super::parse_seed)]
    seed: Option<u64>,
    /// Override a config value, e.g. `--set executor.sim.image_size=128`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Take SCALE seconds per second of trajectory before answering (1: real time).
    #[arg(long, value_name = "SCALE")]
    pace: Option<f64>,
    /// Exit once the first client disconnects.
    #[arg(long)]
    once: bool,
    /// Close a session that sends no whole frame for this long, seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    idle_timeout: f64,
    /// Refuse trajectories longer than this, seconds of robot time.
    #[arg(long, value_name = "SECONDS", default_value_t = 600.0)]
    max_trajectory: f64,
}

/// The simulator `input` describes.
fn simulator(args: &ServeSimArgs) -> Result<SimExecutor, String> {
    let input = args.input.clone().unwrap_or_else(default_config);
    let path = if input.is_dir() {
        input.join("config.toml")
    } else {
        input
    };
    let text = imagine_tamp::bounded_read::read_bounded_string(
        &path,
        imagine_tamp::bounded_read::MAX_TEXT_BYTES,
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
    // A scene file has [[object]] tables; a run config has a [task] table.
    let is_config = text
        .parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("task"));
    if !is_config {
        if !args.set.is_empty() {
            return Err("--set applies to a run config, not a scene file".into());
        }
        let scene = Scene::load(&path).map_err(|e| e.to_string())?;
        let config = SimConfig {
            seed: args.seed.unwrap_or(0),
            ..SimConfig::default()
        };
        return SimExecutor::panda(scene, config).map_err(|e| e.to_string());
    }
    let mut overrides = Vec::new();
    for text in &args.set {
        overrides.push(
            ConfigOverride::parse(text)
                .ok_or_else(|| format!("--set expects KEY=VALUE, got `{text}`"))?,
        );
    }
    if let Some(seed) = args.seed {
        overrides.push(ConfigOverride {
            key: "planner.seed".into(),
            value: seed.to_string(),
        });
    }
    let config = RunConfig::load(&path, &overrides).map_err(|e| e.to_string())?;
    simulator_for_config(&config).map_err(|e| e.to_string())
}

/// The address to bind; a non-loopback one needs a token.
fn listen_address(args: &ServeSimArgs) -> Result<SocketAddr, String> {
    let address = args
        .listen
        .to_socket_addrs()
        .map_err(|e| format!("--listen {}: {e}", args.listen))?
        .next()
        .ok_or_else(|| format!("--listen {}: no address", args.listen))?;
    if !address.ip().is_loopback() && args.token.is_none() {
        return Err(format!(
            "--listen {address} is not a loopback address: anyone who can reach it could move the robot; pass --token"
        ));
    }
    Ok(address)
}

/// Runs `serve-sim`.
pub fn run(args: ServeSimArgs) -> anyhow::Result<ExitCode> {
    let bad = |message: String| {
        eprintln!("error: {message}");
        Ok(ExitCode::from(EXIT_BAD_INPUT))
    };
    if let Some(p) = args.pace
        && !(p.is_finite() && p >= 0.0)
    {
        return bad(format!("--pace must be a finite number ≥ 0, got {p}"));
    }
    let limit = imagine_tamp::config::MAX_TIME_LIMIT_S;
    let idle_timeout = match Some(args.idle_timeout)
        .filter(|t| t.is_finite() && *t > 0.0 && *t <= limit)
        .and_then(|t| Duration::try_from_secs_f64(t).ok())
    {
        Some(t) => t,
        None => {
            return bad(format!(
                "--idle-timeout must be a number of seconds in (0, {limit}], got {}",
                args.idle_timeout
            ));
        }
    };
    if !(args.max_trajectory.is_finite() && args.max_trajectory > 0.0) {
        return bad(format!(
            "--max-trajectory must be a positive number of seconds, got {}",
            args.max_trajectory
        ));
    }
    let address = match listen_address(&args) {
        Ok(a) => a,
        Err(e) => return bad(e),
    };
    let mut exec = match simulator(&args) {
        Ok(e) => e,
        Err(e) => return bad(e),
    };
    let listener = match TcpListener::bind(address) {
        Ok(l) => l,
        Err(e) => return bad(format!("cannot listen on {address}: {e}")),
    };
    let bound = listener.local_addr()?;
    // The first line, for scripts and tests that started it on port 0.
    println!("listening on {bound}");
    let joint_names = exec
        .model()
        .active_joint_names()
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    let options = ServerOptions {
        token: args.token.clone(),
        pace: args.pace.filter(|p| *p > 0.0),
        idle_timeout,
        max_trajectory_s: args.max_trajectory,
        ..ServerOptions::default()
    };
    let mut server = RobotServer::new(&mut exec, joint_names, options);
    let mut log = |line: &str| println!("{line}");
    match server.serve(&listener, args.once, &mut log) {
        Ok(()) => Ok(ExitCode::from(EXIT_OK)),
        Err(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(EXIT_FAILED))
        }
    }
}
