//! Many viewpoints at once: segmentations and target-pixel counts over a camera list.
//!
//! Results come back in camera order whatever the execution mode, and every render is a
//! pure function of (scene, camera), so parallel and sequential runs agree exactly.

use rayon::prelude::*;

use super::camera::Camera;
use super::segmentation::Segmentation;
use super::tracer::PreparedScene;

/// How a batch is executed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Execution {
    /// One viewpoint after the other on the calling thread (cheapest for a few tiny renders,
    /// where thread hand-off costs more than it saves).
    Sequential,
    /// Viewpoints spread over rayon's thread pool.
    #[default]
    Parallel,
}

impl PreparedScene {
    /// Segmentations of every camera, in camera order.
    pub fn segment_many(&self, cameras: &[Camera], execution: Execution) -> Vec<Segmentation> {
        match execution {
            Execution::Sequential => cameras.iter().map(|c| self.segment(c)).collect(),
            Execution::Parallel => cameras.par_iter().map(|c| self.segment(c)).collect(),
        }
    }

    /// Target-pixel counts (`n_vis`) of every camera, in camera order.
    pub fn count_target_pixels_many(&self, cameras: &[Camera], execution: Execution) -> Vec<usize> {
        match execution {
            Execution::Sequential => cameras
                .iter()
                .map(|c| self.count_target_pixels(c))
                .collect(),
            Execution::Parallel => cameras
                .par_iter()
                .map(|c| self.count_target_pixels(c))
                .collect(),
        }
    }
}
