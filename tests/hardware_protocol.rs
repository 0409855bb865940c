//! The hardware executor against the simulator served in-process over a real socket, and
//! against misbehaving servers: equivalence with the simulator, the boundary safety check,
//! and the failure paths (malformed frames, wrong version, timeouts, lost connections).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::io::Write;
use std::net::{Shutdown, TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use imagine_tamp::config::RunConfig;
use imagine_tamp::exec::hardware::messages::{
    ErrorCode, PROTOCOL_NAME, PROTOCOL_VERSION, Reply, ReplyFrame, Request, RequestFrame, WirePose,
    WireRobotState,
};
use imagine_tamp::exec::hardware::{
    ClientError, ClientOptions, RobotServer, ServerOptions, read_frame, write_frame,
};
use imagine_tamp::exec::{
    CaptureSource, ExecError, Executor, GraspReport, HardwareExecutor, MotionReport, Observation,
    ReleaseReport, RobotState, SimExecutor,
};
use imagine_tamp::geometry::{ObjectId, Scene};
use imagine_tamp::robot::{JointTrajectory, RobotModel};
use imagine_tamp::runner::setup::simulator_for_config;

const LIMIT: usize = 16 * 1024 * 1024;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn shipped_config() -> RunConfig {
    RunConfig::load(&repo("problems/object-search/shelf.toml"), &[]).expect("shipped config")
}

fn shipped_world() -> Scene {
    let config = shipped_config();
    Scene::load(config.scene.as_ref().expect("scene")).expect("scene loads")
}

fn shipped_sim() -> SimExecutor {
    simulator_for_config(&shipped_config()).expect("simulator")
}

fn joint_names() -> Vec<String> {
    RobotModel::panda()
        .active_joint_names()
        .iter()
        .map(|s| (*s).to_owned())
        .collect()
}

fn options(timeout: Duration) -> ClientOptions {
    ClientOptions {
        connect_timeout: Duration::from_secs(10),
        command_timeout: timeout,
        ..ClientOptions::default()
    }
}

/// A server thread serving one connection, and the lines it logged.
struct Served {
    address: String,
    log: Arc<Mutex<Vec<String>>>,
    thread: JoinHandle<()>,
}

impl Served {
    /// Waits for the server to finish its connection; returns what it logged.
    fn finish(self) -> Vec<String> {
        self.thread.join().expect("server thread");
        self.log.lock().expect("log").clone()
    }
}

fn serve(exec: impl Executor + Send + 'static, options: ServerOptions) -> Served {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let address = listener.local_addr().expect("address").to_string();
    let log = Arc::new(Mutex::new(Vec::new()));
    let sink = Arc::clone(&log);
    let thread = thread::spawn(move || {
        let mut exec = exec;
        let mut server = RobotServer::new(&mut exec, joint_names(), options);
        let mut record = |line: &str| sink.lock().expect("log").push(line.to_owned());
        let _ = server.serve(&listener, true, &mut record);
    });
    Served {
        address,
        log,
        thread,
    }
}

fn connect(served: &Served, timeout: Duration) -> HardwareExecutor {
    HardwareExecutor::connect(
        &served.address,
        options(timeout),
        shipped_world(),
        RobotModel::panda(),
    )
    .expect("connects")
}

/// A short, slow wrist turn from `q`: well within every limit.
fn wrist_turn(q: &[f64], angle: f64) -> JointTrajectory {
    let waypoints = (0..=4)
        .map(|k| {
            let mut w = q.to_vec();
            w[6] += angle * f64::from(k) / 4.0;
            w
        })
        .collect();
    JointTrajectory::new(waypoints, vec![0.0, 0.5, 1.0, 1.5, 2.0]).expect("trajectory")
}

fn same_observation(a: &Observation, b: &Observation) {
    assert_eq!(a.camera, b.camera);
    assert_eq!(a.rgb, b.rgb);
    // Depth holds +inf for background; equality of the bit patterns is exact.
    let bits = |o: &Observation| {
        o.depth
            .as_slice()
            .iter()
            .map(|d| d.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(a), bits(b));
    assert_eq!(a.segmentation.is_some(), b.segmentation.is_some());
    if let (Some(x), Some(y)) = (&a.segmentation, &b.segmentation) {
        assert!(x.labels().eq(y.labels()), "segmentation labels differ");
    }
    assert_eq!(a.detected, b.detected);
    assert_eq!(a.verdict, b.verdict);
    assert_eq!(a.sequence, b.sequence);
}

#[test]
fn served_simulator_answers_like_the_simulator() {
    let mut local = shipped_sim();
    let served = serve(local.clone(), ServerOptions::default());
    let mut remote = connect(&served, Duration::from_secs(30));
    assert_eq!(remote.name(), "hardware");
    assert_eq!(
        remote.robot_state().expect("state"),
        local.robot_state().expect("state")
    );
    same_observation(
        &remote.capture(&CaptureSource::Mounted).expect("capture"),
        &local.capture(&CaptureSource::Mounted).expect("capture"),
    );
    let q = local.robot_state().expect("state").joints;
    let motion = wrist_turn(&q, 0.1);
    let a: MotionReport = remote
        .execute_trajectory(&motion, &[])
        .expect("remote motion");
    let b = local
        .execute_trajectory(&motion, &[])
        .expect("local motion");
    assert_eq!(a.final_state, b.final_state);
    assert_eq!(a.waypoints, b.waypoints);
    assert_eq!(a.duration, b.duration);
    same_observation(
        &remote.capture(&CaptureSource::Mounted).expect("capture"),
        &local.capture(&CaptureSource::Mounted).expect("capture"),
    );
    // No ground truth over the wire; the perceived scene holds what the captures showed.
    assert!(matches!(
        remote.scene_snapshot(),
        Err(ExecError::Unsupported { .. })
    ));
    let perceived = remote.perceived_scene().expect("perceived");
    let truth = local.scene_snapshot().expect("truth");
    assert!(perceived.movable_objects().count() < truth.movable_objects().count());
    for object in perceived.movable_objects() {
        let real = truth.find(object.name()).expect("perceived objects exist");
        assert_eq!(object.pose(), real.pose(), "{}", object.name());
        assert_eq!(object.id(), real.id());
    }
    // A refusal of the robot side leaves the link up: grasping a fixture part.
    let board = truth
        .objects()
        .find(|o| o.is_fixture())
        .map(|o| o.id())
        .expect("a fixture");
    let err = remote.grasp(board).expect_err("fixtures cannot be grasped");
    assert!(
        matches!(
            err,
            ExecError::RobotRefused {
                command: "grasp",
                ..
            }
        ),
        "{err}"
    );
    assert!(remote.robot_state().is_ok());
    drop(remote);
    served.finish();
}

#[test]
fn unsafe_trajectories_are_refused_before_sending() {
    let sim = shipped_sim();
    let q = sim.configuration().to_vec();
    let served = serve(sim, ServerOptions::default());
    let mut robot = connect(&served, Duration::from_secs(30));
    let model = RobotModel::panda();
    let names = model.active_joint_names();

    // Velocity: joint 1 turns 1 rad in 0.2 s (its limit is 2.175 rad/s).
    let mut fast = q.clone();
    fast[0] += 1.0;
    let too_fast = JointTrajectory::new(vec![q.clone(), fast], vec![0.0, 0.2]).expect("trajectory");
    match robot.execute_trajectory(&too_fast, &[]) {
        Err(ExecError::VelocityLimit {
            waypoint,
            joint,
            velocity,
            limit,
        }) => {
            assert_eq!((waypoint, joint.as_str()), (1, names[0]));
            assert!((velocity - 5.0).abs() < 1e-9 && velocity > limit);
        }
        other => panic!("expected a velocity-limit refusal, got {other:?}"),
    }
    // Acceleration: 0.1 rad in 0.1 s from rest is 1 rad/s (allowed) reached at 20 rad/s²
    // (joint 1's limit is 15).
    let mut step = q.clone();
    step[0] += 0.1;
    let jerky = JointTrajectory::new(vec![q.clone(), step], vec![0.0, 0.1]).expect("trajectory");
    let err = robot
        .execute_trajectory(&jerky, &[])
        .expect_err("too abrupt");
    match &err {
        ExecError::AccelerationLimit {
            waypoint,
            joint,
            acceleration,
            limit,
        } => {
            assert_eq!((*waypoint, joint.as_str()), (0, names[0]));
            assert!((acceleration - 20.0).abs() < 1e-6 && *limit == 15.0);
        }
        other => panic!("expected an acceleration-limit refusal, got {other:?}"),
    }
    assert!(err.to_string().contains("panda_joint1"), "{err}");
    // Position: joint 4 beyond its upper limit.
    let mut beyond = q.clone();
    beyond[3] = 0.5;
    let out = JointTrajectory::new(vec![q.clone(), beyond], vec![0.0, 60.0]).expect("trajectory");
    assert!(matches!(
        robot.execute_trajectory(&out, &[]),
        Err(ExecError::JointLimit { waypoint: 1, .. })
    ));
    // Nothing moved, the link is up, and not one trajectory reached the server.
    assert_eq!(robot.robot_state().expect("state").joints, q);
    drop(robot);
    let lines = served.finish();
    assert!(
        !lines.iter().any(|l| l.contains("execute_trajectory")),
        "{lines:?}"
    );
}

#[test]
fn collisions_with_known_fixtures_are_refused_locally() {
    let sim = shipped_sim();
    let q = sim.configuration().to_vec();
    let served = serve(sim, ServerOptions::default());
    let mut robot = connect(&served, Duration::from_secs(30));
    // Swing the shoulder down towards the shelf, slowly: within every limit, but the arm
    // runs into the world file's fixtures on the way.
    let waypoints: Vec<Vec<f64>> = (0..=40)
        .map(|k| {
            let mut w = q.clone();
            w[1] += 1.6 * f64::from(k) / 40.0;
            w[3] = (w[3] + 1.0 * f64::from(k) / 40.0).min(-0.07);
            w
        })
        .collect();
    let times = (0..=40).map(|k| f64::from(k) * 0.5).collect();
    let swing = JointTrajectory::new(waypoints, times).expect("trajectory");
    match robot.execute_trajectory(&swing, &[]) {
        Err(ExecError::Collision { contacts, .. }) => assert!(!contacts.is_empty()),
        other => panic!("expected a local refusal, got {other:?}"),
    }
    drop(robot);
    assert!(
        !served
            .finish()
            .iter()
            .any(|l| l.contains("execute_trajectory"))
    );
}

/// A fake server: accepts one connection and hands it to `script`.
fn fake_server(script: impl FnOnce(TcpStream) + Send + 'static) -> (String, JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let address = listener.local_addr().expect("address").to_string();
    let thread = thread::spawn(move || {
        if let Ok((stream, _)) = listener.accept() {
            script(stream);
        }
    });
    (address, thread)
}

fn read_request(stream: &mut TcpStream) -> Option<RequestFrame> {
    let bytes = read_frame(stream, LIMIT).ok()?;
    serde_json::from_slice(&bytes).ok()
}

fn reply(stream: &mut TcpStream, id: u64, body: Reply) {
    // The client may already have hung up; that is its business.
    let bytes = serde_json::to_vec(&ReplyFrame { id, body }).expect("encode");
    let _ = write_frame(stream, &bytes, LIMIT);
}

fn hello(version: u32) -> Reply {
    Reply::Hello {
        protocol: PROTOCOL_NAME.into(),
        version,
        server: "fake".into(),
        joint_names: joint_names(),
    }
}

/// A robot state as a server sends it.
fn wire_state(state: &RobotState) -> WireRobotState {
    WireRobotState {
        joints: state.joints.clone(),
        gripper_opening: state.gripper.opening,
        holding: None,
        base: WirePose::from_pose(&state.base),
        tcp: WirePose::from_pose(&state.tcp),
    }
}

fn connect_to(address: &str, timeout: Duration) -> Result<HardwareExecutor, ExecError> {
    HardwareExecutor::connect(
        address,
        options(timeout),
        shipped_world(),
        RobotModel::panda(),
    )
}

#[test]
fn a_server_of_another_version_is_refused() {
    let (address, thread) = fake_server(|mut s| {
        if let Some(r) = read_request(&mut s) {
            reply(&mut s, r.id, hello(PROTOCOL_VERSION + 1));
        }
        // The client hangs up.
        assert!(read_request(&mut s).is_none());
    });
    let err = connect_to(&address, Duration::from_secs(5)).expect_err("wrong version");
    let text = err.to_string();
    assert!(
        text.contains("version 2") && text.contains("version 1"),
        "{text}"
    );
    thread.join().expect("fake server");
}

#[test]
fn the_server_refuses_a_client_of_another_version_or_without_the_token() {
    let served = serve(
        shipped_sim(),
        ServerOptions {
            token: Some("s3cret".into()),
            ..ServerOptions::default()
        },
    );
    let mut s = TcpStream::connect(&served.address).expect("connect");
    let frame = RequestFrame {
        id: 1,
        timeout_ms: 1000,
        body: Request::Hello {
            protocol: PROTOCOL_NAME.into(),
            version: 99,
            token: Some("s3cret".into()),
            client: "test".into(),
        },
    };
    write_frame(&mut s, &serde_json::to_vec(&frame).expect("encode"), LIMIT).expect("send");
    let answer: ReplyFrame =
        serde_json::from_slice(&read_frame(&mut s, LIMIT).expect("reply")).expect("reply frame");
    assert_eq!(answer.id, 1);
    assert!(matches!(
        answer.body,
        Reply::Error { code: ErrorCode::VersionMismatch, ref message } if message.contains("99")
    ));
    // The server closed the connection after refusing.
    assert!(read_frame(&mut s, LIMIT).is_err());
    served.finish();

    let served = serve(
        shipped_sim(),
        ServerOptions {
            token: Some("s3cret".into()),
            ..ServerOptions::default()
        },
    );
    let err = connect_to(&served.address, Duration::from_secs(5)).expect_err("no token");
    assert!(err.to_string().contains("unauthorized"), "{err}");
    served.finish();
}

#[test]
fn malformed_frames_are_clear_errors_on_both_ends() {
    // The client gets garbage where the state should be.
    let (address, thread) = fake_server(move |mut s| {
        let mut robot_state = None;
        while let Some(r) = read_request(&mut s) {
            match r.body {
                Request::Hello { .. } => reply(&mut s, r.id, hello(PROTOCOL_VERSION)),
                Request::RobotState if robot_state.is_none() => {
                    // The first state is genuine (the handshake checks the base).
                    let mut sim = shipped_sim();
                    let st = sim.robot_state().expect("state");
                    robot_state = Some(st.clone());
                    let wire = wire_state(&st);
                    reply(&mut s, r.id, Reply::RobotState(wire));
                }
                _ => {
                    let _ = write_frame(
                        &mut s,
                        b"{\"id\": 3, \"body\": {\"type\": \"robot_sta",
                        LIMIT,
                    );
                }
            }
        }
    });
    let mut robot = connect_to(&address, Duration::from_secs(5)).expect("connects");
    let err = robot.robot_state().expect_err("garbage");
    assert!(
        matches!(
            err,
            ExecError::Link(ClientError::Malformed {
                command: "robot_state",
                ..
            })
        ),
        "{err}"
    );
    // The link is closed for good: nothing else is sent.
    let err = robot
        .capture(&CaptureSource::Mounted)
        .expect_err("link down");
    assert!(
        matches!(err, ExecError::Link(ClientError::LinkDown { .. })),
        "{err}"
    );
    assert!(
        err.to_string().contains("malformed reply to `robot_state`"),
        "{err}"
    );
    drop(robot);
    thread.join().expect("fake server");

    // The server gets garbage: a bad_request reply, then it hangs up.
    let served = serve(shipped_sim(), ServerOptions::default());
    let mut s = TcpStream::connect(&served.address).expect("connect");
    write_frame(&mut s, b"{not json", LIMIT).expect("send");
    let answer: ReplyFrame =
        serde_json::from_slice(&read_frame(&mut s, LIMIT).expect("reply")).expect("reply frame");
    assert!(matches!(
        answer.body,
        Reply::Error {
            code: ErrorCode::BadRequest,
            ..
        }
    ));
    assert!(read_frame(&mut s, LIMIT).is_err());
    served.finish();

    // An oversized header is refused before the payload is read.
    let served = serve(shipped_sim(), ServerOptions::default());
    let mut s = TcpStream::connect(&served.address).expect("connect");
    s.write_all(&u32::MAX.to_be_bytes()).expect("send");
    let answer: ReplyFrame =
        serde_json::from_slice(&read_frame(&mut s, LIMIT).expect("reply")).expect("reply frame");
    assert!(
        matches!(answer.body, Reply::Error { code: ErrorCode::BadRequest, ref message } if message.contains("exceeds"))
    );
    served.finish();
}

#[test]
fn a_reply_slower_than_the_timeout_stops_the_robot_and_closes_the_link() {
    let (seen_tx, seen_rx) = mpsc::channel::<String>();
    let (address, thread) = fake_server(move |mut s| {
        let mut sim = shipped_sim();
        while let Some(r) = read_request(&mut s) {
            let _ = seen_tx.send(r.body.kind().to_owned());
            match r.body {
                Request::Hello { .. } => reply(&mut s, r.id, hello(PROTOCOL_VERSION)),
                Request::RobotState => {
                    let st = sim.robot_state().expect("state");
                    let wire = wire_state(&st);
                    reply(&mut s, r.id, Reply::RobotState(wire));
                }
                // Never answers a capture; answers the stop.
                Request::Observe { .. } => {}
                Request::Stop => reply(&mut s, r.id, Reply::Stopped),
                _ => {}
            }
        }
    });
    let mut robot = connect_to(&address, Duration::from_millis(300)).expect("connects");
    let started = Instant::now();
    let err = robot
        .capture(&CaptureSource::Mounted)
        .expect_err("times out");
    let waited = started.elapsed();
    assert!(
        matches!(
            err,
            ExecError::Link(ClientError::Timeout {
                command: "observe",
                ..
            })
        ),
        "{err}"
    );
    assert!(
        waited >= Duration::from_millis(300) && waited < Duration::from_secs(5),
        "{waited:?}"
    );
    // The server was told to stop.
    let kinds: Vec<String> = (0..4)
        .map_while(|_| seen_rx.recv_timeout(Duration::from_secs(5)).ok())
        .collect();
    assert_eq!(kinds, ["hello", "robot_state", "observe", "stop"]);
    assert!(matches!(
        robot.robot_state(),
        Err(ExecError::Link(ClientError::LinkDown { .. }))
    ));
    drop(robot);
    thread.join().expect("fake server");
}

/// The simulator, with a trajectory that reports when it starts and then waits to be let go.
struct HeldUp {
    inner: SimExecutor,
    started: mpsc::Sender<()>,
    go: mpsc::Receiver<()>,
}

impl Executor for HeldUp {
    fn name(&self) -> &'static str {
        "held-up"
    }
    fn robot_state(&mut self) -> Result<RobotState, ExecError> {
        self.inner.robot_state()
    }
    fn execute_trajectory(
        &mut self,
        trajectory: &JointTrajectory,
        allowed: &[ObjectId],
    ) -> Result<MotionReport, ExecError> {
        let _ = self.started.send(());
        let _ = self.go.recv_timeout(Duration::from_secs(30));
        self.inner.execute_trajectory(trajectory, allowed)
    }
    fn grasp(&mut self, object: ObjectId) -> Result<GraspReport, ExecError> {
        self.inner.grasp(object)
    }
    fn release(&mut self) -> Result<ReleaseReport, ExecError> {
        self.inner.release()
    }
    fn capture(&mut self, source: &CaptureSource) -> Result<Observation, ExecError> {
        self.inner.capture(source)
    }
    fn scene_snapshot(&self) -> Result<Scene, ExecError> {
        self.inner.scene_snapshot()
    }
}

#[test]
fn a_connection_lost_mid_trajectory_stops_execution() {
    let sim = shipped_sim();
    let q = sim.configuration().to_vec();
    let (started_tx, started_rx) = mpsc::channel();
    let (go_tx, go_rx) = mpsc::channel();
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let address = listener.local_addr().expect("address").to_string();
    let (socket_tx, socket_rx) = mpsc::channel::<TcpStream>();
    let server = thread::spawn(move || {
        let mut exec = HeldUp {
            inner: sim,
            started: started_tx,
            go: go_rx,
        };
        let (stream, _) = listener.accept().expect("accept");
        let _ = socket_tx.send(stream.try_clone().expect("clone"));
        let mut server = RobotServer::new(&mut exec, joint_names(), ServerOptions::default());
        server.serve_connection(stream, &mut |_| {})
    });
    let mut robot = connect_to(&address, Duration::from_secs(30)).expect("connects");
    let socket = socket_rx
        .recv_timeout(Duration::from_secs(10))
        .expect("server socket");
    let client = thread::spawn(move || {
        let result = robot.execute_trajectory(&wrist_turn(&q, 0.1), &[]);
        (result.map(|_| ()), robot.robot_state().map(|_| ()))
    });
    // The server is inside the trajectory: cut the connection.
    started_rx
        .recv_timeout(Duration::from_secs(30))
        .expect("trajectory started");
    socket.shutdown(Shutdown::Both).expect("cut");
    let (motion, after) = client.join().expect("client thread");
    let err = motion.expect_err("connection lost");
    assert!(
        matches!(
            err,
            ExecError::Link(ClientError::ConnectionLost {
                command: "execute_trajectory",
                ..
            })
        ),
        "{err}"
    );
    assert!(matches!(
        after,
        Err(ExecError::Link(ClientError::LinkDown { .. }))
    ));
    let _ = go_tx.send(());
    assert!(server.join().expect("server thread").is_err());
}

/// A robot link whose trajectories are played ten times faster than planned: what a planner
/// bug would send.
struct Hurried {
    inner: HardwareExecutor,
}

impl Executor for Hurried {
    fn name(&self) -> &'static str {
        "hurried"
    }
    fn robot_state(&mut self) -> Result<RobotState, ExecError> {
        self.inner.robot_state()
    }
    fn execute_trajectory(
        &mut self,
        trajectory: &JointTrajectory,
        allowed: &[ObjectId],
    ) -> Result<MotionReport, ExecError> {
        let times = trajectory.times.iter().map(|t| t / 10.0).collect();
        let fast = JointTrajectory::new(trajectory.waypoints.clone(), times)?;
        self.inner.execute_trajectory(&fast, allowed)
    }
    fn grasp(&mut self, object: ObjectId) -> Result<GraspReport, ExecError> {
        self.inner.grasp(object)
    }
    fn release(&mut self) -> Result<ReleaseReport, ExecError> {
        self.inner.release()
    }
    fn capture(&mut self, source: &CaptureSource) -> Result<Observation, ExecError> {
        self.inner.capture(source)
    }
    fn scene_snapshot(&self) -> Result<Scene, ExecError> {
        self.inner.scene_snapshot()
    }
    fn perceived_scene(&self) -> Result<Scene, ExecError> {
        self.inner.perceived_scene()
    }
}

#[test]
fn a_trial_whose_trajectories_break_the_limits_is_refused_locally_and_logged() {
    use imagine_tamp::record::{McapRecorder, Recorder};
    use imagine_tamp::runner::{Silent, TrialSetup, run_trial};
    use imagine_tamp::streams::BuiltinResolver;

    let config = shipped_config();
    let setup = TrialSetup::from_config(&config, &BuiltinResolver).expect("setup");
    let served = serve(shipped_sim(), ServerOptions::default());
    let mut robot = Hurried {
        inner: connect(&served, Duration::from_secs(30)),
    };
    let log =
        std::env::temp_dir().join(format!("imagine-tamp-hurried-{}.mcap", std::process::id()));
    let mut recorder = McapRecorder::create(&log).expect("run log");
    let record = run_trial(&setup, &mut robot, &mut Silent, &mut recorder);
    let summary = recorder.finish().expect("run log closes");
    drop(robot);
    let lines = served.finish();
    let record = record.expect("the trial ends normally: refusals are replanned, not fatal");
    assert!(!record.success && record.occluders_removed == 0);
    let refusals: Vec<&str> = record
        .iterations
        .iter()
        .map(|i| i.outcome.as_str())
        .filter(|o| o.contains("refused"))
        .collect();
    assert!(!refusals.is_empty(), "{:?}", record.iterations);
    assert!(
        refusals
            .iter()
            .all(|o| o.contains("joint `panda_joint") && o.contains("its limit is")),
        "{refusals:?}"
    );
    // Not one trajectory reached the robot.
    assert!(
        !lines.iter().any(|l| l.contains("execute_trajectory")),
        "{lines:?}"
    );
    assert!(summary.total_messages() > 0);
    let bytes = std::fs::read(&log).expect("log");
    assert!(mcap::Summary::read(&bytes).expect("valid").is_some());
    let _ = std::fs::remove_file(&log);
}

#[test]
fn an_aborted_motion_stops_the_robot_and_closes_the_link() {
    let (seen_tx, seen_rx) = mpsc::channel::<String>();
    let (address, thread) = fake_server(move |mut s| {
        let mut sim = shipped_sim();
        while let Some(r) = read_request(&mut s) {
            let _ = seen_tx.send(r.body.kind().to_owned());
            match r.body {
                Request::Hello { .. } => reply(&mut s, r.id, hello(PROTOCOL_VERSION)),
                Request::RobotState => {
                    let st = sim.robot_state().expect("state");
                    reply(&mut s, r.id, Reply::RobotState(wire_state(&st)));
                }
                Request::ExecuteTrajectory(_) => reply(
                    &mut s,
                    r.id,
                    Reply::Error {
                        code: ErrorCode::Aborted,
                        message: "protective stop: joint 4 torque".into(),
                    },
                ),
                Request::Stop => reply(&mut s, r.id, Reply::Stopped),
                _ => {}
            }
        }
    });
    let mut robot = connect_to(&address, Duration::from_secs(10)).expect("connects");
    let q = robot.robot_state().expect("state").joints;
    let err = robot
        .execute_trajectory(&wrist_turn(&q, 0.1), &[])
        .expect_err("aborted");
    assert!(
        matches!(
            err,
            ExecError::Link(ClientError::Remote {
                command: "execute_trajectory",
                code: ErrorCode::Aborted,
                ..
            })
        ),
        "{err}"
    );
    assert!(err.to_string().contains("protective stop"), "{err}");
    let after = robot.robot_state().expect_err("link down");
    assert!(after.to_string().contains("protective stop"), "{after}");
    drop(robot);
    thread.join().expect("fake server");
    let kinds: Vec<String> = seen_rx.try_iter().collect();
    assert_eq!(
        kinds,
        [
            "hello",
            "robot_state",
            "robot_state",
            "robot_state",
            "execute_trajectory",
            "stop"
        ]
    );
}

/// A raw `hello` of this protocol with `id`.
fn raw_hello(stream: &mut TcpStream, id: u64) {
    let frame = RequestFrame {
        id,
        timeout_ms: 1000,
        body: Request::Hello {
            protocol: PROTOCOL_NAME.into(),
            version: imagine_tamp::exec::hardware::messages::PROTOCOL_VERSION,
            token: None,
            client: "test".into(),
        },
    };
    write_frame(stream, &serde_json::to_vec(&frame).expect("encode"), LIMIT).expect("send");
}

/// Regression: `serve-sim` served one connection at a time and a second client waited,
/// unanswered, for as long as the first stayed.
#[test]
fn a_second_client_is_answered_busy_while_a_session_runs() {
    let served = serve(shipped_sim(), ServerOptions::default());
    let mut first = connect(&served, Duration::from_secs(30));
    first.robot_state().expect("the first session works");
    let mut second = TcpStream::connect(&served.address).expect("connect");
    second
        .set_read_timeout(Some(Duration::from_secs(20)))
        .expect("timeout");
    raw_hello(&mut second, 5);
    let answer: ReplyFrame =
        serde_json::from_slice(&read_frame(&mut second, LIMIT).expect("an answer at once"))
            .expect("reply frame");
    assert_eq!(answer.id, 5);
    assert!(
        matches!(
            answer.body,
            Reply::Error {
                code: ErrorCode::Busy,
                ..
            }
        ),
        "{:?}",
        answer.body
    );
    assert!(read_frame(&mut second, LIMIT).is_err(), "closed after busy");
    first.robot_state().expect("the first session is untouched");
    drop(first);
    let log = served.finish();
    assert!(log.iter().any(|l| l.contains("answered busy")), "{log:?}");
}

/// Regression: a client that sent a length header announcing 16 MiB and then nothing (or a
/// hello and then silence) held the server for ever.
#[test]
fn a_client_that_stalls_mid_frame_loses_its_session() {
    let served = serve(
        shipped_sim(),
        ServerOptions {
            idle_timeout: Duration::from_millis(300),
            ..ServerOptions::default()
        },
    );
    let mut stalled = TcpStream::connect(&served.address).expect("connect");
    stalled
        .set_read_timeout(Some(Duration::from_secs(30)))
        .expect("timeout");
    stalled
        .write_all(&(16u32 << 20).to_be_bytes())
        .expect("header");
    // The server gives up on the frame and closes the connection.
    assert!(read_frame(&mut stalled, LIMIT).is_err());
    let log = served.finish();
    assert!(log.iter().any(|l| l.contains("timed out")), "{log:?}");
}

/// Regression: with `--pace 1`, a valid zero-motion trajectory with `times: [0, 1e308]`
/// held the server for up to an hour.
#[test]
fn a_trajectory_longer_than_the_servers_bound_is_refused() {
    let served = serve(
        shipped_sim(),
        ServerOptions {
            pace: Some(1.0),
            ..ServerOptions::default()
        },
    );
    let mut robot = connect(&served, Duration::from_secs(30));
    let q = robot.robot_state().expect("state").joints;
    let endless = JointTrajectory::new(vec![q.clone(), q], vec![0.0, 1e308]).expect("valid");
    let err = robot
        .execute_trajectory(&endless, &[])
        .expect_err("refused");
    assert!(err.to_string().contains("longer than"), "{err}");
    drop(robot);
    served.finish();
}

/// Regression: the client accepted a joint value of 1e308 (finite, so "valid") and object
/// poses at 1e308 from a broken server.
#[test]
fn a_robot_state_outside_the_robots_limits_is_a_named_protocol_error() {
    let good = shipped_sim().robot_state().expect("state");
    for (what, edit) in [
        (
            "outside the robot's limits",
            Box::new(|w: &mut WireRobotState| w.joints[3] = 1e308)
                as Box<dyn Fn(&mut WireRobotState) + Send>,
        ),
        (
            "within 1000 m of the origin",
            Box::new(|w: &mut WireRobotState| w.tcp.position[0] = 1e308),
        ),
        (
            "gripper opening",
            Box::new(|w: &mut WireRobotState| w.gripper_opening = 1e308),
        ),
    ] {
        let st = good.clone();
        let (address, thread) = fake_server(move |mut s| {
            if let Some(r) = read_request(&mut s) {
                reply(&mut s, r.id, hello(PROTOCOL_VERSION));
            }
            if let Some(r) = read_request(&mut s) {
                let mut wire = wire_state(&st);
                edit(&mut wire);
                reply(&mut s, r.id, Reply::RobotState(wire));
            }
            // The client hangs up (after a `stop`, perhaps).
            while read_request(&mut s).is_some() {}
        });
        let err = connect_to(&address, Duration::from_secs(5)).expect_err("refused");
        assert!(err.to_string().contains(what), "{what}: {err}");
        thread.join().expect("fake server");
    }
}
