//! `imagine-tamp streams [--config FILE] [--json]`: every declared stream, what it is bound
//! to, and its inputs and outputs.

use std::path::PathBuf;
use std::process::ExitCode;

use imagine_tamp::config::{ConfigOverride, RunConfig, TaskFiles};
use imagine_tamp::streams::StreamSet;
use serde_json::json;

use super::{EXIT_BAD_INPUT, EXIT_OK, default_config, stream_resolver};

/// Arguments of `streams`.
#[derive(Debug, clap::Args)]
pub struct StreamsArgs {
    /// Run config (default: the shipped problems/object-search/shelf.toml).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override a config value, e.g. `--set streams.sample-grasp=builtin:sample-grasp`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `streams`.
pub fn run(args: StreamsArgs) -> anyhow::Result<ExitCode> {
    let mut overrides = Vec::new();
    for text in &args.set {
        match ConfigOverride::parse(text) {
            Some(o) => overrides.push(o),
            None => {
                eprintln!("error: --set expects KEY=VALUE, got `{text}`");
                return Ok(ExitCode::from(EXIT_BAD_INPUT));
            }
        }
    }
    let path = args.config.unwrap_or_else(default_config);
    let config = match RunConfig::load(&path, &overrides) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    let files = match TaskFiles::load(&config.domain, &config.streams) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{e}");
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    let resolver = stream_resolver(&config);
    let set = match StreamSet::bind_files(&files.streams, &config.bindings, resolver.as_ref()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    if args.json {
        let streams: Vec<_> = set
            .iter()
            .map(|(_, b)| {
                json!({
                    "name": b.declaration.name,
                    "kind": b.implementation.kind().name(),
                    "binding": b.binding.to_string(),
                    "inputs": b.declaration.inputs,
                    "outputs": b.declaration.outputs,
                    "fluents": b.declaration.fluents,
                    "declared_at": b.declaration.location.describe(),
                    "description": b.implementation.description(),
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({ "config": path.display().to_string(), "streams": streams })
            )?
        );
    } else {
        println!(
            "streams of {} ({}):",
            config.domain.display(),
            path.display()
        );
        for (_, b) in set.iter() {
            let d = &b.declaration;
            let outputs = if d.outputs.is_empty() {
                String::new()
            } else {
                format!(" -> ({})", d.outputs.join(" "))
            };
            println!(
                "  {:<20} {:<8} ({}){}  = {}",
                d.name,
                b.implementation.kind().name(),
                d.inputs.join(" "),
                outputs,
                b.binding
            );
            if !b.implementation.description().is_empty() {
                println!("  {:<20} {}", "", b.implementation.description());
            }
        }
    }
    Ok(ExitCode::from(EXIT_OK))
}
