//! `imagine-tamp generate shelf|tabletop|clusters --occluders N --seed S --out DIR`: writes a
//! seeded scene with a hidden target, its run config, the domain and stream files and the
//! ground truth into DIR (see `imagine_tamp::scenario`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, ValueEnum};

use imagine_tamp::scenario::{ScenarioError, ScenarioKind, ScenarioSpec, generate};

use super::{EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK};

/// The scene family on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum KindArg {
    /// One shelf tier seen only from the front (frontal-grid viewpoints).
    Shelf,
    /// The same grocery clutter on an open table (hemisphere viewpoints).
    Tabletop,
    /// Three clusters of cylinders, cubes and pyramids; the target hides in one (H3).
    Clusters,
}

impl From<KindArg> for ScenarioKind {
    fn from(kind: KindArg) -> Self {
        match kind {
            KindArg::Shelf => ScenarioKind::Shelf,
            KindArg::Tabletop => ScenarioKind::Tabletop,
            KindArg::Clusters => ScenarioKind::Clusters,
        }
    }
}

/// Arguments of `generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Scene family.
    #[arg(value_enum)]
    kind: KindArg,
    /// Occluders to place: 5–15 for shelf and tabletop, 6–15 for clusters (default 10; 9 for
    /// clusters).
    #[arg(long, value_name = "N")]
    occluders: Option<usize>,
    /// Seed of every random choice: the same seed writes the same files.
    #[arg(long, value_name = "S", default_value_t = 0)]
    seed: u64,
    /// Output folder (created if missing; must be empty unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Overwrite the generated files in a non-empty output folder.
    #[arg(long)]
    force: bool,
}

/// Runs `generate`.
pub fn run(args: GenerateArgs) -> anyhow::Result<ExitCode> {
    let kind = ScenarioKind::from(args.kind);
    let occluders = args.occluders.unwrap_or(kind.default_occluders());
    let spec = match ScenarioSpec::new(kind, occluders, args.seed) {
        Ok(spec) => spec,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    // Refuse a non-empty folder before spending time on generation.
    if args.out.is_dir() && !args.force {
        let non_empty = std::fs::read_dir(&args.out)
            .with_context(|| format!("cannot read {}", args.out.display()))?
            .next()
            .is_some();
        if non_empty {
            eprintln!(
                "error: {}",
                ScenarioError::OutputNotEmpty {
                    path: args.out.clone()
                }
            );
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    }
    let scenario = match generate(&spec) {
        Ok(s) => s,
        Err(e @ ScenarioError::Exhausted { .. }) => {
            eprintln!("error: {e}; try another --seed or fewer --occluders");
            return Ok(ExitCode::from(EXIT_FAILED));
        }
        Err(e) => return Err(e.into()),
    };
    let written = match scenario.write_to(&args.out, args.force) {
        Ok(w) => w,
        Err(
            e @ (ScenarioError::OutputNotEmpty { .. } | ScenarioError::OutputNotAFolder { .. }),
        ) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
        Err(e) => return Err(e.into()),
    };
    let truth = &scenario.truth;
    println!(
        "{} scene, seed {}, {} occluders: target `{}` hidden from the initial view (mostly by `{}`){}",
        kind,
        spec.seed,
        spec.occluders,
        truth.target,
        truth.hiding_occluder,
        truth
            .true_cluster
            .as_deref()
            .map(|c| format!(", in the {c} cluster"))
            .unwrap_or_default()
    );
    for path in &written {
        println!("  wrote {}", path.display());
    }
    println!("solve it with: imagine-tamp solve {}", args.out.display());
    Ok(ExitCode::from(EXIT_OK))
}
