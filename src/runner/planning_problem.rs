//! The symbolic problem of one planning iteration, written from the scene hypothesis: the
//! objects the robot knows of, the ghost target, which objects may hide it, where they can
//! go, and what the hand holds.

use std::fmt::Write as _;

use crate::geometry::Scene;
use crate::pddl::ast::{Domain, Problem};
use crate::pddl::source::SourceFile;
use crate::pddl::{check_problem, lower_problem};
use crate::streams::{Grasp, Value, ValueTable};

use super::blockers::GraspOptions;
use super::error::RunError;

/// The problem of one iteration and the continuous values its objects stand for.
#[derive(Debug, Clone)]
pub struct PlanningProblem {
    /// The PDDL text (kept for records and `--json`).
    pub text: String,
    /// The lowered problem.
    pub problem: Problem,
    /// `p-<object>` → the object's current pose.
    pub values: ValueTable,
    /// The objects marked as occluders, most occluding first.
    pub occluders: Vec<String>,
}

/// What the problem says about the target and the hand.
#[derive(Debug, Clone, Default)]
pub struct ProblemState<'s> {
    /// The target's name (the ghost in the scene).
    pub target: &'s str,
    /// Whether the target has been detected (then it is `located` and no detect is needed).
    pub target_located: bool,
    /// The objects that may be moved out of the way, most occluding first.
    pub occluders: &'s [String],
    /// What the hand holds, with its grasp (the object is not in the scene then).
    pub held: Option<(&'s str, Grasp)>,
    /// For the objects no grasp reaches as things stand, the sets of objects to move first,
    /// any one enough ([`super::blockers::Obstructions::options`]).
    pub grasp_options: &'s [(String, GraspOptions)],
}

/// The grasp object naming how `object` is held.
pub fn grasp_object(object: &str) -> String {
    format!("g-{object}")
}

/// The object naming the `k`-th way to clear an object for a grasp.
pub fn grasp_option_object(k: usize) -> String {
    format!("grasp-option-{k}")
}

/// The pose object naming where `object` rests now.
pub fn pose_object(object: &str) -> String {
    format!("p-{object}")
}

impl PlanningProblem {
    /// The object-search problem for `scene` (which holds the ghost target named
    /// `state.target`) in `domain`.
    pub fn object_search(
        domain: &Domain,
        scene: &Scene,
        state: &ProblemState<'_>,
    ) -> Result<Self, RunError> {
        let mut objects: Vec<&str> = Vec::new();
        let mut init = String::new();
        let mut values = ValueTable::new();
        let held = state.held.as_ref().map(|(h, _)| *h);
        // The held object may wait in the scene (parked, for the streams that place it); it
        // rests nowhere.
        for object in scene.movable_objects().filter(|o| Some(o.name()) != held) {
            let name = object.name();
            check_name(name)?;
            objects.push(name);
            let pose = pose_object(name);
            writeln!(init, "    (pose {name} {pose}) (at-pose {name} {pose})").ok();
            values.insert(pose, Value::Pose(*object.pose()));
            if name == state.target {
                writeln!(init, "    (target {name}) (pickable {name})").ok();
                if state.target_located {
                    writeln!(init, "    (located {name})").ok();
                }
            } else {
                writeln!(init, "    (located {name})").ok();
            }
        }
        let mut hand = String::from("    (hand-empty)\n");
        let mut extra_objects = Vec::new();
        if let Some((held, grasp)) = &state.held {
            check_name(held)?;
            let g = grasp_object(held);
            hand = format!("    (holding {held} {g}) (held {held}) (grasp {held} {g})\n");
            if *held != state.target {
                writeln!(
                    init,
                    "    (located {held}) (occluder {held}) (pickable {held})"
                )
                .ok();
            }
            values.insert(g.clone(), Value::Grasp(grasp.clone()));
            extra_objects.push(held.to_string());
            extra_objects.push(g);
        }
        if !objects.contains(&state.target)
            && state.held.as_ref().is_none_or(|(h, _)| *h != state.target)
        {
            return Err(RunError::NoGhost(state.target.to_string()));
        }
        for occluder in state.occluders {
            if occluder != state.target && objects.contains(&occluder.as_str()) {
                writeln!(init, "    (occluder {occluder}) (pickable {occluder})").ok();
            }
        }
        let mut option_objects = 0;
        for (blocked, options) in state.grasp_options {
            let movable = |o: &String| objects.contains(&o.as_str()) && o != state.target;
            if !objects.contains(&blocked.as_str()) || !options.iter().flatten().all(movable) {
                continue;
            }
            writeln!(init, "    (constrained {blocked})").ok();
            for (k, set) in options.iter().enumerate() {
                let option = grasp_option_object(k);
                write!(init, "    (option {blocked} {option})").ok();
                for blocker in set {
                    let pose = pose_object(blocker);
                    write!(init, " (blocks {blocker} {pose} {blocked} {option})").ok();
                }
                init.push('\n');
            }
            option_objects = option_objects.max(options.len());
        }
        extra_objects.extend((0..option_objects).map(grasp_option_object));
        let mut regions = Vec::new();
        for region in scene.regions() {
            check_name(&region.name)?;
            writeln!(init, "    (region {})", region.name).ok();
            regions.push(region.name.as_str());
        }
        let mut text = String::new();
        writeln!(
            text,
            "; Written by imagine-tamp for one planning iteration.\n(define (problem iteration)\n  (:domain {})",
            domain.name.text
        )
        .ok();
        write!(text, "  (:objects").ok();
        for o in objects.iter().chain(&regions) {
            write!(text, " {o}").ok();
        }
        for o in &objects {
            write!(text, " {}", pose_object(o)).ok();
        }
        for o in &extra_objects {
            write!(text, " {o}").ok();
        }
        writeln!(text, ")\n  (:init\n    (= (total-cost) 0)").ok();
        text.push_str(&hand);
        text.push_str(&init);
        writeln!(
            text,
            "  )\n  (:goal (held {}))\n  (:metric minimize (total-cost)))",
            state.target
        )
        .ok();
        let file = SourceFile::new("<planning iteration>", text.clone());
        let (problem, _) = lower_problem(&file).map_err(|d| RunError::Problem(d.to_string()))?;
        check_problem(domain, &problem).map_err(|d| RunError::Problem(d.to_string()))?;
        Ok(PlanningProblem {
            text,
            problem,
            values,
            occluders: state.occluders.to_vec(),
        })
    }
}

/// Scene names become PDDL objects: they must be lower-case identifiers.
fn check_name(name: &str) -> Result<(), RunError> {
    let ok = name.chars().next().is_some_and(|c| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(RunError::BadObjectName(name.to_string()))
    }
}
