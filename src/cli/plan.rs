//! `imagine-tamp plan DOMAIN PROBLEM [--streams FILE] [-k K] [--json]`: grounds the task and
//! prints the K cheapest distinct loop-free plans (one optimal plan by default).
//!
//! Exit status: 0 when at least one plan is printed; 1 when no plan exists (with an
//! explanation on stderr) or the search budget ran out before a plan was found; 2 when an
//! input cannot be read, is malformed or cannot be grounded.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use imagine_tamp::config::MAX_TIME_LIMIT_S;
use imagine_tamp::pddl::ast::{Domain, Problem};
use imagine_tamp::pddl::{
    Diagnostic, Severity, SourceFile, check_problem, declare_implicit_predicates, lower_domain,
    lower_problem, lower_stream, read_source,
};
use imagine_tamp::search::{
    HeuristicChoice, LimitReached, SearchConfig, SearchLimits, SearchResult, SearchStatus, search,
};
use imagine_tamp::task::optimistic::{
    OptimisticError, OptimisticOptions, OptimisticProblem, idle_streams, instantiate,
};
use imagine_tamp::task::validate::format_cost;
use imagine_tamp::task::{
    GroundError, GroundLimits, GroundTask, explain_unsolvable, ground_within,
};
use imagine_tamp::task::{Plan, PlanStep, StreamPlanEntry, stream_plan};
use serde_json::{Value, json};

use super::{EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK};

/// Arguments of `plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// The domain file.
    domain: PathBuf,
    /// The problem file.
    problem: PathBuf,
    /// A PDDLStream stream file: stream outputs become optimistic placeholder objects
    /// (`#g0`, `#q1`, ...).
    #[arg(long, value_name = "FILE")]
    streams: Option<PathBuf>,
    /// Number of distinct loop-free plans, cheapest first.
    #[arg(short = 'k', long = "k", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    k: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Stop after storing this many distinct states.
    #[arg(long, value_name = "N")]
    max_states: Option<usize>,
    /// Stop after this many seconds, counting reading, stream instantiation, grounding and
    /// the search.
    #[arg(long, value_name = "S")]
    time_limit: Option<f64>,
    /// Memory budget in MiB for grounding and for the search, each by its own count of what
    /// it holds (defaults: 1024 for grounding, 8192 for the search).
    #[arg(long, value_name = "MIB", value_parser = clap::value_parser!(u64).range(1..=1 << 24))]
    memory_limit: Option<u64>,
    /// Heuristic: auto (A* under LM-cut raced against blind A*, and against h_max A* where the task has conditional effects or axioms; the first to finish wins), lmcut, hmax, blind.
    #[arg(long, default_value = "auto", value_parser = HeuristicChoice::NAMES)]
    heuristic: String,
}

/// The grounded task and what is needed to explain a failure.
struct Loaded {
    domain: Domain,
    problem: Problem,
    task: GroundTask,
    idle_streams: Vec<String>,
    ground_time: Duration,
    /// With `--streams`: the optimistic problem the task was ground from (its
    /// placeholders and assumed tests make each plan's stream plan).
    optimistic: Option<OptimisticProblem>,
}

impl Loaded {
    /// The stream plan of `plan` (empty without `--streams`).
    fn stream_plan(&self, plan: &imagine_tamp::search::Plan) -> Vec<StreamPlanEntry> {
        let Some(optimistic) = &self.optimistic else {
            return Vec::new();
        };
        let steps = plan
            .actions
            .iter()
            .filter_map(|&a| self.task.actions.get(a.index()))
            .map(|a| PlanStep::new(a.schema.clone(), a.args.clone()))
            .collect();
        // A plan of the ground task applies to the problem it was ground from; were it not
        // to, the plan is still printed, without its stream plan.
        stream_plan(&self.domain, optimistic, &Plan::from_steps(steps)).unwrap_or_default()
    }
}

/// Runs `plan`.
pub fn run(args: PlanArgs) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    let time_limit = match args.time_limit {
        None => None,
        Some(s) if s.is_finite() && (0.0..=MAX_TIME_LIMIT_S).contains(&s) => {
            Some(Duration::from_secs_f64(s))
        }
        Some(s) => {
            eprintln!(
                "error: --time-limit must be a number of seconds in [0, {MAX_TIME_LIMIT_S}], got {s}"
            );
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    // The limit covers reading, instantiation and grounding as well as the search.
    let deadline = time_limit.map(|t| start + t);
    let loaded = match load(&args, deadline) {
        Ok(l) => l,
        Err(failures) => {
            let timed_out = failures
                .iter()
                .any(|f| matches!(f, LoadFailure::TimeLimit(_)));
            super::print_diagnostics(failures);
            return Ok(ExitCode::from(if timed_out {
                EXIT_FAILED
            } else {
                EXIT_BAD_INPUT
            }));
        }
    };
    let heuristic = HeuristicChoice::parse(&args.heuristic).unwrap_or_default();
    let config = SearchConfig {
        k: usize::try_from(args.k).unwrap_or(usize::MAX),
        limits: SearchLimits {
            max_states: args.max_states,
            time_limit: time_limit.map(|t| t.saturating_sub(start.elapsed())),
            max_memory: args
                .memory_limit
                .map_or(SearchLimits::default().max_memory, |m| {
                    Some(mib_to_bytes(m))
                }),
            ..SearchLimits::default()
        },
        heuristic,
        ..SearchConfig::default()
    };
    let result = search(&loaded.task, &config)?;
    let total = start.elapsed();
    let explanation = match result.status {
        SearchStatus::NoPlan => Some(
            explain_unsolvable(&loaded.domain, &loaded.problem, &loaded.task)
                .with_states_exhausted(result.stats.states)
                .with_empty_streams(loaded.idle_streams.clone())
                .to_string(),
        ),
        _ => None,
    };
    // The search got what the earlier phases left of the limit: name the user's figure.
    let cut_reason = |why: LimitReached| match (why, args.time_limit) {
        (LimitReached::Time(_), Some(limit)) => {
            format!("--time-limit ({limit:.3} s) was reached during the search")
        }
        (why, _) => why.to_string(),
    };
    let cut_message = match result.status {
        SearchStatus::Cut(why) if result.plans.is_empty() => Some(format!(
            "search cut before any plan was found: {why}; a plan may still exist \
             (raise --max-states or --time-limit)",
            why = cut_reason(why)
        )),
        SearchStatus::Cut(why) => Some(format!(
            "search cut after {} of {} plans: {why}; the plans shown are the cheapest ones",
            result.plans.len(),
            args.k,
            why = cut_reason(why)
        )),
        _ => None,
    };
    if args.json {
        let mut out = json_report(&loaded, &result, total);
        if let (Some(e), Some(obj)) = (&explanation, out.as_object_mut()) {
            obj.insert("explanation".into(), Value::String(e.clone()));
        }
        if let (Some(m), Some(obj)) = (&cut_message, out.as_object_mut()) {
            obj.insert("message".into(), Value::String(m.clone()));
        }
        emit(&format!("{out}\n"))?;
    } else {
        emit(&text_report(&loaded, &result, total))?;
    }
    if let Some(e) = &explanation {
        eprintln!("no plan exists.\n{e}");
    }
    if let Some(m) = &cut_message {
        eprintln!("warning: {m}");
    }
    Ok(ExitCode::from(if result.plans.is_empty() {
        EXIT_FAILED
    } else {
        EXIT_OK
    }))
}

fn mib_to_bytes(mib: u64) -> usize {
    usize::try_from(mib.saturating_mul(1024 * 1024)).unwrap_or(usize::MAX)
}

/// Writes `text` to stdout; a closed pipe (`| head`) is not an error.
fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

fn text_report(loaded: &Loaded, result: &SearchResult, total: Duration) -> String {
    use std::fmt::Write;
    let task = &loaded.task;
    let mut out = String::new();
    for (i, plan) in result.plans.iter().enumerate() {
        let _ = writeln!(
            out,
            "; plan {}: cost {}, length {}",
            i + 1,
            format_cost(plan.cost),
            plan.len()
        );
        for a in plan.pddl(task) {
            let _ = writeln!(out, "{a}");
        }
        if loaded.optimistic.is_some() {
            let entries = loaded.stream_plan(plan);
            let tests = entries.iter().filter(|e| e.is_test()).count();
            let samplers = entries.len() - tests;
            let _ = writeln!(
                out,
                "; stream plan: {samplers} sampler instance{}, {tests} test{} assumed true",
                if samplers == 1 { "" } else { "s" },
                if tests == 1 { "" } else { "s" },
            );
            for e in &entries {
                let _ = writeln!(out, ";   {e}");
            }
        }
    }
    let s = &result.stats;
    let _ = writeln!(
        out,
        "; status: {}; ground actions {}, expanded {}, generated {}, states {}, heuristic {}, \
         ground {:.3} s, search {:.3} s, total {:.3} s",
        result.status,
        s.ground_actions,
        s.expanded,
        s.generated,
        s.states,
        s.heuristic.map_or("none", |h| h.name()),
        loaded.ground_time.as_secs_f64(),
        s.time.as_secs_f64(),
        total.as_secs_f64()
    );
    out
}

/// A cost as a JSON integer when it is a whole number.
fn cost_value(cost: f64) -> Value {
    if cost.fract() == 0.0 && cost.abs() < 9.0e15 {
        json!(cost as i64)
    } else {
        json!(cost)
    }
}

fn json_report(loaded: &Loaded, result: &SearchResult, total: Duration) -> Value {
    let plans: Vec<Value> = result
        .plans
        .iter()
        .map(|p| {
            let mut plan = json!({
                "cost": cost_value(p.cost),
                "length": p.len(),
                "actions": p.pddl(&loaded.task),
            });
            if loaded.optimistic.is_some()
                && let Some(obj) = plan.as_object_mut()
            {
                obj.insert("stream_plan".into(), json!(loaded.stream_plan(p)));
            }
            plan
        })
        .collect();
    let s = &result.stats;
    let status = match result.status {
        SearchStatus::Found => "found",
        SearchStatus::AllPlansFound => "all_plans_found",
        SearchStatus::NoPlan => "no_plan",
        SearchStatus::Cut(_) => "cut",
    };
    json!({
        "plans": plans,
        "status": status,
        "stats": {
            "ground_actions": s.ground_actions,
            "expanded": s.expanded,
            "generated": s.generated,
            "reopened": s.reopened,
            "states": s.states,
            "prefixes": s.prefixes,
            "rounds": s.rounds,
            "heuristic": s.heuristic.map(|h| h.name()),
            "initial_h": if s.initial_h.is_finite() { cost_value(s.initial_h) } else { Value::Null },
            "ground_time_s": loaded.ground_time.as_secs_f64(),
            "search_time_s": s.time.as_secs_f64(),
            "time_s": total.as_secs_f64(),
        },
    })
}

/// What a failed load prints: diagnostics, or a plain message for unreadable files.
enum LoadFailure {
    Diagnostic(Diagnostic),
    Message(String),
    /// The time limit passed before the task was ground (not the input's fault).
    TimeLimit(String),
}

impl std::fmt::Display for LoadFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadFailure::Diagnostic(d) => write!(f, "{d}"),
            LoadFailure::TimeLimit(m) => write!(f, "{m}"),
            LoadFailure::Message(m) => write!(f, "error: {m}"),
        }
    }
}

/// Reads, lowers and grounds the inputs; warnings are printed, errors returned.
fn load(args: &PlanArgs, deadline: Option<Instant>) -> Result<Loaded, Vec<LoadFailure>> {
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
    let (mut domain, dwarn) = lower_domain(&dfile).map_err(|d| errors(d.0))?;
    warn(&dwarn);
    let (mut problem, pwarn) = lower_problem(&pfile).map_err(|d| errors(d.0))?;
    warn(&pwarn);
    let streams = match &args.streams {
        Some(path) => {
            let (streams, swarn) = lower_stream(&read(path)?).map_err(|d| errors(d.0))?;
            warn(&swarn);
            let iwarn = declare_implicit_predicates(&mut domain, &[&streams], Some(&problem))
                .map_err(|d| errors(d.0))?;
            warn(&iwarn);
            Some(streams)
        }
        None => None,
    };
    let cwarn = check_problem(&domain, &problem).map_err(|d| errors(d.0))?;
    warn(&cwarn);
    if deadline.is_some_and(|d| Instant::now() >= d) {
        return Err(vec![LoadFailure::TimeLimit(format!(
            "error: --time-limit ({:.3} s) was reached while reading the files",
            args.time_limit.unwrap_or_default()
        ))]);
    }
    let mut idle = Vec::new();
    let mut kept = None;
    if let Some(streams) = &streams {
        let options = OptimisticOptions {
            deadline,
            ..OptimisticOptions::default()
        };
        let optimistic = instantiate(&domain, &problem, streams, &options).map_err(|e| {
            vec![match e {
                OptimisticError::TimeLimit { instances } => LoadFailure::TimeLimit(format!(
                    "error: --time-limit ({:.3} s) was reached during optimistic stream \
                     instantiation, after {instances} stream instances",
                    args.time_limit.unwrap_or_default()
                )),
                e => LoadFailure::Message(e.to_string()),
            }]
        })?;
        if optimistic.truncated {
            eprintln!(
                "warning: optimistic stream instantiation stopped at {} instances; \
                 plans needing more are not considered",
                optimistic.instances
            );
        }
        idle = idle_streams(&optimistic);
        problem = optimistic.problem.clone();
        kept = Some(optimistic);
    }
    let t = Instant::now();
    let defaults = GroundLimits::default();
    let limits = GroundLimits {
        deadline,
        memory_bytes: args
            .memory_limit
            .map_or(defaults.memory_bytes, mib_to_bytes),
        ..defaults
    };
    let task = ground_within(&domain, &problem, &limits).map_err(|e| {
        vec![match e {
            GroundError::TimeLimit { .. } => LoadFailure::TimeLimit(format!(
                "error: --time-limit ({:.3} s) was reached while grounding, after {:.3} s of it",
                args.time_limit.unwrap_or_default(),
                t.elapsed().as_secs_f64()
            )),
            e => LoadFailure::Diagnostic(e.to_diagnostic()),
        }]
    })?;
    Ok(Loaded {
        domain,
        problem,
        task,
        idle_streams: idle,
        ground_time: t.elapsed(),
        optimistic: kept,
    })
}
