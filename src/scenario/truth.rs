//! `truth.toml`: what a generated scene hides, for evaluation and simulated semantic
//! scorers. A planner must not read it — the belief has to find the target.
//!
//! ```toml
//! kind = "clusters"
//! seed = 4
//! occluders = 9
//! target = "red_cube"
//! support = "table.top"
//! place_regions = ["side_table", "left_table"]
//! hiding_occluder = "cube_2"   # hides most of the target from the initial view
//! true_cluster = "left"        # clusters only
//!
//! [initial_view]
//! eye = [-0.25, 0.0, 0.72]
//! look_at = [0.7, 0.0, 0.55]
//!
//! [[clusters]]                 # clusters only, left to right as the initial view sees them
//! name = "left"
//! shape = "cube"
//! members = ["cube_1", "cube_2", "cube_3"]
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::ScenarioError;
use super::initial_view::InitialView;

/// One cluster of a cluster scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClusterTruth {
    /// `left`, `middle` or `right`, as the initial view sees them.
    pub name: String,
    /// `cylinder`, `cube` or `pyramid`.
    pub shape: String,
    /// The occluders in it (the target is not listed).
    pub members: Vec<String>,
}

/// The ground truth of one generated scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioTruth {
    /// `shelf`, `tabletop` or `clusters`.
    pub kind: String,
    /// The generator's seed.
    pub seed: u64,
    /// Occluders placed.
    pub occluders: usize,
    /// The hidden target's object name.
    pub target: String,
    /// The surface the clutter and the target stand on.
    pub support: String,
    /// The placement regions for removed occluders (`place_region = "…"`, one name, as
    /// older generators wrote it, is read too).
    #[serde(alias = "place_region", deserialize_with = "one_or_many")]
    pub place_regions: Vec<String>,
    /// The occluder that on its own hides the most target pixels from the initial view (the
    /// right answer of a ranked semantic query).
    pub hiding_occluder: String,
    /// The cluster holding the target (cluster scenes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_cluster: Option<String>,
    /// Where the first observation is taken from; the target is invisible from here.
    pub initial_view: InitialView,
    /// The clusters, left to right (cluster scenes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clusters: Vec<ClusterTruth>,
}

/// A list of names, or one name on its own.
fn one_or_many<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<Vec<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(String),
        Many(Vec<String>),
    }
    Ok(match OneOrMany::deserialize(deserializer)? {
        OneOrMany::One(name) => vec![name],
        OneOrMany::Many(names) => names,
    })
}

impl ScenarioTruth {
    /// As TOML, with a header saying what the file is for.
    pub fn to_toml_string(&self) -> String {
        // Plain (not pretty) output keeps coordinate arrays on one line.
        let body = toml::to_string(self).unwrap_or_default();
        format!(
            "# Ground truth of a generated scene, for evaluation and simulated semantic scorers.\n\
             # A planner must not read it.\n\n{body}"
        )
    }

    /// Parses `text`; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<ScenarioTruth, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::TruthFile {
            origin: origin.to_owned(),
            message: e.message().trim().to_owned(),
        })
    }

    /// Reads a `truth.toml` file.
    pub fn load(path: &Path) -> Result<ScenarioTruth, ScenarioError> {
        let text =
            crate::bounded_read::read_bounded_string(path, crate::bounded_read::MAX_TEXT_BYTES)
                .map_err(|source| ScenarioError::Io {
                    path: path.to_path_buf(),
                    source,
                })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The cluster named [`Self::true_cluster`].
    pub fn true_cluster(&self) -> Option<&ClusterTruth> {
        let name = self.true_cluster.as_deref()?;
        self.clusters.iter().find(|c| c.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_rejects_unknown_keys() {
        let truth = ScenarioTruth {
            kind: "clusters".into(),
            seed: 4,
            occluders: 6,
            target: "red_cube".into(),
            support: "table.top".into(),
            place_regions: vec!["side_table".into(), "left_table".into()],
            hiding_occluder: "cube_1".into(),
            true_cluster: Some("left".into()),
            initial_view: InitialView {
                eye: [-0.25, 0.0, 0.72],
                look_at: [0.7, 0.0, 0.55],
            },
            clusters: vec![ClusterTruth {
                name: "left".into(),
                shape: "cube".into(),
                members: vec!["cube_1".into(), "cube_2".into()],
            }],
        };
        let text = truth.to_toml_string();
        assert_eq!(ScenarioTruth::from_toml_str(&text, "t").unwrap(), truth);
        assert_eq!(truth.true_cluster().unwrap().shape, "cube");
        let old = text.replace(
            "place_regions = [\"side_table\", \"left_table\"]",
            "place_region = \"side_table\"",
        );
        assert_ne!(old, text);
        assert_eq!(
            ScenarioTruth::from_toml_str(&old, "t")
                .unwrap()
                .place_regions,
            ["side_table"]
        );
        let bad = format!("{text}\nsurprise = 1\n");
        let err = ScenarioTruth::from_toml_str(&bad, "truth.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("truth.toml") && err.contains("surprise"),
            "{err}"
        );
    }
}
