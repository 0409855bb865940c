//! The run log: scenes, robot, belief, cameras, captures, trajectories and planner events of
//! a run, step by step, as an MCAP file for the Foxglove app (`solve --record run.mcap`).
//!
//! - [`Recorder`]: what a run can log; [`NullRecorder`] keeps nothing (the default),
//!   [`McapRecorder`] writes the file.
//! - [`topics`]: the topic names; `docs/run-log.md` lists topics and schemas and tells how to
//!   open a log.
//! - The conversions, one concept each: shapes to primitives (`primitives`), scenes to scene
//!   updates ([`scene_update`]), the robot's transform tree (`robot_tf`), the ghost target
//!   (`ghost`), particles (`particles`), cameras ([`camera`]), images (`images`),
//!   detections (`detection`), trajectories (`trajectory`).
//!
//! Everything is drawn in the frame `world`; times are seconds of run time, written as MCAP
//! log times in nanoseconds from 0.

pub mod camera;
mod convert;
mod detection;
pub mod error;
mod ghost;
mod images;
mod json;
pub mod mcap_recorder;
pub mod null;
mod particles;
mod primitives;
pub mod recorder;
mod robot_tf;
pub mod scene_update;
pub mod summary;
pub mod topics;
mod trajectory;

pub use camera::DEFAULT_FRUSTUM_DEPTH;
pub use error::RecordError;
pub use mcap_recorder::McapRecorder;
pub use null::NullRecorder;
pub use recorder::Recorder;
pub use scene_update::WORLD_FRAME;
pub use summary::RecordSummary;
