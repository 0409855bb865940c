//! `imagine-tamp generate shelf|tabletop|clusters --occluders N --seed S --out DIR`: writes a
//! seeded scene with a hidden target, its run config, the domain and stream files and the
//! ground truth into DIR (see `imagine_tamp::scenario`).
//!
//! `imagine-tamp generate rearrange --objects N --obstructions M --seed S --out DIR`: writes a
//! seeded TAMP rearrangement (N objects into their own goal regions, M of them filled by a
//! blocker to set aside first): scene, problem, run config, domain and stream files
//! (see `imagine_tamp::scenario::rearrange`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, ValueEnum};

use imagine_tamp::scenario::{
    RearrangeSpec, ScenarioError, ScenarioKind, ScenarioSpec, generate, generate_rearrangement,
};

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
    /// A TAMP problem: cubes and cans into their own goal regions, some regions blocked.
    Rearrange,
}

impl KindArg {
    /// The object-search family, `None` for `rearrange`.
    fn scenario(self) -> Option<ScenarioKind> {
        match self {
            KindArg::Shelf => Some(ScenarioKind::Shelf),
            KindArg::Tabletop => Some(ScenarioKind::Tabletop),
            KindArg::Clusters => Some(ScenarioKind::Clusters),
            KindArg::Rearrange => None,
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
    /// rearrange: objects to put into their own goal regions, 1–8 (default 3).
    #[arg(long, value_name = "N")]
    objects: Option<usize>,
    /// rearrange: goal regions filled by a blocker to set aside first, 0 to --objects
    /// (default 1).
    #[arg(long, value_name = "M")]
    obstructions: Option<usize>,
    /// Seed of every random choice: the same seed writes the same files.
    #[arg(long, value_name = "S", default_value_t = 0, value_parser = super::parse_seed)]
    seed: u64,
    /// Output folder (created if missing; must be empty unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Overwrite the generated files in a non-empty output folder.
    #[arg(long)]
    force: bool,
}

/// Prints `message` as an error and returns the bad-input exit code.
fn bad_input(message: impl std::fmt::Display) -> anyhow::Result<ExitCode> {
    eprintln!("error: {message}");
    Ok(ExitCode::from(EXIT_BAD_INPUT))
}

/// Whether `out` is a folder holding something (refused without --force).
fn occupied(out: &std::path::Path) -> anyhow::Result<bool> {
    if !out.is_dir() {
        return Ok(false);
    }
    Ok(std::fs::read_dir(out)
        .with_context(|| format!("cannot read {}", out.display()))?
        .next()
        .is_some())
}

/// Runs `generate`.
pub fn run(args: GenerateArgs) -> anyhow::Result<ExitCode> {
    let Some(kind) = args.kind.scenario() else {
        return rearrange(&args);
    };
    if args.objects.is_some() || args.obstructions.is_some() {
        return bad_input(format!(
            "--objects and --obstructions describe rearrange scenes; {kind} scenes take --occluders"
        ));
    }
    let occluders = args.occluders.unwrap_or(kind.default_occluders());
    let spec = match ScenarioSpec::new(kind, occluders, args.seed) {
        Ok(spec) => spec,
        Err(e) => return bad_input(e),
    };
    // Refuse a non-empty folder before spending time on generation.
    if occupied(&args.out)? && !args.force {
        return bad_input(ScenarioError::OutputNotEmpty {
            path: args.out.clone(),
        });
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
        ) => return bad_input(e),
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

/// `generate rearrange`.
fn rearrange(args: &GenerateArgs) -> anyhow::Result<ExitCode> {
    if args.occluders.is_some() {
        return bad_input(
            "--occluders describes object-search scenes; rearrange scenes take --objects and --obstructions",
        );
    }
    let spec = match RearrangeSpec::new(
        args.objects.unwrap_or(3),
        args.obstructions.unwrap_or(1),
        args.seed,
    ) {
        Ok(spec) => spec,
        Err(e) => return bad_input(e),
    };
    if occupied(&args.out)? && !args.force {
        return bad_input(ScenarioError::OutputNotEmpty {
            path: args.out.clone(),
        });
    }
    let generated = match generate_rearrangement(&spec) {
        Ok(g) => g,
        Err(e @ ScenarioError::RearrangeExhausted { .. }) => {
            eprintln!("error: {e}; try another --seed");
            return Ok(ExitCode::from(EXIT_FAILED));
        }
        Err(e) => return Err(e.into()),
    };
    let written = match generated.write_to(&args.out, args.force) {
        Ok(w) => w,
        Err(
            e @ (ScenarioError::OutputNotEmpty { .. } | ScenarioError::OutputNotAFolder { .. }),
        ) => return bad_input(e),
        Err(e) => return Err(e.into()),
    };
    let blocked: Vec<String> = generated
        .blockers
        .iter()
        .map(|b| format!("{} fills {}", b.name, b.region))
        .collect();
    println!(
        "rearrange scene, seed {}: {} objects into their goal regions{}",
        spec.seed,
        spec.objects,
        if blocked.is_empty() {
            String::new()
        } else {
            format!(" ({})", blocked.join(", "))
        }
    );
    for path in &written {
        println!("  wrote {}", path.display());
    }
    println!("solve it with: imagine-tamp solve {}", args.out.display());
    Ok(ExitCode::from(EXIT_OK))
}
