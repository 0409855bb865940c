//! Values bound to PDDL objects: what streams consume and produce.
//!
//! A skeleton's real objects (`box3`, `shelf-top`) and its placeholders (`#g0`, `#q1`) are
//! names; a [`ValueTable`] maps each name to the [`Value`] it stands for once known. Values
//! are plain data so they can cross the plugin C ABI as `(kind, f64 buffer)` pairs.

use hashbrown::HashMap;

use crate::geometry::Pose;
use crate::render::viewpoints::Viewpoint;
use crate::robot::JointTrajectory;

/// Whether a grasp approaches from above or from the side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GraspKind {
    /// The gripper closes around the object from above.
    Top,
    /// The gripper approaches horizontally.
    Side,
}

/// A grasp: where the gripper's tool frame sits relative to the object.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// The tool-centre-point pose in the object's frame.
    pub object_from_tcp: Pose,
    /// Distance in metres to back off along the approach axis before closing.
    pub approach_distance: f64,
    /// Finger opening needed to close on the object, in metres.
    pub width: f64,
    /// Top or side.
    pub kind: GraspKind,
}

/// A camera viewpoint together with the arm configuration that realises it, if known.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewpointValue {
    /// Where the camera is and what it looks at.
    pub viewpoint: Viewpoint,
    /// An arm configuration placing the camera there (empty when not solved yet).
    pub conf: Vec<f64>,
}

/// The value of one PDDL object.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A named thing of the problem (a scene object, a region, the robot): its name.
    Symbol(String),
    /// A rigid pose in the world frame.
    Pose(Pose),
    /// A grasp.
    Grasp(Grasp),
    /// A robot configuration in the model's layout.
    Conf(Vec<f64>),
    /// A joint-space trajectory.
    Trajectory(JointTrajectory),
    /// A sensing pose.
    Viewpoint(ViewpointValue),
    /// A number.
    Number(f64),
    /// A plugin-defined value: a kind tag of the plugin's choosing and flat data.
    Custom {
        /// The plugin's tag (values below 1024 are reserved for the host's kinds).
        kind: u32,
        /// Its payload.
        data: Vec<f64>,
    },
}

impl Value {
    /// A short name of the value's kind, for messages.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Value::Symbol(_) => "symbol",
            Value::Pose(_) => "pose",
            Value::Grasp(_) => "grasp",
            Value::Conf(_) => "configuration",
            Value::Trajectory(_) => "trajectory",
            Value::Viewpoint(_) => "viewpoint",
            Value::Number(_) => "number",
            Value::Custom { .. } => "custom",
        }
    }

    /// The symbol's name, if this is one.
    pub fn as_symbol(&self) -> Option<&str> {
        match self {
            Value::Symbol(s) => Some(s),
            _ => None,
        }
    }

    /// The pose, if this is one.
    pub fn as_pose(&self) -> Option<&Pose> {
        match self {
            Value::Pose(p) => Some(p),
            _ => None,
        }
    }

    /// The grasp, if this is one.
    pub fn as_grasp(&self) -> Option<&Grasp> {
        match self {
            Value::Grasp(g) => Some(g),
            _ => None,
        }
    }

    /// The configuration, if this is one (a viewpoint's configuration counts).
    pub fn as_conf(&self) -> Option<&[f64]> {
        match self {
            Value::Conf(q) => Some(q),
            Value::Viewpoint(v) if !v.conf.is_empty() => Some(&v.conf),
            _ => None,
        }
    }

    /// The viewpoint, if this is one.
    pub fn as_viewpoint(&self) -> Option<&ViewpointValue> {
        match self {
            Value::Viewpoint(v) => Some(v),
            _ => None,
        }
    }

    /// The trajectory, if this is one.
    pub fn as_trajectory(&self) -> Option<&JointTrajectory> {
        match self {
            Value::Trajectory(t) => Some(t),
            _ => None,
        }
    }

    /// The first number in the value that is NaN or infinite, as a description, if any.
    ///
    /// Streams (plugins above all) are untrusted: the runtime rejects such outputs.
    pub fn non_finite(&self) -> Option<String> {
        let bad = |xs: &[f64]| xs.iter().position(|x| !x.is_finite());
        let pose_bad = |p: &Pose| {
            let t = p.translation.vector;
            let q = p.rotation.coords;
            bad(&[t.x, t.y, t.z, q.x, q.y, q.z, q.w]).is_some()
        };
        match self {
            Value::Symbol(_) => None,
            Value::Pose(p) => pose_bad(p).then(|| "pose has a non-finite component".into()),
            Value::Grasp(g) => (pose_bad(&g.object_from_tcp)
                || !g.approach_distance.is_finite()
                || !g.width.is_finite())
            .then(|| "grasp has a non-finite component".into()),
            Value::Conf(q) => bad(q).map(|i| format!("configuration value {i} is not finite")),
            Value::Trajectory(t) => t.validate().err().map(|e| e.to_string()),
            Value::Viewpoint(v) => (pose_bad(&v.viewpoint.pose) || bad(&v.conf).is_some())
                .then(|| "viewpoint has a non-finite component".into()),
            Value::Number(x) => (!x.is_finite()).then(|| format!("number {x} is not finite")),
            Value::Custom { data, .. } => {
                bad(data).map(|i| format!("custom value entry {i} is not finite"))
            }
        }
    }
}

/// What each object name of a planning problem stands for.
///
/// Real objects get their values when the problem is built from a scene (a body's name maps
/// to [`Value::Symbol`], its initial pose object to [`Value::Pose`]); placeholders get theirs
/// during refinement, when the stream instance that makes them runs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ValueTable {
    values: HashMap<String, Value>,
}

impl ValueTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Binds `name` to `value`, returning the previous value.
    pub fn insert(&mut self, name: impl Into<String>, value: Value) -> Option<Value> {
        self.values.insert(name.into(), value)
    }

    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<&Value> {
        self.values.get(name)
    }

    /// Removes the value of `name`.
    pub fn remove(&mut self, name: &str) -> Option<Value> {
        self.values.remove(name)
    }

    /// Number of bound names.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when nothing is bound.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The values of `names` in order; a name with no value becomes a [`Value::Symbol`] of
    /// itself, so symbolic objects need no entry.
    pub fn resolve(&self, names: &[String]) -> Vec<Value> {
        names
            .iter()
            .map(|n| {
                self.get(n)
                    .cloned()
                    .unwrap_or_else(|| Value::Symbol(n.clone()))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unbound_names_resolve_to_symbols() {
        let mut table = ValueTable::new();
        table.insert("p0", Value::Number(2.0));
        let values = table.resolve(&["box".into(), "p0".into()]);
        assert_eq!(values[0], Value::Symbol("box".into()));
        assert_eq!(values[1], Value::Number(2.0));
    }

    #[test]
    fn non_finite_numbers_are_reported() {
        assert!(Value::Number(f64::NAN).non_finite().is_some());
        assert!(Value::Conf(vec![0.0, f64::INFINITY]).non_finite().is_some());
        assert!(Value::Conf(vec![0.0, 1.0]).non_finite().is_none());
        assert!(Value::Pose(Pose::identity()).non_finite().is_none());
    }
}
