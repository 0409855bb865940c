//! The robot side of the protocol for any [`Executor`]: `imagine-tamp serve-sim` serves the
//! simulator with it, so the hardware path runs end to end over a real socket.
//!
//! One session controls the robot at a time, one request at a time, in order; a client that
//! connects meanwhile is answered `busy` at once and closed. The first request must be a
//! matching `hello` (and carry the token when one is set); a malformed frame, a wrong
//! version or a wrong token is answered with a typed error and the connection closed. Every
//! frame must arrive within the idle timeout of the previous reply, so a client that stalls
//! (a length header and then nothing, or a hello and then silence) loses its session instead
//! of holding the robot.

use std::cell::Cell;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use nalgebra::Point3;

use crate::exec::{CaptureSource, ExecError, Executor, Observation, RobotState};
use crate::geometry::{ObjectId, Scene};
use crate::render::Viewpoint;
use crate::robot::JointTrajectory;

use super::frame::{FrameError, MAX_FRAME_BYTES, read_frame, write_frame};
use super::messages::{
    BACKGROUND_LABEL, ErrorCode, PROTOCOL_NAME, PROTOCOL_VERSION, Reply, ReplyFrame, Request,
    RequestFrame, WireCamera, WireCaptureSource, WireMotionReport, WireObjectPose, WireObservation,
    WirePose, WireReleaseReport, WireRobotState, WireSegmentation, WireSettled, WireVerdict,
    encode_bytes, encode_depth, encode_rgb,
};

/// How a served connection ended, when it did not end cleanly.
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    /// The client sent something that is not a frame of this protocol.
    #[error("bad request: {0}")]
    BadRequest(String),
    /// The handshake failed (answered with `version_mismatch` or `unauthorized`).
    #[error("handshake refused: {0}")]
    Handshake(String),
    /// The socket failed.
    #[error("connection: {0}")]
    Frame(#[from] FrameError),
    /// Accepting a connection failed.
    #[error("accept: {0}")]
    Accept(#[source] std::io::Error),
}

/// Settings of a server.
#[derive(Clone, Debug, PartialEq)]
pub struct ServerOptions {
    /// The token clients must present in `hello`; `None` accepts any client.
    pub token: Option<String>,
    /// Largest request accepted, in bytes.
    pub max_frame_bytes: usize,
    /// Its self-description in the handshake.
    pub name: String,
    /// Seconds of wall time each second of trajectory takes before the reply (`None`: reply
    /// at once). 1 behaves like a robot moving in real time.
    pub pace: Option<f64>,
    /// How long a session may take to send its next whole frame after the last reply
    /// (or, for the first, after connecting) before it is closed.
    pub idle_timeout: Duration,
    /// The longest trajectory accepted, seconds of robot time; longer ones are refused.
    pub max_trajectory_s: f64,
}

/// Default [`ServerOptions::idle_timeout`].
pub const DEFAULT_IDLE_TIMEOUT: Duration = Duration::from_secs(60);
/// Default [`ServerOptions::max_trajectory_s`].
pub const DEFAULT_MAX_TRAJECTORY_S: f64 = 600.0;
/// How long a client turned away as `busy` may take to send its `hello` (whose id the
/// answer carries).
const BUSY_HELLO_WAIT: Duration = Duration::from_secs(1);

impl Default for ServerOptions {
    fn default() -> Self {
        Self {
            token: None,
            max_frame_bytes: MAX_FRAME_BYTES,
            name: format!("imagine-tamp serve-sim {}", env!("CARGO_PKG_VERSION")),
            pace: None,
            idle_timeout: DEFAULT_IDLE_TIMEOUT,
            max_trajectory_s: DEFAULT_MAX_TRAJECTORY_S,
        }
    }
}

/// A TCP stream whose reads fail once the deadline of the frame being read has passed,
/// however slowly the bytes trickle in.
struct DeadlineStream {
    inner: TcpStream,
    deadline: Rc<Cell<Instant>>,
}

impl Read for DeadlineStream {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let left = self
            .deadline
            .get()
            .saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                "the client sent no whole frame within the idle timeout",
            ));
        }
        self.inner.set_read_timeout(Some(left))?;
        self.inner.read(buf)
    }
}

impl Write for DeadlineStream {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// An [`Executor`] served behind the protocol.
pub struct RobotServer<'e> {
    exec: &'e mut dyn Executor,
    joint_names: Vec<String>,
    options: ServerOptions,
}

impl<'e> RobotServer<'e> {
    /// Serves `exec`, whose configuration values are named `joint_names` (the handshake
    /// tells the client, and every trajectory must use that order).
    pub fn new(
        exec: &'e mut dyn Executor,
        joint_names: Vec<String>,
        options: ServerOptions,
    ) -> Self {
        Self {
            exec,
            joint_names,
            options,
        }
    }

    /// Serves sessions from `listener` one after another, forever (or only the first when
    /// `once`); a client connecting while a session runs is answered `busy` and closed.
    /// `log` hears one line per request and per connection.
    pub fn serve(
        &mut self,
        listener: &TcpListener,
        once: bool,
        log: &mut dyn FnMut(&str),
    ) -> Result<(), ServerError> {
        let acceptor = listener.try_clone().map_err(ServerError::Accept)?;
        // Set by the acceptor when it hands a connection over, cleared when its session ends.
        let in_session = Arc::new(AtomicBool::new(false));
        let (handover, sessions) = mpsc::channel::<(TcpStream, std::net::SocketAddr)>();
        let (turned_away, refusals) = mpsc::channel::<String>();
        let max_frame_bytes = self.options.max_frame_bytes;
        let busy = Arc::clone(&in_session);
        std::thread::spawn(move || {
            loop {
                let Ok((stream, peer)) = acceptor.accept() else {
                    // Out of descriptors, say: wait instead of spinning.
                    std::thread::sleep(Duration::from_millis(50));
                    continue;
                };
                if busy.swap(true, Ordering::SeqCst) {
                    answer_busy(stream, max_frame_bytes);
                    let _ = turned_away.send(format!(
                        "{peer}: answered busy (another session controls the robot)"
                    ));
                } else if handover.send((stream, peer)).is_err() {
                    // The server is gone.
                    return;
                }
            }
        });
        loop {
            let (stream, peer) = sessions
                .recv()
                .map_err(|e| ServerError::Accept(std::io::Error::other(e)))?;
            for line in refusals.try_iter() {
                log(&line);
            }
            let _ = stream.set_nodelay(true);
            log(&format!("connection from {peer}"));
            let deadline = Rc::new(Cell::new(Instant::now() + self.options.idle_timeout));
            let stream = DeadlineStream {
                inner: stream,
                deadline: Rc::clone(&deadline),
            };
            let idle = self.options.idle_timeout;
            let mut next_frame = || deadline.set(Instant::now() + idle);
            match self.serve_session(stream, log, &mut next_frame) {
                Ok(()) => log(&format!("{peer} disconnected")),
                Err(e) => log(&format!("{peer}: {e}")),
            }
            in_session.store(false, Ordering::SeqCst);
            for line in refusals.try_iter() {
                log(&line);
            }
            if once {
                return Ok(());
            }
        }
    }

    /// Serves one connection until the client closes it or breaks the protocol.
    pub fn serve_connection<S: Read + Write>(
        &mut self,
        stream: S,
        log: &mut dyn FnMut(&str),
    ) -> Result<(), ServerError> {
        self.serve_session(stream, log, &mut || {})
    }

    /// [`Self::serve_connection`], calling `next_frame` after each reply (and so before each
    /// frame is read).
    fn serve_session<S: Read + Write>(
        &mut self,
        mut stream: S,
        log: &mut dyn FnMut(&str),
        next_frame: &mut dyn FnMut(),
    ) -> Result<(), ServerError> {
        let options = &self.options;
        let mut greeted = false;
        loop {
            next_frame();
            let bytes = match read_frame(&mut stream, options.max_frame_bytes) {
                Ok(b) => b,
                Err(FrameError::Closed) => return Ok(()),
                Err(e @ (FrameError::TooLarge { .. } | FrameError::Empty)) => {
                    let message = e.to_string();
                    send(
                        &mut stream,
                        0,
                        error(ErrorCode::BadRequest, &message),
                        options,
                    )?;
                    return Err(ServerError::BadRequest(message));
                }
                Err(e) => return Err(e.into()),
            };
            let frame: RequestFrame = match serde_json::from_slice(&bytes) {
                Ok(f) => f,
                Err(e) => {
                    let message = format!("not a request frame: {e}");
                    let id = request_id(&bytes);
                    send(
                        &mut stream,
                        id,
                        error(ErrorCode::BadRequest, &message),
                        options,
                    )?;
                    return Err(ServerError::BadRequest(message));
                }
            };
            let id = frame.id;
            if !greeted {
                if let Err((code, message)) = check_hello(&frame.body, options) {
                    send(&mut stream, id, error(code, &message), options)?;
                    return Err(ServerError::Handshake(message));
                }
                greeted = true;
                let hello = Reply::Hello {
                    protocol: PROTOCOL_NAME.into(),
                    version: PROTOCOL_VERSION,
                    server: options.name.clone(),
                    joint_names: self.joint_names.clone(),
                };
                log(&format!("#{id} hello"));
                send(&mut stream, id, hello, options)?;
                continue;
            }
            log(&describe(id, &frame.body));
            let reply = handle(self.exec, &frame.body, &self.joint_names, options);
            if let Reply::Error { code, message } = &reply {
                log(&format!("#{id} {}: {message}", code.name()));
            }
            send(&mut stream, id, reply, options)?;
        }
    }
}

/// Answers a client that connected while a session runs: `busy`, with the id of its
/// `hello` when it sends one within [`BUSY_HELLO_WAIT`], then closes.
fn answer_busy(mut stream: TcpStream, max_frame_bytes: usize) {
    let _ = stream.set_read_timeout(Some(BUSY_HELLO_WAIT));
    let _ = stream.set_write_timeout(Some(BUSY_HELLO_WAIT));
    let id = read_frame(&mut stream, max_frame_bytes.min(64 * 1024))
        .map_or(0, |bytes| request_id(&bytes));
    let options = ServerOptions::default();
    let _ = send(
        &mut stream,
        id,
        error(
            ErrorCode::Busy,
            "another session controls the robot; try again when it has ended",
        ),
        &options,
    );
}

fn send<S: Write>(
    stream: &mut S,
    id: u64,
    body: Reply,
    options: &ServerOptions,
) -> Result<(), ServerError> {
    let frame = ReplyFrame { id, body };
    let payload = match serde_json::to_vec(&frame) {
        Ok(p) => p,
        Err(e) => serde_json::to_vec(&ReplyFrame {
            id,
            body: error(
                ErrorCode::Internal,
                &format!("cannot encode the reply: {e}"),
            ),
        })
        .map_err(|e| ServerError::BadRequest(e.to_string()))?,
    };
    write_frame(stream, &payload, options.max_frame_bytes)?;
    Ok(())
}

/// The id of a frame that did not parse, when it has a numeric `id`.
fn request_id(bytes: &[u8]) -> u64 {
    serde_json::from_slice::<serde_json::Value>(bytes)
        .ok()
        .and_then(|v| v.get("id").and_then(serde_json::Value::as_u64))
        .unwrap_or(0)
}

fn error(code: ErrorCode, message: &str) -> Reply {
    Reply::Error {
        code,
        message: message.to_owned(),
    }
}

fn check_hello(body: &Request, options: &ServerOptions) -> Result<(), (ErrorCode, String)> {
    let Request::Hello {
        protocol,
        version,
        token,
        ..
    } = body
    else {
        return Err((
            ErrorCode::BadRequest,
            format!("the first request must be `hello`, not `{}`", body.kind()),
        ));
    };
    if protocol != PROTOCOL_NAME || *version != PROTOCOL_VERSION {
        return Err((
            ErrorCode::VersionMismatch,
            format!(
                "this server speaks `{PROTOCOL_NAME}` version {PROTOCOL_VERSION}, not `{protocol}` version {version}"
            ),
        ));
    }
    if let Some(expected) = &options.token
        && token.as_deref() != Some(expected.as_str())
    {
        return Err((ErrorCode::Unauthorized, "missing or wrong token".into()));
    }
    Ok(())
}

fn describe(id: u64, body: &Request) -> String {
    match body {
        Request::ExecuteTrajectory(t) => format!(
            "#{id} execute_trajectory: {} waypoints, {:.3} s",
            t.waypoints.len(),
            t.times.last().copied().unwrap_or(0.0)
        ),
        Request::Grasp { object } => format!("#{id} grasp {object}"),
        other => format!("#{id} {}", other.kind()),
    }
}

/// The reply to one request after the handshake.
fn handle(
    exec: &mut dyn Executor,
    body: &Request,
    joint_names: &[String],
    options: &ServerOptions,
) -> Reply {
    let names = exec.scene_snapshot().ok();
    let names = names.as_ref();
    let result = match body {
        Request::Hello { .. } => Ok(error(
            ErrorCode::BadRequest,
            "hello was already exchanged on this connection",
        )),
        Request::RobotState => exec
            .robot_state()
            .map(|s| Reply::RobotState(wire_state(&s, names))),
        Request::Observe { source } => observe(exec, source, names),
        Request::ExecuteTrajectory(t) => execute(exec, t, joint_names, names, options),
        Request::Grasp { object } => match find(names, object) {
            Some(id) => exec.grasp(id).map(|g| Reply::Grasped {
                object: object.clone(),
                object_in_tcp: WirePose::from_pose(&g.object_in_tcp),
                opening: g.opening,
            }),
            None => Ok(error(
                ErrorCode::Refused,
                &format!("unknown object `{object}`"),
            )),
        },
        Request::Release => exec.release().map(|r| {
            let name = |id: ObjectId| name_of(names, id);
            Reply::Released(WireReleaseReport {
                object: name(r.object),
                released_pose: WirePose::from_pose(&r.released_pose),
                settled: r.settled.map(|s| WireSettled {
                    pose: WirePose::from_pose(&s.pose),
                    steps: s.steps,
                    simulated_time: s.simulated_time,
                    at_rest: s.at_rest,
                    touching: s.touching.iter().map(|id| name(*id)).collect(),
                    on_floor: s.on_floor,
                    disturbed: s
                        .disturbed
                        .iter()
                        .map(|(id, p)| WireObjectPose {
                            label: name(*id),
                            pose: WirePose::from_pose(p),
                        })
                        .collect(),
                }),
                opening: r.opening,
            })
        }),
        // Commands run to completion before the next is read: there is nothing to stop.
        Request::Stop => Ok(Reply::Stopped),
    };
    result.unwrap_or_else(|e| error(error_code(&e), &e.to_string()))
}

/// How an executor's error travels: a refusal (nothing changed) or something worse.
fn error_code(e: &ExecError) -> ErrorCode {
    match e {
        ExecError::InvalidTrajectory { .. }
        | ExecError::StartMismatch { .. }
        | ExecError::JointLimit { .. }
        | ExecError::VelocityLimit { .. }
        | ExecError::AccelerationLimit { .. }
        | ExecError::Collision { .. }
        | ExecError::UnknownObject(_)
        | ExecError::NotMovable { .. }
        | ExecError::AlreadyHolding { .. }
        | ExecError::NotHolding
        | ExecError::OutOfReach { .. }
        | ExecError::TooWide { .. }
        | ExecError::CameraNotAtViewpoint { .. }
        | ExecError::RobotRefused { .. }
        | ExecError::Kinematics(_) => ErrorCode::Refused,
        ExecError::Unsupported { .. } => ErrorCode::Unsupported,
        _ => ErrorCode::Internal,
    }
}

fn find(names: Option<&Scene>, name: &str) -> Option<ObjectId> {
    names.and_then(|s| s.find(name)).map(|o| o.id())
}

fn name_of(names: Option<&Scene>, id: ObjectId) -> String {
    names
        .and_then(|s| s.object(id))
        .map_or_else(|| format!("object-{}", id.index()), |o| o.name().to_owned())
}

fn wire_state(state: &RobotState, names: Option<&Scene>) -> WireRobotState {
    WireRobotState {
        joints: state.joints.clone(),
        gripper_opening: state.gripper.opening,
        holding: state.gripper.holding.map(|id| name_of(names, id)),
        base: WirePose::from_pose(&state.base),
        tcp: WirePose::from_pose(&state.tcp),
    }
}

fn execute(
    exec: &mut dyn Executor,
    t: &super::messages::WireTrajectory,
    expected: &[String],
    names: Option<&Scene>,
    options: &ServerOptions,
) -> Result<Reply, ExecError> {
    if t.joint_names != expected {
        return Ok(error(
            ErrorCode::BadRequest,
            &format!(
                "joint_names [{}] are not this robot's [{}]",
                t.joint_names.join(", "),
                expected.join(", ")
            ),
        ));
    }
    let trajectory = match JointTrajectory::new(t.waypoints.clone(), t.times.clone()) {
        Ok(t) => t,
        Err(e) => {
            return Ok(error(
                ErrorCode::Refused,
                &format!("invalid trajectory: {e}"),
            ));
        }
    };
    // A safety bound as much as a sanity check: `times: [0, 1e308]` is a valid trajectory
    // that would hold a paced robot for ever.
    let duration = trajectory.duration();
    if duration.is_nan() || duration > options.max_trajectory_s {
        return Ok(error(
            ErrorCode::Refused,
            &format!(
                "the trajectory lasts {:e} s, longer than this server's bound of {} s",
                trajectory.duration(),
                options.max_trajectory_s
            ),
        ));
    }
    let mut allowed = Vec::new();
    for name in &t.allowed_contacts {
        match find(names, name) {
            Some(id) => allowed.push(id),
            None => {
                return Ok(error(
                    ErrorCode::Refused,
                    &format!("unknown object `{name}`"),
                ));
            }
        }
    }
    let report = exec.execute_trajectory(&trajectory, &allowed)?;
    if let Some(scale) = options.pace.filter(|s| s.is_finite() && *s > 0.0) {
        // The time a robot would take to follow it.
        std::thread::sleep(Duration::from_secs_f64(
            (trajectory.duration() * scale).min(3600.0),
        ));
    }
    Ok(Reply::MotionDone(WireMotionReport {
        waypoints: report.waypoints,
        checked_states: report.checked_states,
        duration: report.duration,
        joint_path_length: report.joint_path_length,
        tcp_path_length: report.tcp_path_length,
        final_state: wire_state(&report.final_state, names),
    }))
}

fn observe(
    exec: &mut dyn Executor,
    source: &WireCaptureSource,
    names: Option<&Scene>,
) -> Result<Reply, ExecError> {
    let source = match source {
        WireCaptureSource::Mounted => CaptureSource::Mounted,
        WireCaptureSource::Viewpoint { eye, look_at, pose } => match pose.to_pose() {
            Some(pose) => CaptureSource::Viewpoint(Viewpoint {
                eye: Point3::from(*eye),
                look_at: Point3::from(*look_at),
                pose,
            }),
            None => {
                return Ok(error(
                    ErrorCode::BadRequest,
                    "viewpoint pose is not a valid pose",
                ));
            }
        },
    };
    let observation = exec.capture(&source)?;
    // Perception of a simulator is perfect: the poses of the movable objects in sight.
    let truth = exec.scene_snapshot().ok();
    Ok(Reply::Observation(Box::new(wire_observation(
        &observation,
        names,
        truth.as_ref(),
    ))))
}

fn wire_observation(
    o: &Observation,
    names: Option<&Scene>,
    truth: Option<&Scene>,
) -> WireObservation {
    let segmentation = o.segmentation.as_ref().map(|s| {
        let visible = s.visible_objects();
        let labels: Vec<String> = visible.iter().map(|id| name_of(names, *id)).collect();
        let mask: Vec<u8> = s
            .labels()
            .flat_map(|l| {
                l.and_then(|id| visible.iter().position(|v| *v == id))
                    .map_or(BACKGROUND_LABEL, |i| i as u32)
                    .to_le_bytes()
            })
            .collect();
        WireSegmentation {
            labels,
            mask: encode_bytes(&mask),
        }
    });
    let objects = match (o.segmentation.as_ref(), truth) {
        (Some(s), Some(truth)) => s
            .visible_objects()
            .into_iter()
            .filter_map(|id| truth.object(id))
            .filter(|object| object.is_movable() && !object.is_fixture())
            .map(|object| WireObjectPose {
                label: object.name().to_owned(),
                pose: WirePose::from_pose(object.pose()),
            })
            .collect(),
        _ => Vec::new(),
    };
    WireObservation {
        camera: WireCamera::from_camera(&o.camera),
        rgb: encode_rgb(&o.rgb),
        depth: encode_depth(&o.depth),
        segmentation,
        objects,
        detected: o.detected.as_ref().map(WirePose::from_pose),
        verdict: o.verdict.as_ref().map(|v| WireVerdict {
            target: name_of(names, v.target),
            in_field_of_view: v.in_field_of_view,
            line_of_sight_clear: v.line_of_sight_clear,
            blocked_by: v.blocked_by.map(|id| name_of(names, id)),
            target_pixels: v.target_pixels,
            min_target_pixels: v.min_target_pixels,
        }),
        sequence: o.sequence,
    }
}
