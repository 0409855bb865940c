//! The three scenario families of the paper's Sec. V and their occluder-count ranges.

use std::fmt;
use std::str::FromStr;

use super::error::ScenarioError;

/// Which scene family to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ScenarioKind {
    /// One shelf tier seen only from the front (frontal-grid viewpoints), grocery clutter.
    Shelf,
    /// The same clutter on an open table (hemisphere viewpoints).
    Tabletop,
    /// Three separated clusters of cylinders, cubes and pyramids on a table; the target
    /// matches one cluster's shape and hides inside it (H3).
    Clusters,
}

impl ScenarioKind {
    /// Every kind, in CLI order.
    pub const ALL: [ScenarioKind; 3] = [
        ScenarioKind::Shelf,
        ScenarioKind::Tabletop,
        ScenarioKind::Clusters,
    ];

    /// The name the CLI and the written files use.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Shelf => "shelf",
            ScenarioKind::Tabletop => "tabletop",
            ScenarioKind::Clusters => "clusters",
        }
    }

    /// Allowed occluder counts, inclusive. Shelf and tabletop follow the paper's protocol
    /// (5–15); clusters need at least two occluders per cluster to hide the target.
    pub fn occluder_range(self) -> (usize, usize) {
        match self {
            ScenarioKind::Shelf | ScenarioKind::Tabletop => (5, 15),
            ScenarioKind::Clusters => (6, 15),
        }
    }

    /// The count used when none is given.
    pub fn default_occluders(self) -> usize {
        match self {
            ScenarioKind::Shelf | ScenarioKind::Tabletop => 10,
            ScenarioKind::Clusters => 9,
        }
    }

    /// `Ok(count)` when the count lies in [`Self::occluder_range`].
    pub fn check_occluders(self, count: usize) -> Result<usize, ScenarioError> {
        let (min, max) = self.occluder_range();
        if (min..=max).contains(&count) {
            Ok(count)
        } else {
            Err(ScenarioError::OccluderCount {
                kind: self,
                given: count,
                min,
                max,
            })
        }
    }
}

impl fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ScenarioKind {
    type Err = ScenarioError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        ScenarioKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(text.trim()))
            .ok_or_else(|| ScenarioError::UnknownKind(text.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_ranges_are_checked() {
        for kind in ScenarioKind::ALL {
            assert_eq!(kind.name().parse::<ScenarioKind>().unwrap(), kind);
            let (min, max) = kind.occluder_range();
            assert!(kind.check_occluders(min).is_ok());
            assert!(kind.check_occluders(max).is_ok());
            assert!(kind.check_occluders(min - 1).is_err());
            assert!(kind.check_occluders(max + 1).is_err());
            assert!(kind.check_occluders(kind.default_occluders()).is_ok());
        }
        assert!("shelves".parse::<ScenarioKind>().is_err());
        let message = ScenarioKind::Shelf
            .check_occluders(40)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("5 to 15") && message.contains("40"),
            "{message}"
        );
    }
}
