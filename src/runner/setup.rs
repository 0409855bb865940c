//! From a run config to a trial: task files, bound streams, the scene, the scenario's truth,
//! and the simulator starting where the scenario says the first look is taken from.

use std::path::Path;

use crate::config::{ExecutorConfig, RunConfig, TaskFiles};
use crate::exec::{SimConfig, SimExecutor};
use crate::geometry::{Pose, Scene};
use crate::pddl::ast::StreamFile;
use crate::refine::RefinerConfig;
use crate::render::Viewpoint;
use crate::render::viewpoints::IkReach;
use crate::scenario::{InitialView, ScenarioTruth};
use crate::streams::{StreamResolver, StreamSet};

use super::error::RunError;
use super::trial::TrialSetup;

/// The truth file a generated scenario folder holds beside its scene.
pub const TRUTH_FILE: &str = "truth.toml";

impl TrialSetup {
    /// Loads and checks everything `config` names; streams are bound through `resolver`.
    pub fn from_config(
        config: &RunConfig,
        resolver: &dyn StreamResolver,
    ) -> Result<TrialSetup, RunError> {
        let files = TaskFiles::load(&config.domain, &config.streams)
            .map_err(|e| RunError::Setup(e.to_string()))?;
        let streams = StreamSet::bind_files(&files.streams, &config.bindings, resolver)
            .map_err(|e| RunError::Setup(e.to_string()))?;
        let stream_file = merge_stream_files(&files.streams)?;
        let scene_path = config.scene.as_ref().ok_or_else(|| {
            RunError::Setup(format!(
                "{}: task.scene is required to solve (the executor needs a world)",
                config
                    .source
                    .as_ref()
                    .map_or("<config>".into(), |p| p.display().to_string())
            ))
        })?;
        let scene = Scene::load(scene_path).map_err(|e| RunError::Setup(e.to_string()))?;
        if scene.target().is_none() {
            return Err(RunError::Setup(format!(
                "{}: the scene names no target to search for (set `target = \"NAME\"`)",
                scene_path.display()
            )));
        }
        for name in &config.planner.search_supports {
            let known =
                scene.surfaces().iter().any(|s| &s.name == name) || scene.region(name).is_some();
            if !known {
                let surfaces: Vec<String> = scene.surfaces().into_iter().map(|s| s.name).collect();
                return Err(RunError::Setup(format!(
                    "planner.search_supports: `{name}` is not a support surface or placement region of {} (surfaces: {})",
                    scene_path.display(),
                    surfaces.join(", ")
                )));
            }
        }
        let truth_path = scene_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(TRUTH_FILE);
        let truth = if truth_path.exists() {
            Some(ScenarioTruth::load(&truth_path).map_err(|e| RunError::Setup(e.to_string()))?)
        } else {
            None
        };
        Ok(TrialSetup {
            domain: files.domain,
            stream_file,
            streams,
            scene,
            truth,
            params: config.planner.clone(),
            semantic: config.semantic.clone(),
            imagination: config.imagination,
            refiner: RefinerConfig::default(),
        })
    }

    /// The simulator for this trial, per the config's executor section: the arm starts with
    /// its camera at the scenario's initial view when it can reach it, else at its ready pose.
    pub fn simulator(&self, executor: &ExecutorConfig) -> Result<SimExecutor, RunError> {
        let settings = match executor {
            ExecutorConfig::Sim(s) => s.clone(),
            ExecutorConfig::Hardware(_) => {
                return Err(RunError::Setup(
                    "executor.kind = \"hardware\" is not available in this build; use \"sim\""
                        .into(),
                ));
            }
        };
        let mut config = SimConfig {
            seed: self.params.seed,
            ..SimConfig::default()
        };
        let mut intrinsics = *self.scene.camera();
        intrinsics.width = settings.image_size;
        intrinsics.height = settings.image_size;
        config.camera.intrinsics = Some(intrinsics);
        config.physics.max_steps = settings.settle_steps.max(1);
        config.detection.min_target_pixels = self.params.min_target_pixels;
        if let Some(view) = self.truth.as_ref().map(|t| t.initial_view) {
            config.initial_configuration =
                initial_configuration(&view, self.scene.robot_base(), &config);
        }
        SimExecutor::panda(self.scene.clone(), config).map_err(RunError::Exec)
    }
}

/// The arm configuration that puts the mounted camera at `view`, if the arm reaches it.
fn initial_configuration(view: &InitialView, base: &Pose, config: &SimConfig) -> Option<Vec<f64>> {
    if config.camera.placement == crate::exec::sim::config::CameraPlacement::Free {
        return None;
    }
    let mount = config.camera.mount;
    let eye = nalgebra::Point3::from(view.eye);
    let look_at = nalgebra::Point3::from(view.look_at);
    let viewpoint = Viewpoint::aimed(
        eye,
        look_at,
        &nalgebra::Vector3::z(),
        &nalgebra::Vector3::x(),
    )
    .ok()?;
    let reach = IkReach::panda(mount, *base, config.seed).ok()?;
    reach.solve(&viewpoint).map(|s| s.q)
}

/// One stream file holding every declaration of `files` (names are unique across files:
/// binding checks that).
fn merge_stream_files(files: &[StreamFile]) -> Result<StreamFile, RunError> {
    let mut iter = files.iter();
    let mut merged = iter
        .next()
        .cloned()
        .ok_or_else(|| RunError::Setup("task.streams names no stream file".into()))?;
    for f in iter {
        merged.streams.extend(f.streams.iter().cloned());
        merged.functions.extend(f.functions.iter().cloned());
        merged.predicates.extend(f.predicates.iter().cloned());
        merged.rules.extend(f.rules.iter().cloned());
    }
    Ok(merged)
}
