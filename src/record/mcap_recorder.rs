//! The MCAP run log, written with the Foxglove SDK.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use foxglove::messages::Timestamp;
use foxglove::{Context, Encode, McapWriterHandle, PartialMetadata, RawChannel, Schema};
use nalgebra::Isometry3;
use schemars::JsonSchema;
use serde::Serialize;

use super::camera::{
    DEFAULT_FRUSTUM_DEPTH, calibration, camera_frame, camera_transform, frustum_update,
};
use super::convert::run_time;
use super::detection::{DETECTION_SCHEMA, DetectionMessage};
use super::error::RecordError;
use super::ghost::ghost_update;
use super::images::{depth_image, rgb_image, segmentation_rgb};
use super::json::{PLANNER_EVENT_SCHEMA, planner_event_schema, schema_of};
use super::particles::particle_cloud;
use super::recorder::Recorder;
use super::robot_tf::{joint_states, robot_geometry, robot_transforms};
use super::scene_update::scene_update;
use super::summary::RecordSummary;
use super::topics::{self, camera_topic, planner_topic};
use super::trajectory::{TRAJECTORY_SCHEMA, TrajectoryMessage, path_update, tool_link, tool_path};
use crate::belief::{ParticleBelief, TargetModel};
use crate::exec::Observation;
use crate::geometry::{Pose, Scene};
use crate::render::Camera;
use crate::robot::{JointTrajectory, RobotModel};

/// One topic of the file: its channel and the message type it was created for.
struct Topic {
    channel: Arc<RawChannel>,
    /// What the topic carries, to refuse a second message type on it.
    kind: &'static str,
    schema_name: String,
}

/// Writes the run log as an MCAP file the Foxglove app opens: well-known Foxglove schemas
/// (protobuf) for everything it can draw, JSON with JSON Schemas for the rest. See
/// `docs/run-log.md` for the topics.
///
/// Each recorder has its own Foxglove context, so recorders in one process (parallel runs,
/// tests) never see each other's channels. Messages are written as they are recorded, in
/// zstd-compressed chunks, each written out once it spans a second of run or wall time;
/// [`Recorder::finish`] (or dropping the recorder) writes the index.
pub struct McapRecorder {
    path: PathBuf,
    context: Arc<Context>,
    writer: Option<McapWriterHandle<BufWriter<File>>>,
    topics: HashMap<String, Topic>,
    counts: BTreeMap<String, u64>,
    buffer: Vec<u8>,
    /// Robot models whose link geometry is in the file (it follows the transforms after).
    robots_drawn: HashSet<String>,
    frustum_depth: f64,
    tool_link: Option<String>,
    /// Log time (ns) and wall time of the last chunk written out.
    flushed: (u64, std::time::Instant),
}

/// Takes an exclusive advisory lock on `file` without waiting: `false` when another open
/// file holds one. (`File::try_lock` needs a newer Rust than the crate's minimum.)
#[cfg(unix)]
fn lock_exclusive(file: &File) -> std::io::Result<bool> {
    use std::os::unix::io::AsRawFd;
    // SAFETY: `flock` on a descriptor this function borrows for the call's duration.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

#[cfg(not(unix))]
fn lock_exclusive(_file: &File) -> std::io::Result<bool> {
    Ok(true)
}

/// A chunk is written out once it holds this much run time or wall time, so a run killed
/// outright (SIGKILL, power loss) loses at most about a second of its log.
const FLUSH_EVERY: std::time::Duration = std::time::Duration::from_secs(1);

impl std::fmt::Debug for McapRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRecorder")
            .field("path", &self.path)
            .field("finished", &self.writer.is_none())
            .field("messages", &self.counts)
            .finish_non_exhaustive()
    }
}

impl McapRecorder {
    /// Creates (or truncates) the MCAP file at `path`.
    ///
    /// The file is locked for the recorder's life: a second run pointed at the same file is
    /// refused instead of both writing into it.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let create = |source| RecordError::Create {
            path: path.to_path_buf(),
            source,
        };
        // Not truncated before the lock is held: a refused run leaves the other's log intact.
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(create)?;
        if !lock_exclusive(&file).map_err(create)? {
            return Err(create(std::io::Error::new(
                std::io::ErrorKind::ResourceBusy,
                "another run is writing it",
            )));
        }
        file.set_len(0).map_err(create)?;
        let context = Context::new();
        let writer = context
            .mcap_writer()
            .create(BufWriter::new(file))
            .map_err(|source| RecordError::Write {
                path: path.to_path_buf(),
                source,
            })?;
        let metadata = BTreeMap::from([
            ("writer".to_owned(), "imagine-tamp".to_owned()),
            ("version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
            ("time".to_owned(), "seconds of run time from 0".to_owned()),
        ]);
        writer
            .write_metadata("imagine-tamp", metadata)
            .map_err(|source| RecordError::Write {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            context,
            writer: Some(writer),
            topics: HashMap::new(),
            counts: BTreeMap::new(),
            buffer: Vec::with_capacity(64 * 1024),
            robots_drawn: HashSet::new(),
            frustum_depth: DEFAULT_FRUSTUM_DEPTH,
            tool_link: None,
            flushed: (0, std::time::Instant::now()),
        })
    }

    /// Draws camera frusta this deep (metres of z-depth; default
    /// [`DEFAULT_FRUSTUM_DEPTH`]), clamped into each camera's near–far range. Non-positive or
    /// non-finite values keep the default.
    pub fn with_frustum_depth(mut self, depth: f64) -> Self {
        if depth.is_finite() && depth > 0.0 {
            self.frustum_depth = depth;
        }
        self
    }

    /// Traces trajectories with the origin of link `name` (default: the first link whose
    /// name contains `tcp`, else the deepest link).
    pub fn with_tool_link(mut self, name: impl Into<String>) -> Self {
        self.tool_link = Some(name.into());
        self
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far per topic.
    pub fn message_counts(&self) -> &BTreeMap<String, u64> {
        &self.counts
    }

    fn stamp(&self, t: f64, topic: &str) -> Result<(Timestamp, u64), RecordError> {
        run_time(t).ok_or_else(|| RecordError::InvalidTime {
            path: self.path.clone(),
            topic: topic.to_owned(),
            time: t,
        })
    }

    fn invalid_topic(&self, topic: &str, reason: &'static str) -> RecordError {
        RecordError::InvalidTopic {
            path: self.path.clone(),
            topic: topic.to_owned(),
            reason,
        }
    }

    fn kinematics(&self, source: crate::robot::KinematicsError) -> RecordError {
        RecordError::Kinematics {
            path: self.path.clone(),
            source,
        }
    }

    fn ensure_open(&self) -> Result<(), RecordError> {
        if self.writer.is_none() {
            return Err(RecordError::Finished {
                path: self.path.clone(),
            });
        }
        Ok(())
    }

    /// The channel of `topic`, created on first use with `schema`; a topic first used for
    /// another kind of message is refused.
    fn channel(
        &mut self,
        topic: &str,
        kind: &'static str,
        encoding: &str,
        schema: impl FnOnce() -> Option<Schema>,
    ) -> Result<Arc<RawChannel>, RecordError> {
        if let Some(existing) = self.topics.get(topic) {
            if existing.kind != kind {
                return Err(RecordError::SchemaConflict {
                    path: self.path.clone(),
                    topic: topic.to_owned(),
                    existing: existing.schema_name.clone(),
                    requested: schema().map_or_else(|| kind.to_owned(), |s| s.name),
                });
            }
            return Ok(Arc::clone(&existing.channel));
        }
        let schema = schema();
        let schema_name = schema
            .as_ref()
            .map_or_else(|| kind.to_owned(), |s| s.name.clone());
        let channel = self
            .context
            .channel_builder(topic)
            .message_encoding(encoding)
            .schema(schema)
            .build_raw()
            .map_err(|source| RecordError::Write {
                path: self.path.clone(),
                source,
            })?;
        self.topics.insert(
            topic.to_owned(),
            Topic {
                channel: Arc::clone(&channel),
                kind,
                schema_name,
            },
        );
        Ok(channel)
    }

    /// Writes the encoded message in `self.buffer` on `channel` and counts it.
    fn write_buffer(&mut self, channel: &RawChannel, log_time: u64) {
        channel.log_with_meta(&self.buffer, PartialMetadata::with_log_time(log_time));
        *self.counts.entry(channel.topic().to_owned()).or_insert(0) += 1;
        let every = FLUSH_EVERY.as_nanos() as u64;
        if log_time.saturating_sub(self.flushed.0) >= every
            || self.flushed.1.elapsed() >= FLUSH_EVERY
        {
            self.write_out();
            self.flushed.0 = log_time;
        }
    }

    /// Ends the current chunk and writes it to the file.
    fn write_out(&mut self) {
        // A failed flush shows again, as an error, when the log is finished.
        if let Some(writer) = &self.writer {
            let _ = writer.flush();
        }
        self.flushed.1 = std::time::Instant::now();
    }

    /// Logs a well-known Foxglove message.
    fn log<T: Encode>(
        &mut self,
        topic: &str,
        log_time: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        self.ensure_open()?;
        let channel = self.channel(
            topic,
            std::any::type_name::<T>(),
            &T::get_message_encoding(),
            T::get_schema,
        )?;
        self.buffer.clear();
        message
            .encode(&mut self.buffer)
            .map_err(|e| RecordError::Encode {
                path: self.path.clone(),
                topic: topic.to_owned(),
                reason: e.to_string(),
            })?;
        self.write_buffer(&channel, log_time);
        Ok(())
    }

    /// Logs one of the project's JSON messages under schema `schema_name`.
    fn log_json<T: Serialize + JsonSchema>(
        &mut self,
        topic: &str,
        schema_name: &'static str,
        log_time: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        self.ensure_open()?;
        let channel = self.channel(topic, schema_name, "json", || {
            Some(Schema::new(
                schema_name,
                "jsonschema",
                schema_of::<T>(schema_name),
            ))
        })?;
        self.log_serialized(topic, &channel, log_time, message)
    }

    fn log_serialized<T: Serialize + ?Sized>(
        &mut self,
        topic: &str,
        channel: &RawChannel,
        log_time: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        self.buffer.clear();
        serde_json::to_writer(&mut self.buffer, message).map_err(|e| RecordError::Encode {
            path: self.path.clone(),
            topic: topic.to_owned(),
            reason: e.to_string(),
        })?;
        self.write_buffer(channel, log_time);
        Ok(())
    }
}

impl Recorder for McapRecorder {
    fn scene(&mut self, t: f64, topic: &str, scene: &Scene) -> Result<(), RecordError> {
        topics::check_topic(topic).map_err(|reason| self.invalid_topic(topic, reason))?;
        let (stamp, log_time) = self.stamp(t, topic)?;
        self.log(topic, log_time, &scene_update(scene, stamp))
    }

    fn robot(
        &mut self,
        t: f64,
        model: &RobotModel,
        world_from_base: &Isometry3<f64>,
        conf: &[f64],
    ) -> Result<(), RecordError> {
        let (stamp, log_time) = self.stamp(t, topics::TF)?;
        self.ensure_open()?;
        let transforms = robot_transforms(model, world_from_base, conf, stamp)
            .map_err(|e| self.kinematics(e))?;
        if !self.robots_drawn.contains(model.name()) {
            self.log(
                topics::ROBOT_GEOMETRY,
                log_time,
                &robot_geometry(model, stamp),
            )?;
            self.robots_drawn.insert(model.name().to_owned());
        }
        self.log(topics::TF, log_time, &transforms)?;
        self.log(
            topics::JOINT_STATES,
            log_time,
            &joint_states(model, conf, stamp),
        )
    }

    fn ghost(
        &mut self,
        t: f64,
        target: &TargetModel,
        pose: Option<&Pose>,
    ) -> Result<(), RecordError> {
        let (stamp, log_time) = self.stamp(t, topics::GHOST)?;
        self.log(topics::GHOST, log_time, &ghost_update(target, pose, stamp))
    }

    fn particles(&mut self, t: f64, belief: &ParticleBelief) -> Result<(), RecordError> {
        let (stamp, log_time) = self.stamp(t, topics::PARTICLES)?;
        self.log(topics::PARTICLES, log_time, &particle_cloud(belief, stamp))
    }

    fn camera(&mut self, t: f64, name: &str, camera: &Camera) -> Result<(), RecordError> {
        topics::check_camera_name(name).map_err(|reason| self.invalid_topic(name, reason))?;
        let (stamp, log_time) = self.stamp(t, &camera_topic(name, "frustum"))?;
        self.log(topics::TF, log_time, &camera_transform(name, camera, stamp))?;
        self.log(
            &camera_topic(name, "calibration"),
            log_time,
            &calibration(name, camera, stamp),
        )?;
        let frustum = frustum_update(name, camera, self.frustum_depth, stamp);
        self.log(&camera_topic(name, "frustum"), log_time, &frustum)
    }

    fn observation(
        &mut self,
        t: f64,
        name: &str,
        observation: &Observation,
    ) -> Result<(), RecordError> {
        topics::check_camera_name(name).map_err(|reason| self.invalid_topic(name, reason))?;
        let (stamp, log_time) = self.stamp(t, &camera_topic(name, "rgb"))?;
        let frame = camera_frame(name);
        self.log(
            &camera_topic(name, "rgb"),
            log_time,
            &rgb_image(&observation.rgb, &frame, stamp),
        )?;
        self.log(
            &camera_topic(name, "depth"),
            log_time,
            &depth_image(&observation.depth, &frame, stamp),
        )?;
        if let Some(segmentation) = &observation.segmentation {
            self.log(
                &camera_topic(name, "segmentation"),
                log_time,
                &segmentation_rgb(segmentation, &frame, stamp),
            )?;
        }
        self.log_json(
            &camera_topic(name, "detection"),
            DETECTION_SCHEMA,
            log_time,
            &DetectionMessage::of(observation),
        )
    }

    fn trajectory(
        &mut self,
        t: f64,
        model: &RobotModel,
        world_from_base: &Isometry3<f64>,
        trajectory: &JointTrajectory,
    ) -> Result<(), RecordError> {
        let (stamp, log_time) = self.stamp(t, topics::TRAJECTORY_PATH)?;
        self.ensure_open()?;
        let tool = tool_link(model, self.tool_link.as_deref());
        let path =
            tool_path(model, world_from_base, trajectory, tool).map_err(|e| self.kinematics(e))?;
        self.log(
            topics::TRAJECTORY_PATH,
            log_time,
            &path_update(model, tool, &path, stamp),
        )?;
        self.log_json(
            topics::TRAJECTORY_JOINTS,
            TRAJECTORY_SCHEMA,
            log_time,
            &TrajectoryMessage::new(model, tool, trajectory),
        )?;
        // The robot is about to move, and nothing is logged while it does: what the log
        // holds so far goes to the file before the wait.
        self.write_out();
        Ok(())
    }

    fn event(&mut self, t: f64, topic: &str, event: &serde_json::Value) -> Result<(), RecordError> {
        topics::check_relative_topic(topic).map_err(|reason| self.invalid_topic(topic, reason))?;
        let full = planner_topic(topic);
        let (_, log_time) = self.stamp(t, &full)?;
        self.ensure_open()?;
        let channel = self.channel(&full, PLANNER_EVENT_SCHEMA, "json", || {
            Some(Schema::new(
                PLANNER_EVENT_SCHEMA,
                "jsonschema",
                planner_event_schema(),
            ))
        })?;
        self.log_serialized(&full, &channel, log_time, event)
    }

    fn finish(&mut self) -> Result<RecordSummary, RecordError> {
        let writer = self.writer.take().ok_or_else(|| RecordError::Finished {
            path: self.path.clone(),
        })?;
        let path = self.path.clone();
        let buffered = writer.close().map_err(|source| RecordError::Write {
            path: path.clone(),
            source,
        })?;
        let flush_error = |source| RecordError::Flush {
            path: path.clone(),
            source,
        };
        let mut file = buffered
            .into_inner()
            .map_err(|e| flush_error(e.into_error()))?;
        file.flush().map_err(flush_error)?;
        let bytes = file.metadata().map_err(flush_error)?.len();
        for topic in self.topics.values() {
            topic.channel.close();
        }
        Ok(RecordSummary {
            path: Some(path),
            messages: self.counts.clone(),
            bytes,
        })
    }
}
