//! Errors of the scene generator.

use std::path::PathBuf;

use super::kind::ScenarioKind;

/// Why a scenario could not be generated, written or read back.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The occluder count lies outside the range the protocol allows for this kind.
    #[error("{kind} scenes take {min} to {max} occluders (--occluders), got {given}")]
    OccluderCount {
        /// The scenario kind.
        kind: ScenarioKind,
        /// The requested count.
        given: usize,
        /// Smallest allowed count.
        min: usize,
        /// Largest allowed count.
        max: usize,
    },
    /// A rearrangement asks for no objects or more than the generator lays out.
    #[error("rearrange scenes take 1 to {max} objects (--objects), got {given}")]
    ObjectCount {
        /// The requested count.
        given: usize,
        /// Largest allowed count.
        max: usize,
    },
    /// A rearrangement asks for more obstructed goal regions than it has objects.
    #[error(
        "rearrange scenes take 0 to {objects} obstructions (--obstructions, at most one per \
         object's goal region), got {given}"
    )]
    ObstructionCount {
        /// The requested count.
        given: usize,
        /// The object count, the largest allowed.
        objects: usize,
    },
    /// A seed the run config cannot hold (TOML integers are signed 64-bit).
    #[error(
        "--seed must be at most {} (the run config stores it as a TOML integer), got {given}",
        i64::MAX
    )]
    SeedTooLarge {
        /// The requested seed.
        given: u64,
    },
    /// No valid rearrangement scene was found within the attempt budget.
    #[error(
        "no valid rearrange scene with {objects} objects and {obstructions} obstructions found \
         for seed {seed} after {attempts} attempts ({reason})"
    )]
    RearrangeExhausted {
        /// Requested objects.
        objects: usize,
        /// Requested obstructions.
        obstructions: usize,
        /// The seed.
        seed: u64,
        /// Attempts made.
        attempts: usize,
        /// What failed most often.
        reason: String,
    },
    /// The kind name is not one of `shelf`, `tabletop`, `clusters`.
    #[error("unknown scenario kind `{0}`; expected shelf, tabletop or clusters")]
    UnknownKind(String),
    /// No valid scene was found within the attempt budget.
    #[error(
        "no valid {kind} scene with {occluders} occluders found for seed {seed} after \
         {attempts} attempts ({reason})"
    )]
    Exhausted {
        /// The scenario kind.
        kind: ScenarioKind,
        /// Requested occluders.
        occluders: usize,
        /// The seed.
        seed: u64,
        /// Attempts made.
        attempts: usize,
        /// What failed most often.
        reason: String,
    },
    /// The output folder exists and is not empty.
    #[error(
        "{} is not empty; choose another --out folder or pass --force to overwrite the \
         generated files in it",
        path.display()
    )]
    OutputNotEmpty {
        /// The folder.
        path: PathBuf,
    },
    /// The output path exists but is not a folder.
    #[error("{} exists and is not a folder", path.display())]
    OutputNotAFolder {
        /// The path.
        path: PathBuf,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A `truth.toml` file could not be parsed.
    #[error("{origin}: {message}")]
    TruthFile {
        /// The file (or the name given for a string).
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// The generated scene failed a geometry operation (a bug in the generator's layout).
    #[error("scene construction failed: {0}")]
    Scene(#[from] crate::geometry::SceneError),
    /// The fixed furniture of a kind is inconsistent (a bug in the generator's layout).
    #[error("scenario layout: {0}")]
    Layout(String),
    /// Rendering the initial view failed.
    #[error("rendering the initial view failed: {0}")]
    Render(#[from] crate::render::RenderError),
    /// The robot model or its kinematics failed.
    #[error("robot model: {0}")]
    Robot(String),
}
