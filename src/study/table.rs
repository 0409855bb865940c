//! The tables in the paper's layout, as Markdown: Table I (shelf / tabletop), II (occluder
//! sweep), III (visibility-weight sweep) and IV (semantic shaping).

use std::fmt::Write as _;

use super::plan::{StudyKind, StudyPlan};
use super::run::StudyResults;
use super::stats::PairedTest;
use super::summary::{VariantSummary, method_short, paired, paired_by, summarise, variant_label};

/// Every row of the study's table: one per variant (per level for the occluder sweep).
pub fn summaries(results: &StudyResults) -> Vec<VariantSummary> {
    let plan = &results.plan;
    let levels = level_count(plan);
    let mut rows = Vec::new();
    for level in 0..levels {
        for v in &plan.variants {
            let label = variant_label(plan.spec.kind, v, plan.spec.methods.len());
            rows.push(summarise(
                v,
                label,
                level,
                results
                    .outcomes
                    .iter()
                    .filter(|o| o.variant == v.key && o.level == level),
            ));
        }
    }
    rows
}

fn level_count(plan: &StudyPlan) -> usize {
    if plan.spec.kind == StudyKind::OccluderSweep {
        plan.spec.occluder_levels.len()
    } else {
        1
    }
}

fn fixed(value: Option<f64>, digits: usize) -> String {
    value.map_or_else(|| "--".into(), |v| format!("{v:.digits$}"))
}

fn percent(value: Option<f64>) -> String {
    value.map_or_else(|| "--".into(), |v| format!("{:.1}", 100.0 * v))
}

fn success_ci(s: &VariantSummary) -> String {
    format!(
        "{:.1} [{:.0},{:.0}]",
        100.0 * s.success.rate,
        100.0 * s.success.lower,
        100.0 * s.success.upper
    )
}

/// A p-value as the paper prints it (`0.500`, `0.0078`, `3.8e-6`), bold below 0.05.
pub fn format_p(p: f64) -> String {
    let text = if p >= 0.1 {
        format!("{p:.3}")
    } else if p >= 0.001 {
        format!("{p:.4}")
    } else {
        format!("{p:.1e}")
    };
    if p < 0.05 {
        format!("**{text}**")
    } else {
        text
    }
}

fn test_line(t: &PairedTest, first: &str, second: &str) -> String {
    format!(
        "{first} vs {second}: {} paired scenes, {} only {first}, {} only {second}, p = {}",
        t.pairs,
        t.only_first,
        t.only_second,
        format_p(t.p_value)
    )
}

/// The study's table in Markdown, with a caption line and the notes (paired tests,
/// errors, missing trials).
pub fn render(results: &StudyResults) -> String {
    let plan = &results.plan;
    let rows = summaries(results);
    let mut out = String::new();
    let _ = writeln!(out, "{}\n", caption(results));
    match plan.spec.kind {
        StudyKind::Shelf | StudyKind::Tabletop => table_one(&mut out, results, &rows),
        StudyKind::OccluderSweep => table_two(&mut out, results, &rows),
        StudyKind::VisWeightSweep => table_three(&mut out, &rows),
        StudyKind::Semantic => table_four(&mut out, &rows),
    }
    notes(&mut out, results, &rows);
    out
}

fn caption(results: &StudyResults) -> String {
    let spec = &results.plan.spec;
    let n = spec.trials;
    match spec.kind {
        StudyKind::Shelf => format!(
            "**Shelf (frontal-only viewpoints)** — n = {n} paired trials, 9–15 occluders, seed {}; 95 % Wilson interval in brackets; t = mean task-level decision time per decision.",
            spec.seed
        ),
        StudyKind::Tabletop => format!(
            "**Tabletop (hemispherical viewpoints)** — n = {n} paired trials, 9–15 occluders, seed {}; 95 % Wilson interval in brackets; t = mean task-level decision time per decision.",
            spec.seed
        ),
        StudyKind::OccluderSweep => format!(
            "**Shelf occluder-count sweep** — n = {n} paired trials per level, seed {}; p: exact two-sided McNemar on paired success.",
            spec.seed
        ),
        StudyKind::VisWeightSweep => format!(
            "**Visibility-weight sweep on the shelf** — n = {n} paired trials per weight (the shelf study's scenes for the same seed, {}), λ_effort = 1.0.",
            spec.seed
        ),
        StudyKind::Semantic => format!(
            "**Semantic belief shaping on cluster scenes** — n = {n} environments, seed {}; one all-cylinder, one all-cube and one all-pyramid cluster each.",
            spec.seed
        ),
    }
}

fn best<'a>(
    rows: impl Iterator<Item = &'a VariantSummary>,
    key: impl Fn(&VariantSummary) -> Option<f64>,
    max: bool,
) -> Option<f64> {
    rows.filter_map(key)
        .reduce(|a, b| if (b > a) == max { b } else { a })
}

fn bold_if(text: String, value: Option<f64>, best: Option<f64>) -> String {
    match (value, best) {
        (Some(v), Some(b)) if (v - b).abs() < 1e-9 => format!("**{text}**"),
        _ => text,
    }
}

fn table_one(out: &mut String, results: &StudyResults, rows: &[VariantSummary]) {
    let _ = writeln!(
        out,
        "| Method | Succ. % [95% CI] ↑ | Traj. Len. (m) | Replans ↓ | Occl. Rem. | t (s) ↓ |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    let best_success = best(rows.iter(), |r| Some(r.success.rate), true);
    let best_replans = best(rows.iter(), |r| r.replans, false);
    let best_t = best(
        rows.iter(),
        |r| r.decision_time_s.map(|t| (t * 1e3).round()),
        false,
    );
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} |",
            r.label,
            bold_if(success_ci(r), Some(r.success.rate), best_success),
            fixed(r.trajectory_length_m, 2),
            bold_if(fixed(r.replans, 2), r.replans, best_replans),
            fixed(r.occluders_removed, 2),
            bold_if(
                fixed(r.decision_time_s, 3),
                r.decision_time_s.map(|t| (t * 1e3).round()),
                best_t
            ),
        );
    }
    let variants = &results.plan.variants;
    if let Some(last) = variants.last() {
        let mut lines = Vec::new();
        for v in &variants[..variants.len() - 1] {
            let t = paired(&results.outcomes, &v.key, &last.key, None);
            lines.push(test_line(
                &t,
                method_short(v.method),
                method_short(last.method),
            ));
        }
        if !lines.is_empty() {
            let _ = writeln!(
                out,
                "\nPaired success (exact two-sided McNemar): {}.",
                lines.join("; ")
            );
        }
    }
}

fn table_two(out: &mut String, results: &StudyResults, rows: &[VariantSummary]) {
    let plan = &results.plan;
    let names: Vec<&str> = plan
        .variants
        .iter()
        .map(|v| method_short(v.method))
        .collect();
    let cols = |metric: &str| {
        names
            .iter()
            .map(|n| format!("{metric} {n}"))
            .collect::<Vec<_>>()
            .join(" | ")
    };
    let _ = writeln!(
        out,
        "| N_occ | {} | {} | {} | p |",
        cols("Succ. %"),
        cols("Traj. Len. (m)"),
        cols("Replans")
    );
    let _ = writeln!(out, "|---|{}---|", "---|".repeat(3 * names.len()));
    let first = plan.variants.first();
    let last = plan.variants.last();
    for (level, &n) in plan.spec.occluder_levels.iter().enumerate() {
        let at: Vec<&VariantSummary> = rows.iter().filter(|r| r.level == level).collect();
        let join = |f: &dyn Fn(&VariantSummary) -> String| {
            at.iter().map(|r| f(r)).collect::<Vec<_>>().join(" | ")
        };
        let p = match (first, last) {
            (Some(a), Some(b)) if a.key != b.key => {
                format_p(paired(&results.outcomes, &a.key, &b.key, Some(level)).p_value)
            }
            _ => "--".into(),
        };
        let _ = writeln!(
            out,
            "| {n} | {} | {} | {} | {p} |",
            join(&|r| format!("{:.1}", 100.0 * r.success.rate)),
            join(&|r| fixed(r.trajectory_length_m, 2)),
            join(&|r| fixed(r.replans, 2)),
        );
    }
    if let (Some(a), Some(b)) = (first, last)
        && a.key != b.key
    {
        let mut lines = Vec::new();
        for (level, &n) in plan.spec.occluder_levels.iter().enumerate() {
            let t = paired(&results.outcomes, &a.key, &b.key, Some(level));
            lines.push(format!(
                "{n} occluders: {}",
                test_line(&t, method_short(a.method), method_short(b.method))
            ));
        }
        let _ = writeln!(out, "\nDiscordant pairs: {}.", lines.join("; "));
    }
}

fn table_three(out: &mut String, rows: &[VariantSummary]) {
    let _ = writeln!(
        out,
        "| λ_vis | Succ. % | Traj. (m) ↓ | Replans ↓ | Occl. Rem. ↓ |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    let rounded = |v: Option<f64>| v.map(|x| (x * 100.0).round());
    let bt = best(rows.iter(), |r| rounded(r.trajectory_length_m), false);
    let br = best(rows.iter(), |r| rounded(r.replans), false);
    let bo = best(rows.iter(), |r| rounded(r.occluders_removed), false);
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {:.1} | {} | {} | {} |",
            r.label,
            100.0 * r.success.rate,
            bold_if(
                fixed(r.trajectory_length_m, 2),
                rounded(r.trajectory_length_m),
                bt
            ),
            bold_if(fixed(r.replans, 2), rounded(r.replans), br),
            bold_if(
                fixed(r.occluders_removed, 2),
                rounded(r.occluders_removed),
                bo
            ),
        );
    }
}

fn table_four(out: &mut String, rows: &[VariantSummary]) {
    let _ = writeln!(
        out,
        "| Method | Succ. % ↑ | Cluster acc. % ↑ | 1st-Ghost acc. % ↑ | Replans ↓ | Occl. Rem. ↓ |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {:.1} | {} | {} | {} | {} |",
            r.label,
            100.0 * r.success.rate,
            percent(r.cluster_accuracy),
            percent(r.first_ghost_accuracy),
            fixed(r.replans, 2),
            fixed(r.occluders_removed, 2),
        );
    }
}

fn notes(out: &mut String, results: &StudyResults, rows: &[VariantSummary]) {
    // Success above is the trial record's (the target grasped where the goal asks); the
    // paper counts a trial as a success once the target is detected.
    let detected: Vec<String> = rows
        .iter()
        .map(|r| {
            let level = level_name(results, r);
            format!(
                "{}{level} {:.1} % [{:.0},{:.0}]{}",
                r.label,
                100.0 * r.detected.rate,
                100.0 * r.detected.lower,
                100.0 * r.detected.upper,
                r.replans_to_detection
                    .map(|m| format!(" after {m:.2} replans"))
                    .unwrap_or_default()
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "\nTarget detected within the budget (the paper's success criterion; success above requires the grasp), with the mean replans to detection over the trials that detected it: {}.",
        detected.join("; ")
    );
    let hidden: Vec<String> = rows
        .iter()
        .filter(|r| r.hidden_scenes > 0)
        .map(|r| {
            format!(
                "{}{} {} of {} detected ({:.0} %), {} after moving an occluder first",
                r.label,
                level_name(results, r),
                r.hidden_detected,
                r.hidden_scenes,
                100.0 * r.hidden_detected as f64 / r.hidden_scenes as f64,
                r.hidden_removed_first
            )
        })
        .collect();
    if !hidden.is_empty() {
        let _ = writeln!(
            out,
            "\nOn the scenes where no candidate view (nor the first look) shows the target before an occluder is moved, by ground truth at generation: {}.",
            hidden.join("; ")
        );
    }
    // The paper's p-values are on detection: the same test on it, first vs last variant.
    let plan = &results.plan;
    if let (Some(a), Some(b)) = (plan.variants.first(), plan.variants.last())
        && a.key != b.key
        && matches!(
            plan.spec.kind,
            StudyKind::Shelf | StudyKind::Tabletop | StudyKind::OccluderSweep
        )
    {
        let levels: Vec<Option<usize>> = if plan.spec.kind == StudyKind::OccluderSweep {
            (0..plan.spec.occluder_levels.len()).map(Some).collect()
        } else {
            vec![None]
        };
        let tests: Vec<String> = levels
            .into_iter()
            .map(|level| {
                let t = paired_by(&results.outcomes, &a.key, &b.key, level, |o| o.detected);
                let at = level
                    .and_then(|l| plan.spec.occluder_levels.get(l))
                    .map(|n| format!("{n} occluders: "))
                    .unwrap_or_default();
                format!(
                    "{at}{}",
                    test_line(&t, method_short(a.method), method_short(b.method))
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "Paired detection (exact two-sided McNemar): {}.",
            tests.join("; ")
        );
    }
    let errors: usize = rows.iter().map(|r| r.errors).sum();
    if errors > 0 {
        let first = results
            .outcomes
            .iter()
            .find_map(|o| o.error.as_deref())
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "\n{errors} trial(s) stopped with an error and count as failures (first: {first})."
        );
        let ran: Vec<String> = rows
            .iter()
            .map(|r| {
                let ran = r.trials - r.errors;
                let level = level_name(results, r);
                format!(
                    "{}{level} {}/{ran} ({:.1} %)",
                    r.label,
                    r.success.successes,
                    100.0 * r.success.successes as f64 / ran.max(1) as f64
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "Success among the trials that ran: {}.",
            ran.join("; ")
        );
    }
    let expected = results.expected_trials();
    if results.outcomes.len() < expected {
        let _ = writeln!(
            out,
            "\nIncomplete: {} of {expected} trials (a shard's results are missing).",
            results.outcomes.len()
        );
    }
}

/// ` (N occluders)` for a row of the occluder sweep, else nothing.
fn level_name(results: &StudyResults, row: &VariantSummary) -> String {
    match results.plan.spec.kind {
        StudyKind::OccluderSweep => results
            .plan
            .spec
            .occluder_levels
            .get(row.level)
            .map(|n| format!(" ({n} occluders)"))
            .unwrap_or_default(),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_values_print_as_in_the_paper() {
        assert_eq!(format_p(0.5), "0.500");
        assert_eq!(format_p(0.453125), "0.453");
        assert_eq!(format_p(0.0078125), "**0.0078**");
        assert_eq!(format_p(0.001953125), "**0.0020**");
        assert_eq!(format_p(3.814697e-6), "**3.8e-6**");
        assert_eq!(format_p(1.0), "1.000");
    }
}
