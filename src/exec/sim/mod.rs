//! The simulator executor ([`SimExecutor`]) and its settings ([`SimConfig`]).

mod camera;
pub mod config;
pub(crate) mod gripper;
pub(crate) mod motion;
pub(crate) mod primitives;
mod settle;
mod simulator;

pub use config::{
    CameraConfig, CameraPlacement, DetectionConfig, GripperConfig, MotionCheckConfig,
    PhysicsConfig, SimConfig,
};
pub use simulator::SimExecutor;
