//! A few numbers that describe a belief, for narration and records.

use std::collections::BTreeMap;
use std::fmt;

use nalgebra::{Point3, Vector3};

/// Where most of the belief's mass sits: the heaviest cell of a regular grid over the
/// particle positions.
#[derive(Clone, Debug, PartialEq)]
pub struct BeliefMode {
    /// Weighted mean position of the particles in the cell.
    pub position: Point3<f64>,
    /// Total weight of the cell.
    pub mass: f64,
    /// Particles in the cell.
    pub particles: usize,
    /// Name of the support its heaviest particle stands on.
    pub support: Option<String>,
}

/// The state of a belief at a glance.
#[derive(Clone, Debug, PartialEq)]
pub struct BeliefSummary {
    /// Number of particles.
    pub particles: usize,
    /// Effective sample size `1 / Σ w²`.
    pub effective_sample_size: f64,
    /// Entropy of the weights, nats.
    pub entropy: f64,
    /// `ln N`, the entropy of uniform weights.
    pub max_entropy: f64,
    /// The heaviest grid cell.
    pub top_mode: Option<BeliefMode>,
    /// Whether the target has been detected (the belief is the observed pose).
    pub detected: bool,
}

impl fmt::Display for BeliefSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.detected {
            write!(f, "target detected")?;
        } else {
            write!(
                f,
                "{} particles, ESS {:.1}, entropy {:.2}/{:.2} nats",
                self.particles, self.effective_sample_size, self.entropy, self.max_entropy
            )?;
        }
        if let Some(mode) = &self.top_mode {
            let p = mode.position;
            write!(f, "; mode ({:.3}, {:.3}, {:.3})", p.x, p.y, p.z)?;
            if let Some(support) = &mode.support {
                write!(f, " on {support}")?;
            }
            if !self.detected {
                write!(f, " holds {:.1}%", 100.0 * mode.mass)?;
            }
        }
        Ok(())
    }
}

/// Every occupied cell of side `cell` over `(position, weight, support)` triples as a mode,
/// heaviest first. Ties go to the cell with the smallest grid coordinates, so the result
/// does not depend on order.
pub(crate) fn ranked_modes<'a>(
    entries: impl Iterator<Item = (Point3<f64>, f64, Option<&'a str>)>,
    cell: f64,
) -> Vec<BeliefMode> {
    struct Cell<'a> {
        mass: f64,
        weighted: Vector3<f64>,
        count: usize,
        heaviest: (f64, Option<&'a str>),
    }
    let mut cells: BTreeMap<(i64, i64, i64), Cell<'a>> = BTreeMap::new();
    for (p, w, support) in entries {
        // `as` saturates, so absurd coordinates land in an edge cell instead of failing.
        let key = (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        );
        let entry = cells.entry(key).or_insert(Cell {
            mass: 0.0,
            weighted: Vector3::zeros(),
            count: 0,
            heaviest: (f64::NEG_INFINITY, None),
        });
        entry.mass += w;
        entry.weighted += p.coords * w;
        entry.count += 1;
        if w > entry.heaviest.0 {
            entry.heaviest = (w, support);
        }
    }
    let mut ranked: Vec<&Cell<'a>> = cells.values().collect();
    // A stable sort keeps the grid order among equal masses.
    ranked.sort_by(|a, b| b.mass.total_cmp(&a.mass));
    ranked
        .into_iter()
        .map(|c| BeliefMode {
            position: if c.mass > 0.0 {
                Point3::from(c.weighted / c.mass)
            } else {
                Point3::origin()
            },
            mass: c.mass,
            particles: c.count,
            support: c.heaviest.1.map(str::to_owned),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heaviest_cell_wins_and_its_centroid_is_weighted() {
        let entries = [
            (Point3::new(0.01, 0.01, 0.0), 0.2, Some("a")),
            (Point3::new(0.03, 0.01, 0.0), 0.2, Some("a")),
            (Point3::new(0.51, 0.0, 0.0), 0.3, Some("b")),
            (Point3::new(1.01, 0.0, 0.0), 0.3, Some("c")),
        ];
        let mode = ranked_modes(entries.into_iter(), 0.05).remove(0);
        assert!((mode.mass - 0.4).abs() < 1e-12);
        assert_eq!(mode.particles, 2);
        assert!((mode.position - Point3::new(0.02, 0.01, 0.0)).norm() < 1e-12);
        assert_eq!(mode.support.as_deref(), Some("a"));
        assert!(ranked_modes(std::iter::empty(), 0.05).is_empty());
    }

    #[test]
    fn modes_come_heaviest_first_with_ties_in_grid_order() {
        let entries = [
            (Point3::new(1.01, 0.0, 0.0), 0.3, Some("c")),
            (Point3::new(0.01, 0.01, 0.0), 0.2, Some("a")),
            (Point3::new(0.51, 0.0, 0.0), 0.3, Some("b")),
            (Point3::new(0.03, 0.01, 0.0), 0.2, Some("a")),
        ];
        let modes = ranked_modes(entries.into_iter(), 0.05);
        let supports: Vec<Option<&str>> = modes.iter().map(|m| m.support.as_deref()).collect();
        assert_eq!(supports, [Some("a"), Some("b"), Some("c")]);
        assert_eq!(
            modes.iter().map(|m| m.particles).collect::<Vec<_>>(),
            [2, 1, 1]
        );
    }
}
