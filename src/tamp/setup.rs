//! From a run config naming a problem file to a solve: the task files, the problem checked
//! against its domain, the bound streams, the scene and the executor's primitives.

use std::path::PathBuf;

use crate::config::{PlannerParams, RunConfig, TaskFiles, ValueBinding};
use crate::exec::RobotState;
use crate::geometry::Scene;
use crate::pddl::ast::{Domain, Problem, StreamFile};
use crate::pddl::{
    Severity, check_problem, declare_implicit_predicates, lower_problem, read_source,
};
use crate::refine::{ActionPrimitives, RefineHorizon, RefinerConfig};
use crate::robot::RobotModel;
use crate::robot::panda::PANDA_TCP_LINK;
use crate::streams::{RobotContext, StreamParams, StreamResolver, StreamSet, ViewpointOrder};

use super::error::TampError;

/// Everything a TAMP solve needs, loaded and checked.
pub struct TampSetup {
    /// The domain.
    pub domain: Domain,
    /// All stream files merged.
    pub stream_file: StreamFile,
    /// The bound streams.
    pub streams: StreamSet,
    /// The user's problem.
    pub problem: Problem,
    /// Where it was read from.
    pub problem_path: PathBuf,
    /// The scene the executor starts from.
    pub scene: Scene,
    /// The config's `[values]`.
    pub values: std::collections::BTreeMap<String, ValueBinding>,
    /// Planner parameters.
    pub params: PlannerParams,
    /// Refinement budgets and the actions' primitives.
    pub refiner: RefinerConfig,
}

/// The streams' view of the Panda `model` (its tool point as the tip) in the executor's
/// `state`, without a camera mount.
pub fn panda_context(model: &RobotModel, state: &RobotState) -> Result<RobotContext, String> {
    let tcp = model
        .require_link(PANDA_TCP_LINK)
        .map_err(|e| e.to_string())?;
    RobotContext::new(model.clone(), tcp, state.base, state.joints.clone())
        .map_err(|e| e.to_string())
}

/// The stream parameters of `params`. Only `mc` has the visibility evaluator: the unit-cost
/// and effort-only baselines do not reason about imagined geometry (the paper's Fig. 1), so
/// they price viewpoints with λ_vis = 0 and take them in the viewpoint stream's sampling
/// order ([`ViewpointOrder::Sampled`]), not ranked by visibility or by nearness. So does `mc`
/// with λ_vis = 0, which is effort-only (the paper's Table III).
pub fn stream_params(params: &PlannerParams) -> StreamParams {
    let mc = params.method == crate::config::Method::Mc;
    let ranks_views = mc && params.lambda_vis > 0.0;
    StreamParams {
        lambda_vis: if mc { params.lambda_vis } else { 0.0 },
        lambda_effort: params.lambda_effort,
        sigma_pix: params.sigma_pix,
        d_max: params.d_max,
        viewpoint_order: if ranks_views {
            ViewpointOrder::BestFirst
        } else {
            ViewpointOrder::Sampled {
                seed: crate::robot::derive_seed(params.seed, VIEWPOINT_ORDER_STREAM),
            }
        },
        // Only a method that predicts visibility can tell that a look would see nothing.
        min_view_pixels: if ranks_views {
            params.min_target_pixels
        } else {
            0
        },
        ..StreamParams::default()
    }
}

/// Stream index of the baselines' viewpoint shuffle (mixed into the planner seed).
const VIEWPOINT_ORDER_STREAM: u64 = 0x5a3b_1e77;

impl TampSetup {
    /// Loads `config` (which names `task.problem`), binding its streams through `resolver`.
    pub fn from_config(
        config: &RunConfig,
        resolver: &dyn StreamResolver,
    ) -> Result<TampSetup, TampError> {
        let bad = |e: String| TampError::BadInput(e);
        let problem_path = config.problem.clone().ok_or_else(|| {
            bad("the run config names no `task.problem` (the PDDL problem to solve)".into())
        })?;
        let mut files =
            TaskFiles::load(&config.domain, &config.streams).map_err(|e| bad(e.to_string()))?;
        let stream_file = merge_stream_files(&files.streams).ok_or_else(|| {
            bad("the run config names no stream file (`task.streams`): a TAMP problem needs streams for its continuous values".into())
        })?;
        let streams = StreamSet::bind_files(&files.streams, &config.bindings, resolver)
            .map_err(|e| bad(e.to_string()))?;
        let source = read_source(&problem_path).map_err(|e| bad(e.to_string()))?;
        let (problem, _) = lower_problem(&source).map_err(|d| bad(errors(&d.0)))?;
        // The stream files' implicit predicates are declared already; the problem's static
        // facts may add more (PDDLStream's habit).
        let refs: Vec<&StreamFile> = files.streams.iter().collect();
        let implicit = declare_implicit_predicates(&mut files.domain, &refs, Some(&problem))
            .map_err(|d| bad(errors(&d.0)))?;
        files.warnings.extend(implicit);
        check_problem(&files.domain, &problem).map_err(|d| bad(errors(&d.0)))?;
        let scene_path = config.scene.as_ref().ok_or_else(|| {
            bad(format!(
                "{}: task.scene is required to solve (the executor needs a world)",
                config
                    .source
                    .as_ref()
                    .map_or("<config>".into(), |p| p.display().to_string())
            ))
        })?;
        let scene = Scene::load(scene_path).map_err(|e| bad(e.to_string()))?;
        crate::runner::setup::check_robot_urdf(&scene, scene_path).map_err(bad)?;
        let primitives =
            ActionPrimitives::from_config(&config.actions, &files.domain).map_err(bad)?;
        Ok(TampSetup {
            domain: files.domain,
            stream_file,
            streams,
            problem,
            problem_path,
            scene,
            values: config.values.clone(),
            params: config.planner.clone(),
            refiner: RefinerConfig {
                primitives,
                horizon: RefineHorizon::WholePlan,
                ..RefinerConfig::default()
            },
        })
    }
}

fn errors(diagnostics: &[crate::pddl::Diagnostic]) -> String {
    diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

/// One stream file holding every declaration of `files` (names are unique across files:
/// binding checks that); `None` for no file.
pub fn merge_stream_files(files: &[StreamFile]) -> Option<StreamFile> {
    let mut iter = files.iter();
    let mut merged = iter.next()?.clone();
    for f in iter {
        merged.streams.extend(f.streams.iter().cloned());
        merged.functions.extend(f.functions.iter().cloned());
        merged.predicates.extend(f.predicates.iter().cloned());
        merged.rules.extend(f.rules.iter().cloned());
    }
    Some(merged)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Method;

    fn order(method: Method, lambda_vis: f64) -> ViewpointOrder {
        stream_params(&PlannerParams {
            method,
            lambda_vis,
            ..PlannerParams::default()
        })
        .viewpoint_order
    }

    #[test]
    fn only_a_visibility_weight_ranks_viewpoints() {
        assert_eq!(order(Method::Mc, 2.5), ViewpointOrder::BestFirst);
        for (method, lambda_vis) in [(Method::Uc, 2.5), (Method::Effort, 2.5), (Method::Mc, 0.0)] {
            assert!(
                matches!(order(method, lambda_vis), ViewpointOrder::Sampled { .. }),
                "{method:?} with lambda_vis = {lambda_vis}"
            );
        }
        // The shuffle follows the planner's seed.
        let seeded = |seed| {
            stream_params(&PlannerParams {
                method: Method::Uc,
                seed,
                ..PlannerParams::default()
            })
            .viewpoint_order
        };
        assert_eq!(seeded(4), seeded(4));
        assert_ne!(seeded(4), seeded(5));
    }
}
