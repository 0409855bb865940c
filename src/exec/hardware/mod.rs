//! The hardware executor: [`HardwareExecutor`] drives a robot through a robot-side server
//! over the protocol of `docs/protocol.md` (length-prefixed JSON frames over TCP), checking
//! every trajectory at the boundary first ([`SafetyCheck`]); [`RobotServer`] serves any
//! [`crate::exec::Executor`] — the simulator in `imagine-tamp serve-sim` — behind it.

pub mod client;
pub mod executor;
pub mod frame;
pub mod messages;
pub mod safety;
pub mod server;
pub mod world;

pub use client::{ClientError, ClientOptions, RobotClient, ServerInfo};
pub use executor::HardwareExecutor;
pub use frame::{FrameError, MAX_FRAME_BYTES, read_frame, write_frame};
pub use messages::{PROTOCOL_NAME, PROTOCOL_VERSION};
pub use safety::SafetyCheck;
pub use server::{RobotServer, ServerError, ServerOptions};
pub use world::KnownWorld;
