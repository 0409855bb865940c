//! Where plans are executed: the simulator or a real robot.

/// The executor section of a run config.
#[derive(Debug, Clone, PartialEq)]
pub enum ExecutorConfig {
    /// The built-in rapier simulator.
    Sim(SimConfig),
    /// A robot behind the hardware protocol.
    Hardware(HardwareConfig),
}

/// Simulator settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Most physics steps to let a placed object settle.
    pub settle_steps: usize,
    /// Side of the square camera images the simulator renders.
    pub image_size: u32,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            settle_steps: 240,
            image_size: 64,
        }
    }
}

/// Hardware executor settings.
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareConfig {
    /// `host:port` of the robot-side server.
    pub address: String,
    /// Seconds to wait for the connection.
    pub connect_timeout_s: f64,
    /// Seconds to wait for one command's reply (a trajectory's duration is added).
    pub command_timeout_s: f64,
    /// The shared token the robot-side server requires, if any. Never read from a config
    /// file (so it is not committed with one): `solve --token` or the
    /// `IMAGINE_TAMP_ROBOT_TOKEN` environment variable set it.
    pub token: Option<String>,
}

impl HardwareConfig {
    /// Settings for the robot at `address` with default time limits.
    pub fn new(address: String) -> Self {
        HardwareConfig {
            address,
            connect_timeout_s: 5.0,
            command_timeout_s: 60.0,
            token: None,
        }
    }
}
