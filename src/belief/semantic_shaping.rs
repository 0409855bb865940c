//! Semantic belief shaping (Sec. IV-B): `w̄_i ∝ w̃_i (ε + ℓ_sem(x_i))^λ_sem`.
//!
//! `ℓ_sem(x) = s_ρ(x)`, the score of the highest-scored occluder whose occlusion cone holds
//! `x`, or 0 when no cone holds it. `ε = 1e-4` keeps every geometrically consistent particle
//! alive, so a wrong semantic preference delays the search instead of excluding the truth.

use nalgebra::Point3;

use super::error::BeliefError;
use super::occlusion_cone::OcclusionCone;
use super::semantic_answer::SemanticAnswer;

/// `ε` of the shaping formula.
pub const SEMANTIC_EPSILON: f64 = 1e-4;

/// A default semantic guidance strength `λ_sem` (the paper leaves the value open).
pub const DEFAULT_LAMBDA_SEM: f64 = 1.0;

/// Largest accepted `λ_sem`: beyond it `(ε + ℓ)^λ` underflows for unscored particles.
pub const MAX_LAMBDA_SEM: f64 = 50.0;

/// A validated semantic answer plus the guidance strength `λ_sem`.
#[derive(Clone, Debug, PartialEq)]
pub struct SemanticShaping {
    scores: Vec<(String, f64)>,
    lambda_sem: f64,
}

impl SemanticShaping {
    /// Shaping by `answer` with strength `lambda_sem` (in `[0, 50]`). Fails on a score
    /// outside `[0, 1]`.
    pub fn new(answer: &SemanticAnswer, lambda_sem: f64) -> Result<Self, BeliefError> {
        if !(0.0..=MAX_LAMBDA_SEM).contains(&lambda_sem) {
            return Err(BeliefError::InvalidParameter {
                name: "lambda_sem",
                value: lambda_sem,
                reason: "must lie in [0, 50]",
            });
        }
        let scores = answer.scores();
        if let Some((object, score)) = scores.iter().find(|(_, s)| !(0.0..=1.0).contains(s)) {
            return Err(BeliefError::InvalidScore {
                object: object.clone(),
                score: *score,
            });
        }
        Ok(Self { scores, lambda_sem })
    }

    /// `λ_sem`.
    pub fn lambda_sem(&self) -> f64 {
        self.lambda_sem
    }

    /// Whether the shaping changes anything: it names an object with a positive score and
    /// `λ_sem > 0`.
    pub fn is_informative(&self) -> bool {
        self.lambda_sem > 0.0 && self.scores.iter().any(|(_, s)| *s > 0.0)
    }

    /// `s_j` of an occluder (0 when the answer does not name it).
    pub fn score(&self, occluder: &str) -> f64 {
        self.scores
            .iter()
            .filter(|(n, _)| n == occluder)
            .map(|(_, s)| *s)
            .fold(0.0, f64::max)
    }

    /// `ℓ_sem(x)`: the largest `s_j` among the cones that hold `x`, 0 when none does.
    pub fn semantic_likelihood(&self, x: &Point3<f64>, cones: &[OcclusionCone]) -> f64 {
        cones
            .iter()
            .filter(|cone| cone.contains(x))
            .map(|cone| self.score(&cone.name))
            .fold(0.0, f64::max)
    }

    /// The factor `(ε + ℓ_sem)^λ_sem` a weight is multiplied by.
    pub fn factor(&self, semantic_likelihood: f64) -> f64 {
        (SEMANTIC_EPSILON + semantic_likelihood).powf(self.lambda_sem)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_translation;
    use crate::geometry::{ObjectId, SceneObject, Shape};

    fn cone(id: u32, name: &str, y: f64) -> OcclusionCone {
        let mut object = SceneObject::new(
            name,
            Shape::cuboid(0.1, 0.1, 0.1),
            pose_from_translation(0.5, y, 0.0),
        );
        object.id = ObjectId(id);
        OcclusionCone::of_object(&Point3::origin(), &object).unwrap()
    }

    #[test]
    fn likelihood_is_the_best_score_of_the_cones_holding_the_particle() {
        // Two overlapping cones (boxes side by side at y = 0 and y = 0.05) and one apart.
        let cones = [cone(0, "a", 0.0), cone(1, "b", 0.05), cone(2, "c", 0.4)];
        let shaping = SemanticShaping::new(&SemanticAnswer::ranked(["b", "a"]), 2.0).unwrap();
        // Behind both a and b: max(s_a = 0.1, s_b = 1.0) = 1.0.
        assert_eq!(
            shaping.semantic_likelihood(&Point3::new(0.8, 0.02, 0.0), &cones),
            1.0
        );
        // Behind a only: 0.0997 rad off a's axis (α_a = 0.1741), 0.1994 rad off b's (α_b = 0.1732).
        assert_eq!(
            shaping.semantic_likelihood(&Point3::new(0.8, -0.08, 0.0), &cones),
            0.1
        );
        // Behind c, which is unranked; and in the open.
        assert_eq!(
            shaping.semantic_likelihood(&Point3::new(0.8, 0.64, 0.0), &cones),
            0.0
        );
        assert_eq!(
            shaping.semantic_likelihood(&Point3::new(0.8, -0.5, 0.0), &cones),
            0.0
        );
    }

    #[test]
    fn shaping_exponent_by_hand() {
        let shaping = SemanticShaping::new(&SemanticAnswer::ranked(["a"]), 2.0).unwrap();
        // (1e-4 + 1)^2 = 1.00020001, (1e-4 + 0.1)^2 = 0.01002001, (1e-4)^2 = 1e-8.
        assert!((shaping.factor(1.0) - 1.000_200_01).abs() < 1e-15);
        assert!((shaping.factor(0.1) - 0.010_020_01).abs() < 1e-15);
        assert!((shaping.factor(0.0) - 1e-8).abs() < 1e-22);
        let flat = SemanticShaping::new(&SemanticAnswer::ranked(["a"]), 0.0).unwrap();
        assert_eq!(flat.factor(0.7), 1.0);
        assert!(!flat.is_informative());
    }

    #[test]
    fn invalid_strength_and_scores_are_rejected() {
        let answer = SemanticAnswer::ranked(["a"]);
        assert!(SemanticShaping::new(&answer, -1.0).is_err());
        assert!(SemanticShaping::new(&answer, f64::NAN).is_err());
        let bad = SemanticAnswer::Ranked(vec![("a".into(), 1.5)]);
        assert!(matches!(
            SemanticShaping::new(&bad, 1.0),
            Err(BeliefError::InvalidScore { .. })
        ));
    }
}
