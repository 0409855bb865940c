//! The paper's experimental studies (Sec. V, Tables I–IV) as reproducible, parallel,
//! shardable runs: `imagine-tamp bench shelf|tabletop|occluder-sweep|vis-weight-sweep|semantic`.
//!
//! - [`plan`]: the protocol — scenes, variants, seeds, shards;
//! - [`run`]: running a (shard of a) study in-process on a rayon pool;
//! - [`outcome`]: one trial's result and where its time went;
//! - [`stats`]: Wilson intervals and the exact McNemar test;
//! - [`summary`] and [`table`]: the rows and the Markdown tables in the paper's layout;
//! - [`output`] and [`plot`]: results.csv, results.json, table.md and SVG plots;
//! - [`merge`]: combining shard outputs;
//! - [`progress`]: the stderr progress bar;
//! - [`timed_executor`]: timing what the simulator does;
//! - [`tamp_bench`]: the TAMP rearrangement benchmark (`bench tamp`).

pub mod error;
pub mod merge;
pub mod outcome;
pub mod output;
pub mod plan;
pub mod plot;
pub mod progress;
pub mod run;
pub mod stats;
pub mod summary;
pub mod table;
pub mod tamp_bench;
pub mod timed_executor;

pub use error::StudyError;
pub use merge::merge;
pub use outcome::{TrialOutcome, TrialTiming};
pub use output::{read_results, write_outputs};
pub use plan::{ScorerSpec, Shard, StudyKind, StudyPlan, StudySpec, Variant};
pub use progress::{NoProgress, Progress, StderrBar};
pub use run::{RunOptions, RunTime, StudyResults, run_study};
pub use stats::{PairedTest, Proportion, mcnemar_exact, wilson};
pub use table::render;
