//! The run config written next to a generated scene, in the format of
//! `problems/object-search/shelf.toml`, with the planner's default parameters spelled out so
//! the user can edit them.

use super::spec::ScenarioSpec;
use crate::config::{PlannerParams, SimConfig};

/// File name of the domain copied into the output folder.
pub const DOMAIN_FILE: &str = "domain.pddl";
/// File name of the stream file copied into the output folder.
pub const STREAMS_FILE: &str = "streams.pddl";
/// File name of the scene.
pub const SCENE_FILE: &str = "scene.toml";
/// File name of the run config.
pub const CONFIG_FILE: &str = "config.toml";
/// File name of the ground truth.
pub const TRUTH_FILE: &str = "truth.toml";

/// The object-search domain shipped with the crate (copied so the folder is self-contained).
pub const OBJECT_SEARCH_DOMAIN: &str = include_str!("../../domains/object-search/domain.pddl");
/// The object-search stream file shipped with the crate.
pub const OBJECT_SEARCH_STREAMS: &str = include_str!("../../streams/object-search.pddl");

/// The run config text for `spec`'s scene; paths are relative to the folder it is written to.
pub fn run_config_text(spec: &ScenarioSpec, support: &str) -> String {
    let p = PlannerParams {
        seed: spec.seed,
        ..PlannerParams::default()
    };
    let sim = SimConfig::default();
    let semantic_hint = match spec.kind {
        super::ScenarioKind::Clusters => {
            "# For the paper's H3 study, simulate a VLM that names the true cluster (recorded in\n\
             # truth.toml) with a given accuracy:\n\
             #   scorer = \"simulated\"\n\
             #   accuracy = 0.9\n"
        }
        _ => {
            "# A simulated VLM (scorer = \"simulated\", accuracy = 0..1) names the occluder that\n\
             # hides the target (recorded in truth.toml); \"openai\" asks a real model.\n"
        }
    };
    format!(
        r#"# Run config written by `{command}`.
# `imagine-tamp solve <this folder>`; every value below can be overridden on the command line
# (`--method uc`, `--seed 3`, or `--set planner.k=20`). Paths are relative to this file.

[task]
domain = "{DOMAIN_FILE}"
streams = ["{STREAMS_FILE}"]
scene = "{SCENE_FILE}"

[executor]
kind = "sim"

[executor.sim]
settle_steps = {settle_steps}
image_size = {image_size}

[planner]
# Skeleton evaluator: uc (unit cost), effort (effort only), mc (effort + visibility).
method = "{method}"
# K skeletons per decision.
k = {k}
# Heuristic of the skeleton search: blind, lmcut, hmax, or auto (races lmcut against blind).
search_heuristic = "{search_heuristic}"
# Skeletons count once per what they do before their first detect (first-observation), per
# observation strategy with the actions between two detects in any order (observations), or
# every action sequence is its own skeleton (sequences).
distinct_skeletons = "{distinct_skeletons}"
# c_view = (lambda_vis * c_vis + lambda_effort * c_effort) / (lambda_vis + lambda_effort)
lambda_vis = {lambda_vis:?}
lambda_effort = {lambda_effort:?}
# c_vis = exp(-n_vis / sigma_pix), n_vis counted in segmentation renders.
sigma_pix = {sigma_pix:?}
# Workspace distance normalising the reach effort of a viewpoint, metres.
d_max = {d_max:?}
# Probability of detecting a visible target (belief update after a failed detect).
p_det = {p_det:?}
# Strength of semantic shaping of the belief.
lambda_sem = {lambda_sem:?}
particles = {particles}
replan_budget = {replan_budget}
# Target pixels a detection needs.
min_target_pixels = {min_target_pixels}
# Candidate grasps / placements sampled per manipulation action when pricing it.
samples_per_action = {samples_per_action}
seed = {seed}
# Where the target is searched for (the task: "find it on this support").
search_supports = ["{support}"]

[semantic]
{semantic_hint}scorer = "none"

[imagination]
# known-geometry or primitive-completion.
kind = "known-geometry"
"#,
        command = spec.command_line(),
        settle_steps = sim.settle_steps,
        image_size = sim.image_size,
        method = p.method.name(),
        k = p.k,
        search_heuristic = p.search_heuristic.name(),
        distinct_skeletons = p.distinct_skeletons.name(),
        lambda_vis = p.lambda_vis,
        lambda_effort = p.lambda_effort,
        sigma_pix = p.sigma_pix,
        d_max = p.d_max,
        p_det = p.p_det,
        lambda_sem = p.lambda_sem,
        particles = p.particles,
        replan_budget = p.replan_budget,
        min_target_pixels = p.min_target_pixels,
        samples_per_action = p.samples_per_action,
        seed = p.seed,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RunConfig;
    use crate::scenario::ScenarioKind;

    #[test]
    fn the_config_parses_with_the_defaults_and_the_seed() {
        for kind in ScenarioKind::ALL {
            let spec = ScenarioSpec::new(kind, kind.default_occluders(), 17).unwrap();
            let text = run_config_text(&spec, "shelf.tier0");
            let dir = std::path::Path::new("/some/dir");
            let config = RunConfig::from_toml_str(&text, "config.toml", dir, &[]).unwrap();
            assert_eq!(config.domain, dir.join(DOMAIN_FILE));
            assert_eq!(config.streams, vec![dir.join(STREAMS_FILE)]);
            assert_eq!(config.scene, Some(dir.join(SCENE_FILE)));
            let expected = PlannerParams {
                seed: 17,
                search_supports: vec!["shelf.tier0".into()],
                ..PlannerParams::default()
            };
            assert_eq!(config.planner, expected);
        }
    }
}
