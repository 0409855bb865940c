//! Running a refined plan on an executor: each action's arm motion, then its primitive
//! (close the gripper, open it, capture), with the application watching every step and
//! deciding whether execution goes on or the loop replans from what was observed.

use crate::exec::{CaptureSource, ExecError, Executor, Observation};
use crate::geometry::{ObjectId, Pose};
use crate::refine::{ExecutionPrimitive, RefinedAction, RefinedPlan};
use crate::robot::JointTrajectory;

/// What an action's primitive did on the executor.
#[derive(Debug)]
pub enum Done<'a> {
    /// The action was a motion only.
    Moved,
    /// The gripper closed on `object`.
    Grasped {
        /// The object's name in the plan.
        object: &'a str,
        /// Its pose in the tool-centre-point frame as the executor reports it: the planned
        /// grasp up to the IK tolerance at the grasp configuration.
        in_hand: Pose,
    },
    /// The gripper opened, leaving `object` where the motion put it.
    Released {
        /// The object's name in the plan.
        object: &'a str,
    },
    /// The mounted camera captured this.
    Captured(Box<Observation>),
}

/// What execution does after an action.
#[derive(Debug, Clone, PartialEq)]
pub enum Proceed {
    /// The next action.
    Next,
    /// Stop here and replan from what the executor now reports; the reason is the
    /// iteration's outcome.
    Replan(String),
}

/// The application's view of an execution.
pub trait ExecutionWatch {
    /// The error that ends the run.
    type Error: From<ExecError>;

    /// The executor's id of the object the plan names `name`, if it knows one.
    fn object_id(
        &mut self,
        name: &str,
        exec: &mut dyn Executor,
    ) -> Result<Option<ObjectId>, Self::Error>;

    /// Called before `action`'s `motion` is sent (to log it, for example).
    fn before_motion(
        &mut self,
        _action: &RefinedAction,
        _motion: &JointTrajectory,
        _exec: &mut dyn Executor,
    ) -> Result<(), Self::Error> {
        Ok(())
    }

    /// Called once `action`'s motion and primitive are done: whether to go on.
    fn after_action(
        &mut self,
        action: &RefinedAction,
        done: Done<'_>,
        exec: &mut dyn Executor,
    ) -> Result<Proceed, Self::Error>;
}

/// What one execution did.
#[derive(Debug, Clone, PartialEq)]
pub struct Execution {
    /// Actions begun (the one that failed or stopped execution included).
    pub started: usize,
    /// Actions whose motion and primitive both succeeded.
    pub completed: usize,
    /// What happened, in words.
    pub outcome: String,
    /// The robot link failed: nothing more can be commanded, and the run ends with this
    /// execution as its last outcome.
    pub link_lost: bool,
}

/// How the outcome of an execution that lost the robot link begins.
pub const LINK_LOST: &str = "robot link lost";

/// Runs `plan` on `exec` under `watch`: each action's motion, then its primitive. A refused
/// motion, a failed grasp or release, and a lost robot link ([`Execution::link_lost`]) end
/// execution as an outcome.
pub fn execute<W: ExecutionWatch + ?Sized>(
    plan: &RefinedPlan,
    exec: &mut dyn Executor,
    watch: &mut W,
) -> Result<Execution, W::Error> {
    let stopped = |i: usize, outcome: String| Execution {
        started: i + 1,
        completed: i,
        outcome,
        link_lost: false,
    };
    let lost = |i: usize, action: &RefinedAction, e: ExecError| Execution {
        started: i + 1,
        completed: i,
        outcome: format!("{LINK_LOST} during {}: {e}", action.pddl),
        link_lost: true,
    };
    for (i, action) in plan.actions.iter().enumerate() {
        let object = match &action.primitive {
            ExecutionPrimitive::Grasp { object, .. } | ExecutionPrimitive::Release { object } => {
                watch.object_id(object, exec)?
            }
            _ => None,
        };
        let contacts: Vec<ObjectId> = object.into_iter().collect();
        if let Some(motion) = &action.motion {
            watch.before_motion(action, motion, exec)?;
            match exec.execute_trajectory(motion, &contacts) {
                Ok(_) => {}
                // A lost robot link ends the run: nothing more can be commanded.
                Err(e @ ExecError::Link(_)) => return Ok(lost(i, action, e)),
                Err(e) => {
                    return Ok(stopped(
                        i,
                        format!("motion of {} refused: {e}", action.pddl),
                    ));
                }
            }
        }
        let done = match &action.primitive {
            ExecutionPrimitive::Grasp { object: name, .. } => {
                let Some(id) = object else {
                    return Ok(stopped(
                        i,
                        format!("{}: no object {name} to grasp", action.pddl),
                    ));
                };
                let report = match exec.grasp(id) {
                    Ok(report) => report,
                    Err(e @ ExecError::Link(_)) => return Ok(lost(i, action, e)),
                    Err(e) => {
                        return Ok(stopped(i, format!("{}: grasp failed: {e}", action.pddl)));
                    }
                };
                Done::Grasped {
                    object: name,
                    in_hand: report.object_in_tcp,
                }
            }
            ExecutionPrimitive::Release { object: name } => {
                match exec.release() {
                    Ok(_) => {}
                    Err(e @ ExecError::Link(_)) => return Ok(lost(i, action, e)),
                    Err(e) => {
                        return Ok(stopped(i, format!("{}: release failed: {e}", action.pddl)));
                    }
                }
                Done::Released { object: name }
            }
            ExecutionPrimitive::Sense { .. } => match exec.capture(&CaptureSource::Mounted) {
                Ok(observation) => Done::Captured(Box::new(observation)),
                Err(e @ ExecError::Link(_)) => return Ok(lost(i, action, e)),
                Err(e) => return Err(e.into()),
            },
            ExecutionPrimitive::Move => Done::Moved,
        };
        if let Proceed::Replan(outcome) = watch.after_action(action, done, exec)? {
            return Ok(Execution {
                started: i + 1,
                completed: i + 1,
                outcome,
                link_lost: false,
            });
        }
    }
    Ok(Execution {
        started: plan.actions.len(),
        completed: plan.actions.len(),
        outcome: "plan executed".into(),
        link_lost: false,
    })
}
