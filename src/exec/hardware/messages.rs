//! The protocol's messages (`docs/protocol.md`): requests the planner sends, replies the
//! robot side returns, and their conversions to the library's types.
//!
//! Objects are named on the wire (the scene's object names, `fixture/part` for fixture
//! parts), never numbered: each end keeps its own ids. Images travel base64-encoded: RGB as
//! 3 bytes per pixel, depth as little-endian `f32` metres, masks as little-endian `u32`
//! indices into the capture's label list (`0xFFFFFFFF`: background), all row-major from the
//! top-left pixel.

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::exec::DepthImage;
use crate::geometry::Pose;
use crate::render::{Camera, RgbImage};

/// The protocol's name, sent in both halves of the handshake.
pub const PROTOCOL_NAME: &str = "imagine-tamp-robot";

/// The protocol version this build speaks. Peers with another version are refused.
pub const PROTOCOL_VERSION: u32 = 1;

/// Mask value of a pixel that shows no labelled object.
pub const BACKGROUND_LABEL: u32 = u32::MAX;

/// A request frame: `{"id": 7, "timeout_ms": 5000, "body": {"type": "robot_state"}}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RequestFrame {
    /// Chosen by the client, increasing; the reply carries it back.
    pub id: u64,
    /// How long the client waits for the reply; a server that cannot answer in time should
    /// stop the robot and reply `aborted` (the client has given up by then).
    pub timeout_ms: u64,
    /// What is asked.
    pub body: Request,
}

/// A reply frame: `{"id": 7, "body": {...}}`, the id of the request it answers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplyFrame {
    /// The request's id (0 when the request could not be read at all).
    pub id: u64,
    /// The answer.
    pub body: Reply,
}

/// What the planner asks the robot side.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Request {
    /// The handshake; must be the first request of a connection.
    Hello {
        /// [`PROTOCOL_NAME`].
        protocol: String,
        /// [`PROTOCOL_VERSION`].
        version: u32,
        /// The shared token, when the server requires one.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        token: Option<String>,
        /// Who is calling (for the server's log).
        client: String,
    },
    /// The robot's joints, gripper and poses.
    RobotState,
    /// A capture from the camera.
    Observe {
        /// Which camera.
        source: WireCaptureSource,
    },
    /// Follow a joint trajectory (already checked by the client against the robot's limits
    /// and the scene it knows).
    ExecuteTrajectory(WireTrajectory),
    /// Close the gripper on an object.
    Grasp {
        /// The object's name.
        object: String,
    },
    /// Open the gripper.
    Release,
    /// Stop any motion now and hold position.
    Stop,
}

impl Request {
    /// The request's type name, as on the wire.
    pub fn kind(&self) -> &'static str {
        match self {
            Request::Hello { .. } => "hello",
            Request::RobotState => "robot_state",
            Request::Observe { .. } => "observe",
            Request::ExecuteTrajectory(_) => "execute_trajectory",
            Request::Grasp { .. } => "grasp",
            Request::Release => "release",
            Request::Stop => "stop",
        }
    }
}

/// What the robot side answers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Reply {
    /// The handshake accepted.
    Hello {
        /// [`PROTOCOL_NAME`].
        protocol: String,
        /// The server's version.
        version: u32,
        /// Who answers (for the client's log).
        server: String,
        /// The robot's configuration values, in the order every `joints` list uses.
        joint_names: Vec<String>,
    },
    /// The robot's state.
    RobotState(WireRobotState),
    /// A capture.
    Observation(Box<WireObservation>),
    /// The trajectory was followed to its end.
    MotionDone(WireMotionReport),
    /// The gripper holds the object.
    Grasped {
        /// The object's name.
        object: String,
        /// Its pose in the tool-centre-point frame.
        object_in_tcp: WirePose,
        /// Finger distance in metres.
        opening: f64,
    },
    /// The gripper let go.
    Released(WireReleaseReport),
    /// The robot holds still.
    Stopped,
    /// The request failed; see [`ErrorCode`].
    Error {
        /// What kind of failure.
        code: ErrorCode,
        /// A human-readable explanation.
        message: String,
    },
}

impl Reply {
    /// The reply's type name, as on the wire.
    pub fn kind(&self) -> &'static str {
        match self {
            Reply::Hello { .. } => "hello",
            Reply::RobotState(_) => "robot_state",
            Reply::Observation(_) => "observation",
            Reply::MotionDone(_) => "motion_done",
            Reply::Grasped { .. } => "grasped",
            Reply::Released(_) => "released",
            Reply::Stopped => "stopped",
            Reply::Error { .. } => "error",
        }
    }
}

/// Why the robot side did not do what was asked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// The request could not be parsed or is invalid (the connection is closed after it).
    BadRequest,
    /// The token is missing or wrong (the connection is closed).
    Unauthorized,
    /// The protocol name or version is not the server's (the connection is closed).
    VersionMismatch,
    /// The command was checked and not started: robot and world are unchanged, and the
    /// planner may replan (a collision the robot side found, an object out of reach).
    Refused,
    /// The command started and was stopped (fault, timeout, stop request): the robot is
    /// somewhere between start and goal, and the planner ends the run.
    Aborted,
    /// The server does not implement this request.
    Unsupported,
    /// Another session controls the robot (the connection is closed); try again once it
    /// has ended.
    Busy,
    /// Anything else that went wrong on the robot side.
    Internal,
}

impl ErrorCode {
    /// The code as on the wire.
    pub fn name(self) -> &'static str {
        match self {
            ErrorCode::BadRequest => "bad_request",
            ErrorCode::Unauthorized => "unauthorized",
            ErrorCode::VersionMismatch => "version_mismatch",
            ErrorCode::Refused => "refused",
            ErrorCode::Aborted => "aborted",
            ErrorCode::Unsupported => "unsupported",
            ErrorCode::Busy => "busy",
            ErrorCode::Internal => "internal",
        }
    }
}

/// A pose: position in metres and a unit quaternion `[x, y, z, w]` (ROS order).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WirePose {
    /// `[x, y, z]` in metres.
    pub position: [f64; 3],
    /// `[qx, qy, qz, qw]`.
    pub orientation: [f64; 4],
}

impl WirePose {
    /// The pose on the wire.
    pub fn from_pose(pose: &Pose) -> Self {
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        Self {
            position: [t.x, t.y, t.z],
            orientation: [q.i, q.j, q.k, q.w],
        }
    }

    /// The pose; `None` when a value is not finite or the quaternion is far from unit
    /// length (more than 1 % off; it is normalised otherwise).
    pub fn to_pose(&self) -> Option<Pose> {
        if !self
            .position
            .iter()
            .chain(&self.orientation)
            .all(|v| v.is_finite())
        {
            return None;
        }
        let [x, y, z, w] = self.orientation;
        let q = Quaternion::new(w, x, y, z);
        if (q.norm() - 1.0).abs() > 0.01 {
            return None;
        }
        let [px, py, pz] = self.position;
        // A quaternion that is unit to rounding is kept bit for bit, so poses round-trip.
        let rotation = if (q.norm() - 1.0).abs() <= 1e-9 {
            UnitQuaternion::new_unchecked(q)
        } else {
            UnitQuaternion::new_normalize(q)
        };
        Some(Pose::from_parts(Translation3::new(px, py, pz), rotation))
    }
}

/// Which camera a capture uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WireCaptureSource {
    /// The camera on the arm, wherever it is.
    Mounted,
    /// The camera at this viewpoint (the server refuses when the camera is not there).
    Viewpoint {
        /// Camera centre.
        eye: [f64; 3],
        /// The point the optical axis passes through.
        look_at: [f64; 3],
        /// Optical frame to world.
        pose: WirePose,
    },
}

/// The robot's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireRobotState {
    /// Every configuration value (gripper included), in the handshake's `joint_names` order.
    pub joints: Vec<f64>,
    /// Finger distance in metres.
    pub gripper_opening: f64,
    /// The held object's name.
    #[serde(default)]
    pub holding: Option<String>,
    /// World pose of the robot's root frame.
    pub base: WirePose,
    /// World pose of the tool centre point.
    pub tcp: WirePose,
}

/// A timed joint trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireTrajectory {
    /// The order of the values in each waypoint (the handshake's `joint_names`).
    pub joint_names: Vec<String>,
    /// Configurations, one per waypoint; the first is where the robot is.
    pub waypoints: Vec<Vec<f64>>,
    /// Seconds from the start, one per waypoint, from 0 and strictly increasing.
    pub times: Vec<f64>,
    /// Objects the arm may touch on this motion (the one about to be grasped).
    #[serde(default)]
    pub allowed_contacts: Vec<String>,
}

/// A followed trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireMotionReport {
    /// Waypoints followed.
    pub waypoints: usize,
    /// Configurations the robot side collision-checked (0 when it checks none).
    #[serde(default)]
    pub checked_states: usize,
    /// Seconds taken.
    pub duration: f64,
    /// Joint-space path length.
    #[serde(default)]
    pub joint_path_length: f64,
    /// Distance the tool centre point travelled in metres.
    #[serde(default)]
    pub tcp_path_length: f64,
    /// The robot at the end.
    pub final_state: WireRobotState,
}

/// An object's pose, as perception or physics reports it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireObjectPose {
    /// The object's name.
    pub label: String,
    /// Its world pose.
    pub pose: WirePose,
}

/// How a released object came to rest (a simulator knows; a robot omits it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireSettled {
    /// Its pose at rest.
    pub pose: WirePose,
    /// Physics steps.
    pub steps: usize,
    /// Simulated seconds.
    pub simulated_time: f64,
    /// Whether everything came to rest within the budget.
    pub at_rest: bool,
    /// What it touches at rest.
    pub touching: Vec<String>,
    /// Whether it lies on the floor.
    pub on_floor: bool,
    /// Other objects it pushed, with their new poses.
    pub disturbed: Vec<WireObjectPose>,
}

/// An object let go of.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireReleaseReport {
    /// The object's name.
    pub object: String,
    /// Its pose when the fingers opened.
    pub released_pose: WirePose,
    /// How it settled, when the robot side knows.
    #[serde(default)]
    pub settled: Option<WireSettled>,
    /// Finger distance afterwards.
    pub opening: f64,
}

/// A camera: pose and pinhole intrinsics (square pixels, principal point at the centre).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireCamera {
    /// Optical frame to world (`+z` forward, `+x` right, `+y` down).
    pub pose: WirePose,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Vertical field of view in degrees (`2·atan(height / (2·fy))` for a calibrated camera).
    pub vertical_fov_deg: f64,
    /// Near clipping distance in metres.
    pub near: f64,
    /// Far clipping distance in metres (`null`: none).
    #[serde(default)]
    pub far: Option<f64>,
}

impl WireCamera {
    /// The camera on the wire. The field of view is written so that it converts back to
    /// exactly the same radians.
    pub fn from_camera(camera: &Camera) -> Self {
        Self {
            pose: WirePose::from_pose(camera.pose()),
            width: camera.width(),
            height: camera.height(),
            vertical_fov_deg: exact_degrees(camera.vertical_fov()),
            near: camera.near(),
            far: camera.far().is_finite().then_some(camera.far()),
        }
    }

    /// The camera; a message saying what is wrong otherwise.
    pub fn to_camera(&self) -> Result<Camera, String> {
        let pose = self
            .pose
            .to_pose()
            .ok_or("camera pose is not a valid pose")?;
        let camera = Camera::new(pose, self.width, self.height)
            .and_then(|c| c.with_vertical_fov_degrees(self.vertical_fov_deg))
            .and_then(|c| c.with_far(self.far.unwrap_or(f64::INFINITY)))
            .and_then(|c| c.with_near(self.near))
            .map_err(|e| format!("camera: {e}"))?;
        Ok(camera)
    }
}

/// Degrees that `to_radians` maps back to exactly `radians` (the nearest such value).
fn exact_degrees(radians: f64) -> f64 {
    let degrees = radians.to_degrees();
    let mut candidates = [degrees; 5];
    let bits = degrees.to_bits();
    for (k, c) in candidates.iter_mut().enumerate().skip(1) {
        let step = (k as u64).div_ceil(2);
        let b = if k % 2 == 1 {
            bits.wrapping_add(step)
        } else {
            bits.wrapping_sub(step)
        };
        *c = f64::from_bits(b);
    }
    candidates
        .into_iter()
        .find(|d| d.is_finite() && d.to_radians() == radians)
        .unwrap_or(degrees)
}

/// Per-pixel labels of a capture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireSegmentation {
    /// The names the mask's indices refer to.
    pub labels: Vec<String>,
    /// Base64 of little-endian `u32` indices into `labels`, [`BACKGROUND_LABEL`] for none.
    pub mask: String,
}

/// Whether the detector saw the target, in detail (a simulator knows the ground truth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireVerdict {
    /// The target's name.
    pub target: String,
    /// Its centre projects into the image.
    pub in_field_of_view: bool,
    /// Nothing else lies on the ray to its centre.
    pub line_of_sight_clear: bool,
    /// What blocks that ray.
    #[serde(default)]
    pub blocked_by: Option<String>,
    /// Pixels showing it.
    pub target_pixels: usize,
    /// Pixels needed for a detection.
    pub min_target_pixels: usize,
}

/// One capture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireObservation {
    /// The camera.
    pub camera: WireCamera,
    /// Base64 RGB, 3 bytes per pixel.
    pub rgb: String,
    /// Base64 little-endian `f32` z-depths in metres (`+inf`: nothing seen, `NaN`: no reading).
    pub depth: String,
    /// Labels per pixel, when the robot side segments its images.
    #[serde(default)]
    pub segmentation: Option<WireSegmentation>,
    /// 6-DoF poses of the movable objects perception recognised in this capture (known
    /// geometry: their models are in the planner's world file, by name).
    #[serde(default)]
    pub objects: Vec<WireObjectPose>,
    /// The target's pose, when the detector found it.
    #[serde(default)]
    pub detected: Option<WirePose>,
    /// The detection test in detail, when known.
    #[serde(default)]
    pub verdict: Option<WireVerdict>,
    /// The server's capture counter, from 0.
    pub sequence: u64,
}

/// Base64 of raw bytes.
pub fn encode_bytes(bytes: &[u8]) -> String {
    BASE64.encode(bytes)
}

/// Bytes of base64 text; `None` when it is not valid base64 or decodes to more than
/// `max_bytes`.
pub fn decode_bytes(text: &str, max_bytes: usize) -> Option<Vec<u8>> {
    if text.len() / 4 * 3 > max_bytes + 3 {
        return None;
    }
    BASE64.decode(text).ok().filter(|b| b.len() <= max_bytes)
}

/// An RGB image on the wire.
pub fn encode_rgb(image: &RgbImage) -> String {
    encode_bytes(image.as_bytes())
}

/// Depths on the wire.
pub fn encode_depth(depth: &DepthImage) -> String {
    let bytes: Vec<u8> = depth
        .as_slice()
        .iter()
        .flat_map(|d| d.to_le_bytes())
        .collect();
    encode_bytes(&bytes)
}

/// Little-endian 4-byte words of base64 text: exactly `count` of them, or `None`.
pub fn decode_words(text: &str, count: usize) -> Option<Vec<[u8; 4]>> {
    let bytes = decode_bytes(text, count.checked_mul(4)?)?;
    if bytes.len() != count * 4 {
        return None;
    }
    Some(
        bytes
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect(),
    )
}
