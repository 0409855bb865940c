//! Settings of the particle belief (Sec. IV-A of the paper).

use super::error::BeliefError;
use super::support::SupportSelection;
use super::visibility::VisibilityModel;

/// Largest accepted particle count (keeps memory bounded for user input).
pub const MAX_PARTICLES: usize = 1_000_000;

/// A nominal probability of detecting a visible target, `p_det`, for callers without a
/// calibrated detector. The paper leaves the value open.
pub const DEFAULT_P_DET: f64 = 0.95;

/// How resampled duplicates are spread out again (regularisation): each copy beyond the
/// first of a particle is moved by Gaussian noise on its support, keeping it only if it
/// stays a free supported location.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResampleJitter {
    /// Standard deviation of the position noise along the support, metres.
    pub position_std: f64,
    /// Standard deviation of the yaw noise, radians (unused for yaw-symmetric targets).
    pub yaw_std: f64,
    /// Tries per copy to find a free jittered location before keeping the exact copy.
    pub attempts: usize,
}

impl Default for ResampleJitter {
    /// 1 cm, about 6°, 8 tries.
    fn default() -> Self {
        Self {
            position_std: 0.01,
            yaw_std: 0.1,
            attempts: 8,
        }
    }
}

/// Settings of a [`crate::belief::ParticleBelief`].
#[derive(Clone, Debug, PartialEq)]
pub struct BeliefConfig {
    /// Number of particles `N`.
    pub num_particles: usize,
    /// Resample when the effective sample size falls below `resample_threshold · N`.
    pub resample_threshold: f64,
    /// Spreading of resampled duplicates.
    pub jitter: ResampleJitter,
    /// The supports particles are spread over.
    pub supports: SupportSelection,
    /// How `ν(v, x)` is computed from a render.
    pub visibility: VisibilityModel,
    /// Rejection-sampling tries per particle when drawing free supported locations.
    pub max_attempts_per_particle: usize,
    /// Side of the grid cells whose summed weight finds the belief's top mode, metres.
    pub mode_cell_size: f64,
}

impl Default for BeliefConfig {
    /// 1,000 particles, resampling below ESS = N/2, every support surface, detection-based
    /// visibility with at least 10 target pixels, 200 tries per particle, 5 cm mode cells.
    fn default() -> Self {
        Self {
            num_particles: 1000,
            resample_threshold: 0.5,
            jitter: ResampleJitter::default(),
            supports: SupportSelection::Surfaces,
            visibility: VisibilityModel::default(),
            max_attempts_per_particle: 200,
            mode_cell_size: 0.05,
        }
    }
}

impl BeliefConfig {
    /// Checks every setting's range.
    pub fn validate(&self) -> Result<(), BeliefError> {
        let invalid =
            |key, value: String, reason| Err(BeliefError::InvalidConfig { key, value, reason });
        if self.num_particles == 0 || self.num_particles > MAX_PARTICLES {
            return invalid(
                "num_particles",
                self.num_particles.to_string(),
                "must lie in 1..=1000000",
            );
        }
        if !(0.0..=1.0).contains(&self.resample_threshold) {
            return invalid(
                "resample_threshold",
                self.resample_threshold.to_string(),
                "must lie in [0, 1]",
            );
        }
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        if !non_negative(self.jitter.position_std) {
            return invalid(
                "jitter.position_std",
                self.jitter.position_std.to_string(),
                "must be finite and >= 0",
            );
        }
        if !non_negative(self.jitter.yaw_std) {
            return invalid(
                "jitter.yaw_std",
                self.jitter.yaw_std.to_string(),
                "must be finite and >= 0",
            );
        }
        if self.max_attempts_per_particle == 0 {
            return invalid(
                "max_attempts_per_particle",
                "0".into(),
                "must be at least 1",
            );
        }
        if !(self.mode_cell_size.is_finite() && self.mode_cell_size > 0.0) {
            return invalid(
                "mode_cell_size",
                self.mode_cell_size.to_string(),
                "must be finite and > 0",
            );
        }
        self.visibility.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_ranges_are_checked() {
        assert!(BeliefConfig::default().validate().is_ok());
        let bad = BeliefConfig {
            num_particles: 0,
            ..BeliefConfig::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(BeliefError::InvalidConfig {
                key: "num_particles",
                ..
            })
        ));
        let bad = BeliefConfig {
            resample_threshold: 1.5,
            ..BeliefConfig::default()
        };
        assert!(bad.validate().is_err());
        let bad = BeliefConfig {
            jitter: ResampleJitter {
                position_std: f64::NAN,
                ..ResampleJitter::default()
            },
            ..BeliefConfig::default()
        };
        assert!(bad.validate().is_err());
    }
}
