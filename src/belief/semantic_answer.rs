//! A semantic scorer's judgment and its conversion to scores `s_j ∈ [0, 1]` (Sec. IV-B).

use std::fmt;

/// Scores of ranks 1–4 of a ranked answer.
pub const RANK_SCORES: [f64; 4] = [1.0, 0.1, 0.05, 0.02];
/// Score of every rank after the fourth.
pub const RANK_SCORE_TAIL: f64 = 0.01;
/// Score of every member of a cluster answer.
pub const CLUSTER_MEMBER_SCORE: f64 = 1.0;

/// The score of the `k`-th ranked object (`k` counted from 1): 1.0, 0.1, 0.05, 0.02 for
/// `k ≤ 4`, 0.01 after; 0 for `k = 0` (not ranked).
pub fn rank_score(k: usize) -> f64 {
    match k {
        0 => 0.0,
        k => RANK_SCORES.get(k - 1).copied().unwrap_or(RANK_SCORE_TAIL),
    }
}

/// What a semantic scorer answered.
#[derive(Clone, Debug, PartialEq)]
pub enum SemanticAnswer {
    /// Visible objects ranked by how likely each hides the target, most likely first, with
    /// their scores `s_j` (objects not listed score 0). Build it with
    /// [`SemanticAnswer::ranked`] to get the paper's scores.
    Ranked(Vec<(String, f64)>),
    /// A group of objects (a cluster) the target most likely hides in: members score 1,
    /// everything else 0.
    Cluster(Vec<String>),
    /// No judgment (semantics disabled, endpoint unreachable, answer unparsable): the belief
    /// is left unshaped. The reason is for the narration.
    Abstain {
        /// Why there is no judgment.
        reason: String,
    },
}

impl SemanticAnswer {
    /// A ranked answer with the paper's scores; repeated names keep their first rank.
    pub fn ranked<S: Into<String>>(names: impl IntoIterator<Item = S>) -> Self {
        let mut ranked: Vec<(String, f64)> = Vec::new();
        for name in names {
            let name = name.into();
            if !ranked.iter().any(|(n, _)| *n == name) {
                let score = rank_score(ranked.len() + 1);
                ranked.push((name, score));
            }
        }
        Self::Ranked(ranked)
    }

    /// A cluster answer (duplicates removed).
    pub fn cluster<S: Into<String>>(members: impl IntoIterator<Item = S>) -> Self {
        let mut unique: Vec<String> = Vec::new();
        for member in members {
            let member = member.into();
            if !unique.contains(&member) {
                unique.push(member);
            }
        }
        Self::Cluster(unique)
    }

    /// No judgment, for this reason.
    pub fn abstain(reason: impl Into<String>) -> Self {
        Self::Abstain {
            reason: reason.into(),
        }
    }

    /// `s_j` of the named object (the highest if a ranked answer lists it twice).
    pub fn score(&self, object: &str) -> f64 {
        match self {
            Self::Ranked(ranked) => ranked
                .iter()
                .filter(|(n, _)| n == object)
                .map(|(_, s)| *s)
                .fold(0.0, f64::max),
            Self::Cluster(members) => {
                if members.iter().any(|m| m == object) {
                    CLUSTER_MEMBER_SCORE
                } else {
                    0.0
                }
            }
            Self::Abstain { .. } => 0.0,
        }
    }

    /// Every `(object, s_j)` with a positive score.
    pub fn scores(&self) -> Vec<(String, f64)> {
        match self {
            Self::Ranked(ranked) => ranked.clone(),
            Self::Cluster(members) => members
                .iter()
                .map(|m| (m.clone(), CLUSTER_MEMBER_SCORE))
                .collect(),
            Self::Abstain { .. } => Vec::new(),
        }
    }

    /// Whether the answer names anything (an abstention or an empty list does not).
    pub fn is_informative(&self) -> bool {
        match self {
            Self::Ranked(ranked) => !ranked.is_empty(),
            Self::Cluster(members) => !members.is_empty(),
            Self::Abstain { .. } => false,
        }
    }

    /// The top-ranked object, or the first cluster member.
    pub fn top(&self) -> Option<&str> {
        match self {
            Self::Ranked(ranked) => ranked.first().map(|(n, _)| n.as_str()),
            Self::Cluster(members) => members.first().map(String::as_str),
            Self::Abstain { .. } => None,
        }
    }
}

impl fmt::Display for SemanticAnswer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Ranked(ranked) => {
                write!(f, "ranked:")?;
                for (name, score) in ranked {
                    write!(f, " {name} ({score})")?;
                }
                Ok(())
            }
            Self::Cluster(members) => write!(f, "cluster: {}", members.join(", ")),
            Self::Abstain { reason } => write!(f, "no judgment ({reason})"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_map_to_the_paper_scores() {
        let scores: Vec<f64> = (0..=6).map(rank_score).collect();
        assert_eq!(scores, [0.0, 1.0, 0.1, 0.05, 0.02, 0.01, 0.01]);
        let answer = SemanticAnswer::ranked(["a", "b", "a", "c", "d", "e", "f"]);
        assert_eq!(answer.score("a"), 1.0);
        assert_eq!(answer.score("b"), 0.1);
        assert_eq!(answer.score("c"), 0.05);
        assert_eq!(answer.score("d"), 0.02);
        assert_eq!(answer.score("e"), 0.01);
        assert_eq!(answer.score("f"), 0.01);
        assert_eq!(answer.score("unranked"), 0.0);
        assert_eq!(answer.top(), Some("a"));
    }

    #[test]
    fn cluster_members_score_one() {
        let answer = SemanticAnswer::cluster(["cyl1", "cyl2", "cyl1"]);
        assert_eq!(answer.scores().len(), 2);
        assert_eq!(answer.score("cyl2"), 1.0);
        assert_eq!(answer.score("cube1"), 0.0);
        let none = SemanticAnswer::abstain("disabled");
        assert!(!none.is_informative());
        assert_eq!(none.score("cyl1"), 0.0);
        assert!(none.to_string().contains("disabled"));
    }
}
