//! Cameras and ray-cast segmentation/depth rendering.
//!
//! Build a [`PreparedScene`] once per scene hypothesis, then render any number of
//! [`Camera`]s: [`PreparedScene::segment`] gives per-pixel object ids and z-depths,
//! [`PreparedScene::count_target_pixels`] gives only the visibility count `n_vis` (tracing
//! nothing outside the target's projected box), and the `*_many` methods run viewpoint
//! batches on rayon. [`viewpoints`] generates the candidate sensing poses (frontal grid for
//! shelves, hemisphere for tabletops) and filters them by reachability; [`png_export`] turns
//! renders into images. Conventions (optical frame, pixel centres, z-depth, near/far
//! clipping) are documented on [`Camera`].

mod batch;
mod camera;
mod error;
pub mod png_export;
pub mod ray_primitive;
mod segmentation;
mod target_pixels;
mod tracer;
pub mod viewpoints;

pub use batch::Execution;
pub use camera::{Camera, look_at_pose};
pub use error::RenderError;
pub use png_export::{RgbImage, segmentation_image, shaded_image};
pub use segmentation::Segmentation;
pub use tracer::{PreparedScene, RenderFilter};
pub use viewpoints::Viewpoint;
