//! Aggregating trials into a table row: one summary per variant (and level), with paired
//! tests between variants on the same scenes.

use serde::{Deserialize, Serialize};

use crate::config::Method;

use super::outcome::TrialOutcome;
use super::plan::{StudyKind, Variant};
use super::stats::{PairedTest, Proportion, Z_95, mean, wilson};

/// One row's numbers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantSummary {
    /// The variant's key.
    pub variant: String,
    /// The row label in the paper's words.
    pub label: String,
    /// The level index (occluder sweep), else 0.
    pub level: usize,
    /// Trials present.
    pub trials: usize,
    /// Trials stopped by an error (counted as failures).
    pub errors: usize,
    /// Success with its 95 % Wilson interval (errors count as failures).
    pub success: Proportion,
    /// Target detected within the budget (the paper's success criterion), with its
    /// interval.
    pub detected: Proportion,
    /// Mean trajectory length of the trials that ran, metres.
    pub trajectory_length_m: Option<f64>,
    /// Mean replans.
    pub replans: Option<f64>,
    /// Mean replans to detection, over the trials that detected the target.
    pub replans_to_detection: Option<f64>,
    /// Trials on scenes where no view shows the target before a removal (ground truth at
    /// generation).
    #[serde(default)]
    pub hidden_scenes: usize,
    /// Those that detected the target.
    #[serde(default)]
    pub hidden_detected: usize,
    /// Those that detected it after moving at least one occluder first.
    #[serde(default)]
    pub hidden_removed_first: usize,
    /// Mean occluders removed.
    pub occluders_removed: Option<f64>,
    /// Mean per-decision task-level decision time, seconds.
    pub decision_time_s: Option<f64>,
    /// Share of trials whose scorer named the true cluster (semantic variants).
    pub cluster_accuracy: Option<f64>,
    /// Share of trials whose first ghost lay in the true cluster (cluster scenes).
    pub first_ghost_accuracy: Option<f64>,
}

/// The paper's name of a method.
pub fn method_label(method: Method) -> &'static str {
    match method {
        Method::Uc => "Unit-Cost",
        Method::Effort => "Effort-Only",
        Method::Mc => "Motion-Cost",
    }
}

/// The short name of a method (`UC`, `Effort`, `MC`).
pub fn method_short(method: Method) -> &'static str {
    match method {
        Method::Uc => "UC",
        Method::Effort => "Effort",
        Method::Mc => "MC",
    }
}

/// The row label of `variant` in `kind`'s table.
pub fn variant_label(kind: StudyKind, variant: &Variant, methods: usize) -> String {
    match kind {
        StudyKind::VisWeightSweep => {
            let w = variant.lambda_vis.unwrap_or_default();
            let mut label = format!("{w:.1}");
            if w == 0.0 {
                label.push_str(" (Effort-Only)");
            } else if w == 2.5 {
                label.push_str(" (default)");
            }
            if methods > 1 {
                label = format!("{} {label}", method_short(variant.method));
            }
            label
        }
        StudyKind::Semantic => match &variant.scorer {
            None => format!("{} (no VLM)", method_short(variant.method)),
            Some(s) => format!("{} + {}", method_short(variant.method), s.name()),
        },
        _ => method_label(variant.method).into(),
    }
}

/// The summary of `outcomes` (one variant's trials, any order).
pub fn summarise<'a>(
    variant: &Variant,
    label: String,
    level: usize,
    outcomes: impl IntoIterator<Item = &'a TrialOutcome>,
) -> VariantSummary {
    let trials: Vec<&TrialOutcome> = outcomes.into_iter().collect();
    let ran: Vec<&&TrialOutcome> = trials.iter().filter(|o| o.ran()).collect();
    let hidden: Vec<&&TrialOutcome> = trials
        .iter()
        .filter(|o| o.needs_removal == Some(true))
        .collect();
    let share = |f: &dyn Fn(&TrialOutcome) -> Option<bool>| {
        let values: Vec<bool> = trials.iter().filter_map(|o| f(o)).collect();
        (!values.is_empty())
            .then(|| values.iter().filter(|&&b| b).count() as f64 / values.len() as f64)
    };
    VariantSummary {
        variant: variant.key.clone(),
        label,
        level,
        trials: trials.len(),
        errors: trials.len() - ran.len(),
        success: wilson(
            trials.iter().filter(|o| o.success).count(),
            trials.len(),
            Z_95,
        ),
        detected: wilson(
            trials.iter().filter(|o| o.detected).count(),
            trials.len(),
            Z_95,
        ),
        trajectory_length_m: mean(ran.iter().map(|o| o.trajectory_length_m)),
        replans: mean(ran.iter().map(|o| o.replans as f64)),
        replans_to_detection: mean(
            ran.iter()
                .filter_map(|o| o.replans_to_detection.map(|r| r as f64)),
        ),
        hidden_scenes: hidden.len(),
        hidden_detected: hidden.iter().filter(|o| o.detected).count(),
        hidden_removed_first: hidden
            .iter()
            .filter(|o| o.detected && o.removals_to_detection.is_some_and(|r| r > 0))
            .count(),
        occluders_removed: mean(ran.iter().map(|o| o.occluders_removed as f64)),
        decision_time_s: mean(ran.iter().map(|o| o.mean_decision_time_s)),
        cluster_accuracy: share(&|o| o.cluster_correct),
        first_ghost_accuracy: share(&|o| o.first_ghost_correct),
    }
}

/// The paired test of two variants' successes on the scenes both ran.
pub fn paired(
    outcomes: &[TrialOutcome],
    first: &str,
    second: &str,
    level: Option<usize>,
) -> PairedTest {
    paired_by(outcomes, first, second, level, |o| o.success)
}

/// The paired test of two variants on the outcome `pass` (e.g. detection) on the scenes
/// both ran.
pub fn paired_by(
    outcomes: &[TrialOutcome],
    first: &str,
    second: &str,
    level: Option<usize>,
    pass: impl Fn(&TrialOutcome) -> bool,
) -> PairedTest {
    let of = |key: &str| {
        outcomes
            .iter()
            .filter(|o| o.variant == key && level.is_none_or(|l| o.level == l))
            .map(|o| (o.scene, pass(o)))
            .collect::<std::collections::BTreeMap<usize, bool>>()
    };
    let a = of(first);
    let b = of(second);
    PairedTest::of(
        a.iter()
            .filter_map(|(scene, &sa)| b.get(scene).map(|&sb| (sa, sb))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::outcome::TrialTiming;

    pub(crate) fn outcome(scene: usize, variant: &str, success: bool) -> TrialOutcome {
        TrialOutcome {
            trial: scene,
            scene,
            level: 0,
            scenario: "shelf".into(),
            occluders: 9,
            seed: scene as u64,
            variant: variant.into(),
            method: variant.into(),
            lambda_vis: None,
            semantic: "none".into(),
            success,
            detected: success,
            replans: if success { 2 } else { 20 },
            replans_to_detection: success.then_some(1),
            removals_to_detection: success.then_some(1),
            needs_removal: None,
            occluders_removed: 1,
            trajectory_length_m: 1.5,
            decision_time_s: 1.0,
            mean_decision_time_s: 0.1,
            iterations: 3,
            ended: String::new(),
            error: None,
            cluster_correct: None,
            first_ghost_correct: None,
            timing: TrialTiming::default(),
            generate: String::new(),
            solve: String::new(),
        }
    }

    #[test]
    fn summaries_count_errors_as_failures_and_skip_them_in_means() {
        let v = Variant {
            key: "mc".into(),
            method: Method::Mc,
            lambda_vis: None,
            scorer: None,
        };
        let mut failed = outcome(2, "mc", false);
        failed.error = Some("boom".into());
        failed.replans = 0;
        let all = [outcome(0, "mc", true), outcome(1, "mc", false), failed];
        let s = summarise(&v, "Motion-Cost".into(), 0, &all);
        assert_eq!((s.trials, s.errors, s.success.successes), (3, 1, 1));
        assert_eq!(s.replans, Some(11.0));
        assert_eq!(s.cluster_accuracy, None);
    }

    #[test]
    fn paired_tests_match_scenes() {
        let mut all = Vec::new();
        for scene in 0..19 {
            all.push(outcome(scene, "uc", false));
            all.push(outcome(scene, "mc", true));
        }
        all.push(outcome(30, "mc", true)); // unpaired: ignored
        let t = paired(&all, "uc", "mc", None);
        assert_eq!((t.pairs, t.only_first, t.only_second), (19, 0, 19));
        assert!((t.p_value - 3.814_697e-6).abs() < 1e-11);
    }
}
