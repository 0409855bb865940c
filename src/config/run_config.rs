//! The run config file (TOML): what to solve, how streams are bound, where it executes, and
//! the planner's parameters. See `problems/object-search/shelf.toml` for a commented example.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::streams::{Binding, BindingTable};
use crate::toml_source::{Check, KeyPath, TomlDocument, TomlProblem, invalid};

use super::error::ConfigError;
use super::executor_config::{ExecutorConfig, HardwareConfig, SimConfig};
use super::planner_params::{DistinctSkeletons, Method, PlannerParams};
use super::semantic_config::{ImaginationKind, SemanticConfig};
use crate::search::HeuristicChoice;

/// A validated run config. Paths are resolved against the config file's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The file it was read from, if any.
    pub source: Option<PathBuf>,
    /// The PDDL domain.
    pub domain: PathBuf,
    /// Stream files.
    pub streams: Vec<PathBuf>,
    /// A PDDL problem (symbolic runs; `solve` builds its problems from the scene).
    pub problem: Option<PathBuf>,
    /// The scene file.
    pub scene: Option<PathBuf>,
    /// Explicit stream bindings.
    pub bindings: BindingTable,
    /// Per-stream call time limits in seconds (plugin streams).
    pub stream_timeouts: BTreeMap<String, f64>,
    /// Where plans run.
    pub executor: ExecutorConfig,
    /// Planner parameters.
    pub planner: PlannerParams,
    /// The semantic scorer (the VLM of the paper).
    pub semantic: SemanticConfig,
    /// How hidden geometry is imagined.
    pub imagination: ImaginationKind,
    /// What the problem's value objects stand for in the world (`[values]`), by object name.
    pub values: BTreeMap<String, ValueBinding>,
    /// What each action asks of the executor, where the config says so (`[actions]`), by
    /// action name; other actions' primitives are inferred from their values.
    pub actions: BTreeMap<String, ActionBinding>,
}

/// What one object of the user's problem stands for, from `[values]`.
#[derive(Debug, Clone, PartialEq)]
pub enum ValueSpec {
    /// The pose a scene object rests at when the run starts: `{ pose_of = "block_a" }`.
    PoseOf(String),
    /// A fixed world pose: `{ pose = { position = [x, y, z], rpy = [r, p, y] } }`.
    Pose {
        /// Metres.
        position: [f64; 3],
        /// Roll, pitch, yaw in radians.
        rpy: [f64; 3],
    },
    /// The arm's configuration when the run starts: `{ conf = "initial" }`.
    InitialConf,
    /// A given arm configuration, one value per joint of the model: `{ conf = [q1, ...] }`.
    Conf(Vec<f64>),
}

/// A `[values]` entry and where the config writes it.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueBinding {
    /// What the object stands for.
    pub spec: ValueSpec,
    /// `file:line:col` of the entry (the config's name when it came from elsewhere).
    pub location: String,
}

/// What an action asks of the executor once its motion is done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PrimitiveKind {
    /// Close the gripper on an object.
    Grasp,
    /// Open the gripper.
    Release,
    /// Capture an image from a viewpoint.
    Sense,
    /// Nothing beyond the motion.
    None,
}

impl PrimitiveKind {
    /// Parses `grasp`, `release`, `sense` or `none`.
    pub fn parse(text: &str) -> Option<PrimitiveKind> {
        match text {
            "grasp" => Some(PrimitiveKind::Grasp),
            "release" => Some(PrimitiveKind::Release),
            "sense" => Some(PrimitiveKind::Sense),
            "none" => Some(PrimitiveKind::None),
            _ => None,
        }
    }
}

/// An `[actions.NAME]` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionBinding {
    /// The primitive.
    pub primitive: PrimitiveKind,
    /// The parameter naming the object acted on (`?b`); default: the first parameter bound
    /// to a plain object.
    pub object: Option<String>,
    /// `file:line:col` of the entry.
    pub location: String,
}

/// One `key=value` given on the command line, applied over the file's values.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigOverride {
    /// Dotted key path, e.g. `planner.k`.
    pub key: String,
    /// The value as TOML (`5`, `0.5`, `"mc"`, or a bare word taken as a string).
    pub value: String,
}

impl ConfigOverride {
    /// Parses `key=value`.
    pub fn parse(text: &str) -> Option<ConfigOverride> {
        let (key, value) = text.split_once('=')?;
        let key = key.trim();
        (!key.is_empty()).then(|| ConfigOverride {
            key: key.to_string(),
            value: value.trim().to_string(),
        })
    }
}

// ---------------------------------------------------------------------------------------------
// The file's structure.

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    #[serde(default)]
    task: RawTask,
    #[serde(default)]
    streams: BTreeMap<String, RawBinding>,
    #[serde(default)]
    executor: RawExecutor,
    #[serde(default)]
    planner: RawPlanner,
    #[serde(default)]
    semantic: RawSemantic,
    #[serde(default)]
    imagination: RawImagination,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    values: BTreeMap<String, RawValue>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    actions: BTreeMap<String, RawAction>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawValue {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pose_of: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pose: Option<RawPose>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    conf: Option<RawConf>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawPose {
    position: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(untagged)]
enum RawConf {
    Named(String),
    Values(Vec<f64>),
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawAction {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    primitive: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    object: Option<String>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    domain: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    streams: Option<OneOrMany>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    problem: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scene: Option<String>,
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(untagged)]
enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(untagged)]
enum RawBinding {
    Name(String),
    Plugin(RawPluginBinding),
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawPluginBinding {
    plugin: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stream: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    timeout_s: Option<f64>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawExecutor {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kind: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sim: Option<RawSim>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    hardware: Option<RawHardware>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawSim {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    settle_steps: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    image_size: Option<i64>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawHardware {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    address: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    connect_timeout_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    command_timeout_s: Option<f64>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawPlanner {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    method: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    k: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    search_heuristic: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    distinct_skeletons: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lambda_vis: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lambda_effort: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sigma_pix: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    d_max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    p_det: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lambda_sem: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    particles: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    replan_budget: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_target_pixels: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    samples_per_action: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    seed: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    search_supports: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    time_limit_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_level: Option<i64>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawSemantic {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scorer: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    accuracy: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    endpoint: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    model: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    api_key_env: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    timeout_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    retries: Option<i64>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawImagination {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kind: Option<String>,
}

// ---------------------------------------------------------------------------------------------
// Reading.

impl RunConfig {
    /// Reads and validates the config file at `path`, then applies `overrides` in order.
    pub fn load(path: &Path, overrides: &[ConfigOverride]) -> Result<RunConfig, ConfigError> {
        let text =
            crate::bounded_read::read_bounded_string(path, crate::bounded_read::MAX_TEXT_BYTES)
                .map_err(|e| ConfigError::Io {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
        let base = path.parent().unwrap_or(Path::new("."));
        let mut config = Self::from_toml_str(&text, &path.display().to_string(), base, overrides)?;
        config.source = Some(path.to_path_buf());
        Ok(config)
    }

    /// Validates config `text` named `origin`, resolving paths against `base_dir`.
    pub fn from_toml_str(
        text: &str,
        origin: &str,
        base_dir: &Path,
        overrides: &[ConfigOverride],
    ) -> Result<RunConfig, ConfigError> {
        let document = TomlDocument::parse(text, origin).map_err(ConfigError::from)?;
        let raw: RawConfig = document.deserialize().map_err(ConfigError::from)?;
        let raw = apply_overrides(raw, overrides)?;
        let mut config = build(raw, base_dir).map_err(|e| {
            if overrides
                .iter()
                .any(|o| e.path.to_string().starts_with(&o.key))
            {
                ConfigError::Override {
                    key: e.path.to_string(),
                    message: e.message,
                }
            } else {
                ConfigError::from(document.problem(e))
            }
        })?;
        let root = KeyPath::default();
        for (name, binding) in &mut config.values {
            binding.location = document.location_of(&root.key("values").key(name));
        }
        for (name, binding) in &mut config.actions {
            binding.location = document.location_of(&root.key("actions").key(name));
        }
        Ok(config)
    }

    /// The defaults with `domain`, for runs given files on the command line.
    pub fn with_domain(domain: PathBuf) -> RunConfig {
        RunConfig {
            source: None,
            domain,
            streams: Vec::new(),
            problem: None,
            scene: None,
            bindings: BindingTable::new(),
            stream_timeouts: BTreeMap::new(),
            executor: ExecutorConfig::Sim(SimConfig::default()),
            planner: PlannerParams::default(),
            semantic: SemanticConfig::None,
            imagination: ImaginationKind::KnownGeometry,
            values: BTreeMap::new(),
            actions: BTreeMap::new(),
        }
    }
}

fn apply_overrides(raw: RawConfig, overrides: &[ConfigOverride]) -> Result<RawConfig, ConfigError> {
    if overrides.is_empty() {
        return Ok(raw);
    }
    let bad = |key: &str, message: String| ConfigError::Override {
        key: key.to_string(),
        message,
    };
    let mut root = toml::Value::try_from(&raw).map_err(|e| bad("", e.to_string()))?;
    for o in overrides {
        let value = parse_override_value(&o.value);
        let mut table = &mut root;
        let segments: Vec<&str> = o.key.split('.').collect();
        let Some((last, parents)) = segments.split_last() else {
            return Err(bad(&o.key, "empty key".into()));
        };
        for segment in parents {
            let toml::Value::Table(t) = table else {
                return Err(bad(&o.key, format!("`{segment}` is not a table")));
            };
            table = t
                .entry(segment.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        }
        let toml::Value::Table(t) = table else {
            return Err(bad(&o.key, "the parent is not a table".into()));
        };
        t.insert(last.to_string(), value);
    }
    RawConfig::deserialize(root).map_err(|e| {
        let message = e.message().trim().to_string();
        let key = overrides
            .iter()
            .find(|o| message.contains(o.key.rsplit('.').next().unwrap_or("")))
            .or(overrides.last())
            .map_or("", |o| o.key.as_str());
        bad(key, message)
    })
}

fn parse_override_value(text: &str) -> toml::Value {
    let wrapped = format!("v = {text}");
    toml::from_str::<toml::Table>(&wrapped)
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

fn build(raw: RawConfig, base: &Path) -> Check<RunConfig> {
    let root = KeyPath::default();
    let task = root.key("task");
    let resolve = |p: &str| base.join(p);
    let domain = raw
        .task
        .domain
        .as_deref()
        .map(resolve)
        .ok_or_else(|| invalid(&task.key("domain"), "the run config needs `task.domain`"))?;
    let streams = match raw.task.streams {
        None => Vec::new(),
        Some(OneOrMany::One(s)) => vec![resolve(&s)],
        Some(OneOrMany::Many(v)) => v.iter().map(|s| resolve(s)).collect(),
    };
    let mut bindings = BindingTable::new();
    let mut stream_timeouts = BTreeMap::new();
    for (name, binding) in &raw.streams {
        let path = root.key("streams").key(name);
        match binding {
            RawBinding::Name(text) => {
                let b = Binding::parse_builtin(text).ok_or_else(|| {
                    invalid(
                        &path,
                        format!(
                            "`{text}` is not a binding: write \"builtin:NAME\" or \
                             {{ plugin = \"path/to/lib.so\", stream = \"NAME\" }}"
                        ),
                    )
                })?;
                bindings.insert(name.clone(), b);
            }
            RawBinding::Plugin(p) => {
                if p.plugin.trim().is_empty() {
                    return Err(invalid(&path.key("plugin"), "the plugin path is empty"));
                }
                if let Some(t) = p.timeout_s {
                    stream_timeouts.insert(name.clone(), seconds(&path.key("timeout_s"), t)?);
                }
                bindings.insert(
                    name.clone(),
                    Binding::Plugin {
                        library: resolve(&p.plugin),
                        stream: p.stream.clone().unwrap_or_else(|| name.clone()),
                    },
                );
            }
        }
    }
    Ok(RunConfig {
        source: None,
        domain,
        streams,
        problem: raw.task.problem.as_deref().map(resolve),
        scene: raw.task.scene.as_deref().map(resolve),
        bindings,
        stream_timeouts,
        values: values(&root.key("values"), &raw.values)?,
        actions: actions(&root.key("actions"), &raw.actions)?,
        executor: executor(&root.key("executor"), &raw.executor)?,
        planner: planner(&root.key("planner"), &raw.planner)?,
        semantic: semantic(&root.key("semantic"), &raw.semantic)?,
        imagination: match raw.imagination.kind.as_deref() {
            None | Some("known-geometry") => ImaginationKind::KnownGeometry,
            Some("primitive-completion") => ImaginationKind::PrimitiveCompletion,
            Some(other) => {
                return Err(invalid(
                    &root.key("imagination").key("kind"),
                    format!(
                        "unknown imagination `{other}`; expected known-geometry or primitive-completion"
                    ),
                ));
            }
        },
    })
}

fn values(
    path: &KeyPath,
    raw: &BTreeMap<String, RawValue>,
) -> Check<BTreeMap<String, ValueBinding>> {
    let mut out = BTreeMap::new();
    for (name, v) in raw {
        let key = path.key(name);
        let given = [v.pose_of.is_some(), v.pose.is_some(), v.conf.is_some()];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(invalid(
                &key,
                "give exactly one of `pose_of = \"OBJECT\"`, `pose = { position = [x, y, z], rpy = [r, p, y] }`, `conf = \"initial\"` or `conf = [q1, ...]`",
            ));
        }
        let spec = if let Some(object) = &v.pose_of {
            if object.trim().is_empty() {
                return Err(invalid(&key.key("pose_of"), "names no scene object"));
            }
            ValueSpec::PoseOf(object.clone())
        } else if let Some(pose) = &v.pose {
            if pose
                .position
                .iter()
                .chain(&pose.rpy)
                .any(|x| !x.is_finite())
            {
                return Err(invalid(&key.key("pose"), "every number must be finite"));
            }
            ValueSpec::Pose {
                position: pose.position,
                rpy: pose.rpy,
            }
        } else {
            match &v.conf {
                Some(RawConf::Named(n)) if n == "initial" => ValueSpec::InitialConf,
                Some(RawConf::Named(n)) => {
                    return Err(invalid(
                        &key.key("conf"),
                        format!(
                            "`{n}` is not a configuration: write \"initial\" or a list of joint values"
                        ),
                    ));
                }
                Some(RawConf::Values(q)) => {
                    if q.is_empty() || q.iter().any(|x| !x.is_finite()) {
                        return Err(invalid(
                            &key.key("conf"),
                            "a configuration is a non-empty list of finite joint values",
                        ));
                    }
                    ValueSpec::Conf(q.clone())
                }
                None => ValueSpec::InitialConf,
            }
        };
        out.insert(
            name.to_lowercase(),
            ValueBinding {
                spec,
                location: String::new(),
            },
        );
    }
    Ok(out)
}

fn actions(
    path: &KeyPath,
    raw: &BTreeMap<String, RawAction>,
) -> Check<BTreeMap<String, ActionBinding>> {
    let mut out = BTreeMap::new();
    for (name, a) in raw {
        let key = path.key(name);
        let text = a.primitive.as_deref().ok_or_else(|| {
            invalid(
                &key.key("primitive"),
                "give `primitive = \"grasp\" | \"release\" | \"sense\" | \"none\"`",
            )
        })?;
        let primitive = PrimitiveKind::parse(text).ok_or_else(|| {
            invalid(
                &key.key("primitive"),
                format!("unknown primitive `{text}`; expected grasp, release, sense or none"),
            )
        })?;
        if let Some(o) = &a.object
            && !o.starts_with('?')
        {
            return Err(invalid(
                &key.key("object"),
                format!("`{o}` is not a parameter: write it as in the action, e.g. \"?b\""),
            ));
        }
        out.insert(
            name.to_lowercase(),
            ActionBinding {
                primitive,
                object: a.object.as_ref().map(|o| o.to_lowercase()),
                location: String::new(),
            },
        );
    }
    Ok(out)
}

fn executor(path: &KeyPath, raw: &RawExecutor) -> Check<ExecutorConfig> {
    match raw.kind.as_deref().unwrap_or("sim") {
        "sim" => {
            if raw.hardware.is_some() {
                return Err(invalid(
                    &path.key("hardware"),
                    "hardware settings given but executor.kind is \"sim\"",
                ));
            }
            let mut sim = SimConfig::default();
            if let Some(s) = &raw.sim {
                if let Some(n) = s.settle_steps {
                    sim.settle_steps =
                        count_in(&path.key("sim").key("settle_steps"), n, 1, 100_000)?;
                }
                if let Some(n) = s.image_size {
                    let key = path.key("sim").key("image_size");
                    sim.image_size = u32::try_from(count_in(&key, n, 8, 4096)?)
                        .map_err(|_| invalid(&key, "too large"))?;
                }
            }
            Ok(ExecutorConfig::Sim(sim))
        }
        "hardware" => {
            let h = raw.hardware.as_ref().ok_or_else(|| {
                invalid(
                    &path.key("hardware"),
                    "executor.kind is \"hardware\" but there is no [executor.hardware] table",
                )
            })?;
            let hp = path.key("hardware");
            let address = h
                .address
                .clone()
                .filter(|a| !a.trim().is_empty())
                .ok_or_else(|| invalid(&hp.key("address"), "the robot's address is required"))?;
            let mut hw = HardwareConfig::new(address);
            if let Some(t) = h.connect_timeout_s {
                hw.connect_timeout_s = seconds(&hp.key("connect_timeout_s"), t)?;
            }
            if let Some(t) = h.command_timeout_s {
                hw.command_timeout_s = seconds(&hp.key("command_timeout_s"), t)?;
            }
            Ok(ExecutorConfig::Hardware(hw))
        }
        other => Err(invalid(
            &path.key("kind"),
            format!("unknown executor `{other}`; expected \"sim\" or \"hardware\""),
        )),
    }
}

fn planner(path: &KeyPath, raw: &RawPlanner) -> Check<PlannerParams> {
    let mut p = PlannerParams::default();
    if let Some(m) = &raw.method {
        p.method = Method::parse(m).ok_or_else(|| {
            invalid(
                &path.key("method"),
                format!("unknown method `{m}`; expected uc, effort or mc"),
            )
        })?;
    }
    if let Some(k) = raw.k {
        p.k = count_in(&path.key("k"), k, 1, 10_000)?;
    }
    if let Some(h) = &raw.search_heuristic {
        p.search_heuristic = HeuristicChoice::parse(h).ok_or_else(|| {
            invalid(
                &path.key("search_heuristic"),
                format!(
                    "unknown heuristic `{h}`; expected {}",
                    HeuristicChoice::NAMES.join(", ")
                ),
            )
        })?;
    }
    if let Some(d) = &raw.distinct_skeletons {
        p.distinct_skeletons = DistinctSkeletons::parse(d).ok_or_else(|| {
            invalid(
                &path.key("distinct_skeletons"),
                format!(
                    "unknown value `{d}`; expected {}",
                    DistinctSkeletons::NAMES.join(" or ")
                ),
            )
        })?;
    }
    let weights = [
        ("lambda_vis", raw.lambda_vis, &mut p.lambda_vis),
        ("lambda_effort", raw.lambda_effort, &mut p.lambda_effort),
        ("lambda_sem", raw.lambda_sem, &mut p.lambda_sem),
    ];
    for (key, value, slot) in weights {
        if let Some(v) = value {
            *slot = non_negative(&path.key(key), v)?;
        }
    }
    if p.lambda_vis + p.lambda_effort <= 0.0 {
        return Err(invalid(
            &path.key("lambda_effort"),
            "lambda_vis + lambda_effort must be positive (c_view divides by it)",
        ));
    }
    if let Some(v) = raw.sigma_pix {
        p.sigma_pix = positive(&path.key("sigma_pix"), v)?;
    }
    if let Some(v) = raw.d_max {
        p.d_max = positive(&path.key("d_max"), v)?;
    }
    if let Some(v) = raw.p_det {
        if !(0.0..=1.0).contains(&v) {
            return Err(invalid(
                &path.key("p_det"),
                format!("{v} is not a probability in [0, 1]"),
            ));
        }
        p.p_det = v;
    }
    if let Some(n) = raw.particles {
        p.particles = count_in(&path.key("particles"), n, 1, 1_000_000)?;
    }
    if let Some(n) = raw.replan_budget {
        p.replan_budget = count_in(&path.key("replan_budget"), n, 0, 100_000)?;
    }
    if let Some(n) = raw.min_target_pixels {
        p.min_target_pixels = count_in(&path.key("min_target_pixels"), n, 1, 1 << 24)?;
    }
    if let Some(n) = raw.samples_per_action {
        p.samples_per_action = count_in(&path.key("samples_per_action"), n, 1, 10_000)?;
    }
    if let Some(s) = raw.seed {
        p.seed = u64::try_from(s)
            .map_err(|_| invalid(&path.key("seed"), format!("{s} is not a non-negative seed")))?;
    }
    if let Some(names) = &raw.search_supports {
        if let Some(blank) = names.iter().find(|n| n.trim().is_empty()) {
            return Err(invalid(
                &path.key("search_supports"),
                format!("`{blank}` is not a surface or region name"),
            ));
        }
        p.search_supports = names.clone();
    }
    if let Some(t) = raw.time_limit_s {
        if !(t.is_finite() && t > 0.0 && t <= MAX_TIME_LIMIT_S) {
            return Err(invalid(
                &path.key("time_limit_s"),
                format!("{t} is not a time limit in (0, {MAX_TIME_LIMIT_S}] seconds"),
            ));
        }
        p.time_limit_s = t;
    }
    if let Some(n) = raw.max_level {
        p.max_level = count(&path.key("max_level"), n, 0)?;
        if p.max_level > MAX_LEVEL {
            return Err(invalid(
                &path.key("max_level"),
                format!("{n} is more than {MAX_LEVEL} levels of sampled values"),
            ));
        }
    }
    Ok(p)
}

fn semantic(path: &KeyPath, raw: &RawSemantic) -> Check<SemanticConfig> {
    match raw.scorer.as_deref().unwrap_or("none") {
        "none" => Ok(SemanticConfig::None),
        "simulated" => {
            let accuracy = raw.accuracy.ok_or_else(|| {
                invalid(
                    &path.key("accuracy"),
                    "the simulated scorer needs `accuracy` in [0, 1]",
                )
            })?;
            if !(0.0..=1.0).contains(&accuracy) {
                return Err(invalid(
                    &path.key("accuracy"),
                    format!("{accuracy} is not in [0, 1]"),
                ));
            }
            Ok(SemanticConfig::Simulated { accuracy })
        }
        "openai" => {
            let endpoint = raw.endpoint.clone().ok_or_else(|| {
                invalid(
                    &path.key("endpoint"),
                    "the openai scorer needs `endpoint` (e.g. \"http://localhost:11434/v1\")",
                )
            })?;
            let model = raw
                .model
                .clone()
                .ok_or_else(|| invalid(&path.key("model"), "the openai scorer needs `model`"))?;
            let timeout_s = match raw.timeout_s {
                Some(t) => seconds(&path.key("timeout_s"), t)?,
                None => 30.0,
            };
            let retries = match raw.retries {
                Some(n) => count_in(&path.key("retries"), n, 0, 100)?,
                None => 2,
            };
            Ok(SemanticConfig::OpenAi {
                endpoint,
                model,
                api_key_env: raw.api_key_env.clone(),
                timeout_s,
                retries,
            })
        }
        other => Err(invalid(
            &path.key("scorer"),
            format!("unknown scorer `{other}`; expected none, simulated or openai"),
        )),
    }
}

/// The longest time limit a run config may set, seconds (a day).
pub const MAX_TIME_LIMIT_S: f64 = 86_400.0;
/// The deepest optimistic level a run config may ask for.
const MAX_LEVEL: usize = 8;

/// A count in `[min, max]`: the upper bounds keep a typo (`particles = 1000000000`) from
/// failing at run time, far from its key, or exhausting memory.
fn count_in(path: &KeyPath, value: i64, min: usize, max: usize) -> Check<usize> {
    usize::try_from(value)
        .ok()
        .filter(|v| (min..=max).contains(v))
        .ok_or_else(|| invalid(path, format!("{value} is not an integer in [{min}, {max}]")))
}

fn count(path: &KeyPath, value: i64, min: usize) -> Check<usize> {
    usize::try_from(value)
        .ok()
        .filter(|&v| v >= min)
        .ok_or_else(|| invalid(path, format!("{value} is not an integer ≥ {min}")))
}

/// A timeout or time limit: positive, finite and at most [`MAX_TIME_LIMIT_S`], so that a
/// deadline computed from it never overflows and a typo never waits for centuries.
fn seconds(path: &KeyPath, value: f64) -> Check<f64> {
    if value.is_finite() && value > 0.0 && value <= MAX_TIME_LIMIT_S {
        Ok(value)
    } else {
        Err(invalid(
            path,
            format!(
                "{} is not a number of seconds in (0, {MAX_TIME_LIMIT_S}]",
                shown(value)
            ),
        ))
    }
}

/// `value` as a user would write it: `1e300`, not three hundred digits.
fn shown(value: f64) -> String {
    if value != 0.0 && value.is_finite() && !(1e-4..1e9).contains(&value.abs()) {
        format!("{value:e}")
    } else {
        format!("{value}")
    }
}

fn positive(path: &KeyPath, value: f64) -> Check<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(invalid(
            path,
            format!("{} is not a positive number", shown(value)),
        ))
    }
}

fn non_negative(path: &KeyPath, value: f64) -> Check<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(invalid(
            path,
            format!("{value} is not a non-negative number"),
        ))
    }
}

impl From<TomlProblem> for ConfigError {
    fn from(problem: TomlProblem) -> Self {
        match problem {
            TomlProblem::Syntax { location, message } => ConfigError::Syntax { location, message },
            TomlProblem::Invalid {
                location,
                key,
                message,
            } => ConfigError::Invalid {
                location,
                key,
                message,
            },
        }
    }
}
