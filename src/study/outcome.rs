//! What one trial of a study produced: the scene and variant, the per-trial record's
//! numbers the tables aggregate, where its time went, and the commands that rerun it.

use serde::{Deserialize, Serialize};

/// Where a trial's wall time went, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialTiming {
    /// The whole trial: loading the config, binding streams, the simulator, the loop.
    pub wall_s: f64,
    /// Loading the generated folder, binding streams and building the simulator.
    pub setup_s: f64,
    /// Task-level decisions (the record's `decision_time_s`: problem, grounding, top-K
    /// search, skeleton evaluation with its IK and visibility renders).
    pub decision_s: f64,
    /// Refinement (the record's `refinement_time_s`: candidate bindings and motion planning).
    pub refinement_s: f64,
    /// Simulated execution: trajectories, grasps and releases with physics settling.
    pub execution_s: f64,
    /// Simulated captures (rendering the camera's images and detection).
    pub capture_s: f64,
    /// Scene snapshots and robot-state queries of the simulator.
    pub queries_s: f64,
    /// Everything else in the loop: belief updates, scene memory, occluder and blocker
    /// queries, the semantic scorer (wall time minus the parts above).
    pub other_s: f64,
}

/// One trial's outcome, as results.csv and results.json hold it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialOutcome {
    /// Index in the study (`scene * variants + variant`).
    pub trial: usize,
    /// The scene's index in the study.
    pub scene: usize,
    /// Its level index (occluder sweep), else 0.
    pub level: usize,
    /// Scene family (`shelf`, `tabletop`, `clusters`).
    pub scenario: String,
    /// Occluders placed.
    pub occluders: usize,
    /// The scene's generator and planner seed.
    pub seed: u64,
    /// The variant's key (`uc`, `mc:vis=0.5`, `mc+simulated:0.9`).
    pub variant: String,
    /// The method (`uc`, `effort`, `mc`).
    pub method: String,
    /// λ_vis the variant sets, if it sets one.
    pub lambda_vis: Option<f64>,
    /// The semantic scorer (`none`, `simulated:0.9`, …).
    pub semantic: String,
    /// The trial's success (target grasped within the replan budget); false on an error.
    pub success: bool,
    /// Target detected.
    pub detected: bool,
    /// Replans (iterations after the first).
    pub replans: usize,
    /// Replans before the iteration whose capture detected the target (the paper's
    /// "replans" under its success criterion); `None` when it was never detected.
    #[serde(default)]
    pub replans_to_detection: Option<usize>,
    /// Occluders moved before the detecting capture; `None` when never detected.
    #[serde(default)]
    pub removals_to_detection: Option<usize>,
    /// Whether no viewpoint of the scene's candidate set (nor the initial view) shows the
    /// target before an occluder is moved, by ground truth at generation; `None` where
    /// not computed.
    #[serde(default)]
    pub needs_removal: Option<bool>,
    /// Occluders moved.
    pub occluders_removed: usize,
    /// Cumulative planar distance to sensing poses and manipulated objects, metres.
    pub trajectory_length_m: f64,
    /// Total task-level decision time, seconds.
    pub decision_time_s: f64,
    /// Mean decision time per iteration, seconds.
    pub mean_decision_time_s: f64,
    /// Iterations (decisions).
    pub iterations: usize,
    /// Why the trial ended, or the error that stopped it.
    pub ended: String,
    /// The error that stopped the trial, if one did (the trial counts as a failure).
    pub error: Option<String>,
    /// Whether the semantic scorer named the true cluster (semantic variants of cluster
    /// scenes; `None` otherwise).
    pub cluster_correct: Option<bool>,
    /// Whether the first ghost lay in the true cluster (cluster scenes).
    pub first_ghost_correct: Option<bool>,
    /// Where the time went.
    pub timing: TrialTiming,
    /// The command that writes this trial's scene.
    pub generate: String,
    /// The command that reruns this trial on it.
    pub solve: String,
}

impl TrialOutcome {
    /// Whether the trial ran to an outcome (no error stopped it).
    pub fn ran(&self) -> bool {
        self.error.is_none()
    }
}
