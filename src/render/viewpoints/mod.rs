//! Candidate sensing viewpoints around a hypothesised target.
//!
//! Shelf scenes allow only frontal views ([`frontal_grid`]); tabletop scenes allow a
//! hemisphere ([`hemisphere`]); [`scene_viewpoints`] picks from the scene's fixtures.
//! [`filter_reachable`] keeps the ones the robot can reach.

mod for_scene;
mod frontal_grid;
mod hemisphere;
mod reach;
mod viewpoint;

pub use for_scene::{
    ViewpointLayout, ViewpointOptions, scene_viewpoints, shelf_tier_under, target_point,
};
pub use frontal_grid::{FrontalGrid, MAX_GRID_VIEWS, frontal_grid};
pub use hemisphere::{Hemisphere, MAX_HEMISPHERE_VIEWS, hemisphere};
pub use reach::{
    AcceptAll, CameraMount, IkReach, PANDA_CAMERA_LINK, ReachFilter, filter_reachable,
};
pub use viewpoint::Viewpoint;
