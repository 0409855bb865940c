//! The statistics the paper's tables report: success rates with a 95 % Wilson score
//! interval, the exact two-sided McNemar test on paired success outcomes, and means.

use serde::{Deserialize, Serialize};

/// The standard normal quantile of 0.975 (two-sided 95 %).
pub const Z_95: f64 = 1.959_963_984_540_054;

/// A proportion with its Wilson score interval, all in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Proportion {
    /// Successes.
    pub successes: usize,
    /// Trials.
    pub trials: usize,
    /// `successes / trials` (0 for no trials).
    pub rate: f64,
    /// Lower end of the interval.
    pub lower: f64,
    /// Upper end of the interval.
    pub upper: f64,
}

/// The Wilson score interval of `successes` out of `trials` at normal quantile `z`
/// (use [`Z_95`] for 95 %). No trials give the uninformative `[0, 1]`; more successes than
/// trials are clamped to `trials`.
pub fn wilson(successes: usize, trials: usize, z: f64) -> Proportion {
    let successes = successes.min(trials);
    if trials == 0 {
        return Proportion {
            successes,
            trials,
            rate: 0.0,
            lower: 0.0,
            upper: 1.0,
        };
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2 = z * z;
    let denominator = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denominator;
    let half = z / denominator * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Proportion {
        successes,
        trials,
        rate: p,
        // The ends are exactly 0 and 1 at the extremes; clamping removes rounding noise.
        lower: if successes == 0 {
            0.0
        } else {
            (centre - half).clamp(0.0, 1.0)
        },
        upper: if successes == trials {
            1.0
        } else {
            (centre + half).clamp(0.0, 1.0)
        },
    }
}

/// The exact two-sided McNemar test on paired binary outcomes: `b` pairs where only the
/// first method succeeded, `c` where only the second did. Under the null hypothesis the
/// discordant pairs split as Binomial(b + c, ½); the p-value is twice the smaller tail,
/// capped at 1 (1 when there is no discordant pair).
pub fn mcnemar_exact(b: usize, c: usize) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    let k = b.min(c);
    // ln C(n, i) - n ln 2, accumulated in log space so large n neither overflows nor
    // underflows.
    let ln_half_n = -(n as f64) * std::f64::consts::LN_2;
    let mut ln_choose = 0.0_f64;
    let mut terms = Vec::with_capacity(k + 1);
    for i in 0..=k {
        if i > 0 {
            ln_choose += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        terms.push(ln_choose + ln_half_n);
    }
    let max = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let tail = max.exp() * terms.iter().map(|t| (t - max).exp()).sum::<f64>();
    (2.0 * tail).min(1.0)
}

/// Paired success outcomes of two methods on the same scenes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedTest {
    /// Pairs present for both methods.
    pub pairs: usize,
    /// Pairs where only the first method succeeded.
    pub only_first: usize,
    /// Pairs where only the second method succeeded.
    pub only_second: usize,
    /// The exact two-sided McNemar p-value.
    pub p_value: f64,
}

impl PairedTest {
    /// The test of `pairs` of (first succeeded, second succeeded).
    pub fn of(pairs: impl IntoIterator<Item = (bool, bool)>) -> PairedTest {
        let (mut n, mut b, mut c) = (0, 0, 0);
        for (first, second) in pairs {
            n += 1;
            match (first, second) {
                (true, false) => b += 1,
                (false, true) => c += 1,
                _ => {}
            }
        }
        PairedTest {
            pairs: n,
            only_first: b,
            only_second: c,
            p_value: mcnemar_exact(b, c),
        }
    }
}

/// The arithmetic mean of the finite `values`; `None` when there is none.
pub fn mean(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut sum, mut count) = (0.0, 0usize);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        sum += v;
        count += 1;
    }
    (count > 0).then(|| sum / count as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn percent(x: f64) -> f64 {
        (100.0 * x).round()
    }

    #[test]
    fn wilson_matches_the_papers_intervals() {
        // Table I: 46 % [33, 60], 84 % [71, 92], 96 % [87, 99], 100 % [93, 100] of 50.
        for (k, lo, hi) in [
            (23, 33.0, 60.0),
            (42, 71.0, 92.0),
            (48, 87.0, 99.0),
            (50, 93.0, 100.0),
        ] {
            let p = wilson(k, 50, Z_95);
            assert_eq!((percent(p.lower), percent(p.upper)), (lo, hi), "{k}/50");
        }
    }

    #[test]
    fn wilson_hand_checked_and_edge_cases() {
        // 5/10: centre 0.5, half-width 1.96/1.38416 * sqrt(0.025 + 0.0096040) = 0.26340.
        let p = wilson(5, 10, Z_95);
        assert!((p.lower - 0.236_593).abs() < 1e-5, "{p:?}");
        assert!((p.upper - 0.763_407).abs() < 1e-5, "{p:?}");
        let none = wilson(0, 0, Z_95);
        assert_eq!((none.rate, none.lower, none.upper), (0.0, 0.0, 1.0));
        let zero = wilson(0, 20, Z_95);
        assert_eq!(zero.lower, 0.0);
        assert!((zero.upper - 0.161_125).abs() < 1e-5, "{zero:?}");
        assert_eq!(wilson(7, 5, Z_95).successes, 5);
    }

    #[test]
    fn mcnemar_exact_hand_checked() {
        // 19 discordant pairs all one way: 2 / 2^19 = 3.8e-6 (the paper's shelf result).
        assert!((mcnemar_exact(0, 19) - 3.814_697e-6).abs() < 1e-11);
        assert_eq!(mcnemar_exact(19, 0), mcnemar_exact(0, 19));
        assert!((mcnemar_exact(16, 0) - 3.051_758e-5).abs() < 1e-10);
        assert!((mcnemar_exact(9, 0) - 0.003_906_25).abs() < 1e-12);
        // 5/2: 2 (1 + 7 + 21) / 128 = 0.453125.
        assert!((mcnemar_exact(5, 2) - 0.453_125).abs() < 1e-12);
        // Table II: 8/0 → 0.0078, 10/0 → 0.0020; Table I tabletop 0/2 → 0.5.
        assert!((mcnemar_exact(0, 8) - 0.007_812_5).abs() < 1e-12);
        assert!((mcnemar_exact(0, 10) - 0.001_953_125).abs() < 1e-12);
        assert!((mcnemar_exact(0, 2) - 0.5).abs() < 1e-12);
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        assert_eq!(mcnemar_exact(3, 3), 1.0);
        // Large counts neither overflow nor give NaN.
        let p = mcnemar_exact(0, 2000);
        assert!((0.0..1e-300).contains(&p), "{p}");
        assert!((mcnemar_exact(1000, 1000) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn paired_test_counts_discordant_pairs() {
        let t = PairedTest::of([
            (true, true),
            (false, true),
            (false, true),
            (true, false),
            (false, false),
        ]);
        assert_eq!((t.pairs, t.only_first, t.only_second), (5, 1, 2));
        assert!((t.p_value - 1.0).abs() < 1e-12);
    }

    #[test]
    fn mean_skips_non_finite_values() {
        assert_eq!(mean([1.0, 2.0, f64::NAN, 6.0]), Some(3.0));
        assert_eq!(mean(std::iter::empty()), None);
    }
}
