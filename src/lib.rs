//! imagine-tamp: task and motion planning under partial observability.
//!
//! The data flows one way: [`pddl`] (read) → [`task`] (ground) → [`search`] (top-K
//! skeletons) → evaluate → refine → execute → observe → update belief. Geometry
//! ([`geometry`], [`robot`], [`render`]) serves the cost and refinement streams.

pub mod belief;
pub mod bounded_read;
pub mod config;
pub mod evaluate;
pub mod exec;
pub mod geometry;
pub mod imagine;
pub mod motion;
pub mod pddl;
pub mod record;
pub mod refine;
pub mod render;
pub mod robot;
pub mod runner;
pub mod scenario;
pub mod search;
pub mod streams;
pub mod study;
pub mod tamp;
pub mod task;
pub(crate) mod toml_source;
