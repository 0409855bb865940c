//! The paper's cost terms as pure functions (Imagine-TAMP, Sec. IV-F and IV-G).
//!
//! Symbols and parameter names follow the paper:
//!
//! | paper | here |
//! |---|---|
//! | d̄_opt(q, q′) = sqrt(1/D Σ_j ((q_j − q′_j) / (q_j^max − q_j^min))²) | [`normalized_joint_distance`] |
//! | c_vis(v) = exp(−n_vis(v) / σ_pix) | [`visibility_cost`] |
//! | c̄_effort(v) = ‖p_current − p_v‖₂ / d_max | [`viewpoint_reach_effort`] |
//! | c_view(v) = (λ_vis c_vis(v) + λ_effort c̄_effort(v)) / (λ_vis + λ_effort) | [`view_cost`] |
//!
//! Every function checks its parameters and answers a [`CostTermError`] instead of a NaN, so
//! a misconfigured weight is reported where it is used, never propagated into a ranking.

use nalgebra::Point3;

/// Why a cost term could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CostTermError {
    /// A parameter (σ_pix, d_max, λ_vis, λ_effort) or an input term is out of its domain.
    #[error("cost parameter `{name}` = {value} must be {requirement}")]
    InvalidParameter {
        /// The paper's name of the parameter (`sigma_pix`, `d_max`, `lambda_vis`, …).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The two configurations and the joint limits do not have the same number of joints.
    #[error(
        "d_opt: q has {q} joints, q' has {q_prime} and the limits cover {limits}; all must agree"
    )]
    LengthMismatch {
        /// Joints in q.
        q: usize,
        /// Joints in q′.
        q_prime: usize,
        /// Joints in the limits.
        limits: usize,
    },
    /// D = 0: there is no joint to measure.
    #[error("d_opt needs at least one joint (D = 0)")]
    NoJoints,
    /// A joint's valid range q^max − q^min is not a positive finite number.
    #[error(
        "d_opt: joint {joint} has the range [{lower}, {upper}], which is not a positive finite interval"
    )]
    DegenerateRange {
        /// Position of the joint among the D joints.
        joint: usize,
        /// q_j^min.
        lower: f64,
        /// q_j^max.
        upper: f64,
    },
    /// A joint value is NaN or infinite.
    #[error("d_opt: joint {joint} has a non-finite value")]
    NonFiniteJoint {
        /// Position of the joint among the D joints.
        joint: usize,
    },
}

/// d̄_opt(q, q′): the root-mean-square joint displacement between `q` and `q_prime`, each
/// joint's displacement divided by its valid range `limits[j] = (q_j^min, q_j^max)`; D is the
/// number of joints given (`q.len()`).
///
/// The result is dimensionless: 0 for the same configuration, 1 when every joint travels its
/// whole range. The paper's manipulation effort is the minimum of this over an action's
/// IK-feasible parameters, ĉ_effort(a) = min_θ d̄_opt(q_current, q(a, θ)).
pub fn normalized_joint_distance(
    q: &[f64],
    q_prime: &[f64],
    limits: &[(f64, f64)],
) -> Result<f64, CostTermError> {
    if q.len() != q_prime.len() || q.len() != limits.len() {
        return Err(CostTermError::LengthMismatch {
            q: q.len(),
            q_prime: q_prime.len(),
            limits: limits.len(),
        });
    }
    if q.is_empty() {
        return Err(CostTermError::NoJoints);
    }
    let mut sum = 0.0;
    for (joint, ((&a, &b), &(lower, upper))) in q.iter().zip(q_prime).zip(limits).enumerate() {
        let range = upper - lower;
        if !(range.is_finite() && range > 0.0) {
            return Err(CostTermError::DegenerateRange {
                joint,
                lower,
                upper,
            });
        }
        if !(a.is_finite() && b.is_finite()) {
            return Err(CostTermError::NonFiniteJoint { joint });
        }
        let normalised = (a - b) / range;
        sum += normalised * normalised;
    }
    Ok((sum / q.len() as f64).sqrt())
}

/// c_vis(v) = exp(−n_vis(v) / σ_pix): the visibility cost of a viewpoint whose low-resolution
/// segmentation shows `n_vis` target pixels.
///
/// A fully occluded target (n_vis = 0) costs exactly 1; more exposure costs less, towards 0.
/// `sigma_pix` must be finite and positive.
pub fn visibility_cost(n_vis: usize, sigma_pix: f64) -> Result<f64, CostTermError> {
    check_positive("sigma_pix", sigma_pix)?;
    Ok((-(n_vis as f64) / sigma_pix).exp())
}

/// c̄_effort(v) = ‖p_current − p_v‖₂ / d_max: the Euclidean distance from the current arm
/// (camera) position to the candidate viewpoint position, normalised by the fixed workspace
/// distance `d_max` (finite, positive).
///
/// The paper does not clamp it: a viewpoint farther than d_max costs more than 1.
pub fn viewpoint_reach_effort(
    p_current: &Point3<f64>,
    p_v: &Point3<f64>,
    d_max: f64,
) -> Result<f64, CostTermError> {
    check_positive("d_max", d_max)?;
    let distance = (p_current - p_v).norm();
    if !distance.is_finite() {
        return Err(CostTermError::InvalidParameter {
            name: "p_current - p_v",
            value: distance,
            requirement: "a finite distance",
        });
    }
    Ok(distance / d_max)
}

/// c_view(v) = (λ_vis c_vis(v) + λ_effort c̄_effort(v)) / (λ_vis + λ_effort): the viewpoint
/// score, a weighted mean of visibility and reach effort.
///
/// Both weights must be finite and non-negative with a positive sum (λ_vis = 0 gives the
/// paper's effort-only evaluator); both terms must be finite and non-negative. With
/// c_vis ∈ (0, 1] and c̄_effort ∈ [0, 1] the score lies in [0, 1].
pub fn view_cost(
    c_vis: f64,
    c_effort: f64,
    lambda_vis: f64,
    lambda_effort: f64,
) -> Result<f64, CostTermError> {
    check_weights(lambda_vis, lambda_effort)?;
    check_non_negative("c_vis", c_vis)?;
    check_non_negative("c_effort", c_effort)?;
    Ok((lambda_vis * c_vis + lambda_effort * c_effort) / (lambda_vis + lambda_effort))
}

/// The parameters of the visibility-aware detection cost, checked once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewCostParams {
    /// λ_vis: weight of c_vis.
    pub lambda_vis: f64,
    /// λ_effort: weight of c̄_effort.
    pub lambda_effort: f64,
    /// σ_pix: pixel scale of c_vis.
    pub sigma_pix: f64,
    /// d_max: workspace distance normalising c̄_effort, metres.
    pub d_max: f64,
}

/// Every term of one viewpoint's score, for ranking and for reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewCostTerms {
    /// n_vis: target pixels in the viewpoint's segmentation.
    pub n_vis: usize,
    /// c_vis.
    pub c_vis: f64,
    /// c̄_effort.
    pub c_effort: f64,
    /// c_view.
    pub c_view: f64,
}

impl ViewCostParams {
    /// Checked parameters: σ_pix and d_max finite and positive, λ_vis and λ_effort finite and
    /// non-negative with a positive sum.
    pub fn new(
        lambda_vis: f64,
        lambda_effort: f64,
        sigma_pix: f64,
        d_max: f64,
    ) -> Result<Self, CostTermError> {
        check_weights(lambda_vis, lambda_effort)?;
        check_positive("sigma_pix", sigma_pix)?;
        check_positive("d_max", d_max)?;
        Ok(ViewCostParams {
            lambda_vis,
            lambda_effort,
            sigma_pix,
            d_max,
        })
    }

    /// c_vis, c̄_effort and c_view of a viewpoint at `p_v` showing `n_vis` target pixels, the
    /// arm's camera being at `p_current` now.
    pub fn evaluate(
        &self,
        n_vis: usize,
        p_current: &Point3<f64>,
        p_v: &Point3<f64>,
    ) -> Result<ViewCostTerms, CostTermError> {
        let c_vis = visibility_cost(n_vis, self.sigma_pix)?;
        let c_effort = viewpoint_reach_effort(p_current, p_v, self.d_max)?;
        let c_view = view_cost(c_vis, c_effort, self.lambda_vis, self.lambda_effort)?;
        Ok(ViewCostTerms {
            n_vis,
            c_vis,
            c_effort,
            c_view,
        })
    }
}

fn check_positive(name: &'static str, value: f64) -> Result<(), CostTermError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CostTermError::InvalidParameter {
            name,
            value,
            requirement: "finite and > 0",
        })
    }
}

fn check_non_negative(name: &'static str, value: f64) -> Result<(), CostTermError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(CostTermError::InvalidParameter {
            name,
            value,
            requirement: "finite and >= 0",
        })
    }
}

fn check_weights(lambda_vis: f64, lambda_effort: f64) -> Result<(), CostTermError> {
    check_non_negative("lambda_vis", lambda_vis)?;
    check_non_negative("lambda_effort", lambda_effort)?;
    if lambda_vis + lambda_effort > 0.0 {
        Ok(())
    } else {
        Err(CostTermError::InvalidParameter {
            name: "lambda_vis + lambda_effort",
            value: lambda_vis + lambda_effort,
            requirement: "> 0",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn d_opt_matches_a_hand_computed_value() {
        // Joint 0: Δ = −1 over a range of 2 → −0.5; joint 1: Δ = −0.5 over 1 → −0.5.
        // Mean of squares 0.25, root 0.5.
        let d = normalized_joint_distance(&[0.0, 0.0], &[1.0, 0.5], &[(-1.0, 1.0), (0.0, 1.0)])
            .unwrap();
        assert!(close(d, 0.5), "{d}");
        // Three joints, only one moves a quarter of its range: sqrt(0.0625 / 3).
        let d = normalized_joint_distance(
            &[0.0, 1.0, 2.0],
            &[0.0, 1.0, 3.0],
            &[(0.0, 1.0), (0.0, 2.0), (0.0, 4.0)],
        )
        .unwrap();
        assert!(close(d, (0.0625f64 / 3.0).sqrt()), "{d}");
    }

    #[test]
    fn d_opt_is_zero_for_the_same_configuration_and_symmetric() {
        let limits = [(-2.9, 2.9), (-1.76, 1.76)];
        let q = [0.3, -1.2];
        let q2 = [1.1, 0.4];
        assert_eq!(normalized_joint_distance(&q, &q, &limits).unwrap(), 0.0);
        assert!(close(
            normalized_joint_distance(&q, &q2, &limits).unwrap(),
            normalized_joint_distance(&q2, &q, &limits).unwrap()
        ));
    }

    #[test]
    fn d_opt_rejects_bad_inputs() {
        let limits = [(0.0, 1.0)];
        assert!(matches!(
            normalized_joint_distance(&[0.0, 1.0], &[0.0], &limits),
            Err(CostTermError::LengthMismatch { .. })
        ));
        assert_eq!(
            normalized_joint_distance(&[], &[], &[]),
            Err(CostTermError::NoJoints)
        );
        assert!(matches!(
            normalized_joint_distance(&[0.0], &[0.0], &[(1.0, 1.0)]),
            Err(CostTermError::DegenerateRange { joint: 0, .. })
        ));
        assert_eq!(
            normalized_joint_distance(&[f64::NAN], &[0.0], &limits),
            Err(CostTermError::NonFiniteJoint { joint: 0 })
        );
    }

    #[test]
    fn c_vis_matches_hand_computed_values() {
        assert_eq!(visibility_cost(0, 50.0).unwrap(), 1.0);
        assert!(close(visibility_cost(50, 50.0).unwrap(), (-1.0f64).exp()));
        // 100 pixels at σ_pix = 25: e^{−4} = 0.018315638888734...
        assert!(close(
            visibility_cost(100, 25.0).unwrap(),
            0.018_315_638_888_734_18
        ));
        assert!(visibility_cost(10, 0.0).is_err());
        assert!(visibility_cost(10, f64::NAN).is_err());
    }

    #[test]
    fn reach_effort_matches_a_hand_computed_value() {
        // A 3-4-5 triangle: distance 0.5 m over d_max = 1 m.
        let e = viewpoint_reach_effort(
            &Point3::new(0.1, 0.2, 0.3),
            &Point3::new(0.4, 0.6, 0.3),
            1.0,
        )
        .unwrap();
        assert!(close(e, 0.5), "{e}");
        let e =
            viewpoint_reach_effort(&Point3::origin(), &Point3::new(0.0, 0.0, 3.0), 1.5).unwrap();
        assert!(close(e, 2.0), "not clamped: {e}");
        assert!(viewpoint_reach_effort(&Point3::origin(), &Point3::origin(), -1.0).is_err());
    }

    #[test]
    fn c_view_matches_hand_computed_values() {
        // (2.5 · 0.4 + 1.0 · 0.5) / 3.5 = 1.5 / 3.5.
        let c = view_cost(0.4, 0.5, 2.5, 1.0).unwrap();
        assert!(close(c, 1.5 / 3.5), "{c}");
        // λ_vis = 0: effort only.
        assert!(close(view_cost(0.9, 0.2, 0.0, 1.0).unwrap(), 0.2));
        assert!(view_cost(0.4, 0.5, 0.0, 0.0).is_err());
        assert!(view_cost(0.4, 0.5, -1.0, 2.0).is_err());
        assert!(view_cost(f64::NAN, 0.5, 1.0, 1.0).is_err());
    }

    #[test]
    fn params_evaluate_every_term() {
        let params = ViewCostParams::new(2.5, 1.0, 50.0, 1.5).unwrap();
        let terms = params
            .evaluate(50, &Point3::origin(), &Point3::new(0.9, 0.0, 1.2))
            .unwrap();
        // c_vis = e^{−1}; distance 1.5 → c̄_effort = 1; c_view = (2.5 e^{−1} + 1) / 3.5.
        assert_eq!(terms.n_vis, 50);
        assert!(close(terms.c_vis, (-1.0f64).exp()));
        assert!(close(terms.c_effort, 1.0));
        assert!(close(terms.c_view, (2.5 * (-1.0f64).exp() + 1.0) / 3.5));
        assert!(ViewCostParams::new(1.0, 1.0, 0.0, 1.0).is_err());
        assert!(ViewCostParams::new(1.0, 1.0, 1.0, 0.0).is_err());
        assert!(ViewCostParams::new(0.0, 0.0, 1.0, 1.0).is_err());
    }
}
