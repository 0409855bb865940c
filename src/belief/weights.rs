//! Weight arithmetic of the particle belief: the failed-detection update, normalisation,
//! effective sample size, entropy and systematic resampling. Pure functions, so each formula
//! can be checked against hand-computed values.

use super::error::BeliefError;

/// The failed-detection update of Sec. IV-A: `w̃_i = w_i · [1 − p_det · ν_i]`, in place.
///
/// `p_det` must lie in `[0, 1]`; each `ν_i` is clamped to `[0, 1]`. Returns the prior
/// probability that the detection would have succeeded, `Σ_i w_i · p_det · ν_i` (for
/// normalised `w`).
pub fn apply_failed_detection(
    weights: &mut [f64],
    visibility: &[f64],
    p_det: f64,
) -> Result<f64, BeliefError> {
    check_probability("p_det", p_det)?;
    let mut detection_probability = 0.0;
    for (w, nu) in weights.iter_mut().zip(visibility) {
        let nu = if nu.is_nan() { 0.0 } else { nu.clamp(0.0, 1.0) };
        detection_probability += *w * p_det * nu;
        *w *= 1.0 - p_det * nu;
    }
    Ok(detection_probability)
}

/// Scales weights to sum to one; returns the sum before scaling. Fails (leaving the weights
/// as they are) when the sum is zero or not finite.
pub fn normalise(weights: &mut [f64]) -> Result<f64, BeliefError> {
    let total: f64 = weights.iter().sum();
    if !(total.is_finite() && total > 0.0) {
        return Err(BeliefError::Degenerate { total });
    }
    for w in weights.iter_mut() {
        *w /= total;
    }
    Ok(total)
}

/// Effective sample size of normalised weights, `1 / Σ w_i²` (N for uniform weights, 1 when
/// one particle holds everything).
pub fn effective_sample_size(weights: &[f64]) -> f64 {
    let sum_sq: f64 = weights.iter().map(|w| w * w).sum();
    if sum_sq > 0.0 { 1.0 / sum_sq } else { 0.0 }
}

/// Shannon entropy of normalised weights in nats, `−Σ w_i ln w_i` (`0 · ln 0 = 0`).
pub fn weight_entropy(weights: &[f64]) -> f64 {
    weights
        .iter()
        .filter(|w| **w > 0.0)
        .map(|w| -w * w.ln())
        .sum()
}

/// Systematic resampling: draws `weights.len()` indices at the positions `(u0 + k) / N`,
/// `k = 0 … N−1`, of the cumulative weights, `u0 ∈ [0, 1)` being the one random offset.
/// Index `i` is picked for position `u` when `C_{i−1} ≤ u < C_i` (`C` the running sums).
/// Indices come out in ascending order.
pub fn systematic_resample(weights: &[f64], u0: f64) -> Vec<usize> {
    let n = weights.len();
    let mut picks = Vec::with_capacity(n);
    if n == 0 {
        return picks;
    }
    let total: f64 = weights.iter().sum();
    let u0 = if u0.is_finite() {
        u0.clamp(0.0, 1.0 - f64::EPSILON)
    } else {
        0.0
    };
    let mut index = 0;
    let mut cumulative = weights.first().copied().unwrap_or(0.0);
    let mut last_positive = None;
    for k in 0..n {
        let u = (u0 + k as f64) / n as f64 * total;
        // Rounding can leave the last running sum a hair below the last position: the
        // clamp to the last index keeps every pick in range.
        while cumulative <= u && index + 1 < n {
            index += 1;
            cumulative += weights.get(index).copied().unwrap_or(0.0);
        }
        let weight = weights.get(index).copied().unwrap_or(0.0);
        if weight > 0.0 {
            last_positive = Some(index);
        }
        // Never a zero-weight particle, even when rounding walks past the last positive one.
        picks.push(if weight > 0.0 {
            index
        } else {
            last_positive.unwrap_or(index)
        });
    }
    picks
}

/// Checks that a probability-like parameter lies in `[0, 1]`.
pub(crate) fn check_probability(name: &'static str, value: f64) -> Result<(), BeliefError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(BeliefError::InvalidParameter {
            name,
            value,
            reason: "must lie in [0, 1]",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_detection_on_three_particles() {
        // w = (0.5, 0.3, 0.2), ν = (1, 0.5, 0), p_det = 0.9:
        // w̃ = (0.5·0.1, 0.3·0.55, 0.2·1) = (0.05, 0.165, 0.2), Σ = 0.415,
        // P(detect) = 0.5·0.9 + 0.3·0.45 = 0.585 = 1 − 0.415.
        let mut w = [0.5, 0.3, 0.2];
        let p = apply_failed_detection(&mut w, &[1.0, 0.5, 0.0], 0.9).unwrap();
        assert!((p - 0.585).abs() < 1e-15);
        for (got, want) in w.iter().zip([0.05, 0.165, 0.2]) {
            assert!((got - want).abs() < 1e-15, "{w:?}");
        }
        let total = normalise(&mut w).unwrap();
        assert!((total - 0.415).abs() < 1e-15);
        for (got, want) in w.iter().zip([0.05 / 0.415, 0.165 / 0.415, 0.2 / 0.415]) {
            assert!((got - want).abs() < 1e-15, "{w:?}");
        }
        assert!(apply_failed_detection(&mut w, &[0.0; 3], 1.5).is_err());
        assert!(apply_failed_detection(&mut w, &[0.0; 3], f64::NAN).is_err());
    }

    #[test]
    fn normalise_rejects_all_zero() {
        let mut w = [0.0, 0.0];
        assert!(matches!(
            normalise(&mut w),
            Err(BeliefError::Degenerate { .. })
        ));
        assert_eq!(w, [0.0, 0.0]);
    }

    #[test]
    fn ess_and_entropy_by_hand() {
        // 1 / (0.25 + 0.09 + 0.04) = 1 / 0.38 = 2.631578947…
        assert!((effective_sample_size(&[0.5, 0.3, 0.2]) - 1.0 / 0.38).abs() < 1e-12);
        assert!((effective_sample_size(&[0.25; 4]) - 4.0).abs() < 1e-12);
        assert_eq!(effective_sample_size(&[1.0, 0.0]), 1.0);
        // −(0.5 ln 0.5 + 0.5 ln 0.5) = ln 2.
        assert!((weight_entropy(&[0.5, 0.5, 0.0]) - std::f64::consts::LN_2).abs() < 1e-15);
    }

    #[test]
    fn systematic_resampling_by_hand() {
        // C = (0.5, 0.8, 1.0); u0 = 0.25 → positions 0.0833, 0.4167, 0.75 → 0, 0, 1.
        assert_eq!(systematic_resample(&[0.5, 0.3, 0.2], 0.25), [0, 0, 1]);
        // u0 = 0.9 → positions 0.3, 0.6333, 0.9667 → 0, 1, 2.
        assert_eq!(systematic_resample(&[0.5, 0.3, 0.2], 0.9), [0, 1, 2]);
        // A zero-weight particle is never picked.
        assert_eq!(systematic_resample(&[0.0, 1.0, 0.0], 0.0), [1, 1, 1]);
        // Unnormalised weights give the same picks as normalised ones.
        assert_eq!(systematic_resample(&[5.0, 3.0, 2.0], 0.25), [0, 0, 1]);
        assert!(systematic_resample(&[], 0.5).is_empty());
    }
}
