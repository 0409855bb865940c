//! What to generate: the kind, the occluder count and the seed.

use super::error::ScenarioError;
use super::kind::ScenarioKind;

/// A validated request for one scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenarioSpec {
    /// The scene family.
    pub kind: ScenarioKind,
    /// Occluders to place (within [`ScenarioKind::occluder_range`]).
    pub occluders: usize,
    /// Seed of every random choice.
    pub seed: u64,
}

impl ScenarioSpec {
    /// A request, rejected when the occluder count is outside the kind's range.
    pub fn new(kind: ScenarioKind, occluders: usize, seed: u64) -> Result<Self, ScenarioError> {
        Ok(Self {
            kind,
            occluders: kind.check_occluders(occluders)?,
            seed,
        })
    }

    /// The command line that generates this scene.
    pub fn command_line(&self) -> String {
        format!(
            "imagine-tamp generate {} --occluders {} --seed {}",
            self.kind, self.occluders, self.seed
        )
    }
}
