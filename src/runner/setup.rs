//! From a run config to a trial: task files, bound streams, the scene, the scenario's truth,
//! and the simulator starting where the scenario says the first look is taken from.

use std::path::Path;
use std::time::Duration;

use crate::config::{ExecutorConfig, RunConfig, TaskFiles};
use crate::exec::hardware::ClientOptions;
use crate::exec::{ExecError, Executor, HardwareExecutor, SimConfig, SimExecutor};
use crate::geometry::Scene;
use crate::geometry::collision::{CollisionWorld, RobotCollisionChecker};
use crate::pddl::ast::StreamFile;
use crate::refine::RefinerConfig;
use crate::render::Viewpoint;
use crate::render::viewpoints::IkReach;
use crate::robot::RobotModel;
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
        let (scene, truth) = load_world(config)?;
        let scene_path = config.scene.as_deref().unwrap_or(Path::new("<scene>"));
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
    /// A hardware section is refused here (see [`TrialSetup::executor`]).
    pub fn simulator(&self, executor: &ExecutorConfig) -> Result<SimExecutor, RunError> {
        match executor {
            ExecutorConfig::Sim(settings) => {
                build_simulator(&self.scene, self.truth.as_ref(), &self.params, settings)
            }
            ExecutorConfig::Hardware(_) => Err(RunError::Setup(
                "executor.kind = \"hardware\" has no simulator; use TrialSetup::executor".into(),
            )),
        }
    }

    /// The executor the config's executor section names: the simulator, or the robot behind
    /// the protocol at `executor.hardware.address` (connected and handshaken; its world
    /// model is this trial's scene file, whose movable objects count as unseen).
    pub fn executor(&self, executor: &ExecutorConfig) -> Result<Box<dyn Executor>, RunError> {
        executor_for(&self.scene, self.truth.as_ref(), &self.params, executor)
    }
}

/// The executor `executor` names for `scene`: the simulator (starting at the scenario's
/// initial view, when `truth` gives one, else at the arm's ready pose), or the robot behind
/// the protocol at `executor.hardware.address`, connected and handshaken, with `scene` as its
/// world model.
pub fn executor_for(
    scene: &Scene,
    truth: Option<&ScenarioTruth>,
    params: &crate::config::PlannerParams,
    executor: &ExecutorConfig,
) -> Result<Box<dyn Executor>, RunError> {
    match executor {
        ExecutorConfig::Sim(settings) => {
            Ok(Box::new(build_simulator(scene, truth, params, settings)?))
        }
        ExecutorConfig::Hardware(hw) => {
            let seconds = |key: &str, s: f64| {
                Duration::try_from_secs_f64(s)
                    .map_err(|e| RunError::Setup(format!("executor.hardware.{key}: {e}")))
            };
            let options = ClientOptions {
                connect_timeout: seconds("connect_timeout_s", hw.connect_timeout_s)?,
                command_timeout: seconds("command_timeout_s", hw.command_timeout_s)?,
                token: hw.token.clone(),
                ..ClientOptions::default()
            };
            let model = RobotModel::try_panda().map_err(|e| RunError::Setup(e.to_string()))?;
            let exec = HardwareExecutor::connect(&hw.address, options, scene.clone(), model)?;
            Ok(Box::new(exec))
        }
    }
}

/// The simulator a run config describes — its scene, the scenario's initial view, the
/// planner's seed and detection threshold, the `[executor.sim]` settings (defaults when the
/// config names hardware) — without loading the task files: what `serve-sim` serves.
pub fn simulator_for_config(config: &RunConfig) -> Result<SimExecutor, RunError> {
    let (scene, truth) = load_world(config)?;
    let settings = match &config.executor {
        ExecutorConfig::Sim(s) => s.clone(),
        ExecutorConfig::Hardware(_) => crate::config::SimConfig::default(),
    };
    build_simulator(&scene, truth.as_ref(), &config.planner, &settings)
}

/// The config's scene (which must name a target) and the truth file beside it, if any.
/// A scene's `[robot] urdf` must load and describe the robot the planner plans for, the
/// built-in Panda (same active joints, in order): a file that is missing, malformed or of
/// another robot is an error naming it, not a key silently ignored.
pub fn check_robot_urdf(scene: &Scene, scene_path: &Path) -> Result<(), String> {
    let Some(urdf) = scene.robot_urdf() else {
        return Ok(());
    };
    let what = || format!("{}: [robot] urdf", scene_path.display());
    // Only the kinematic tree is compared: meshes it cannot find do not matter here.
    let loaded = crate::robot::UrdfLoader::new()
        .mesh_policy(crate::robot::MeshPolicy::FallbackToPrimitive)
        .load_file(urdf)
        .map_err(|e| format!("{}: {e}", what()))?;
    let panda = RobotModel::panda();
    let (given, expected) = (
        loaded.model.active_joint_names(),
        panda.active_joint_names(),
    );
    if given != expected {
        return Err(format!(
            "{}: the robot has the joints [{}]; imagine-tamp plans for the built-in Panda ([{}]) only",
            what(),
            given.join(", "),
            expected.join(", ")
        ));
    }
    Ok(())
}

fn load_world(config: &RunConfig) -> Result<(Scene, Option<ScenarioTruth>), RunError> {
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
    check_robot_urdf(&scene, scene_path).map_err(RunError::Setup)?;
    // A run of the user's own problem (`task.problem`) searches for nothing.
    if scene.target().is_none() && config.problem.is_none() {
        return Err(RunError::Setup(format!(
            "{}: the scene names no target to search for (set `target = \"NAME\"`)",
            scene_path.display()
        )));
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
    Ok((scene, truth))
}

fn build_simulator(
    scene: &Scene,
    truth: Option<&ScenarioTruth>,
    params: &crate::config::PlannerParams,
    settings: &crate::config::SimConfig,
) -> Result<SimExecutor, RunError> {
    let mut config = SimConfig {
        seed: params.seed,
        ..SimConfig::default()
    };
    let mut intrinsics = *scene.camera();
    intrinsics.width = settings.image_size;
    intrinsics.height = settings.image_size;
    config.camera.intrinsics = Some(intrinsics);
    config.physics.max_steps = settings.settle_steps.max(1);
    config.detection.min_target_pixels = params.min_target_pixels;
    if let Some(view) = truth.map(|t| t.initial_view) {
        config.initial_configuration = initial_configuration(&view, scene, &config);
    }
    match SimExecutor::panda(scene.clone(), config.clone()) {
        // The first look's arm pose is checked with the planner's collision model; should the
        // simulator's still refuse it, the arm starts at its ready pose as when the view is
        // out of reach.
        Err(ExecError::StartsInCollision { .. }) if config.initial_configuration.is_some() => {
            config.initial_configuration = None;
            SimExecutor::panda(scene.clone(), config).map_err(RunError::Exec)
        }
        built => built.map_err(RunError::Exec),
    }
}

/// The arm configuration that puts the mounted camera at `view` free of collisions with
/// itself and `scene`, if the arm reaches it so.
fn initial_configuration(
    view: &InitialView,
    scene: &Scene,
    config: &SimConfig,
) -> Option<Vec<f64>> {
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
    let base = *scene.robot_base();
    let reach = IkReach::panda(mount, base, config.seed).ok()?;
    let model = RobotModel::try_panda().ok()?;
    let world = CollisionWorld::new(scene);
    let checker = RobotCollisionChecker::new(&model, &world, base);
    let collision_free = |q: &[f64]| checker.is_free(q);
    reach
        .solve_filtered(&viewpoint, &collision_free)
        .map(|s| s.q)
}

fn merge_stream_files(files: &[StreamFile]) -> Result<StreamFile, RunError> {
    crate::tamp::merge_stream_files(files)
        .ok_or_else(|| RunError::Setup("task.streams names no stream file".into()))
}
