//! The loop (the paper's Fig. 2) as an application of the engine ([`crate::tamp::run`]):
//! observe, update the belief, imagine the scene, put a ghost target at the most likely
//! particle and pose the iteration's problem; the engine decides (K skeletons, priced),
//! refines the cheapest that refines, and executes it until a detection fails or the scene
//! changes; then the loop replans, within a budget of replans.

use nalgebra::Point3;

use crate::belief::{
    BeliefConfig, BeliefMode, ClusterOption, NoSemantics, OpenAiConfig, OpenAiScorer,
    ParticleBelief, SemanticAnswer, SemanticQuery, SemanticScorer, SemanticShaping, SensingView,
    SimulatedScorer, SimulatedTruth, SupportSelection, TargetModel, VisibilityModel,
};
use crate::config::{ImaginationKind, PlannerParams, SemanticConfig};
use crate::exec::{CaptureSource, Executor, Observation, RobotState};
use crate::geometry::{ObjectId, Pose, Scene};
use crate::pddl::ast::{Domain, StreamFile};
use crate::record::Recorder;
use crate::refine::refined_plan::RefinedActionRecord;
use crate::refine::{ExecutionPrimitive, RefinedAction, RefinerConfig};
use crate::render::viewpoints::{CameraMount, PANDA_CAMERA_LINK};
use crate::render::{Camera, RenderFilter};
use crate::robot::{JointTrajectory, RobotModel};
use crate::scenario::ScenarioTruth;
use crate::streams::{RobotContext, StreamParams, StreamSet, Value};
use crate::tamp::{
    Application, Bound, Done, Engine, Execution, ExecutionWatch, PlanOutcome, Posed, PosedProblem,
    Proceed, SymbolicMemo, on_pool,
};

use super::blockers::GraspBlockers;
use super::error::RunError;
use super::imagination::SceneMemory;
use super::occluders::occluders_of_target;
use super::planning_problem::{PlanningProblem, ProblemState};
use super::trial_record::{BeliefRecord, IterationRecord, TrialRecord, median};

/// Most objects offered to the search as occluders in one decision.
pub const MAX_OCCLUDERS: usize = 4;
/// Most objects offered to the search as movable in one decision: occluders and what blocks
/// the grasps of the target and of them.
pub const MAX_OFFERED: usize = 6;
/// Modes of the belief tried, heaviest first, for a ghost the arm could fetch.
const GHOST_MODES: usize = 8;
/// A lighter mode stands in for the heaviest one because the arm could fetch from it only
/// while it holds at least this share of the heaviest mode's mass.
const FETCHABLE_MASS_SHARE: f64 = 0.25;

/// Everything a trial needs, loaded and checked.
pub struct TrialSetup {
    /// The domain.
    pub domain: Domain,
    /// All stream files merged.
    pub stream_file: StreamFile,
    /// The bound streams.
    pub streams: StreamSet,
    /// The true scene the executor starts from (the simulator's; the planner never reads it).
    pub scene: Scene,
    /// The scenario's ground truth (for the simulated scorer), when known.
    pub truth: Option<ScenarioTruth>,
    /// Planner parameters.
    pub params: PlannerParams,
    /// Semantic scorer.
    pub semantic: SemanticConfig,
    /// Imagination.
    pub imagination: ImaginationKind,
    /// Refinement budgets.
    pub refiner: RefinerConfig,
}

pub use crate::tamp::{Narrator, Silent, stream_params};

/// The streams' view of the Panda `model` (its tool point as the tip) in the executor's
/// `state`, without a camera mount.
pub fn panda_context(model: &RobotModel, state: &RobotState) -> Result<RobotContext, RunError> {
    crate::tamp::panda_context(model, state).map_err(RunError::Setup)
}

/// The scorer of `config` for this trial (the simulated one needs the ground truth).
pub fn semantic_scorer(
    config: &SemanticConfig,
    truth: Option<&SimulatedTruth>,
    seed: u64,
) -> Result<Box<dyn SemanticScorer>, RunError> {
    match config {
        SemanticConfig::None => Ok(Box::new(NoSemantics)),
        SemanticConfig::Simulated { accuracy } => {
            let truth = truth.cloned().ok_or_else(|| {
                RunError::Setup(
                    "semantic.scorer = \"simulated\" needs to know which occluder hides the target, and this scene does not say"
                        .into(),
                )
            })?;
            Ok(Box::new(
                SimulatedScorer::new(truth, *accuracy, seed)
                    .map_err(|e| RunError::Setup(format!("semantic.accuracy: {e}")))?,
            ))
        }
        SemanticConfig::OpenAi {
            endpoint,
            model,
            api_key_env,
            timeout_s,
            retries,
        } => {
            let api_key = api_key_env.as_ref().and_then(|v| std::env::var(v).ok());
            let config = OpenAiConfig {
                base_url: endpoint.clone(),
                model: model.clone(),
                api_key,
                timeout: std::time::Duration::try_from_secs_f64(*timeout_s)
                    .map_err(|e| RunError::Setup(format!("semantic.timeout_s: {e}")))?,
                retries: u32::try_from(*retries).unwrap_or(u32::MAX),
                ..OpenAiConfig::default()
            };
            Ok(Box::new(
                OpenAiScorer::new(config).map_err(|e| RunError::Setup(format!("semantic: {e}")))?,
            ))
        }
    }
}

/// What the simulated scorer should answer: the scenario's truth, or else the object that
/// covers most of the target from the first camera in the true scene.
pub fn simulated_truth(
    truth: Option<&ScenarioTruth>,
    scene: &Scene,
    camera: &Camera,
) -> Option<SimulatedTruth> {
    if let Some(t) = truth {
        if let Some(c) = &t.true_cluster {
            return Some(SimulatedTruth::Cluster(c.clone()));
        }
        return Some(SimulatedTruth::Occluder(t.hiding_occluder.clone()));
    }
    super::occluders::occluders_of_target(scene, std::slice::from_ref(camera), 1)
        .into_iter()
        .next()
        .map(SimulatedTruth::Occluder)
}

/// Where the simulator's mounted camera (on [`PANDA_CAMERA_LINK`], as its default
/// [`crate::exec::sim::CameraConfig`] puts it) sits in the tool link's frame, so that a
/// viewpoint reached by the streams' IK is the camera the executor captures from.
fn camera_on_tool(
    model: &RobotModel,
    tool: crate::robot::LinkId,
    q: &[f64],
) -> Result<CameraMount, RunError> {
    let kin = |e: crate::robot::KinematicsError| RunError::Setup(e.to_string());
    let camera_link = model.require_link(PANDA_CAMERA_LINK).map_err(kin)?;
    let world_from_tool = model.link_pose(q, tool).map_err(kin)?;
    let world_from_camera_link = model.link_pose(q, camera_link).map_err(kin)?;
    Ok(CameraMount {
        link_from_camera: world_from_tool.inverse()
            * world_from_camera_link
            * CameraMount::default().link_from_camera,
    })
}

/// The state of one trial.
struct Trial<'s> {
    setup: &'s TrialSetup,
    narrator: &'s mut dyn Narrator,
    recorder: &'s mut dyn Recorder,
    /// Run time for the log: executed motion time plus a fixed time per capture, seconds.
    clock: f64,
    model: RobotModel,
    target: TargetModel,
    memory: SceneMemory,
    blockers: GraspBlockers<'s>,
    belief: ParticleBelief,
    /// Asked at every observation that does not detect the target (Sec. III's step 1).
    scorer: Option<Box<dyn SemanticScorer>>,
    stream_params: StreamParams,
    located: Option<Pose>,
    /// The ghost of the current iteration (none before the first, or once located).
    ghost: Option<Pose>,
    held: Option<String>,
    held_grasp: Option<crate::streams::Grasp>,
    last_camera: Option<Camera>,
    focus: Option<Point3<f64>>,
    trajectory_length: f64,
    occluders_removed: usize,
    detections: usize,
    /// The record of the iteration under way.
    pending: Option<IterationRecord>,
    /// The iteration whose capture first detected the target (0 for the first look).
    detected_at: Option<usize>,
    /// Occluders moved by then.
    removals_at_detection: Option<usize>,
    /// What the last removal of the plan under way did, for the iteration's outcome.
    last_removal: Option<String>,
    iterations: Vec<IterationRecord>,
}

/// Log time one capture takes, seconds.
const CAPTURE_TIME: f64 = 0.5;

/// Runs one trial on `exec`, whose scene is `setup.scene`, narrating to `narrator` and
/// logging to `recorder` (a [`crate::record::NullRecorder`] logs nothing).
pub fn run_trial(
    setup: &TrialSetup,
    exec: &mut dyn Executor,
    narrator: &mut dyn Narrator,
    recorder: &mut dyn Recorder,
) -> Result<TrialRecord, RunError> {
    let params = &setup.params;
    let target = TargetModel::from_scene(&setup.scene)?;
    let memory = SceneMemory::new(&setup.scene, setup.imagination)?;
    let belief_config = BeliefConfig {
        num_particles: params.particles,
        supports: if params.search_supports.is_empty() {
            SupportSelection::Surfaces
        } else {
            SupportSelection::Named(params.search_supports.clone())
        },
        // The executor's detection threshold, so a hypothesis the detector would have seen
        // loses its weight and one it would have missed keeps most of it.
        visibility: VisibilityModel::GradedDetection {
            min_target_pixels: params.min_target_pixels,
        },
        ..BeliefConfig::default()
    };
    let belief = ParticleBelief::new(memory.scene(), target.clone(), belief_config, params.seed)?;
    setup.streams.reset_stats();
    let mut trial = Trial {
        setup,
        narrator,
        recorder,
        clock: 0.0,
        model: RobotModel::panda(),
        target,
        blockers: GraspBlockers::new(&setup.streams, &stream_params(params))?,
        memory,
        belief,
        scorer: None,
        stream_params: stream_params(params),
        located: None,
        ghost: None,
        held: None,
        held_grasp: None,
        last_camera: None,
        focus: None,
        trajectory_length: 0.0,
        occluders_removed: 0,
        detections: 0,
        pending: None,
        detected_at: None,
        removals_at_detection: None,
        last_removal: None,
        iterations: Vec::new(),
    };
    trial.run(exec)
}

impl Trial<'_> {
    fn run(&mut self, exec: &mut dyn Executor) -> Result<TrialRecord, RunError> {
        let params = self.setup.params.clone();
        let start = std::time::Instant::now();
        let tcp = exec.robot_state()?.tcp;
        self.focus = Some(Point3::from(tcp.translation.vector));
        // The first look, from wherever the camera points at the start.
        let first = exec.capture(&CaptureSource::Mounted)?;
        self.log_observation(&first)?;
        let scorer_truth = simulated_truth(
            self.setup.truth.as_ref(),
            &exec
                .scene_snapshot()
                .unwrap_or_else(|_| self.setup.scene.clone()),
            &first.camera,
        );
        let scorer = semantic_scorer(
            &self.setup.semantic,
            scorer_truth.as_ref(),
            crate::robot::derive_seed(params.seed, 0x5e3a),
        )?;
        let semantic_name = scorer.name();
        // Without a scorer there is no image to render for one.
        if !matches!(self.setup.semantic, SemanticConfig::None) {
            self.scorer = Some(scorer);
        }
        let first_outcome = self.observe(&first, None, exec)?;
        self.narrator.say(&format!("start: {first_outcome}"));

        // Search, pricing, binding, refinement and execution are the engine's; the trial
        // poses each iteration's problem and follows what execution observes.
        let limit = std::time::Duration::try_from_secs_f64(params.time_limit_s)
            .map_err(|e| RunError::Setup(format!("planner.time_limit_s: {e}")))?;
        let memo = SymbolicMemo::new();
        let setup = self.setup;
        let engine = Engine {
            domain: &setup.domain,
            stream_file: &setup.stream_file,
            streams: &setup.streams,
            planner: &setup.params,
            refiner: &setup.refiner,
            deadline: Some(start + limit),
            memo: Some(&memo),
        };
        let mut ended = crate::tamp::run(&engine, self, exec)?;
        if let Some(mut record) = self.pending.take() {
            record.outcome = "stopped".into();
            self.iterations.push(record);
        }
        let grasped = self.held.as_deref() == Some(self.target.name());
        if grasped {
            ended = "target grasped".into();
        }
        let iterations = std::mem::take(&mut self.iterations);
        let decision_times: Vec<f64> = iterations.iter().map(|i| i.decision_time_s).collect();
        let refinement_time_s = iterations.iter().map(|i| i.refinement.time_s).sum();
        let skeletons_considered = iterations.iter().map(|i| i.skeletons_considered).sum();
        let skeletons_tried = iterations
            .iter()
            .map(|i| i.refinement.skeletons_tried)
            .sum();
        let candidates_tried = iterations
            .iter()
            .map(|i| i.refinement.candidates_tried)
            .sum();
        let record = TrialRecord {
            method: params.method.name().to_string(),
            semantic: semantic_name,
            seed: params.seed,
            success: grasped,
            detected: self.located.is_some() || grasped,
            grasped,
            replans: iterations.len().saturating_sub(1),
            replans_to_detection: self.detected_at,
            removals_to_detection: self.removals_at_detection,
            occluders_removed: self.occluders_removed,
            trajectory_length_m: self.trajectory_length,
            decision_time_s: decision_times.iter().sum(),
            median_decision_time_s: median(&decision_times),
            refinement_time_s,
            skeletons_considered,
            skeletons_tried,
            candidates_tried,
            detections: self.detections,
            interrupted: ended == crate::tamp::replanning::INTERRUPTED,
            ended,
            iterations,
            streams: self.setup.streams.named_stats(),
            streams_never_succeeded: self.setup.streams.never_succeeded(),
        };
        let located = self.located;
        self.log_state(located.as_ref(), exec)?;
        self.log_event(
            "outcome",
            &serde_json::json!({
                "success": record.success,
                "ended": record.ended,
                "replans": record.replans,
                "occluders_removed": record.occluders_removed,
            }),
        )?;
        Ok(record)
    }

    /// Folds an observation into the belief and the scene memory; returns a narration.
    fn observe(
        &mut self,
        observation: &Observation,
        commanded: Option<&Camera>,
        exec: &mut dyn Executor,
    ) -> Result<String, RunError> {
        self.detections += 1;
        self.last_camera = Some(observation.camera.clone());
        let pose = *commanded.unwrap_or(&observation.camera).pose();
        self.stream_params.exhausted_views.push(pose);
        self.memory.observe(observation, exec)?;
        if let Some(pose) = observation.detected {
            self.belief.observe_detection(pose);
            self.located = Some(pose);
            if self.detected_at.is_none() {
                self.detected_at = Some(self.pending.as_ref().map_or(0, |r| r.iteration));
                self.removals_at_detection = Some(self.occluders_removed);
            }
            return Ok(format!(
                "target seen at ({:.3}, {:.3}, {:.3})",
                pose.translation.x, pose.translation.y, pose.translation.z
            ));
        }
        let view = SensingView::new(self.memory.scene(), observation.camera.clone())?;
        let mut shaping = None;
        let mut said = String::from("target not seen");
        if let Some(ghost) = self.ghost {
            let px = view.target_pixels(&self.target, &ghost)?;
            said.push_str(&format!(
                " (the ghost would have shown {} of {} pixels{})",
                px.visible,
                px.silhouette,
                if px.centre_visible {
                    ", centre in sight"
                } else {
                    ""
                }
            ));
        }
        if let Some(mut scorer) = self.scorer.take() {
            let answer = self.semantic_shaping(scorer.as_mut(), observation, exec);
            self.scorer = Some(scorer);
            match answer {
                Ok(Some(s)) => shaping = Some(s),
                Ok(None) => {}
                Err(e) => said.push_str(&format!(" (semantic scorer skipped: {e})")),
            }
        }
        let alternatives = match commanded {
            Some(c) => vec![SensingView::new(self.memory.scene(), c.clone())?],
            None => Vec::new(),
        };
        let report = self.belief.update_from_views(
            &view,
            &alternatives,
            self.setup.params.p_det,
            shaping.as_ref(),
        )?;
        said.push_str(&format!(
            "; belief: {} particles visible, ESS {:.0}{}",
            report.visible_particles,
            report.ess,
            if report.semantic_applied {
                ", shaped by the semantic scorer"
            } else {
                ""
            }
        ));
        Ok(said)
    }

    fn semantic_shaping(
        &mut self,
        scorer: &mut dyn SemanticScorer,
        observation: &Observation,
        exec: &mut dyn Executor,
    ) -> Result<Option<SemanticShaping>, RunError> {
        let truth = exec.scene_snapshot()?;
        let clusters: Vec<ClusterOption> = self
            .setup
            .truth
            .as_ref()
            .map(|t| {
                t.clusters
                    .iter()
                    .map(|c| ClusterOption {
                        name: c.name.clone(),
                        members: c.members.clone(),
                    })
                    .collect()
            })
            .unwrap_or_default();
        // The strict check: the real image must not show a single target pixel.
        let query = SemanticQuery::from_scene(
            &truth,
            &observation.camera,
            &RenderFilter::all(),
            &self.target,
            clusters,
        )?;
        let answer = scorer.score(&query)?;
        if let SemanticAnswer::Abstain { reason } = &answer {
            if !matches!(self.setup.semantic, SemanticConfig::None) {
                self.narrator.say(&format!(
                    "semantic scorer {} abstained: {reason}",
                    scorer.name()
                ));
            }
            return Ok(None);
        }
        self.narrator
            .say(&format!("semantic scorer {}: {answer:?}", scorer.name()));
        Ok(Some(SemanticShaping::new(
            &answer,
            self.setup.params.lambda_sem,
        )?))
    }

    /// The most likely target pose: the heaviest particle of the belief's densest cell.
    ///
    /// After resampling, particles carry equal weights and the single heaviest one is an
    /// arbitrary tie; the mass of a small cell of space measures likelihood instead, and its
    /// heaviest particle (nearest the cell's mean on ties) stands for it.
    fn most_likely_pose(&self) -> Option<Pose> {
        let summary = self.belief.summary();
        let Some(mode) = summary.top_mode else {
            return self.belief.most_likely().map(|(p, _)| *p.pose());
        };
        self.heaviest_near(&mode.position)
            .or_else(|| self.belief.most_likely().map(|(p, _)| *p.pose()))
    }

    /// The heaviest particle within a mode cell of `position` (ties: the nearer).
    fn heaviest_near(&self, position: &Point3<f64>) -> Option<Pose> {
        let cell = self.belief.config().mode_cell_size;
        self.belief
            .iter()
            .map(|(p, w)| (p, w, (p.position() - position).norm()))
            .filter(|(_, _, d)| *d <= cell)
            .min_by(|a, b| b.1.total_cmp(&a.1).then(a.2.total_cmp(&b.2)))
            .map(|(p, _, _)| *p.pose())
    }

    /// The ghost's pose: the most likely particle at which the target could be fetched at
    /// all, i.e. where the grasp and IK streams reach it once objects that can themselves
    /// be picked are moved (see [`GraspBlockers::fetchable`]). A hypothesis the arm could
    /// never fetch from leads to no plan whatever is moved; among the [`GHOST_MODES`]
    /// heaviest modes the first fetchable one is taken, as long as it holds at least
    /// [`FETCHABLE_MASS_SHARE`] of the heaviest mode's mass, and the most likely particle
    /// otherwise: looking where the target almost surely is not, because it could be fetched
    /// from there, only burns the replans (failed looks there leave the heavy mode as it is).
    fn fetchable_ghost(&mut self, robot: &RobotContext) -> Result<(Scene, Pose), RunError> {
        let first = self
            .most_likely_pose()
            .ok_or_else(|| RunError::NoGhost(self.target.name().into()))?;
        let modes = self.belief.modes();
        let mut candidates = vec![first];
        candidates.extend(
            stand_in_modes(&modes)
                .into_iter()
                .filter_map(|m| self.heaviest_near(&m.position)),
        );
        for pose in candidates {
            let Ok(scene) = self.scene_with_ghost(pose) else {
                continue;
            };
            if self.blockers.fetchable(&scene, robot, self.target.name()) {
                return Ok((scene, pose));
            }
        }
        Ok((self.scene_with_ghost(first)?, first))
    }

    /// The planning scene with a ghost target at the most likely fetchable particle (or
    /// the detection).
    fn determinize(&mut self, robot: &RobotContext) -> Result<(Scene, Pose), RunError> {
        match self.located {
            Some(p) => Ok((self.scene_with_ghost(p)?, p)),
            None => self.fetchable_ghost(robot),
        }
    }

    /// The hypothesis with the ghost target at `pose`.
    fn scene_with_ghost(&self, pose: Pose) -> Result<Scene, RunError> {
        let mut scene = self.memory.scene().clone();
        if let Some(seen) = scene.find(self.target.name()).map(|o| o.id()) {
            // Detected: the imagination placed it; the ghost at the detection stands for it.
            scene.remove(seen);
        }
        if let Some(held) = &self.held
            && let Some((id, pose)) = scene.find(held).map(|o| (o.id(), *o.pose()))
        {
            // What the hand holds is not on the shelf; the plan starts with it in hand, and
            // the streams that place it still need its shape.
            scene
                .set_pose(id, crate::evaluate::parked(Some(pose)))
                .map_err(|e| RunError::Imagine(e.to_string()))?;
        }
        let ghost = crate::geometry::SceneObject::new(
            self.target.name(),
            self.target.shape().clone(),
            pose,
        )
        .with_colour(self.target.colour());
        let id = scene
            .insert(ghost)
            .map_err(|e| RunError::Imagine(e.to_string()))?;
        scene
            .set_target(Some(id))
            .map_err(|e| RunError::Imagine(e.to_string()))?;
        Ok(scene)
    }

    /// Ends the iteration under way with `outcome`: narrated, logged and kept.
    fn finish_iteration(&mut self, outcome: String) -> Result<(), RunError> {
        if self.pending.is_some() {
            self.narrator.say(&format!("  -> {outcome}"));
        }
        self.keep_iteration(outcome)
    }

    /// Ends the iteration under way with `outcome`, logged and kept (already narrated).
    fn keep_iteration(&mut self, outcome: String) -> Result<(), RunError> {
        let Some(mut record) = self.pending.take() else {
            return Ok(());
        };
        record.outcome = outcome;
        self.log_event("iteration", &record)?;
        self.iterations.push(record);
        Ok(())
    }

    /// Logs the true and believed scenes, the robot and the belief at the current time.
    fn log_state(&mut self, ghost: Option<&Pose>, exec: &mut dyn Executor) -> Result<(), RunError> {
        let t = self.clock;
        let rec = |e: crate::record::RecordError| RunError::Record(e.to_string());
        if let Ok(truth) = exec.scene_snapshot() {
            self.recorder
                .scene(t, "/scene/truth", &truth)
                .map_err(rec)?;
        }
        self.recorder
            .scene(t, "/scene/imagined", self.memory.scene())
            .map_err(rec)?;
        // After a lost link the robot cannot say where it is; the log goes on without it.
        if let Ok(state) = exec.robot_state() {
            self.recorder
                .robot(t, &self.model, &state.base, &state.joints)
                .map_err(rec)?;
        }
        self.recorder.ghost(t, &self.target, ghost).map_err(rec)?;
        self.recorder.particles(t, &self.belief).map_err(rec)
    }

    /// Logs a capture.
    fn log_observation(&mut self, observation: &Observation) -> Result<(), RunError> {
        let rec = |e: crate::record::RecordError| RunError::Record(e.to_string());
        self.clock += CAPTURE_TIME;
        let t = self.clock;
        self.recorder
            .camera(t, "mounted", &observation.camera)
            .map_err(rec)?;
        self.recorder
            .observation(t, "mounted", observation)
            .map_err(rec)
    }

    /// Logs a planner event.
    fn log_event<T: serde::Serialize>(&mut self, topic: &str, event: &T) -> Result<(), RunError> {
        let value =
            serde_json::to_value(event).map_err(|e| RunError::Record(format!("{topic}: {e}")))?;
        self.recorder
            .event(self.clock, topic, &value)
            .map_err(|e| RunError::Record(e.to_string()))
    }

    /// The cameras occluders are judged from: the last one looked through and every fourth
    /// candidate viewpoint around the ghost.
    fn judging_cameras(&self, scene: &Scene, ghost: &Pose, params: &StreamParams) -> Vec<Camera> {
        let mut cameras: Vec<Camera> = self.last_camera.iter().cloned().collect();
        let centre = self.target.center_at(ghost);
        if let Ok((_, views)) =
            crate::render::viewpoints::scene_viewpoints(scene, &centre, &params.viewpoints)
        {
            cameras.extend(
                views
                    .iter()
                    .step_by(4)
                    .filter_map(|v| v.camera(params.render_size, params.render_size).ok()),
            );
        }
        cameras
    }

    /// Adds the planar distance from the last focus point to `p`.
    fn travel_to(&mut self, p: Point3<f64>) {
        if let Some(f) = self.focus {
            self.trajectory_length += ((p.x - f.x).powi(2) + (p.y - f.y).powi(2)).sqrt();
        }
        self.focus = Some(p);
    }
}

impl ExecutionWatch for Trial<'_> {
    type Error = RunError;

    fn object_id(
        &mut self,
        name: &str,
        _exec: &mut dyn Executor,
    ) -> Result<Option<ObjectId>, RunError> {
        // Plans name the hypothesis' objects, whose ids are the executor's.
        Ok(self.memory.id_of(name))
    }

    fn before_motion(
        &mut self,
        _action: &RefinedAction,
        motion: &JointTrajectory,
        exec: &mut dyn Executor,
    ) -> Result<(), RunError> {
        let state = exec.robot_state()?;
        self.recorder
            .trajectory(self.clock, &self.model, &state.base, motion)
            .map_err(|e| RunError::Record(e.to_string()))?;
        self.clock += motion.duration();
        Ok(())
    }

    fn after_action(
        &mut self,
        action: &RefinedAction,
        done: Done<'_>,
        exec: &mut dyn Executor,
    ) -> Result<Proceed, RunError> {
        // Only the last action of the plan speaks for a plan that runs out of actions.
        self.last_removal = None;
        match (done, &action.primitive) {
            (Done::Captured(observation), ExecutionPrimitive::Sense { viewpoint, .. }) => {
                self.travel_to(Point3::from(viewpoint.viewpoint.eye.coords));
                self.log_observation(&observation)?;
                // The camera the viewpoint asked for, with the captured one's optics.
                let commanded = observation
                    .camera
                    .clone()
                    .with_pose(viewpoint.viewpoint.pose);
                let said = self.observe(&observation, Some(&commanded), exec)?;
                Ok(Proceed::Replan(format!("{}: {said}", action.pddl)))
            }
            (Done::Grasped { object, in_hand }, ExecutionPrimitive::Grasp { grasp, .. }) => {
                if let Some(c) = self.memory.scene().find(object).map(|o| o.aabb().center()) {
                    self.travel_to(c);
                }
                self.held = Some(object.to_string());
                // Carries are planned with the object where the hand really holds it, which
                // differs from the planned grasp by the IK tolerance (a degree turns the far
                // end of a tall box by several millimetres).
                self.held_grasp = grasp.clone().map(|g| crate::streams::Grasp {
                    object_from_tcp: in_hand.inverse(),
                    ..g
                });
                if object == self.target.name() {
                    return Ok(Proceed::Replan(format!("{}: target grasped", action.pddl)));
                }
                Ok(Proceed::Next)
            }
            (Done::Released { object }, _) => {
                self.held = None;
                self.held_grasp = None;
                self.occluders_removed += 1;
                let placed = action.values.iter().flatten().find_map(|v| match v {
                    Value::Pose(p) => Some(*p),
                    _ => None,
                });
                if let Some(p) = placed {
                    self.travel_to(Point3::from(p.translation.vector));
                }
                self.memory.moved(object, exec)?;
                // The scene changed: every view shows something new again. Only an
                // observation brings news the plan has not already counted on (Sec. III),
                // so the plan goes on, its next actions bound for this very removal.
                self.stream_params.exhausted_views.clear();
                let said = format!("{}: {object} moved out of the way", action.pddl);
                self.narrator.say(&format!("  -> {said}"));
                self.last_removal = Some(said);
                Ok(Proceed::Next)
            }
            _ => Ok(Proceed::Next),
        }
    }
}

impl Application for Trial<'_> {
    fn narrator(&mut self) -> &mut dyn Narrator {
        self.narrator
    }

    /// The iteration's problem: the belief's ghost in the imagined scene, the objects that
    /// hide it or block grasps, and the hand.
    fn pose(&mut self, iteration: usize, exec: &mut dyn Executor) -> Result<Posed, RunError> {
        if self.held.as_deref() == Some(self.target.name()) {
            return Ok(Posed::Done("target grasped".into()));
        }
        let setup = self.setup;
        let params = &setup.params;
        let state = exec.robot_state()?;
        let mut robot = panda_context(&self.model, &state)?;
        robot.camera_mount = camera_on_tool(&self.model, robot.tool_link, &state.joints)?;
        let (ghost_scene, ghost_pose) = self.determinize(&robot)?;
        self.ghost = self.located.is_none().then_some(ghost_pose);
        self.log_state(Some(&ghost_pose), exec)?;
        let summary = self.belief.summary();
        let cameras = self.judging_cameras(&ghost_scene, &ghost_pose, &self.stream_params);
        let seed = crate::robot::derive_seed(params.seed, 1 + iteration as u64);
        // Part of the decision: what hides the ghost, and what stands in the way of grasping
        // it or those.
        let blockers = &mut self.blockers;
        let target_name = self.target.name();
        let (obstructions, choosing_s) = on_pool(|| {
            let choosing = std::time::Instant::now();
            let occluders = occluders_of_target(&ghost_scene, &cameras, MAX_OCCLUDERS);
            let obstructions =
                blockers.obstructions(&ghost_scene, &robot, target_name, &occluders, MAX_OFFERED);
            (obstructions, choosing.elapsed().as_secs_f64())
        });
        let writing = std::time::Instant::now();
        let problem = PlanningProblem::object_search(
            &setup.domain,
            &ghost_scene,
            &ProblemState {
                target: target_name,
                target_located: self.located.is_some(),
                occluders: &obstructions.offered,
                held: self.held.as_deref().zip(self.held_grasp.clone()),
                grasp_options: &obstructions.options,
            },
        )?;
        let choosing_s = choosing_s + writing.elapsed().as_secs_f64();
        self.narrator.say(&format!(
            "iteration {iteration}: belief {summary}; ghost at ({:.2}, {:.2}, {:.2})",
            ghost_pose.translation.x, ghost_pose.translation.y, ghost_pose.translation.z,
        ));
        self.narrator
            .say(&format!("  movable: {}", obstructions.describe()));
        self.pending = Some(IterationRecord {
            iteration,
            belief: BeliefRecord::from(&summary),
            ghost: [
                ghost_pose.translation.x,
                ghost_pose.translation.y,
                ghost_pose.translation.z,
            ],
            occluders: problem.occluders.clone(),
            skeletons_considered: 0,
            chosen: None,
            estimated_cost: None,
            cost_terms: Vec::new(),
            executed: Vec::new(),
            decision_time_s: choosing_s,
            refinement: Default::default(),
            outcome: String::new(),
        });
        // Motions keep out of the space no capture has seen, except where the ghost stands
        // (the target is picked there) and the objects the robot knows of.
        let keep_out: std::sync::Arc<[crate::geometry::KeepOutBox]> =
            std::sync::Arc::from(self.memory.keep_out(&ghost_scene));
        Ok(Posed::Plan(Box::new(PosedProblem {
            problem: problem.problem,
            values: problem.values,
            scene: ghost_scene,
            robot,
            params: StreamParams {
                keep_out,
                ..self.stream_params.clone()
            },
            seed,
        })))
    }

    fn planned(
        &mut self,
        _iteration: usize,
        _posed: &PosedProblem,
        outcome: &PlanOutcome,
    ) -> Result<(), RunError> {
        let Some(record) = self.pending.as_mut() else {
            return Ok(());
        };
        record.skeletons_considered = outcome.skeletons_considered;
        record.decision_time_s += outcome.decision_time_s;
        record.refinement = outcome.refinement.clone();
        let Some(bound) = &outcome.bound else {
            self.narrator.say("  no skeleton could be refined");
            return self.finish_iteration("refinement failed".into());
        };
        record.estimated_cost = Some(bound.estimate.total);
        record.cost_terms = bound.estimate.actions.clone();
        record.chosen = Some(bound.plan.outline());
        let said = format!(
            "  refined {} (round {}, {} skeletons tried, {:.0} ms)",
            bound.plan.outline(),
            outcome.rounds.len(),
            record.refinement.skeletons_tried,
            record.refinement.time_s * 1e3
        );
        self.narrator.say(&said);
        Ok(())
    }

    /// A refinement that failed on this iteration's samples may succeed on the next one's,
    /// and a plan the search cannot reach at all will not appear by waiting.
    fn replan_without_plan(&mut self, outcome: &PlanOutcome) -> bool {
        !outcome.rounds.is_empty() && !outcome.failure.starts_with("no skeleton reaches the goal")
    }

    fn executed(
        &mut self,
        _posed: &PosedProblem,
        bound: &Bound,
        execution: &Execution,
        _exec: &mut dyn Executor,
    ) -> Result<(), RunError> {
        if let Some(record) = self.pending.as_mut() {
            record.executed = bound
                .plan
                .actions
                .iter()
                .take(execution.started)
                .map(RefinedActionRecord::from)
                .collect();
        }
        // A plan whose refined prefix ended at a removal ends with that removal's news,
        // already told as it happened.
        match self.last_removal.take() {
            Some(removal) if execution.completed == bound.plan.actions.len() => {
                self.keep_iteration(removal)
            }
            _ => self.finish_iteration(execution.outcome.clone()),
        }
    }
}

/// The modes (of `modes`, heaviest first) that may stand in for the heaviest as the ghost
/// when the arm could not fetch from it: the next [`GHOST_MODES`] − 1, those holding at
/// least [`FETCHABLE_MASS_SHARE`] of its mass.
fn stand_in_modes(modes: &[BeliefMode]) -> Vec<&BeliefMode> {
    let floor = modes.first().map_or(0.0, |m| m.mass) * FETCHABLE_MASS_SHARE;
    modes
        .iter()
        .skip(1)
        .take(GHOST_MODES - 1)
        .filter(|m| m.mass >= floor)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mode(mass: f64) -> BeliefMode {
        BeliefMode {
            position: Point3::origin(),
            mass,
            particles: 1,
            support: None,
        }
    }

    #[test]
    fn a_far_lighter_mode_does_not_stand_in_for_the_heaviest() {
        // Session 20, shelf seed 0 scene 1: the heaviest mode (70 %) sat on the target, its
        // particle judged out of reach; the ghost went to 1 % modes in front, where every
        // look showed nothing, until the budget ran out.
        let modes = [mode(0.70), mode(0.01), mode(0.20), mode(0.05)];
        let masses: Vec<f64> = stand_in_modes(&modes).iter().map(|m| m.mass).collect();
        assert_eq!(masses, [0.20]);
        let many: Vec<BeliefMode> = (0..20).map(|_| mode(0.05)).collect();
        assert_eq!(stand_in_modes(&many).len(), GHOST_MODES - 1);
        assert!(stand_in_modes(&[]).is_empty());
    }
}
