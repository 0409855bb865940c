//! `imagine-tamp validate DOMAIN PROBLEM PLANFILE`: checks a sequential plan against the
//! lifted semantics of the domain and problem.
//!
//! Prints `valid, cost C` and exits 0, or prints the first failure (which step, which
//! precondition literal, or which goal literals) and exits 1. Unreadable or malformed inputs
//! print diagnostics to stderr and exit 2.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use imagine_tamp::pddl::ast::{Domain, Problem};
use imagine_tamp::pddl::{
    Diagnostic, Severity, SourceFile, check_problem, lower_domain, lower_problem, read_source,
};
use imagine_tamp::task::{Plan, parse_plan, validate};

use super::{EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK};

/// Arguments of `validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// The domain file.
    domain: PathBuf,
    /// The problem file.
    problem: PathBuf,
    /// The plan: one `(action arg ...)` per line, `;` comments allowed (IPC format).
    plan: PathBuf,
}

/// Runs `validate`.
pub fn run(args: ValidateArgs) -> anyhow::Result<ExitCode> {
    let (domain, problem, plan) = match load(&args) {
        Ok(inputs) => inputs,
        Err(diagnostics) => {
            super::print_diagnostics(diagnostics);
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    let report = validate(&domain, &problem, &plan);
    println!("{report}");
    if let (Some(failure), Some(file)) = (report.failure(), &plan.file) {
        if let Some(step) = &failure.step {
            // Point at the failing line of the plan file as well.
            let d = Diagnostic::error(file, step.step.span, failure.reason.to_string());
            eprintln!("{d}");
        }
    }
    Ok(ExitCode::from(if report.is_valid() {
        EXIT_OK
    } else {
        EXIT_FAILED
    }))
}

/// What a failed load prints: diagnostics, or a plain message for unreadable files.
enum LoadFailure {
    Diagnostic(Diagnostic),
    Message(String),
}

impl std::fmt::Display for LoadFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadFailure::Diagnostic(d) => write!(f, "{d}"),
            LoadFailure::Message(m) => write!(f, "error: {m}"),
        }
    }
}

/// Reads and lowers the three inputs; warnings are printed, errors returned.
fn load(args: &ValidateArgs) -> Result<(Domain, Problem, Plan), Vec<LoadFailure>> {
    let read = |path: &Path| -> Result<Arc<SourceFile>, Vec<LoadFailure>> {
        read_source(path).map_err(|e| vec![LoadFailure::Message(e.to_string())])
    };
    let errors = |ds: Vec<Diagnostic>| -> Vec<LoadFailure> {
        ds.into_iter().map(LoadFailure::Diagnostic).collect()
    };
    let warn = |ds: &[Diagnostic]| {
        super::print_diagnostics(ds.iter().filter(|d| d.severity == Severity::Warning));
    };
    let dfile = read(&args.domain)?;
    let pfile = read(&args.problem)?;
    let plan_file = read(&args.plan)?;
    let (domain, dwarn) = lower_domain(&dfile).map_err(|d| errors(d.0))?;
    warn(&dwarn);
    let (problem, pwarn) = lower_problem(&pfile).map_err(|d| errors(d.0))?;
    warn(&pwarn);
    let cwarn = check_problem(&domain, &problem).map_err(|d| errors(d.0))?;
    warn(&cwarn);
    let plan =
        parse_plan(&plan_file).map_err(|e| vec![LoadFailure::Diagnostic(e.to_diagnostic())])?;
    Ok((domain, problem, plan))
}
