//! The particle belief over the hidden target's pose (Sec. IV-A, shaped per Sec. IV-B).
//!
//! The particles carry two sets of weights. The *observation weights* are the product of the
//! failed detections' likelihoods, `w̃ = w [1 − p_det ν]`, and are what resampling follows.
//! The *belief weights* `w̄ ∝ w̃ · π(x)` are what the ghost, the modes and every reader see,
//! where the semantic prior `π(x)` is the mean, over the scorer's answers so far, of each
//! answer's `(ε + ℓ_sem(x))^λ_sem` (its occlusion cones taken from the camera it answered
//! for). With one answer this is the paper's shaping exactly. Keeping the prior out of the
//! observation weights is what makes it soft in the paper's sense: a wrong answer lowers the
//! true region to `ε^λ` of its weight, but resampling never thins that region on the
//! answer's say-so, so subsequent negative observations of the favoured region bring it back,
//! and a new answer (one per observation) is one vote among the last
//! [`MAX_SEMANTIC_VOTES`] instead of compounding with the earlier ones.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::config::BeliefConfig;
use super::error::BeliefError;
use super::occlusion_cone::OcclusionCone;
use super::particle::Particle;
use super::semantic_shaping::SemanticShaping;
use super::sensing_view::SensingView;
use super::summary::{BeliefMode, BeliefSummary, ranked_modes};
use super::support::{FreeSpace, SupportSet};
use super::target_model::TargetModel;
use super::visibility::TargetPixels;
use super::weights::{
    apply_failed_detection, check_probability, effective_sample_size, normalise,
    systematic_resample, weight_entropy,
};
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{ObjectId, Pose, Scene, SceneObject};

/// The most semantic answers the prior averages; older ones are dropped first.
pub const MAX_SEMANTIC_VOTES: usize = 16;

/// One semantic answer as evidence: the shaping and the occlusion cones of the camera it was
/// given for.
#[derive(Clone, Debug)]
struct SemanticVote {
    shaping: SemanticShaping,
    cones: Vec<OcclusionCone>,
}

/// What one update did.
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateReport {
    /// Prior probability that the failed detection would have succeeded,
    /// `Σ_i w_i · p_det · ν_i` (0 for a semantic-only update).
    pub detection_probability: f64,
    /// Particles with `ν > 0` from the view.
    pub visible_particles: usize,
    /// Whether semantic shaping changed the weights.
    pub semantic_applied: bool,
    /// Effective sample size of the observation weights after normalising, before any
    /// resampling (resampling follows these; see the module docs).
    pub ess_before_resampling: f64,
    /// Whether the particles were resampled.
    pub resampled: bool,
    /// Effective sample size of the belief weights at the end.
    pub ess: f64,
}

/// `B_t = {(x^(i), w^(i))}`: `N` weighted hypotheses of the target's pose, spread over the
/// free supported locations of the scene, downweighted where a failed detection should have
/// seen the target, shaped by semantic scores, and resampled when degenerate.
///
/// Every random choice flows from the seed given at construction, and parallel steps use
/// per-particle random streams, so the same seed gives the same belief on any thread count.
#[derive(Clone, Debug)]
pub struct ParticleBelief {
    target: TargetModel,
    supports: SupportSet,
    config: BeliefConfig,
    particles: Vec<Particle>,
    /// The observation weights (normalised), which resampling follows.
    observed: Vec<f64>,
    /// The belief weights (normalised): `observed` times the semantic prior.
    weights: Vec<f64>,
    votes: Vec<SemanticVote>,
    rng: ChaCha8Rng,
    detected: Option<Pose>,
}

impl ParticleBelief {
    /// `config.num_particles` particles with equal weights, uniform over the free supported
    /// locations of `scene` (the supports `config.supports` selects, minus every location
    /// where the target would intersect a known object; the scene's own target object, if
    /// any, is disregarded).
    pub fn new(
        scene: &Scene,
        target: TargetModel,
        config: BeliefConfig,
        seed: u64,
    ) -> Result<Self, BeliefError> {
        config.validate()?;
        let supports = SupportSet::from_scene(scene, &config.supports, &target)?;
        let mut belief = Self {
            target,
            supports,
            config,
            particles: Vec::new(),
            observed: Vec::new(),
            weights: Vec::new(),
            votes: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            detected: None,
        };
        belief.reinitialise(scene)?;
        Ok(belief)
    }

    /// [`Self::new`] for the target the scene names.
    pub fn for_scene_target(
        scene: &Scene,
        config: BeliefConfig,
        seed: u64,
    ) -> Result<Self, BeliefError> {
        Self::new(scene, TargetModel::from_scene(scene)?, config, seed)
    }

    /// A belief with the given hypotheses and (unnormalised, non-negative) weights, e.g. a
    /// prior from elsewhere. Each particle is attached to the first support that holds it.
    pub fn from_weighted_particles(
        target: TargetModel,
        supports: SupportSet,
        particles: Vec<(Pose, f64)>,
        config: BeliefConfig,
        seed: u64,
    ) -> Result<Self, BeliefError> {
        config.validate()?;
        if let Some((index, (_, weight))) = particles
            .iter()
            .enumerate()
            .find(|(_, (_, w))| !(w.is_finite() && *w >= 0.0))
        {
            return Err(BeliefError::InvalidWeight {
                index,
                weight: *weight,
            });
        }
        let (poses, mut weights): (Vec<Pose>, Vec<f64>) = particles.into_iter().unzip();
        normalise(&mut weights)?;
        let particles = poses
            .into_iter()
            .map(|pose| {
                let support = supports.locate(&target, &pose);
                Particle::new(pose, support)
            })
            .collect();
        Ok(Self {
            target,
            supports,
            config,
            particles,
            observed: weights.clone(),
            weights,
            votes: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            detected: None,
        })
    }

    /// Forgets every observation: `N` fresh particles uniform over the free supported
    /// locations of `scene` (the next draw of the belief's random stream), weighted by the
    /// semantic prior, which describes where to look rather than what was seen.
    pub fn reinitialise(&mut self, scene: &Scene) -> Result<(), BeliefError> {
        let world = CollisionWorld::new(scene);
        let ignored: Vec<ObjectId> = scene.target().map(SceneObject::id).into_iter().collect();
        let free = FreeSpace {
            world: &world,
            ignored: &ignored,
        };
        let n = self.config.num_particles;
        let attempts = self.config.max_attempts_per_particle;
        let stream_seed = self.rng.next_u64();
        let (target, supports) = (&self.target, &self.supports);
        let drawn: Vec<Option<Particle>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut rng = particle_rng(stream_seed, i);
                (0..attempts).find_map(|_| {
                    let (index, pose) = supports.propose(target, &mut rng);
                    let area = supports.get(index)?;
                    free.is_free(target, area, &pose)
                        .then(|| Particle::new(pose, Some(index)))
                })
            })
            .collect();
        let found = drawn.iter().filter(|p| p.is_some()).count();
        if found < n {
            return Err(BeliefError::NoFreeLocation {
                found,
                wanted: n,
                attempts,
            });
        }
        self.particles = drawn.into_iter().flatten().collect();
        self.observed = vec![1.0 / n as f64; n];
        self.refresh_weights();
        self.detected = None;
        Ok(())
    }

    /// The target model.
    pub fn target(&self) -> &TargetModel {
        &self.target
    }

    /// The supports particles stand on.
    pub fn supports(&self) -> &SupportSet {
        &self.supports
    }

    /// The settings.
    pub fn config(&self) -> &BeliefConfig {
        &self.config
    }

    /// The hypotheses `x^(i)`.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// The normalised belief weights `w^(i)`, in particle order.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The normalised observation weights (the belief without its semantic prior), in
    /// particle order.
    pub fn observation_weights(&self) -> &[f64] {
        &self.observed
    }

    /// How many semantic answers the prior averages.
    pub fn semantic_votes(&self) -> usize {
        self.votes.len()
    }

    /// Hypotheses with their weights.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (&Particle, f64)> + '_ {
        self.particles.iter().zip(self.weights.iter().copied())
    }

    /// Number of particles (1 after a detection, `N` otherwise).
    pub fn len(&self) -> usize {
        self.particles.len()
    }

    /// Whether there are no particles (never, for a constructed belief).
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    /// The observed pose, once the target has been detected.
    pub fn detected(&self) -> Option<&Pose> {
        self.detected.as_ref()
    }

    /// `1 / Σ w²`.
    pub fn effective_sample_size(&self) -> f64 {
        effective_sample_size(&self.weights)
    }

    /// `−Σ w ln w`, nats.
    pub fn entropy(&self) -> f64 {
        weight_entropy(&self.weights)
    }

    /// `ν(v, x^(i))` of every particle from `view`, in particle order (batched on rayon).
    pub fn visibilities(&self, view: &SensingView) -> Result<Vec<f64>, BeliefError> {
        let model = self.config.visibility;
        Ok(self
            .target_pixels(view)?
            .into_iter()
            .map(|pixels| model.nu(pixels))
            .collect())
    }

    /// The rendered pixel counts of every particle from `view` (batched on rayon).
    pub fn target_pixels(&self, view: &SensingView) -> Result<Vec<TargetPixels>, BeliefError> {
        view.target_pixels_many(&self.target, self.particles.par_iter().map(Particle::pose))
    }

    /// A `Detect` from `view` failed: `w̃_i = w_i · [1 − p_det · ν(v, x_i)]`, normalise,
    /// resample if the effective sample size fell below the threshold.
    pub fn update_failed_detection(
        &mut self,
        view: &SensingView,
        p_det: f64,
    ) -> Result<UpdateReport, BeliefError> {
        self.update(view, p_det, None)
    }

    /// A failed `Detect` from `view` followed by semantic shaping of the same observation,
    /// in the paper's order: `w̃_i = w_i [1 − p_det ν_i]`, then
    /// `w̄_i ∝ w̃_i (ε + ℓ_sem(x_i))^λ_sem`, normalise, resample when needed. On error (e.g.
    /// every weight zero) the belief is unchanged.
    pub fn update(
        &mut self,
        view: &SensingView,
        p_det: f64,
        semantic: Option<&SemanticShaping>,
    ) -> Result<UpdateReport, BeliefError> {
        self.update_from_views(view, &[], p_det, semantic)
    }

    /// [`Self::update`] for a capture whose camera pose is known only up to the difference
    /// between `view` (the camera the executor reports) and `alternatives` (e.g. the
    /// viewpoint it was commanded to): `ν_i` is the mean of the visibilities from all of them,
    /// a two-point expectation over that pose error. A hypothesis seen only through a gap
    /// narrower than a pixel's ray spacing from one pose and not the other then counts half,
    /// instead of flickering between fully informative and not at all.
    pub fn update_from_views(
        &mut self,
        view: &SensingView,
        alternatives: &[SensingView],
        p_det: f64,
        semantic: Option<&SemanticShaping>,
    ) -> Result<UpdateReport, BeliefError> {
        check_probability("p_det", p_det)?;
        let mut nu = self.visibilities(view)?;
        for other in alternatives {
            for (n, m) in nu.iter_mut().zip(self.visibilities(other)?) {
                *n += m;
            }
        }
        let views = (1 + alternatives.len()) as f64;
        nu.iter_mut().for_each(|n| *n /= views);
        // The chance of detection under the belief the decision was taken on.
        let mut shaped = self.weights.clone();
        let detection_probability = apply_failed_detection(&mut shaped, &nu, p_det)?;
        let mut observed = self.observed.clone();
        apply_failed_detection(&mut observed, &nu, p_det)?;
        // The known scene grows and sharpens with every capture: a hypothesis drawn where the
        // target fitted then, but that a known object now overlaps, is no longer possible.
        // When the known scene leaves no hypothesis at all, it is the scene that is wrong
        // (an imagined shape too large), and the observation alone counts.
        let consistent: Vec<f64> = observed
            .iter()
            .zip(self.consistent_with(view))
            .map(|(w, free)| if free { *w } else { 0.0 })
            .collect();
        if consistent.iter().sum::<f64>() > 0.0 {
            observed = consistent;
        }
        let report = self.finish_update(observed, view, semantic, detection_probability, &nu)?;
        // A detection that fails no longer vouches for an earlier observed pose.
        self.detected = None;
        Ok(report)
    }

    /// Semantic shaping alone (e.g. of the first observation, before any `Detect`): the
    /// answer joins the prior with the occlusion cones of `view`'s camera (with no earlier
    /// answer, `w̄_i ∝ w_i (ε + ℓ_sem(x_i))^λ_sem`). An uninformative shaping (an
    /// abstention, `λ_sem = 0`) leaves the belief untouched.
    pub fn shape_semantically(
        &mut self,
        view: &SensingView,
        shaping: &SemanticShaping,
    ) -> Result<UpdateReport, BeliefError> {
        if !shaping.is_informative() {
            // Nothing to shape by: the weights stay exactly as they are.
            let ess = self.effective_sample_size();
            return Ok(UpdateReport {
                detection_probability: 0.0,
                visible_particles: 0,
                semantic_applied: false,
                ess_before_resampling: ess,
                resampled: false,
                ess,
            });
        }
        let observed = self.observed.clone();
        self.finish_update(observed, view, Some(shaping), 0.0, &[])
    }

    /// `ℓ_sem(x_i)` of every particle for the cones of `view`.
    pub fn semantic_likelihoods(&self, view: &SensingView, shaping: &SemanticShaping) -> Vec<f64> {
        let cones = view.occlusion_cones();
        self.particles
            .par_iter()
            .map(|p| shaping.semantic_likelihood(&p.position(), cones))
            .collect()
    }

    /// A `Detect` found the target at `pose`: the hypothesis is replaced by the observation.
    pub fn observe_detection(&mut self, pose: Pose) {
        let support = self.supports.locate(&self.target, &pose);
        self.particles = vec![Particle::new(pose, support)];
        self.observed = vec![1.0];
        self.weights = vec![1.0];
        self.detected = Some(pose);
    }

    /// The maximum-weight particle and its weight (the ghost target of determinization, Sec.
    /// IV-D); the first one on ties. `None` only for an empty belief.
    pub fn most_likely(&self) -> Option<(&Particle, f64)> {
        let mut best: Option<(&Particle, f64)> = None;
        for (particle, weight) in self.iter() {
            if best.is_none_or(|(_, w)| weight > w) {
                best = Some((particle, weight));
            }
        }
        best
    }

    /// Every occupied cell of side [`BeliefConfig::mode_cell_size`] as a mode, heaviest
    /// first: the alternatives to the top mode.
    pub fn modes(&self) -> Vec<BeliefMode> {
        let entries = self.iter().map(|(p, w)| {
            let support = p
                .support()
                .and_then(|s| self.supports.get(s))
                .map(|a| a.name.as_str());
            (p.position(), w, support)
        });
        ranked_modes(entries, self.config.mode_cell_size)
    }

    /// ESS, entropy and the top mode, for narration.
    pub fn summary(&self) -> BeliefSummary {
        BeliefSummary {
            particles: self.len(),
            effective_sample_size: self.effective_sample_size(),
            entropy: self.entropy(),
            max_entropy: (self.len().max(1) as f64).ln(),
            top_mode: self.modes().into_iter().next(),
            detected: self.detected.is_some(),
        }
    }

    /// Whether each particle stands free of `view`'s known objects (on its support, when it
    /// has one).
    fn consistent_with(&self, view: &SensingView) -> Vec<bool> {
        let free = FreeSpace {
            world: view.collision_world(),
            ignored: view.ignored(),
        };
        let (target, supports) = (&self.target, &self.supports);
        self.particles
            .par_iter()
            .map(|p| match p.support().and_then(|s| supports.get(s)) {
                Some(area) => free.is_free(target, area, p.pose()),
                None => !free
                    .world
                    .shape_collides(target.shape(), p.pose(), free.ignored),
            })
            .collect()
    }

    /// `π(x_i)` of every particle: the mean of the votes' shaping factors (1 without votes).
    fn semantic_prior(&self) -> Vec<f64> {
        let votes = &self.votes;
        self.particles
            .par_iter()
            .map(|p| {
                let x = p.position();
                let total: f64 = votes
                    .iter()
                    .map(|v| {
                        v.shaping
                            .factor(v.shaping.semantic_likelihood(&x, &v.cones))
                    })
                    .sum();
                total / votes.len() as f64
            })
            .collect()
    }

    /// The belief weights from the observation weights and the prior.
    fn refresh_weights(&mut self) {
        if self.votes.is_empty() {
            self.weights = self.observed.clone();
            return;
        }
        let mut weights: Vec<f64> = self
            .observed
            .iter()
            .zip(self.semantic_prior())
            .map(|(w, pi)| w * pi)
            .collect();
        // Every factor is at least ε^λ > 0, so only an underflow of all products could
        // leave nothing; the observations alone then stand.
        self.weights = match normalise(&mut weights) {
            Ok(_) => weights,
            Err(_) => self.observed.clone(),
        };
    }

    /// Takes the normalised `observed` weights, adds the informative `semantic` answer to
    /// the prior, resamples when the observation weights degenerate, and recomputes the
    /// belief weights; on error the belief is unchanged.
    fn finish_update(
        &mut self,
        mut observed: Vec<f64>,
        view: &SensingView,
        semantic: Option<&SemanticShaping>,
        detection_probability: f64,
        nu: &[f64],
    ) -> Result<UpdateReport, BeliefError> {
        normalise(&mut observed)?;
        self.observed = observed;
        let semantic_applied = match semantic.filter(|s| s.is_informative()) {
            Some(shaping) => {
                if self.votes.len() == MAX_SEMANTIC_VOTES {
                    self.votes.remove(0);
                }
                self.votes.push(SemanticVote {
                    shaping: shaping.clone(),
                    cones: view.occlusion_cones().to_vec(),
                });
                true
            }
            None => false,
        };
        let ess_before_resampling = effective_sample_size(&self.observed);
        let threshold = self.config.resample_threshold * self.len() as f64;
        let resampled = self.len() > 1 && ess_before_resampling < threshold;
        if resampled {
            self.resample(view);
        }
        self.refresh_weights();
        Ok(UpdateReport {
            detection_probability,
            visible_particles: nu.iter().filter(|v| **v > 0.0).count(),
            semantic_applied,
            ess_before_resampling,
            resampled,
            ess: self.effective_sample_size(),
        })
    }

    /// Systematic resampling, then each duplicate is jittered on its support to a free
    /// location of `view`'s known scene.
    fn resample(&mut self, view: &SensingView) {
        let u0: f64 = self.rng.random();
        let picks = systematic_resample(&self.observed, u0);
        let stream_seed = self.rng.next_u64();
        let free = FreeSpace {
            world: view.collision_world(),
            ignored: view.ignored(),
        };
        let jitter = self.config.jitter;
        let (target, supports, old) = (&self.target, &self.supports, &self.particles);
        let particles: Vec<Particle> = picks
            .par_iter()
            .enumerate()
            .filter_map(|(k, &i)| {
                let source = old.get(i)?;
                // Picks are ascending, so a repeat of the previous pick is a duplicate.
                let duplicate = k > 0 && picks.get(k - 1) == Some(&i);
                if !duplicate {
                    return Some(source.clone());
                }
                let mut rng = particle_rng(stream_seed, k);
                Some(jittered(source, target, supports, &free, &jitter, &mut rng))
            })
            .collect();
        let n = particles.len().max(1);
        self.particles = particles;
        self.observed = vec![1.0 / n as f64; self.particles.len()];
        self.weights = self.observed.clone();
    }
}

/// A copy of `source` moved by Gaussian noise on its support, or the exact copy when no try
/// lands on a free location (or the particle stands on no known support).
fn jittered(
    source: &Particle,
    target: &TargetModel,
    supports: &SupportSet,
    free: &FreeSpace<'_>,
    jitter: &super::config::ResampleJitter,
    rng: &mut ChaCha8Rng,
) -> Particle {
    let Some((index, area)) = source
        .support()
        .and_then(|i| supports.get(i).map(|a| (i, a)))
    else {
        return source.clone();
    };
    let (x, y, yaw) = area.local_coordinates(source.pose());
    for _ in 0..jitter.attempts {
        let (dx, dy) = standard_normal_pair(rng);
        let (dyaw, _) = standard_normal_pair(rng);
        let yaw = if target.is_yaw_symmetric() {
            yaw
        } else {
            yaw + dyaw * jitter.yaw_std
        };
        let pose = area.standing_pose(
            target,
            x + dx * jitter.position_std,
            y + dy * jitter.position_std,
            yaw,
        );
        if free.is_free(target, area, &pose) {
            return Particle::new(pose, Some(index));
        }
    }
    source.clone()
}

/// The random stream of particle `index` under `seed` (independent of thread scheduling).
fn particle_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// Two independent standard normal draws (Box–Muller).
fn standard_normal_pair(rng: &mut impl Rng) -> (f64, f64) {
    // 1 − U lies in (0, 1], so the logarithm is finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    let radius = (-2.0 * u1.ln()).sqrt();
    let angle = std::f64::consts::TAU * u2;
    (radius * angle.cos(), radius * angle.sin())
}
