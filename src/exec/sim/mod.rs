//! The simulator executor ([`SimExecutor`]) and its settings ([`SimConfig`]).

mod camera;
pub mod config;
mod gripper;
mod motion;
mod primitives;
mod settle;
mod simulator;

pub use config::{
    CameraConfig, CameraPlacement, DetectionConfig, GripperConfig, MotionCheckConfig,
    PhysicsConfig, SimConfig,
};
pub use simulator::SimExecutor;
