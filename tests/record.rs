//! The MCAP run log end to end: a few steps of the shelf scene with the Panda, a particle
//! belief, a simulator capture, a trajectory and planner events, read back with the `mcap`
//! crate and decoded with Foxglove's message types.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use foxglove::Decode;
use foxglove::messages::{FrameTransforms, JointStates, PointCloud, RawImage, SceneUpdate};
use nalgebra::{Isometry3, Point3, Vector3};
use serde_json::json;

use imagine_tamp::belief::{BeliefConfig, ParticleBelief, SupportSelection, TargetModel};
use imagine_tamp::exec::sim::CameraPlacement;
use imagine_tamp::exec::{CaptureSource, Executor, Observation, SimConfig, SimExecutor};
use imagine_tamp::geometry::Scene;
use imagine_tamp::record::{McapRecorder, NullRecorder, RecordError, Recorder};
use imagine_tamp::render::Viewpoint;
use imagine_tamp::robot::panda::PANDA_READY_ARM;
use imagine_tamp::robot::{JointTrajectory, RobotModel};

/// Steps of the recorded run.
const STEPS: u64 = 3;

fn shelf_scene() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/shelf/scene.toml");
    Scene::load(Path::new(path)).unwrap()
}

/// A file in the temporary directory unique to this process and test.
fn temp_log(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "imagine-tamp-record-{}-{name}.mcap",
        std::process::id()
    ))
}

fn belief(scene: &Scene) -> ParticleBelief {
    let config = BeliefConfig {
        num_particles: 64,
        supports: SupportSelection::Named(vec!["shelf.tier0".into()]),
        ..BeliefConfig::default()
    };
    ParticleBelief::for_scene_target(scene, config, 7).unwrap()
}

/// A capture of the shelf from in front of the tier, by a free simulated camera.
fn capture(scene: &Scene) -> Observation {
    let mut config = SimConfig::default();
    config.camera.placement = CameraPlacement::Free;
    let mut sim = SimExecutor::panda(scene.clone(), config).unwrap();
    let viewpoint = Viewpoint::aimed(
        Point3::new(0.25, 0.0, 0.68),
        Point3::new(0.7, 0.0, 0.55),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap();
    sim.capture(&CaptureSource::Viewpoint(viewpoint)).unwrap()
}

/// The Panda's ready pose with the gripper open, in the model's full layout.
fn ready(model: &RobotModel) -> Vec<f64> {
    let mut q = model.neutral_configuration();
    q[..7].copy_from_slice(&PANDA_READY_ARM);
    q[7] = 0.04;
    q
}

fn trajectory(model: &RobotModel) -> JointTrajectory {
    let start = ready(model);
    let mut end = start.clone();
    end[0] += 0.6;
    end[3] += 0.3;
    JointTrajectory::uniform(vec![start, end], 1.5).unwrap()
}

/// Everything the file holds, by topic: schema name, schema encoding, message encoding and
/// the messages (log time, bytes) in file order.
#[derive(Default)]
struct TopicLog {
    schema: String,
    schema_encoding: String,
    message_encoding: String,
    messages: Vec<(u64, Vec<u8>)>,
}

fn read_back(path: &Path) -> BTreeMap<String, TopicLog> {
    let bytes = std::fs::read(path).unwrap();
    let mut topics: BTreeMap<String, TopicLog> = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let entry = topics.entry(message.channel.topic.clone()).or_default();
        if let Some(schema) = &message.channel.schema {
            entry.schema = schema.name.clone();
            entry.schema_encoding = schema.encoding.clone();
        }
        entry.message_encoding = message.channel.message_encoding.clone();
        entry
            .messages
            .push((message.log_time, message.data.into_owned()));
    }
    // The summary section's statistics agree with the messages themselves.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let stats = summary.stats.unwrap();
    let total: usize = topics.values().map(|t| t.messages.len()).sum();
    assert_eq!(stats.message_count, total as u64);
    topics
}

fn decode<T: Decode>(data: &[u8]) -> T
where
    T::Error: std::fmt::Debug,
{
    T::decode(data).unwrap()
}

/// Records the run into `path`; returns the summary and what was recorded.
fn record_run(path: &Path) -> (imagine_tamp::record::RecordSummary, Recorded) {
    let scene = shelf_scene();
    let model = RobotModel::panda();
    let belief = belief(&scene);
    let observation = capture(&scene);
    let target = belief.target().clone();
    let base = Isometry3::identity();
    let mut recorder = McapRecorder::create(path).unwrap();
    let mut events = Vec::new();
    for step in 0..STEPS {
        let t = step as f64 * 0.5;
        recorder.scene(t, "/scene/truth", &scene).unwrap();
        recorder.robot(t, &model, &base, &ready(&model)).unwrap();
        let ghost = belief.most_likely().map(|(p, _)| *p.pose());
        recorder.ghost(t, &target, ghost.as_ref()).unwrap();
        recorder.particles(t, &belief).unwrap();
        recorder.camera(t, "hand", &observation.camera).unwrap();
        recorder.observation(t, "hand", &observation).unwrap();
        let event = json!({"step": step, "skeletons": [{"cost": 1.5, "actions": ["detect"]}]});
        recorder.event(t, "iteration", &event).unwrap();
        events.push(event);
    }
    recorder
        .trajectory(1.0, &model, &base, &trajectory(&model))
        .unwrap();
    recorder.ghost(1.2, &target, None).unwrap();
    recorder
        .event(1.5, "outcome", &json!({"found": true}))
        .unwrap();
    let summary = recorder.finish().unwrap();
    let recorded = Recorded {
        scene,
        model,
        belief,
        observation,
        events,
    };
    (summary, recorded)
}

struct Recorded {
    scene: Scene,
    model: RobotModel,
    belief: ParticleBelief,
    observation: Observation,
    events: Vec<serde_json::Value>,
}

#[test]
fn a_recorded_run_reads_back_with_its_topics_schemas_and_counts() {
    let path = temp_log("run");
    let (summary, recorded) = record_run(&path);
    let topics = read_back(&path);

    let expected: BTreeMap<&str, (&str, u64)> = BTreeMap::from([
        ("/scene/truth", ("foxglove.SceneUpdate", STEPS)),
        ("/robot/geometry", ("foxglove.SceneUpdate", 1)),
        // The robot's tree and the camera's frame each step.
        ("/tf", ("foxglove.FrameTransforms", 2 * STEPS)),
        ("/robot/joint_states", ("foxglove.JointStates", STEPS)),
        ("/belief/ghost", ("foxglove.SceneUpdate", STEPS + 1)),
        ("/belief/particles", ("foxglove.PointCloud", STEPS)),
        ("/cameras/hand/frustum", ("foxglove.SceneUpdate", STEPS)),
        (
            "/cameras/hand/calibration",
            ("foxglove.CameraCalibration", STEPS),
        ),
        ("/cameras/hand/rgb", ("foxglove.RawImage", STEPS)),
        ("/cameras/hand/depth", ("foxglove.RawImage", STEPS)),
        ("/cameras/hand/segmentation", ("foxglove.RawImage", STEPS)),
        ("/cameras/hand/detection", ("imagine_tamp.Detection", STEPS)),
        ("/robot/trajectory", ("foxglove.SceneUpdate", 1)),
        (
            "/robot/trajectory/joints",
            ("imagine_tamp.JointTrajectory", 1),
        ),
        ("/planner/iteration", ("imagine_tamp.PlannerEvent", STEPS)),
        ("/planner/outcome", ("imagine_tamp.PlannerEvent", 1)),
    ]);
    let found: BTreeMap<&str, (&str, u64)> = topics
        .iter()
        .map(|(topic, log)| {
            (
                topic.as_str(),
                (log.schema.as_str(), log.messages.len() as u64),
            )
        })
        .collect();
    assert_eq!(found, expected);
    let counted: BTreeMap<&str, u64> = summary
        .messages
        .iter()
        .map(|(topic, n)| (topic.as_str(), *n))
        .collect();
    let read: BTreeMap<&str, u64> = found.iter().map(|(t, (_, n))| (*t, *n)).collect();
    assert_eq!(counted, read, "the summary counts what the file holds");
    assert_eq!(summary.path.as_deref(), Some(path.as_path()));
    assert_eq!(summary.bytes, std::fs::metadata(&path).unwrap().len());

    for (topic, log) in &topics {
        let json = log.schema.starts_with("imagine_tamp.");
        let (message, schema) = if json {
            ("json", "jsonschema")
        } else {
            ("protobuf", "protobuf")
        };
        assert_eq!(log.message_encoding, message, "{topic}");
        assert_eq!(log.schema_encoding, schema, "{topic}");
    }
    // Log times are the run times in nanoseconds.
    let iteration_times: Vec<u64> = topics["/planner/iteration"]
        .messages
        .iter()
        .map(|(t, _)| *t)
        .collect();
    assert_eq!(iteration_times, [0, 500_000_000, 1_000_000_000]);
    assert_eq!(topics["/planner/outcome"].messages[0].0, 1_500_000_000);

    // JSON events come back as they went in.
    let events: Vec<serde_json::Value> = topics["/planner/iteration"]
        .messages
        .iter()
        .map(|(_, data)| serde_json::from_slice(data).unwrap())
        .collect();
    assert_eq!(events, recorded.events);

    check_contents(&topics, &recorded);
    std::fs::remove_file(&path).unwrap();
}

/// The decoded messages carry the recorded scene, robot, belief and images.
fn check_contents(topics: &BTreeMap<String, TopicLog>, recorded: &Recorded) {
    let scene: SceneUpdate = decode(&topics["/scene/truth"].messages[0].1);
    let ids: Vec<&str> = scene.entities.iter().map(|e| e.id.as_str()).collect();
    for object in recorded.scene.objects() {
        assert!(ids.contains(&object.name()), "{} missing", object.name());
    }
    let regions = recorded.scene.regions().len();
    assert_eq!(ids.len(), recorded.scene.objects().count() + regions);
    let target = recorded.scene.target().unwrap().name();
    let target_entity = scene.entities.iter().find(|e| e.id == target).unwrap();
    assert!(
        target_entity
            .metadata
            .iter()
            .any(|kv| kv.key == "target" && kv.value == "true")
    );
    assert_eq!(scene.deletions.len(), 1, "each scene replaces the last one");

    let tf: FrameTransforms = decode(&topics["/tf"].messages[0].1);
    let edges: Vec<(&str, &str)> = tf
        .transforms
        .iter()
        .map(|t| (t.parent_frame_id.as_str(), t.child_frame_id.as_str()))
        .collect();
    assert_eq!(edges.len(), recorded.model.links().len());
    assert!(edges.contains(&("world", "panda_link0")));
    assert!(edges.contains(&("panda_link7", "panda_link8")));
    assert!(edges.contains(&("panda_hand", "panda_hand_tcp")));
    let joints: JointStates = decode(&topics["/robot/joint_states"].messages[0].1);
    assert_eq!(joints.joints.len(), recorded.model.dof());
    assert_eq!(joints.joints[0].name, "panda_joint1");
    assert_eq!(joints.joints[3].position, Some(PANDA_READY_ARM[3]));
    let geometry: SceneUpdate = decode(&topics["/robot/geometry"].messages[0].1);
    assert!(geometry.entities.iter().all(|e| e.frame_locked));
    assert!(
        geometry
            .entities
            .iter()
            .any(|e| e.frame_id == "panda_link3")
    );

    let cloud: PointCloud = decode(&topics["/belief/particles"].messages[0].1);
    assert_eq!(cloud.point_stride, 16);
    assert_eq!(cloud.data.len(), 16 * recorded.belief.len());
    let weights: f64 = cloud
        .data
        .chunks_exact(16)
        .map(|p| f64::from(f32::from_le_bytes(p[12..16].try_into().unwrap())))
        .sum();
    assert!((weights - 1.0).abs() < 1e-4, "{weights}");
    let first = recorded.belief.particles()[0].position();
    let x = f32::from_le_bytes(cloud.data[0..4].try_into().unwrap());
    assert!((f64::from(x) - first.x).abs() < 1e-6);

    let last_ghost: SceneUpdate = decode(&topics["/belief/ghost"].messages.last().unwrap().1);
    assert!(
        last_ghost.entities.is_empty(),
        "a cleared ghost draws nothing"
    );
    assert_eq!(last_ghost.deletions.len(), 1);

    let rgb: RawImage = decode(&topics["/cameras/hand/rgb"].messages[0].1);
    assert_eq!(rgb.encoding, "rgb8");
    assert_eq!(rgb.frame_id, "camera/hand");
    assert_eq!(&rgb.data[..], recorded.observation.rgb.as_bytes());
    let depth: RawImage = decode(&topics["/cameras/hand/depth"].messages[0].1);
    assert_eq!(depth.encoding, "32FC1");
    let depths: Vec<f32> = depth
        .data
        .chunks_exact(4)
        .map(|d| f32::from_le_bytes(d.try_into().unwrap()))
        .collect();
    let same = depths
        .iter()
        .zip(recorded.observation.depth.as_slice())
        .all(|(a, b)| a == b || (a.is_nan() && b.is_nan()));
    assert!(same && depths.len() == recorded.observation.depth.as_slice().len());

    let detection: serde_json::Value =
        serde_json::from_slice(&topics["/cameras/hand/detection"].messages[0].1).unwrap();
    assert_eq!(
        detection["detected"],
        json!(recorded.observation.detected.is_some())
    );
    let trajectory: serde_json::Value =
        serde_json::from_slice(&topics["/robot/trajectory/joints"].messages[0].1).unwrap();
    assert_eq!(trajectory["tool_link"], "panda_hand_tcp");
    assert_eq!(trajectory["positions"].as_array().unwrap().len(), 2);
    let path: SceneUpdate = decode(&topics["/robot/trajectory"].messages[0].1);
    let points = &path.entities[0].lines[0].points;
    assert!(
        points.len() > 2,
        "the tool path is densified between waypoints"
    );
}

#[test]
fn a_missing_directory_is_an_error_naming_the_path() {
    let path = std::env::temp_dir()
        .join(format!("imagine-tamp-no-such-dir-{}", std::process::id()))
        .join("run.mcap");
    let error = McapRecorder::create(&path).unwrap_err();
    assert!(matches!(error, RecordError::Create { .. }), "{error:?}");
    assert!(error.to_string().contains(&path.display().to_string()));
}

#[test]
fn bad_input_is_refused_and_nothing_is_recorded_after_finish() {
    let path = temp_log("misuse");
    let model = RobotModel::panda();
    let scene = shelf_scene();
    let mut recorder = McapRecorder::create(&path).unwrap();
    let base = Isometry3::identity();
    let short = vec![0.0; model.dof() - 1];
    assert!(matches!(
        recorder.robot(0.0, &model, &base, &short),
        Err(RecordError::Kinematics { .. })
    ));
    assert!(matches!(
        recorder.scene(-1.0, "/scene/truth", &scene),
        Err(RecordError::InvalidTime { .. })
    ));
    assert!(matches!(
        recorder.scene(f64::NAN, "/scene/truth", &scene),
        Err(RecordError::InvalidTime { .. })
    ));
    assert!(matches!(
        recorder.scene(0.0, "scene", &scene),
        Err(RecordError::InvalidTopic { .. })
    ));
    assert!(matches!(
        recorder.event(0.0, "/outcome", &json!(1)),
        Err(RecordError::InvalidTopic { .. })
    ));
    let belief = belief(&scene);
    recorder.particles(0.0, &belief).unwrap();
    // A topic keeps the message type it started with.
    let conflict = recorder
        .scene(0.0, "/belief/particles", &scene)
        .unwrap_err();
    assert!(
        matches!(&conflict, RecordError::SchemaConflict { existing, requested, .. }
            if existing == "foxglove.PointCloud" && requested == "foxglove.SceneUpdate"),
        "{conflict:?}"
    );
    let summary = recorder.finish().unwrap();
    assert_eq!(
        summary.messages,
        BTreeMap::from([("/belief/particles".to_owned(), 1)]),
        "refused records write nothing"
    );
    let error = recorder.scene(1.0, "/scene/truth", &scene).unwrap_err();
    assert!(matches!(error, RecordError::Finished { .. }), "{error:?}");
    assert!(matches!(
        recorder.finish(),
        Err(RecordError::Finished { .. })
    ));
    assert_eq!(read_back(&path).len(), 1);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn recorders_in_one_process_keep_to_their_own_files() {
    let (a, b) = (temp_log("first"), temp_log("second"));
    let mut first = McapRecorder::create(&a).unwrap();
    let mut second = McapRecorder::create(&b).unwrap();
    first.event(0.0, "one", &json!("a")).unwrap();
    second.event(0.0, "two", &json!("b")).unwrap();
    first.event(0.1, "one", &json!("c")).unwrap();
    first.finish().unwrap();
    second.finish().unwrap();
    let (a_topics, b_topics) = (read_back(&a), read_back(&b));
    assert_eq!(a_topics.keys().collect::<Vec<_>>(), ["/planner/one"]);
    assert_eq!(a_topics["/planner/one"].messages.len(), 2);
    assert_eq!(b_topics.keys().collect::<Vec<_>>(), ["/planner/two"]);
    std::fs::remove_file(&a).unwrap();
    std::fs::remove_file(&b).unwrap();
}

#[test]
fn the_null_recorder_keeps_nothing() {
    let scene = shelf_scene();
    let model = RobotModel::panda();
    let mut recorder: Box<dyn Recorder> = Box::new(NullRecorder);
    recorder.scene(0.0, "/scene/truth", &scene).unwrap();
    let target = TargetModel::from_scene(&scene).unwrap();
    recorder.ghost(0.0, &target, None).unwrap();
    recorder
        .robot(0.0, &model, &Isometry3::identity(), &ready(&model))
        .unwrap();
    let summary = recorder.finish().unwrap();
    assert_eq!(summary.path, None);
    assert!(summary.messages.is_empty());
    assert_eq!(summary.bytes, 0);
}

/// Regression: two `solve --record same.mcap` runs at once both exited 0 and left a corrupt
/// file.
#[test]
fn a_second_recorder_on_the_same_file_is_refused_and_leaves_the_first_intact() {
    let path = std::env::temp_dir().join(format!("imt-lock-{}.mcap", std::process::id()));
    let mut first = McapRecorder::create(&path).expect("first");
    first
        .event(0.0, "iteration", &serde_json::json!({"n": 1}))
        .expect("event");
    let err = McapRecorder::create(&path).expect_err("second refused");
    assert!(
        err.to_string().contains("another run is writing it"),
        "{err}"
    );
    first.finish().expect("finish");
    let bytes = std::fs::read(&path).expect("log");
    assert!(mcap::Summary::read(&bytes).expect("valid").is_some());
    // Once the first has finished, the file is free again.
    McapRecorder::create(&path).expect("free after finish");
    let _ = std::fs::remove_file(&path);
}
