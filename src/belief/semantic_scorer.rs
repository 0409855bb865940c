//! The semantic scorer seam (Sec. IV-B): given the current RGB observation and a description
//! of the search — the target and the candidate occluders, by name or by colour and shape —
//! a scorer (a VLM, a simulation of one, or nothing) says which visible objects most likely
//! conceal the target.

use super::error::BeliefError;
use super::scorer_image::ScorerImage;
use super::semantic_answer::SemanticAnswer;
use super::target_model::TargetModel;
use crate::geometry::{Colour, Scene, SceneObject};
use crate::render::{Camera, PreparedScene, RenderFilter};

/// Judges which visible objects most likely hide the target.
///
/// Implementations must not fail because a remote model misbehaves: they answer
/// [`SemanticAnswer::Abstain`] with the reason, and the belief stays unshaped. `Err` is for
/// misuse (a query the scorer cannot be asked at all).
pub trait SemanticScorer: Send {
    /// Short name for narration and records (`none`, `simulated:0.8`, `openai:qwen3-vl`).
    fn name(&self) -> String;

    /// The judgment for one observation.
    fn score(&mut self, query: &SemanticQuery) -> Result<SemanticAnswer, BeliefError>;
}

/// How an object is described to a scorer: by name and label when identities are known, by
/// colour and shape always.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectDescription {
    /// Unique object name (what the scorer must answer with).
    pub name: String,
    /// Semantic label (e.g. "cereal box"), when known.
    pub label: Option<String>,
    /// A colour word (`red`, `dark blue`, …).
    pub colour: String,
    /// The shape kind (`box`, `cylinder`, `sphere`, `capsule`, `mesh`).
    pub shape: String,
}

impl ObjectDescription {
    /// The description of a scene object.
    pub fn of_object(object: &SceneObject) -> Self {
        Self {
            name: object.name().to_owned(),
            label: object.label().map(str::to_owned),
            colour: colour_name(object.colour()).to_owned(),
            shape: object.shape().kind_name().to_owned(),
        }
    }

    /// The description of the target.
    pub fn of_target(target: &TargetModel) -> Self {
        Self {
            name: target.name().to_owned(),
            label: target.label().map(str::to_owned),
            colour: colour_name(target.colour()).to_owned(),
            shape: target.shape().kind_name().to_owned(),
        }
    }

    /// `label (colour shape)` or `colour shape` — how a prompt refers to it.
    pub fn phrase(&self) -> String {
        match &self.label {
            Some(label) => format!("{label} ({} {})", self.colour, self.shape),
            None => format!("{} {}", self.colour, self.shape),
        }
    }
}

/// A named group of objects a cluster answer may pick.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ClusterOption {
    /// The cluster's name (e.g. `left`, `A`).
    pub name: String,
    /// Names of its member objects.
    pub members: Vec<String>,
}

/// One question to a scorer.
#[derive(Clone, Debug, PartialEq)]
pub struct SemanticQuery {
    /// The current RGB observation, free of target pixels.
    pub image: ScorerImage,
    /// The hidden target.
    pub target: ObjectDescription,
    /// The visible objects that could hide it.
    pub candidates: Vec<ObjectDescription>,
    /// When non-empty, the scorer is asked to pick one of these clusters instead of ranking.
    pub clusters: Vec<ClusterOption>,
}

impl SemanticQuery {
    /// The query for `scene` seen by `camera`: the image is rendered with `filter` and
    /// verified free of target pixels (use `RenderFilter::all()` for the strict check of a
    /// real observation, `hide_target(true)` to leave the target out of the render); the
    /// candidates are the movable objects that show in it.
    pub fn from_scene(
        scene: &Scene,
        camera: &Camera,
        filter: &RenderFilter,
        target: &TargetModel,
        clusters: Vec<ClusterOption>,
    ) -> Result<Self, BeliefError> {
        let prepared = PreparedScene::with_filter(scene, filter)?;
        let (image, _) = ScorerImage::render(&prepared, camera, target.name())?;
        let candidates = image
            .visible_objects()
            .iter()
            .filter_map(|id| scene.object(*id))
            .filter(|o| o.is_movable())
            .map(ObjectDescription::of_object)
            .collect();
        Ok(Self {
            image,
            target: ObjectDescription::of_target(target),
            candidates,
            clusters,
        })
    }

    /// The candidate whose name, or else label, matches `text` (ignoring case and spacing
    /// around it).
    pub fn candidate_named(&self, text: &str) -> Option<&ObjectDescription> {
        let text = text.trim();
        self.candidates
            .iter()
            .find(|c| c.name.eq_ignore_ascii_case(text))
            .or_else(|| {
                self.candidates.iter().find(|c| {
                    c.label
                        .as_deref()
                        .is_some_and(|l| l.eq_ignore_ascii_case(text))
                })
            })
    }

    /// The cluster whose name matches `text` (ignoring case).
    pub fn cluster_named(&self, text: &str) -> Option<&ClusterOption> {
        let text = text.trim();
        self.clusters
            .iter()
            .find(|c| c.name.eq_ignore_ascii_case(text))
    }
}

/// The nearest of a small palette of colour words (hue, lightness and saturation bands).
pub fn colour_name(colour: Colour) -> &'static str {
    let (r, g, b) = (
        f64::from(colour.r),
        f64::from(colour.g),
        f64::from(colour.b),
    );
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let chroma = max - min;
    let lightness = (max + min) / 2.0;
    if chroma < 0.12 {
        return match lightness {
            l if l < 0.2 => "black",
            l if l < 0.45 => "dark grey",
            l if l < 0.8 => "grey",
            _ => "white",
        };
    }
    let hue = if max == r {
        60.0 * ((g - b) / chroma).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / chroma + 2.0)
    } else {
        60.0 * ((r - g) / chroma + 4.0)
    };
    let dark = max < 0.45;
    match hue {
        h if !(15.0..345.0).contains(&h) => {
            if dark {
                "dark red"
            } else {
                "red"
            }
        }
        h if h < 45.0 => {
            if dark || (max < 0.7 && chroma < 0.45) {
                "brown"
            } else {
                "orange"
            }
        }
        h if h < 70.0 => {
            if dark {
                "olive"
            } else {
                "yellow"
            }
        }
        h if h < 165.0 => {
            if dark {
                "dark green"
            } else {
                "green"
            }
        }
        h if h < 200.0 => "cyan",
        h if h < 255.0 => {
            if dark {
                "dark blue"
            } else {
                "blue"
            }
        }
        h if h < 290.0 => "purple",
        _ => "pink",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_words() {
        let name = |r, g, b| colour_name(Colour::new(r, g, b));
        assert_eq!(name(0.85, 0.15, 0.15), "red");
        assert_eq!(name(0.2, 0.35, 0.8), "blue");
        assert_eq!(name(0.3, 0.6, 0.3), "green");
        assert_eq!(name(0.95, 0.6, 0.1), "orange");
        assert_eq!(name(0.55, 0.4, 0.25), "brown");
        assert_eq!(name(0.9, 0.9, 0.9), "white");
        assert_eq!(name(0.05, 0.05, 0.05), "black");
        assert_eq!(name(0.9, 0.85, 0.1), "yellow");
    }
}
