//! `bench merge`: combining the outputs of `--shard I/N` runs of one study into the
//! study's results, as if it had run in one go.

use std::collections::BTreeSet;

use super::error::StudyError;
use super::run::StudyResults;

/// Merges shard results of the same study (same plan). Trials must not overlap; missing
/// ones are allowed (the table says the study is incomplete).
pub fn merge(parts: Vec<StudyResults>) -> Result<StudyResults, StudyError> {
    let mut parts = parts.into_iter();
    let mut merged = parts
        .next()
        .ok_or_else(|| StudyError::Merge("no results given".into()))?;
    let mut seen: BTreeSet<usize> = merged.outcomes.iter().map(|o| o.trial).collect();
    for part in parts {
        if part.plan != merged.plan {
            return Err(StudyError::Merge(format!(
                "the results are of different studies ({} seed {} with {} trials vs {} seed {} with {} trials, or other options differ)",
                merged.plan.spec.kind,
                merged.plan.spec.seed,
                merged.plan.spec.trials,
                part.plan.spec.kind,
                part.plan.spec.seed,
                part.plan.spec.trials
            )));
        }
        for o in &part.outcomes {
            if !seen.insert(o.trial) {
                return Err(StudyError::Merge(format!(
                    "trial {} (scene {}, {}) appears in more than one shard",
                    o.trial, o.scene, o.variant
                )));
            }
        }
        merged.outcomes.extend(part.outcomes);
        merged.runs.extend(part.runs);
    }
    merged.outcomes.sort_by_key(|o| o.trial);
    merged.runs.sort_by_key(|r| r.shard.index);
    Ok(merged)
}
