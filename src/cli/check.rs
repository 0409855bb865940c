//! `imagine-tamp check FILE...`: reads domain, problem and stream files (told apart by their
//! content), checks each, and checks problems and stream files against their domain.
//!
//! Diagnostics go to stderr, one summary line per file to stdout. Exit status 0 when no
//! file has an error (warnings allowed), 2 otherwise.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use imagine_tamp::pddl::ast::{Domain, Problem, StreamFile};
use imagine_tamp::pddl::{
    Diagnostic, Diagnostics, FileKind, Severity, SourceFile, check_problem,
    check_streams_with_problem, declare_implicit_predicates, detect_kind, lower_domain,
    lower_problem, lower_stream, read_source,
};

use super::{EXIT_BAD_INPUT, EXIT_OK};

/// Arguments of `check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// PDDL files: domains, problems and stream files, in any mix and order.
    #[arg(required = true, value_name = "FILE")]
    files: Vec<PathBuf>,
}

/// What became of one file.
enum Lowered {
    Unreadable(String),
    Malformed(Vec<Diagnostic>),
    Domain(Box<Domain>, Vec<Diagnostic>),
    Problem(Box<Problem>, Vec<Diagnostic>),
    Stream(Box<StreamFile>, Vec<Diagnostic>),
}

/// The outcome printed for one file.
struct Report {
    path: String,
    diagnostics: Vec<Diagnostic>,
    /// `None` for a file that could not even be lowered; else the summary's parenthesis.
    summary: Result<String, String>,
}

/// Runs `check`.
pub fn run(args: CheckArgs) -> anyhow::Result<ExitCode> {
    let mut lowered: Vec<(String, Lowered)> = args
        .files
        .iter()
        .map(|path| (path.display().to_string(), lower_file(path)))
        .collect();
    let mut implicit = declare_implicit(&mut lowered);
    let domains = domains_of(&lowered);
    let domain_files = lowered
        .iter()
        .filter(|(_, l)| matches!(l, Lowered::Domain(..)))
        .count();
    let problems: Vec<&Problem> = lowered
        .iter()
        .filter_map(|(_, l)| match l {
            Lowered::Problem(p, _) => Some(p.as_ref()),
            _ => None,
        })
        .collect();
    let mut failed = false;
    for (index, (path, file)) in lowered.iter().enumerate() {
        let mut report = report(path, file, &domains, domain_files, &problems);
        if let Some(result) = implicit.remove(&index) {
            match result {
                Ok(warnings) => {
                    if let Ok(summary) = &report.summary {
                        report.summary = Ok(with_warnings(summary.clone(), &warnings));
                    }
                    report.diagnostics.splice(0..0, warnings);
                }
                Err(errors) => {
                    let mut diagnostics = errors.0;
                    diagnostics.extend(report.diagnostics);
                    report = failure(diagnostics, path);
                }
            }
        }
        super::print_diagnostics(&report.diagnostics);
        match &report.summary {
            Ok(summary) => println!("ok    {} ({summary})", report.path),
            Err(summary) => {
                failed = true;
                println!("error {} ({summary})", report.path);
            }
        }
    }
    Ok(ExitCode::from(if failed {
        EXIT_BAD_INPUT
    } else {
        EXIT_OK
    }))
}

/// PDDLStream's implicit predicates: each domain that stream files are bound to declares
/// what those files and its problem use but it does not. The result (warnings or errors) is
/// keyed by the index of the first stream file bound to the domain, whose report shows it.
fn declare_implicit(
    lowered: &mut [(String, Lowered)],
) -> HashMap<usize, Result<Vec<Diagnostic>, Diagnostics>> {
    let domain_files = lowered
        .iter()
        .filter(|(_, l)| matches!(l, Lowered::Domain(..)))
        .count();
    let mut results = HashMap::new();
    let domain_indices: Vec<usize> = (0..lowered.len())
        .filter(|&i| matches!(lowered[i].1, Lowered::Domain(..)))
        .collect();
    for di in domain_indices {
        let (streams, first_stream, problem) = {
            let Lowered::Domain(domain, _) = &lowered[di].1 else {
                continue;
            };
            let all = domains_of(lowered);
            let bound_here = |name: &str| {
                find_domain(name, &all, domain_files)
                    .is_some_and(|(d, _)| std::ptr::eq(d, domain.as_ref()))
            };
            let mut streams: Vec<StreamFile> = Vec::new();
            let mut first_stream = None;
            let mut problem = None;
            for (i, (_, l)) in lowered.iter().enumerate() {
                match l {
                    Lowered::Stream(s, _) if bound_here(&s.name.text) => {
                        first_stream.get_or_insert(i);
                        streams.push(s.as_ref().clone());
                    }
                    Lowered::Problem(p, _)
                        if problem.is_none() && bound_here(&p.domain_name.text) =>
                    {
                        problem = Some(p.as_ref().clone());
                    }
                    _ => {}
                }
            }
            (streams, first_stream, problem)
        };
        let Some(first_stream) = first_stream else {
            continue;
        };
        if let Lowered::Domain(domain, _) = &mut lowered[di].1 {
            let refs: Vec<&StreamFile> = streams.iter().collect();
            results.insert(
                first_stream,
                declare_implicit_predicates(domain, &refs, problem.as_ref()),
            );
        }
    }
    results
}

fn lower_file(path: &std::path::Path) -> Lowered {
    let file: Arc<SourceFile> = match read_source(path) {
        Ok(f) => f,
        Err(e) => return Lowered::Unreadable(e.to_string()),
    };
    let kind = match detect_kind(&file) {
        Ok(k) => k,
        Err(d) => return Lowered::Malformed(vec![d]),
    };
    let fail = |e: Diagnostics| Lowered::Malformed(e.0);
    match kind {
        FileKind::Domain => match lower_domain(&file) {
            Ok((d, w)) => Lowered::Domain(Box::new(d), w),
            Err(e) => fail(e),
        },
        FileKind::Problem => match lower_problem(&file) {
            Ok((p, w)) => Lowered::Problem(Box::new(p), w),
            Err(e) => fail(e),
        },
        FileKind::Stream => match lower_stream(&file) {
            Ok((s, w)) => Lowered::Stream(Box::new(s), w),
            Err(e) => fail(e),
        },
    }
}

/// The domain a problem or stream file named `name` belongs to: the one with that name, or
/// the only domain given (with a note saying the names differ).
fn find_domain<'a>(
    name: &str,
    domains: &[&'a Domain],
    domain_files: usize,
) -> Option<(&'a Domain, bool)> {
    if let Some(d) = domains.iter().find(|d| d.name.text == name) {
        return Some((d, true));
    }
    match (domains, domain_files) {
        ([only], 1) => Some((only, false)),
        _ => None,
    }
}

fn count(diagnostics: &[Diagnostic], severity: Severity) -> usize {
    diagnostics
        .iter()
        .filter(|d| d.severity == severity)
        .count()
}

fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("1 {word}")
    } else {
        format!("{n} {word}s")
    }
}

fn with_warnings(summary: String, diagnostics: &[Diagnostic]) -> String {
    match count(diagnostics, Severity::Warning) {
        0 => summary,
        n => format!("{summary}; {}", plural(n, "warning")),
    }
}

fn failure(diagnostics: Vec<Diagnostic>, path: &str) -> Report {
    let errors = count(&diagnostics, Severity::Error);
    Report {
        path: path.to_string(),
        summary: Err(with_warnings(plural(errors, "error"), &diagnostics)),
        diagnostics,
    }
}

fn report(
    path: &str,
    file: &Lowered,
    domains: &[&Domain],
    domain_files: usize,
    problems: &[&Problem],
) -> Report {
    match file {
        Lowered::Unreadable(message) => Report {
            path: path.to_string(),
            diagnostics: Vec::new(),
            summary: Err(message.clone()),
        },
        Lowered::Malformed(diagnostics) => failure(diagnostics.clone(), path),
        Lowered::Domain(d, warnings) => {
            let mut summary = format!(
                "domain {}: {}, {}",
                d.name.text,
                plural(d.actions.len(), "action"),
                plural(d.predicates.len(), "predicate")
            );
            if !d.derived.is_empty() {
                summary.push_str(&format!(", {}", plural(d.derived.len(), "derived rule")));
            }
            Report {
                path: path.to_string(),
                summary: Ok(with_warnings(summary, warnings)),
                diagnostics: warnings.clone(),
            }
        }
        Lowered::Problem(p, warnings) => {
            let mut diagnostics = warnings.clone();
            let bound = match find_domain(&p.domain_name.text, domains, domain_files) {
                Some((domain, same_name)) => {
                    if !same_name {
                        diagnostics.push(Diagnostic::warning(
                            &p.file,
                            p.domain_name.span,
                            format!(
                                "no domain named `{}` was given; checking against the only domain, `{}`",
                                p.domain_name.text, domain.name.text
                            ),
                        ));
                    }
                    match check_problem(domain, p) {
                        Ok(w) => {
                            diagnostics.extend(w);
                            format!("for domain {}", domain.name.text)
                        }
                        Err(e) => {
                            diagnostics.extend(e.0);
                            return failure(diagnostics, path);
                        }
                    }
                }
                None => format!("domain {} not given: checked alone", p.domain_name.text),
            };
            let summary = format!(
                "problem {} {bound}: {}, {}",
                p.name.text,
                plural(p.objects.len(), "object"),
                plural(p.init.len() + p.init_values.len(), "initial fact")
            );
            Report {
                path: path.to_string(),
                summary: Ok(with_warnings(summary, &diagnostics)),
                diagnostics,
            }
        }
        Lowered::Stream(s, warnings) => {
            let mut diagnostics = warnings.clone();
            let bound = match find_domain(&s.name.text, domains, domain_files) {
                Some((domain, _)) => {
                    let problem = problems
                        .iter()
                        .find(|p| p.domain_name.text == domain.name.text)
                        .copied();
                    match check_streams_with_problem(domain, problem, s) {
                        Ok(w) => {
                            diagnostics.extend(w);
                            format!("for domain {}", domain.name.text)
                        }
                        Err(e) => {
                            diagnostics.extend(e.0);
                            return failure(diagnostics, path);
                        }
                    }
                }
                None => "no domain given: checked alone".to_string(),
            };
            let summary = format!(
                "stream {} {bound}: {}, {}, {}",
                s.name.text,
                plural(s.streams.len(), "stream"),
                plural(s.functions.len(), "function"),
                plural(s.predicates.len(), "test predicate")
            );
            Report {
                path: path.to_string(),
                summary: Ok(with_warnings(summary, &diagnostics)),
                diagnostics,
            }
        }
    }
}

/// The domains among the read files, in command-line order.
fn domains_of(lowered: &[(String, Lowered)]) -> Vec<&Domain> {
    lowered
        .iter()
        .filter_map(|(_, l)| match l {
            Lowered::Domain(d, _) => Some(d.as_ref()),
            _ => None,
        })
        .collect()
}
