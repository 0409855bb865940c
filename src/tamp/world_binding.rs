//! Binding a user's PDDL problem to the world: every object of the problem either names
//! something in the scene (a movable object, a fixture, a placement region) or is a value
//! object bound by the run config's `[values]` table (an object's current pose, the arm's
//! initial configuration, a fixed pose or configuration).
//!
//! A problem object that names nothing, a `[values]` entry that names no problem object, a
//! `pose_of` that names no movable object, or a configuration of the wrong length is an
//! error naming `file:line:col` (of the problem or of the config).

use std::collections::BTreeMap;

use crate::config::{ValueBinding, ValueSpec};
use crate::geometry::Scene;
use crate::geometry::pose::pose_from_position_rpy;
use crate::pddl::Diagnostic;
use crate::pddl::ast::{Domain, Problem};
use crate::streams::{Value, ValueTable};

use super::error::TampError;

/// What the objects of a problem stand for.
#[derive(Clone, Debug, Default)]
pub struct WorldBinding {
    /// The value objects and their values.
    pub values: ValueTable,
    /// For each value object bound with `pose_of`, the scene object whose pose it is.
    pub pose_of: BTreeMap<String, String>,
    /// The problem objects that name scene objects, fixtures or regions.
    pub symbols: Vec<String>,
}

/// Binds every object of `problem` (and every constant of `domain`) to the world file
/// `scene` and `values`: an object's pose is the one `observed` reports (the executor's
/// perception; the world file's pose for an object it has not perceived); `initial_conf` is
/// the arm's configuration when the run starts.
pub fn bind_world(
    domain: &Domain,
    problem: &Problem,
    scene: &Scene,
    observed: &Scene,
    values: &BTreeMap<String, ValueBinding>,
    initial_conf: &[f64],
) -> Result<WorldBinding, TampError> {
    let mut binding = WorldBinding::default();
    let declared: Vec<&crate::pddl::ast::ObjectDecl> =
        domain.constants.iter().chain(&problem.objects).collect();
    for (name, entry) in values {
        if !declared.iter().any(|o| o.name.text == *name) {
            return Err(TampError::BadInput(format!(
                "{}: `values.{name}`: the problem {} declares no object `{name}`",
                entry.location,
                problem.file.name()
            )));
        }
    }
    for object in declared {
        let name = object.name.text.as_str();
        let in_scene = names_scene_thing(scene, name);
        match values.get(name) {
            Some(entry) => {
                if in_scene {
                    return Err(TampError::BadInput(format!(
                        "{}: `values.{name}`: `{name}` already names a thing of the scene; give the value object another name",
                        entry.location
                    )));
                }
                let value = resolve(name, entry, scene, observed, initial_conf)?;
                if let ValueSpec::PoseOf(of) = &entry.spec {
                    binding.pose_of.insert(name.to_string(), of.clone());
                }
                binding.values.insert(name, value);
            }
            None if in_scene => binding.symbols.push(name.to_string()),
            None => {
                let known = scene_names(scene);
                return Err(TampError::BadInput(
                    Diagnostic::error(
                        &problem.file,
                        object.name.span,
                        format!(
                            "`{name}` names nothing in the scene and has no entry in the run config's [values]"
                        ),
                    )
                    .with_note(format!("the scene has: {}", known.join(", ")))
                    .with_note(format!(
                        "a value object is bound in the config, e.g. `[values] {name} = {{ pose_of = \"OBJECT\" }}` or `{{ conf = \"initial\" }}`"
                    ))
                    .to_string(),
                ));
            }
        }
    }
    Ok(binding)
}

/// Whether `name` is a movable object, a fixture or a placement region of `scene`.
fn names_scene_thing(scene: &Scene, name: &str) -> bool {
    scene.find(name).is_some_and(|o| o.is_movable())
        || scene.fixtures().iter().any(|f| f.name == name)
        || scene.region(name).is_some()
}

fn scene_names(scene: &Scene) -> Vec<String> {
    let mut names: Vec<String> = scene
        .movable_objects()
        .map(|o| o.name().to_string())
        .collect();
    names.extend(
        scene
            .fixtures()
            .iter()
            .map(|f| format!("{} (fixture)", f.name)),
    );
    names.extend(
        scene
            .regions()
            .iter()
            .map(|r| format!("{} (region)", r.name)),
    );
    names
}

fn resolve(
    name: &str,
    entry: &ValueBinding,
    scene: &Scene,
    observed: &Scene,
    initial_conf: &[f64],
) -> Result<Value, TampError> {
    let bad = |key: &str, message: String| {
        TampError::BadInput(format!(
            "{}: `values.{name}.{key}`: {message}",
            entry.location
        ))
    };
    match &entry.spec {
        ValueSpec::PoseOf(object) => match scene.find(object) {
            Some(o) if o.is_movable() => Ok(Value::Pose(
                observed.find(object).map_or(*o.pose(), |seen| *seen.pose()),
            )),
            Some(_) => Err(bad(
                "pose_of",
                format!(
                    "`{object}` is a fixed part of the scene; `pose_of` takes a movable object"
                ),
            )),
            None => {
                let kind = if scene.region(object).is_some() {
                    "a placement region"
                } else if scene.fixtures().iter().any(|f| f.name == *object) {
                    "a fixture"
                } else {
                    "nothing in the scene"
                };
                Err(bad(
                    "pose_of",
                    format!("`{object}` names {kind}; `pose_of` takes a movable object"),
                ))
            }
        },
        ValueSpec::Pose { position, rpy } => {
            Ok(Value::Pose(pose_from_position_rpy(*position, *rpy)))
        }
        ValueSpec::InitialConf => Ok(Value::Conf(initial_conf.to_vec())),
        ValueSpec::Conf(q) => {
            if q.len() != initial_conf.len() {
                return Err(bad(
                    "conf",
                    format!(
                        "{} joint values given, the robot has {}",
                        q.len(),
                        initial_conf.len()
                    ),
                ));
            }
            Ok(Value::Conf(q.clone()))
        }
    }
}
