//! The problem file and the run config written beside a generated rearrangement, in the
//! format of `problems/blocked-region`, and the pick-and-place domain and stream files copied
//! next to them so the folder works on its own.

use std::fmt::Write as _;

use super::rearrange::{
    CAN_DIAMETER, CAN_HEIGHT, CUBE_SIDE, GeneratedRearrangement, RearrangeItem, SIDE_REGION, TABLE,
    TABLE_HEIGHT, TABLE_TOP,
};
use super::run_config_text::{DOMAIN_FILE, SCENE_FILE, STREAMS_FILE};
use crate::config::PlannerParams;

/// File name of the problem.
pub const PROBLEM_FILE: &str = "problem.pddl";

/// The pick-and-place domain shipped with the crate (copied so the folder is self-contained).
pub const PICK_AND_PLACE_DOMAIN: &str = include_str!("../../domains/pick-and-place/domain.pddl");
/// The pick-and-place stream file shipped with the crate.
pub const PICK_AND_PLACE_STREAMS: &str = include_str!("../../streams/pick-and-place.pddl");

/// A region as the scene file writes it.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionText {
    /// A comment line above it.
    pub comment: String,
    /// Its name.
    pub name: String,
    /// Centre in the table top's frame, metres.
    pub center: [f64; 2],
    /// Side lengths, metres.
    pub size: [f64; 2],
}

/// An object as the scene file writes it.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneItemText {
    /// Its name.
    pub name: String,
    /// Cube or can.
    pub item: RearrangeItem,
    /// World position of its centre, metres.
    pub position: [f64; 3],
    /// Turn about the vertical, radians (0 for cans).
    pub yaw: f64,
    /// Linear RGB colour.
    pub colour: [f32; 3],
}

/// A number as the file writes it: the shortest text that reads back as the same `f64`.
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn list(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| num(*v))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The scene file after its header, in the layout of the shipped examples
/// (`problems/blocked-region/scene.toml`): the examples' table, the regions, the objects.
pub fn scene_body(name: &str, regions: &[RegionText], items: &[SceneItemText]) -> String {
    let mut text = String::new();
    let _ = writeln!(text, "[scene]\nname = \"{name}\"\n");
    let _ = writeln!(text, "[robot]\nbase = {{ position = [0.0, 0.0, 0.0] }}\n");
    let _ = writeln!(
        text,
        "[[fixtures]]\n\
         type = \"table\"\n\
         name = \"{TABLE}\"\n\
         # The top spans x 0.3..0.8, y -0.5..0.5, {TABLE_HEIGHT} m above the floor.\n\
         pose = {{ position = [0.55, 0.0, 0.0] }}\n\
         length = 0.5\n\
         width = 1.0\n\
         height = {}\n\
         thickness = 0.04\n\
         colour = [0.75, 0.7, 0.6]\n",
        num(TABLE_HEIGHT)
    );
    for r in regions {
        let _ = writeln!(
            text,
            "[[regions]]\n# {}\nname = \"{}\"\nsurface = \"{TABLE_TOP}\"\ncenter = [{}]\nsize = [{}]\n",
            r.comment,
            r.name,
            list(&r.center),
            list(&r.size)
        );
    }
    for o in items {
        let (shape, size) = match o.item {
            RearrangeItem::Cube => (
                "box",
                format!("{{ x = {0}, y = {0}, z = {0} }}", num(CUBE_SIDE)),
            ),
            RearrangeItem::Can => (
                "cylinder",
                format!(
                    "{{ radius = {}, height = {} }}",
                    num(CAN_DIAMETER * 0.5),
                    num(CAN_HEIGHT)
                ),
            ),
        };
        let rotation = if o.yaw == 0.0 {
            String::new()
        } else {
            format!(", rpy = [0.0, 0.0, {}]", num(o.yaw))
        };
        let [r, g, b] = o.colour;
        let _ = writeln!(
            text,
            "[[objects]]\nname = \"{}\"\nlabel = \"{}\"\nshape = \"{shape}\"\nsize = {size}\n\
             pose = {{ position = [{}]{rotation} }}\ncolour = [{r:?}, {g:?}, {b:?}]\n",
            o.name,
            o.item.label(),
            list(&o.position),
        );
    }
    // One blank line between tables, none at the end.
    let trimmed = text.trim_end().len();
    text.truncate(trimmed);
    text.push('\n');
    text
}

/// The value object bound to `object`'s pose when the run starts.
pub fn pose_object(object: &str) -> String {
    format!("p-{object}")
}

/// Every movable object of the rearrangement: the objects, then the blockers.
fn movables(g: &GeneratedRearrangement) -> Vec<&str> {
    g.goals
        .iter()
        .map(|a| a.object.as_str())
        .chain(g.blockers.iter().map(|b| b.name.as_str()))
        .collect()
}

/// `problem.pddl` for `g`.
pub fn problem_text(g: &GeneratedRearrangement) -> String {
    let spec = &g.spec;
    let movables = movables(g);
    let mut regions: Vec<&str> = g.goals.iter().map(|a| a.region.as_str()).collect();
    if !g.blockers.is_empty() {
        regions.push(SIDE_REGION);
    }
    let poses: Vec<String> = movables.iter().map(|m| pose_object(m)).collect();
    let mut text = String::new();
    let _ = writeln!(text, "; Generated by `{}`.", spec.command_line());
    let _ = writeln!(
        text,
        "; Put every object objK into its own goal region goalK."
    );
    for b in &g.blockers {
        let _ = writeln!(
            text,
            "; {} fills {} and may only be set aside in `{SIDE_REGION}`: it has to move first.",
            b.name, b.region
        );
    }
    let _ = writeln!(
        text,
        "(define (problem rearrange-n{}-m{}-s{})",
        spec.objects, spec.obstructions, spec.seed
    );
    let _ = writeln!(text, "  (:domain pick-and-place)");
    let objects: Vec<&str> = movables
        .iter()
        .copied()
        .chain(regions.iter().copied())
        .chain(poses.iter().map(String::as_str))
        .collect();
    let _ = writeln!(text, "  (:objects {})", objects.join(" "));
    let _ = writeln!(text, "  (:init");
    let facts = |name: &str, args: &[&str]| -> String {
        args.iter()
            .map(|a| format!("({name} {a})"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(text, "    {}", facts("block", &movables));
    let _ = writeln!(text, "    {}", facts("region", &regions));
    // Each goal region holds one object: one a blocker fills is full until it is set aside.
    let goal_regions: Vec<&str> = g.goals.iter().map(|a| a.region.as_str()).collect();
    let _ = writeln!(text, "    {}", facts("single", &goal_regions));
    let placeable: Vec<String> = g
        .goals
        .iter()
        .map(|a| format!("{} {}", a.object, a.region))
        .collect();
    let placeable: Vec<&str> = placeable.iter().map(String::as_str).collect();
    let _ = writeln!(text, "    {}", facts("placeable", &placeable));
    if !g.blockers.is_empty() {
        let aside: Vec<String> = g
            .blockers
            .iter()
            .map(|b| format!("{} {SIDE_REGION}", b.name))
            .collect();
        let aside: Vec<&str> = aside.iter().map(String::as_str).collect();
        let _ = writeln!(text, "    {}", facts("placeable", &aside));
    }
    for (m, p) in movables.iter().zip(&poses) {
        let _ = writeln!(text, "    (pose {m} {p}) (at-pose {m} {p})");
    }
    let _ = writeln!(text, "    (hand-empty)");
    let _ = writeln!(text, "    (= (total-cost) 0))");
    let atoms: Vec<String> = g
        .goals
        .iter()
        .map(|a| format!("(in-region {} {})", a.object, a.region))
        .collect();
    match atoms.as_slice() {
        [one] => {
            let _ = writeln!(text, "  (:goal {one})");
        }
        _ => {
            let _ = writeln!(text, "  (:goal (and {}))", atoms.join("\n              "));
        }
    }
    let _ = writeln!(text, "  (:metric minimize (total-cost)))");
    text
}

/// `config.toml` for `g`; paths are relative to the folder it is written to.
pub fn config_text(g: &GeneratedRearrangement) -> String {
    let p = PlannerParams::default();
    let mut values = String::new();
    for m in movables(g) {
        let _ = writeln!(values, "{} = {{ pose_of = \"{m}\" }}", pose_object(m));
    }
    format!(
        r#"# Run config written by `{command}`.
# `imagine-tamp solve <this folder>`: every object into its goal region, blockers set aside
# first. Override any value on the command line (`--seed 3`, `--set planner.k=20`). Paths are
# relative to this file.

[task]
domain = "{DOMAIN_FILE}"
streams = "{STREAMS_FILE}"
problem = "{PROBLEM_FILE}"
scene = "{SCENE_FILE}"

[executor]
kind = "sim"

# What the problem's value objects stand for: each object's pose when the run starts.
[values]
{values}
[planner]
# Skeletons priced by arm effort (the `effort` cost function).
method = "effort"
k = {k}
seed = {seed}
time_limit_s = {time_limit_s:?}
"#,
        command = g.spec.command_line(),
        k = p.k,
        seed = g.spec.seed,
        time_limit_s = p.time_limit_s,
    )
}
