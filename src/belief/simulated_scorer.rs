//! The `simulated` scorer: a stand-in for a VLM of known accuracy.
//!
//! It is given the ground truth (the occluder that really hides the target, or the cluster
//! that really holds it) and answers it with probability `accuracy`, else picks uniformly
//! among the wrong options. It thus simulates a VLM whose top answer is right with that
//! accuracy — it does not look at the image — and makes semantic-guidance studies
//! reproducible (seeded) without a model.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::error::BeliefError;
use super::semantic_answer::SemanticAnswer;
use super::semantic_scorer::{SemanticQuery, SemanticScorer};
use super::weights::check_probability;

/// What the simulated VLM knows to be true.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SimulatedTruth {
    /// The name of the occluder that hides the target (ranked answers).
    Occluder(String),
    /// The name of the cluster that holds the target (cluster answers; the query must offer
    /// clusters).
    Cluster(String),
}

/// A seeded simulation of a VLM that answers correctly with probability `accuracy`.
#[derive(Clone, Debug)]
pub struct SimulatedScorer {
    truth: SimulatedTruth,
    accuracy: f64,
    ranked_length: usize,
    rng: ChaCha8Rng,
}

impl SimulatedScorer {
    /// A scorer knowing `truth`, right with probability `accuracy ∈ [0, 1]`, seeded.
    pub fn new(truth: SimulatedTruth, accuracy: f64, seed: u64) -> Result<Self, BeliefError> {
        check_probability("accuracy", accuracy)?;
        Ok(Self {
            truth,
            accuracy,
            ranked_length: 1,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// Ranked answers list `length ≥ 1` objects: the pick first, then other visible
    /// candidates in random order (default 1: only the pick).
    pub fn with_ranked_length(mut self, length: usize) -> Self {
        self.ranked_length = length.max(1);
        self
    }

    /// The configured accuracy.
    pub fn accuracy(&self) -> f64 {
        self.accuracy
    }

    /// The ground truth.
    pub fn truth(&self) -> &SimulatedTruth {
        &self.truth
    }

    /// Picks the true option with probability `accuracy` when it is available, else a
    /// uniformly random wrong one; the truth when there is no wrong option.
    fn pick<'a>(&mut self, truth: Option<&'a str>, wrong: &[&'a str]) -> Option<&'a str> {
        let correct = self.rng.random::<f64>() < self.accuracy;
        match (truth, correct, wrong.is_empty()) {
            (Some(t), true, _) | (Some(t), false, true) => Some(t),
            (_, _, false) => wrong.get(self.rng.random_range(0..wrong.len())).copied(),
            (None, _, true) => None,
        }
    }
}

impl SemanticScorer for SimulatedScorer {
    fn name(&self) -> String {
        format!("simulated:{}", self.accuracy)
    }

    fn score(&mut self, query: &SemanticQuery) -> Result<SemanticAnswer, BeliefError> {
        match self.truth.clone() {
            SimulatedTruth::Occluder(true_name) => {
                let names: Vec<&str> = query.candidates.iter().map(|c| c.name.as_str()).collect();
                // A VLM can only name what it sees: a hidden true occluder cannot be picked.
                let truth = names.iter().copied().find(|n| *n == true_name);
                let wrong: Vec<&str> = names.iter().copied().filter(|n| *n != true_name).collect();
                let Some(pick) = self.pick(truth, &wrong) else {
                    return Ok(SemanticAnswer::abstain("no visible candidate to rank"));
                };
                let mut rest: Vec<&str> = names.iter().copied().filter(|n| *n != pick).collect();
                rest.shuffle(&mut self.rng);
                rest.truncate(self.ranked_length - 1);
                Ok(SemanticAnswer::ranked(std::iter::once(pick).chain(rest)))
            }
            SimulatedTruth::Cluster(true_cluster) => {
                let truth = query
                    .clusters
                    .iter()
                    .find(|c| c.name == true_cluster)
                    .ok_or_else(|| BeliefError::SimulatedTruth {
                        reason: format!(
                            "the true cluster `{true_cluster}` is not among the query's {} \
                             cluster(s)",
                            query.clusters.len()
                        ),
                    })?;
                let wrong: Vec<&str> = query
                    .clusters
                    .iter()
                    .filter(|c| c.name != true_cluster)
                    .map(|c| c.name.as_str())
                    .collect();
                let pick = self.pick(Some(truth.name.as_str()), &wrong);
                let members = query
                    .clusters
                    .iter()
                    .find(|c| Some(c.name.as_str()) == pick)
                    .map(|c| c.members.clone())
                    .unwrap_or_default();
                Ok(SemanticAnswer::cluster(members))
            }
        }
    }
}
