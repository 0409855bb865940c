//! The `none` scorer: no semantic guidance (geometry alone shapes the belief).

use super::error::BeliefError;
use super::semantic_answer::SemanticAnswer;
use super::semantic_scorer::{SemanticQuery, SemanticScorer};

/// Always abstains, so the belief is shaped by observations only.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoSemantics;

impl SemanticScorer for NoSemantics {
    fn name(&self) -> String {
        "none".into()
    }

    fn score(&mut self, _query: &SemanticQuery) -> Result<SemanticAnswer, BeliefError> {
        Ok(SemanticAnswer::abstain("semantic guidance is off"))
    }
}
