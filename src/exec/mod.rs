//! Executing plans: the [`Executor`] trait and the simulator behind it.
//!
//! The planner commands a robot through [`Executor`]: follow a joint trajectory, grasp,
//! release, capture an image, read the robot's state. [`SimExecutor`] implements it on a
//! [`crate::geometry::Scene`] with a kinematic arm (densely collision-checked), rigid grasps,
//! rapier physics for released objects and the ray-cast renderer for the camera;
//! [`HardwareExecutor`] implements the same trait over a robot-side protocol
//! (`docs/protocol.md`). Every command returns a typed [`ExecError`] when it is refused, and a
//! refused command changes nothing.

pub mod contact;
pub mod error;
pub mod executor;
pub mod hardware;
pub mod observation;
pub mod outcome;
pub mod robot_state;
pub mod sim;

pub use contact::Contact;
pub use error::ExecError;
pub use executor::Executor;
pub use hardware::HardwareExecutor;
pub use observation::{CaptureSource, DepthImage, DetectionVerdict, Observation};
pub use outcome::{GraspReport, MotionReport, ReleaseReport, Settled};
pub use robot_state::{GripperState, RobotState};
pub use sim::{SimConfig, SimExecutor};
