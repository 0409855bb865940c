//! Random bytes and random frames into both ends of the robot protocol: nothing panics,
//! every failure is an error, and no allocation grows past a bound set by the frame limit.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::{self, Cursor, Read, Write};
use std::net::TcpListener;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, OnceLock};
use std::thread;
use std::time::Duration;

use imagine_tamp::config::RunConfig;
use imagine_tamp::exec::hardware::client::decode_reply;
use imagine_tamp::exec::hardware::messages::{
    PROTOCOL_NAME, PROTOCOL_VERSION, Reply, ReplyFrame, RequestFrame,
};
use imagine_tamp::exec::hardware::{
    ClientOptions, FrameError, RobotServer, ServerOptions, read_frame, write_frame,
};
use imagine_tamp::exec::{Executor, HardwareExecutor, SimExecutor};
use imagine_tamp::geometry::Scene;
use imagine_tamp::robot::RobotModel;
use imagine_tamp::runner::setup::simulator_for_config;
use proptest::prelude::*;

/// The frame limit under test (small, so a breach is unmistakable).
const LIMIT: usize = 64 * 1024;

/// Records the largest single allocation made by a watched thread while `WATCH` is on.
struct Watching;

static WATCH: AtomicBool = AtomicBool::new(false);
static LARGEST: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations count: a test's thread while it runs
    /// [`largest_allocation`], and the helper threads that test starts. Other test threads
    /// keep allocating outside the serial lock (proptest draws each case's input before the
    /// case body takes it): when the watch counted every thread, a refused 4-byte header once
    /// "allocated" 5,888 bytes, made by another test's thread.
    static WATCHED: Cell<bool> = const { Cell::new(false) };
}

/// Makes the calling thread's allocations count while a watch is on (a helper thread's
/// flag dies with it).
fn watch_this_thread(watched: bool) {
    WATCHED.with(|w| w.set(watched));
}

fn record(size: usize) {
    // `try_with`: the allocator also runs while thread-locals are being torn down.
    if WATCH.load(Ordering::Relaxed) && WATCHED.try_with(Cell::get).unwrap_or(false) {
        LARGEST.fetch_max(size, Ordering::Relaxed);
    }
}

// SAFETY: forwards every call to the system allocator unchanged; only records sizes.
unsafe impl GlobalAlloc for Watching {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: same layout contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Watching = Watching;

/// Held by every test case for its whole run: the watch (`WATCH`, `LARGEST`) is shared, so
/// one case watches at a time.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `f` and returns the largest single allocation made meanwhile (by `f` or by a
/// helper thread of the same test that called [`watch_this_thread`]); only the calling
/// thread and those helpers count.
fn largest_allocation(f: impl FnOnce()) -> usize {
    watch_this_thread(true);
    LARGEST.store(0, Ordering::Relaxed);
    WATCH.store(true, Ordering::Relaxed);
    f();
    WATCH.store(false, Ordering::Relaxed);
    watch_this_thread(false);
    LARGEST.load(Ordering::Relaxed)
}

/// What either end may allocate for one frame: the payload, and a parse of it (serde_json
/// buffers a string at most once, doubling).
const BOUND: usize = 4 * LIMIT + 4096;

/// A byte stream: reads from `input`, collects what is written.
struct Duplex {
    input: Cursor<Vec<u8>>,
    output: Vec<u8>,
}

impl Read for Duplex {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.input.read(buf)
    }
}

impl Write for Duplex {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.output.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

fn sim() -> SimExecutor {
    static SIM: OnceLock<SimExecutor> = OnceLock::new();
    SIM.get_or_init(|| simulator_for_config(&shipped_config()).expect("simulator"))
        .clone()
}

fn shipped_config() -> RunConfig {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/object-search/shelf.toml");
    RunConfig::load(&path, &[]).expect("config")
}

fn world() -> Scene {
    Scene::load(shipped_config().scene.as_ref().expect("scene")).expect("world")
}

fn joint_names() -> Vec<String> {
    RobotModel::panda()
        .active_joint_names()
        .iter()
        .map(|s| (*s).to_owned())
        .collect()
}

fn framed(payload: &[u8]) -> Vec<u8> {
    let mut out = (payload.len() as u32).to_be_bytes().to_vec();
    out.extend_from_slice(payload);
    out
}

fn hello_request() -> Vec<u8> {
    framed(
        format!(
            r#"{{"id":1,"timeout_ms":1000,"body":{{"type":"hello","protocol":"{PROTOCOL_NAME}","version":{PROTOCOL_VERSION},"client":"fuzz"}}}}"#
        )
        .as_bytes(),
    )
}

#[test]
fn the_watch_counts_the_watched_thread_and_its_opted_in_helpers_only() {
    let _serial = serial();
    let own = largest_allocation(|| {
        std::hint::black_box(vec![0u8; 100_000]);
    });
    assert!(
        own >= 100_000,
        "the watched thread's allocation was missed: {own}"
    );
    let bystander = largest_allocation(|| {
        thread::spawn(|| std::hint::black_box(vec![0u8; 300_000]).len())
            .join()
            .unwrap();
    });
    assert!(
        bystander < 300_000,
        "a thread that did not opt in was counted"
    );
    let helper = largest_allocation(|| {
        thread::spawn(|| {
            watch_this_thread(true);
            std::hint::black_box(vec![0u8; 300_000]).len()
        })
        .join()
        .unwrap();
    });
    assert!(helper >= 300_000, "an opted-in helper was missed: {helper}");
    assert_eq!(
        largest_allocation(|| {}),
        0,
        "nothing allocated, nothing counted"
    );
}

/// Feeds `input` to a server; every reply it wrote must be a well-formed frame.
fn serve_bytes(input: Vec<u8>) {
    let mut exec = sim();
    let options = ServerOptions {
        max_frame_bytes: LIMIT,
        ..ServerOptions::default()
    };
    let mut server = RobotServer::new(&mut exec, joint_names(), options);
    let mut stream = Duplex {
        input: Cursor::new(input),
        output: Vec::new(),
    };
    let _ = server.serve_connection(&mut stream, &mut |_| {});
    let mut written = stream.output.as_slice();
    while !written.is_empty() {
        let frame = read_frame(&mut written, LIMIT).expect("the server writes whole frames");
        decode_reply(&frame).expect("the server writes valid replies");
    }
}

/// JSON-ish payloads: random bytes, random text, and mutations of real messages.
fn payloads() -> impl Strategy<Value = Vec<u8>> {
    let real = [
        r#"{"id":2,"timeout_ms":5,"body":{"type":"robot_state"}}"#,
        r#"{"id":3,"timeout_ms":5,"body":{"type":"observe","source":{"kind":"mounted"}}}"#,
        r#"{"id":4,"timeout_ms":5,"body":{"type":"grasp","object":"soup_can"}}"#,
        r#"{"id":5,"timeout_ms":5,"body":{"type":"execute_trajectory","joint_names":["panda_joint1"],"waypoints":[[0.0]],"times":[0.0]}}"#,
        r#"{"id":6,"body":{"type":"observation","camera":{"pose":{"position":[0,0,0],"orientation":[0,0,0,1]},"width":8192,"height":8192,"vertical_fov_deg":60,"near":0.01},"rgb":"AAAA","depth":"","sequence":0}}"#,
        r#"{"id":7,"body":{"type":"robot_state","joints":[0,0,0,0,0,0,0,0],"gripper_opening":0.08,"base":{"position":[0,0,0],"orientation":[0,0,0,1]},"tcp":{"position":[0,0,0],"orientation":[0,0,0,2]}}}"#,
    ];
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..512),
        "\\PC{0,300}".prop_map(String::into_bytes),
        (
            0..real.len(),
            proptest::collection::vec((any::<usize>(), any::<u8>()), 0..6)
        )
            .prop_map(move |(i, edits)| {
                let mut bytes = real[i].as_bytes().to_vec();
                for (at, b) in edits {
                    let at = at % bytes.len();
                    bytes[at] = b;
                }
                bytes
            }),
    ]
}

#[test]
fn frames_round_trip_and_limits_hold() {
    let _serial = serial();
    let mut wire = Vec::new();
    write_frame(&mut wire, b"{\"a\":1}", 64).expect("fits");
    assert_eq!(&wire[..4], &[0, 0, 0, 7]);
    let mut reader = wire.as_slice();
    assert_eq!(read_frame(&mut reader, 64).expect("a frame"), b"{\"a\":1}");
    assert!(matches!(
        read_frame(&mut reader, 64),
        Err(FrameError::Closed)
    ));
    let mut huge: &[u8] = &[0xff, 0xff, 0xff, 0xff];
    assert!(matches!(
        read_frame(&mut huge, 64),
        Err(FrameError::TooLarge {
            length: 0xffff_ffff,
            limit: 64
        })
    ));
    let mut short: &[u8] = &[0, 0, 0, 9, b'{'];
    assert!(matches!(
        read_frame(&mut short, 64),
        Err(FrameError::Truncated {
            received: 5,
            expected: 13
        })
    ));
    let mut empty: &[u8] = &[0, 0, 0, 0];
    assert!(matches!(read_frame(&mut empty, 64), Err(FrameError::Empty)));
    assert!(matches!(
        write_frame(&mut Vec::new(), &[b' '; 65], 64),
        Err(FrameError::TooLarge { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn frame_reader_survives_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let _serial = serial();
        let largest = largest_allocation(|| {
            let mut reader = bytes.as_slice();
            while let Ok(frame) = read_frame(&mut reader, LIMIT) {
                let _ = decode_reply(&frame);
                let _ = serde_json::from_slice::<RequestFrame>(&frame);
            }
        });
        prop_assert!(largest <= BOUND, "allocated {largest} bytes");
    }

    #[test]
    fn frame_reader_rejects_huge_headers_without_allocating(length in (LIMIT as u32 + 1)..=u32::MAX) {
        let _serial = serial();
        let largest = largest_allocation(|| {
            let bytes = length.to_be_bytes();
            let result = read_frame(&mut bytes.as_slice(), LIMIT);
            assert!(result.is_err());
        });
        prop_assert!(largest < 1024, "allocated {largest} bytes for a refused header");
    }

    #[test]
    fn server_survives_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..1024)) {
        let _serial = serial();
        let largest = largest_allocation(|| serve_bytes(bytes.clone()));
        prop_assert!(largest <= BOUND, "allocated {largest} bytes");
    }

    #[test]
    fn server_survives_random_frames_after_a_good_hello(payloads in proptest::collection::vec(payloads(), 1..4)) {
        let _serial = serial();
        let mut input = hello_request();
        for p in &payloads {
            input.extend(framed(p));
        }
        serve_bytes(input);
    }

    #[test]
    fn client_survives_random_replies(payload in payloads()) {
        let _serial = serial();
        let reply = payload.clone();
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
        let address = listener.local_addr().expect("address").to_string();
        let server = thread::spawn(move || {
            watch_this_thread(true);
            let Ok((mut s, _)) = listener.accept() else { return };
            let mut sim = sim();
            let state = sim.robot_state().expect("state");
            let wire_state = imagine_tamp::exec::hardware::messages::WireRobotState {
                joints: state.joints,
                gripper_opening: state.gripper.opening,
                holding: None,
                base: imagine_tamp::exec::hardware::messages::WirePose::from_pose(&state.base),
                tcp: imagine_tamp::exec::hardware::messages::WirePose::from_pose(&state.tcp),
            };
            let answers = [
                Reply::Hello {
                    protocol: PROTOCOL_NAME.into(),
                    version: PROTOCOL_VERSION,
                    server: "fuzz".into(),
                    joint_names: joint_names(),
                },
                Reply::RobotState(wire_state),
            ];
            for (id, body) in (1..).zip(answers) {
                if read_frame(&mut s, LIMIT).is_err() {
                    return;
                }
                let bytes = serde_json::to_vec(&ReplyFrame { id, body }).expect("encode");
                let _ = write_frame(&mut s, &bytes, LIMIT);
            }
            // Then garbage, whatever is asked.
            while read_frame(&mut s, LIMIT).is_ok() {
                if write_frame(&mut s, &reply, LIMIT).is_err() {
                    break;
                }
            }
        });
        let world = world();
        let options = ClientOptions {
            connect_timeout: Duration::from_secs(10),
            command_timeout: Duration::from_secs(10),
            max_frame_bytes: LIMIT,
            token: None,
        };
        let mut robot = HardwareExecutor::connect(&address, options, world, RobotModel::panda())
            .expect("handshake");
        let largest = largest_allocation(|| {
            let _ = robot.capture(&imagine_tamp::exec::CaptureSource::Mounted);
            let _ = robot.robot_state();
        });
        drop(robot);
        let _ = server.join();
        prop_assert!(largest <= BOUND, "allocated {largest} bytes");
    }
}
