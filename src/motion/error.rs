//! Why a motion could not be planned.

use crate::robot::KinematicsError;

/// Which end of a motion request is meant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Endpoint {
    /// The start configuration.
    Start,
    /// The goal configuration.
    Goal,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Endpoint::Start => "start",
            Endpoint::Goal => "goal",
        })
    }
}

/// Errors of the motion planners.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// A configuration has the wrong length or a non-finite value.
    #[error("{endpoint} configuration: {source}")]
    InvalidConfiguration {
        /// Which configuration.
        endpoint: Endpoint,
        /// What is wrong with it.
        source: KinematicsError,
    },
    /// A configuration lies outside a joint's limits.
    #[error("{endpoint} configuration: joint `{joint}` = {value} lies outside [{lower}, {upper}]")]
    OutOfLimits {
        /// Which configuration.
        endpoint: Endpoint,
        /// The joint.
        joint: String,
        /// Its value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A configuration collides.
    #[error("{endpoint} configuration is in collision: {contacts}")]
    InCollision {
        /// Which configuration.
        endpoint: Endpoint,
        /// What touches what.
        contacts: String,
    },
    /// The goal moves a joint the planner holds fixed.
    #[error("joint `{joint}` is not planned but differs between start ({start}) and goal ({goal})")]
    UnplannedJointMoves {
        /// The joint.
        joint: String,
        /// Start value.
        start: f64,
        /// Goal value.
        goal: f64,
    },
    /// A setting is out of range.
    #[error("invalid motion setting `{key}`: {message}")]
    InvalidConfig {
        /// The setting.
        key: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A link named by the request does not exist.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// Neither the optimiser nor the sampling planner found a collision-free motion.
    #[error(
        "no collision-free motion found: {seeds} optimiser seeds ({iterations} iterations, \
         {rejected} candidates failed dense checking), sampling planner {sampling}"
    )]
    NoPath {
        /// Optimiser seeds tried.
        seeds: usize,
        /// Optimiser iterations over all seeds.
        iterations: usize,
        /// Feasible optimiser results that dense checking rejected.
        rejected: usize,
        /// What the sampling planner did.
        sampling: String,
    },
}
