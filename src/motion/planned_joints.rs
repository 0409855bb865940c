//! Which configuration values a motion planner moves; the others stay where the start has them.

use super::error::MotionError;
use crate::robot::RobotModel;

/// The planned subset of a model's configuration, in configuration order.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedJoints {
    variables: Vec<usize>,
    names: Vec<String>,
    limits: Vec<(f64, f64)>,
    dof: usize,
}

impl PlannedJoints {
    /// The serial arm: the active joints on the path from the root down to the first link with
    /// more than one child joint (for the Panda, joints 1–7; the fingers hang off the hand,
    /// which branches). A robot without branches plans every active joint.
    pub fn arm(model: &RobotModel) -> Result<Self, MotionError> {
        let mut variables = Vec::new();
        let mut link = model.root();
        while let Some(children) = model.link(link).map(|l| &l.child_joints) {
            let [only] = children.as_slice() else {
                break;
            };
            let Some(joint) = model.joint(*only) else {
                break;
            };
            if joint.mimic.is_none()
                && let Some(v) = joint.variable
            {
                variables.push(v);
            }
            link = joint.child;
        }
        Self::from_variables(model, variables)
    }

    /// Every active joint.
    pub fn all(model: &RobotModel) -> Result<Self, MotionError> {
        Self::from_variables(model, (0..model.dof()).collect())
    }

    /// The named active joints (in configuration order, whatever order the names come in).
    pub fn named(model: &RobotModel, names: &[&str]) -> Result<Self, MotionError> {
        let active = model.active_joint_names();
        let mut variables = Vec::with_capacity(names.len());
        for name in names {
            let v = active.iter().position(|a| a == name).ok_or_else(|| {
                MotionError::InvalidConfig {
                    key: "planned_joints",
                    message: format!("`{name}` is not an active joint of `{}`", model.name()),
                }
            })?;
            variables.push(v);
        }
        Self::from_variables(model, variables)
    }

    fn from_variables(model: &RobotModel, mut variables: Vec<usize>) -> Result<Self, MotionError> {
        variables.sort_unstable();
        variables.dedup();
        if variables.is_empty() {
            return Err(MotionError::InvalidConfig {
                key: "planned_joints",
                message: format!("`{}` has no joint to plan", model.name()),
            });
        }
        let active = model.active_joint_names();
        let names = variables
            .iter()
            .map(|&v| {
                active
                    .get(v)
                    .map_or_else(|| format!("#{v}"), |n| n.to_string())
            })
            .collect();
        let limits = variables
            .iter()
            .map(|&v| {
                model
                    .joint_limits()
                    .get(v)
                    .copied()
                    .unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
            })
            .collect();
        Ok(Self {
            variables,
            names,
            limits,
            dof: model.dof(),
        })
    }

    /// Number of planned values.
    pub fn len(&self) -> usize {
        self.variables.len()
    }

    /// Whether nothing is planned (never true for a constructed set).
    pub fn is_empty(&self) -> bool {
        self.variables.is_empty()
    }

    /// Configuration indices of the planned values.
    pub fn variables(&self) -> &[usize] {
        &self.variables
    }

    /// Joint names of the planned values.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Position limits of the planned values.
    pub fn limits(&self) -> &[(f64, f64)] {
        &self.limits
    }

    /// Length of a full model configuration.
    pub fn model_dof(&self) -> usize {
        self.dof
    }

    /// The planned values of a full configuration (missing values read as 0).
    pub fn extract(&self, full: &[f64]) -> Vec<f64> {
        self.variables
            .iter()
            .map(|&v| full.get(v).copied().unwrap_or(0.0))
            .collect()
    }

    /// Writes planned values into a full configuration.
    pub fn scatter(&self, planned: &[f64], full: &mut [f64]) {
        for (&v, value) in self.variables.iter().zip(planned) {
            if let Some(slot) = full.get_mut(v) {
                *slot = *value;
            }
        }
    }

    /// `template` with the planned values replaced.
    pub fn to_full(&self, planned: &[f64], template: &[f64]) -> Vec<f64> {
        let mut full = template.to_vec();
        self.scatter(planned, &mut full);
        full
    }

    /// Whether configuration index `v` is planned.
    pub fn contains(&self, v: usize) -> bool {
        self.variables.binary_search(&v).is_ok()
    }

    /// Planned index of configuration index `v`.
    pub fn position(&self, v: usize) -> Option<usize> {
        self.variables.binary_search(&v).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panda_arm_is_the_seven_arm_joints() {
        let model = RobotModel::panda();
        let arm = PlannedJoints::arm(&model).unwrap();
        assert_eq!(arm.variables(), &[0, 1, 2, 3, 4, 5, 6]);
        assert_eq!(arm.names()[6], "panda_joint7");
        assert_eq!(arm.model_dof(), 8);
        let named = PlannedJoints::named(&model, &["panda_joint2", "panda_joint1"]).unwrap();
        assert_eq!(named.variables(), &[0, 1]);
        assert!(PlannedJoints::named(&model, &["nope"]).is_err());
    }
}
