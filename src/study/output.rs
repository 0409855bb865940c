//! Writing a study's outputs — `results.csv`, `results.json`, `table.md` and, for the
//! sweeps, SVG plots — and reading `results.json` back (for `bench merge`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::StudyError;
use super::outcome::TrialOutcome;
use super::plan::{StudyKind, StudyPlan};
use super::plot::{Chart, Series};
use super::run::{RunTime, StudyResults};
use super::summary::{VariantSummary, method_short};
use super::table::{render, summaries};

/// The `format` tag of results.json.
pub const RESULTS_FORMAT: &str = "imagine-tamp-study/1";
/// File names in an output folder.
pub const RESULTS_JSON: &str = "results.json";
/// The per-trial CSV.
pub const RESULTS_CSV: &str = "results.csv";
/// The Markdown table.
pub const TABLE_MD: &str = "table.md";

/// The columns of results.csv, in order.
pub const CSV_COLUMNS: [&str; 35] = [
    "trial",
    "scene",
    "level",
    "scenario",
    "occluders",
    "seed",
    "variant",
    "method",
    "lambda_vis",
    "semantic",
    "success",
    "detected",
    "replans",
    "replans_to_detection",
    "removals_to_detection",
    "needs_removal",
    "occluders_removed",
    "trajectory_length_m",
    "decision_time_s",
    "mean_decision_time_s",
    "iterations",
    "cluster_correct",
    "first_ghost_correct",
    "wall_s",
    "setup_s",
    "decision_s",
    "refinement_s",
    "execution_s",
    "capture_s",
    "queries_s",
    "other_s",
    "ended",
    "error",
    "generate",
    "solve",
];

#[derive(Serialize)]
struct JsonOut<'a> {
    format: &'static str,
    study: &'static str,
    plan: &'a StudyPlan,
    runs: &'a [RunTime],
    summary: Vec<VariantSummary>,
    outcomes: &'a [TrialOutcome],
}

#[derive(Deserialize)]
struct JsonIn {
    format: String,
    plan: StudyPlan,
    runs: Vec<RunTime>,
    outcomes: Vec<TrialOutcome>,
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// results.csv: a header of [`CSV_COLUMNS`] and one line per trial.
pub fn csv(results: &StudyResults) -> String {
    let mut out = CSV_COLUMNS.join(",");
    out.push('\n');
    for o in &results.outcomes {
        let t = &o.timing;
        let fields = [
            o.trial.to_string(),
            o.scene.to_string(),
            o.level.to_string(),
            o.scenario.clone(),
            o.occluders.to_string(),
            o.seed.to_string(),
            o.variant.clone(),
            o.method.clone(),
            opt(o.lambda_vis),
            o.semantic.clone(),
            o.success.to_string(),
            o.detected.to_string(),
            o.replans.to_string(),
            opt(o.replans_to_detection),
            opt(o.removals_to_detection),
            opt(o.needs_removal),
            o.occluders_removed.to_string(),
            format!("{:.6}", o.trajectory_length_m),
            format!("{:.6}", o.decision_time_s),
            format!("{:.6}", o.mean_decision_time_s),
            o.iterations.to_string(),
            opt(o.cluster_correct),
            opt(o.first_ghost_correct),
            format!("{:.4}", t.wall_s),
            format!("{:.4}", t.setup_s),
            format!("{:.4}", t.decision_s),
            format!("{:.4}", t.refinement_s),
            format!("{:.4}", t.execution_s),
            format!("{:.4}", t.capture_s),
            format!("{:.4}", t.queries_s),
            format!("{:.4}", t.other_s),
            o.ended.clone(),
            o.error.clone().unwrap_or_default(),
            o.generate.clone(),
            o.solve.clone(),
        ];
        let line: Vec<String> = fields.iter().map(|f| csv_field(f)).collect();
        let _ = writeln!(out, "{}", line.join(","));
    }
    out
}

/// results.json: the plan, the runs, the table's rows and every trial.
pub fn json(results: &StudyResults) -> Result<String, StudyError> {
    let doc = JsonOut {
        format: RESULTS_FORMAT,
        study: results.plan.spec.kind.name(),
        plan: &results.plan,
        runs: &results.runs,
        summary: summaries(results),
        outcomes: &results.outcomes,
    };
    serde_json::to_string_pretty(&doc).map_err(|e| StudyError::io("results.json", e))
}

/// Reads a results.json written by [`write_outputs`].
pub fn read_results(path: &Path) -> Result<StudyResults, StudyError> {
    let text = std::fs::read_to_string(path).map_err(|e| StudyError::io(path, e))?;
    let doc: JsonIn = serde_json::from_str(&text).map_err(|e| StudyError::BadResults {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if doc.format != RESULTS_FORMAT {
        return Err(StudyError::BadResults {
            path: path.to_path_buf(),
            message: format!("format `{}`, expected `{RESULTS_FORMAT}`", doc.format),
        });
    }
    Ok(StudyResults {
        plan: doc.plan,
        outcomes: doc.outcomes,
        runs: doc.runs,
    })
}

/// The sweeps' charts: (file name, chart).
pub fn charts(results: &StudyResults) -> Vec<(&'static str, Chart)> {
    let plan = &results.plan;
    let rows = summaries(results);
    let chart = |title: &str, x: &str, y: &str, series: Vec<Series>, range| Chart {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        series,
        y_range: range,
    };
    type Metric = fn(&VariantSummary) -> Option<f64>;
    // (file, title, y label, value, fixed y range)
    type MetricRow = (
        &'static str,
        &'static str,
        &'static str,
        Metric,
        Option<(f64, f64)>,
    );
    let metrics: [MetricRow; 4] = [
        (
            "success.svg",
            "Success",
            "success %",
            |r| Some(100.0 * r.success.rate),
            Some((0.0, 100.0)),
        ),
        (
            "trajectory.svg",
            "Trajectory length",
            "metres",
            |r| r.trajectory_length_m,
            None,
        ),
        ("replans.svg", "Replans", "replans", |r| r.replans, None),
        (
            "occluders.svg",
            "Occluders removed",
            "occluders",
            |r| r.occluders_removed,
            None,
        ),
    ];
    match plan.spec.kind {
        StudyKind::OccluderSweep => metrics
            .iter()
            .map(|(file, title, y, f, range)| {
                let series = plan
                    .variants
                    .iter()
                    .map(|v| Series {
                        name: method_short(v.method).into(),
                        points: rows
                            .iter()
                            .filter(|r| r.variant == v.key)
                            .filter_map(|r| {
                                let n = *plan.spec.occluder_levels.get(r.level)? as f64;
                                Some((n, f(r)?))
                            })
                            .collect(),
                    })
                    .collect();
                (
                    *file,
                    chart(
                        &format!("{title} vs occluders"),
                        "occluders placed",
                        y,
                        series,
                        *range,
                    ),
                )
            })
            .collect(),
        StudyKind::VisWeightSweep => metrics
            .iter()
            .map(|(file, title, y, f, range)| {
                let series = plan
                    .spec
                    .methods
                    .iter()
                    .map(|&m| Series {
                        name: method_short(m).into(),
                        points: plan
                            .variants
                            .iter()
                            .zip(&rows)
                            .filter(|(v, _)| v.method == m)
                            .filter_map(|(v, r)| Some((v.lambda_vis?, f(r)?)))
                            .collect(),
                    })
                    .collect();
                (
                    *file,
                    chart(&format!("{title} vs λ_vis"), "λ_vis", y, series, *range),
                )
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// Writes results.csv, results.json, table.md and the sweeps' plots into `dir` (created
/// when missing). Returns the written paths.
pub fn write_outputs(results: &StudyResults, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    std::fs::create_dir_all(dir).map_err(|e| StudyError::io(dir, e))?;
    let mut files = vec![
        (RESULTS_CSV.to_string(), csv(results)),
        (RESULTS_JSON.to_string(), json(results)?),
        (TABLE_MD.to_string(), render(results)),
    ];
    for (name, chart) in charts(results) {
        files.push((name.to_string(), chart.to_svg()));
    }
    let mut written = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| StudyError::io(&path, e))?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    }
}
