//! Run configs: one TOML file naming the domain, streams, scene, stream bindings, executor
//! and planner parameters, with command-line overrides. Unknown keys and bad values are
//! errors naming `file:line:col` and the key.

pub mod error;
pub mod executor_config;
pub mod planner_params;
pub mod run_config;
pub mod semantic_config;
pub mod task_files;

pub use error::ConfigError;
pub use executor_config::{ExecutorConfig, HardwareConfig, SimConfig};
pub use planner_params::{DistinctSkeletons, Method, PlannerParams};
pub use run_config::{
    ActionBinding, ConfigOverride, MAX_TIME_LIMIT_S, PrimitiveKind, RunConfig, ValueBinding,
    ValueSpec,
};
pub use semantic_config::{ImaginationKind, SemanticConfig};
pub use task_files::{TaskFiles, TaskFilesError};
