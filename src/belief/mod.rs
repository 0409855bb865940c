//! The belief over the hidden target (Sec. IV-A) and its semantic shaping (Sec. IV-B).
//!
//! - [`ParticleBelief`]: `N` weighted target poses over the free supported locations of a
//!   scene. A failed `Detect` from a [`SensingView`] downweights what should have been seen,
//!   `w̃ = w·[1 − p_det·ν(v, x)]`, with `ν` rendered per particle ([`VisibilityModel`]);
//!   weights are normalised and resampled systematically (with jitter) when the effective
//!   sample size drops; a detection replaces the hypotheses by the observed pose;
//!   [`ParticleBelief::most_likely`] gives the ghost target of determinization.
//! - Semantic shaping: a [`SemanticScorer`] answers with a [`SemanticAnswer`] (a ranked list
//!   scored 1.0, 0.1, 0.05, 0.02, then 0.01, or a cluster scored 1); each particle takes the
//!   best score `ℓ_sem` of the [`OcclusionCone`]s that hold it, and
//!   `w̄ ∝ w̃ (ε + ℓ_sem)^λ_sem` ([`SemanticShaping`]). Scorers: [`NoSemantics`],
//!   [`SimulatedScorer`] (a VLM of given accuracy, simulated from the ground truth) and
//!   [`OpenAiScorer`] (any OpenAI-compatible chat-completions endpoint). A scorer only ever
//!   sees a [`ScorerImage`], which is verified to hold no pixel of the hidden target.

pub mod config;
pub mod error;
pub mod no_semantics;
pub mod occlusion_cone;
pub mod openai_scorer;
pub mod particle;
pub mod particle_belief;
pub mod scorer_image;
pub mod semantic_answer;
pub mod semantic_scorer;
pub mod semantic_shaping;
pub mod sensing_view;
pub mod simulated_scorer;
pub mod summary;
pub mod support;
pub mod target_model;
pub mod visibility;
pub mod weights;

pub use config::{BeliefConfig, DEFAULT_P_DET, MAX_PARTICLES, ResampleJitter};
pub use error::BeliefError;
pub use no_semantics::NoSemantics;
pub use occlusion_cone::OcclusionCone;
pub use openai_scorer::{OpenAiConfig, OpenAiScorer};
pub use particle::Particle;
pub use particle_belief::{MAX_SEMANTIC_VOTES, ParticleBelief, UpdateReport};
pub use scorer_image::ScorerImage;
pub use semantic_answer::{RANK_SCORE_TAIL, RANK_SCORES, SemanticAnswer, rank_score};
pub use semantic_scorer::{ClusterOption, ObjectDescription, SemanticQuery, SemanticScorer};
pub use semantic_shaping::{DEFAULT_LAMBDA_SEM, SEMANTIC_EPSILON, SemanticShaping};
pub use sensing_view::{SensingView, camera_at};
pub use simulated_scorer::{SimulatedScorer, SimulatedTruth};
pub use summary::{BeliefMode, BeliefSummary};
pub use support::{SupportArea, SupportSelection, SupportSet};
pub use target_model::TargetModel;
pub use visibility::{DEFAULT_MIN_TARGET_PIXELS, TargetPixels, VisibilityModel};
