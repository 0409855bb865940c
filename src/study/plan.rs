//! The protocol of the paper's Sec. V: which scenes a study generates, which variants
//! (methods, visibility weights, semantic scorers) run on every scene, and how each trial's
//! seed follows from the study seed and the trial's index.
//!
//! Trials are paired: every variant runs on the same generated scene with the same seed, so
//! the same initial belief and occluders. A scene's seed is
//! [`derive_seed`]`(study seed, scene index)` — never anything that depends on the job count
//! or shard — and the scene's planner seed is the same number (as `generate` writes it), so
//! `imagine-tamp generate KIND --occluders N --seed S --out DIR` followed by
//! `imagine-tamp solve DIR --method M` reruns one trial.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::config::{ConfigOverride, Method};
use crate::robot::derive_seed;
use crate::scenario::ScenarioKind;

use super::error::StudyError;

/// Smallest occluder count of the Table I and III scenes.
pub const DENSE_MIN_OCCLUDERS: usize = 9;
/// Largest occluder count of the Table I and III scenes.
pub const DENSE_MAX_OCCLUDERS: usize = 15;
/// The occluder counts of Table II.
pub const SWEEP_OCCLUDERS: [usize; 4] = [5, 8, 12, 15];
/// The visibility weights of Table III.
pub const SWEEP_WEIGHTS: [f64; 5] = [0.0, 0.5, 1.0, 2.5, 5.0];
/// The default semantic scorer of Table IV (a simulated VLM that names the true cluster
/// with probability 0.9).
pub const DEFAULT_SCORER: &str = "simulated:0.9";
/// Stream index of the occluder-count draw (mixed into the scene seed).
const OCCLUDER_DRAW: u64 = 0x0cc1_ade5;

/// The five studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyKind {
    /// Table I, shelf half: UC / Effort-Only / MC on shelves with 9–15 occluders.
    Shelf,
    /// Table I, tabletop half.
    Tabletop,
    /// Table II: shelves with 5, 8, 12 and 15 occluders, UC vs MC with McNemar p-values.
    OccluderSweep,
    /// Table III: MC with λ_vis ∈ {0, 0.5, 1, 2.5, 5}, λ_effort = 1, on the Table I shelves.
    VisWeightSweep,
    /// Table IV: cluster scenes, UC and MC each without and with semantic shaping.
    Semantic,
}

impl StudyKind {
    /// Every study, in CLI order.
    pub const ALL: [StudyKind; 5] = [
        StudyKind::Shelf,
        StudyKind::Tabletop,
        StudyKind::OccluderSweep,
        StudyKind::VisWeightSweep,
        StudyKind::Semantic,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            StudyKind::Shelf => "shelf",
            StudyKind::Tabletop => "tabletop",
            StudyKind::OccluderSweep => "occluder-sweep",
            StudyKind::VisWeightSweep => "vis-weight-sweep",
            StudyKind::Semantic => "semantic",
        }
    }

    /// The paper's trial count (per level for the occluder sweep).
    pub fn default_trials(self) -> usize {
        match self {
            StudyKind::Shelf | StudyKind::Tabletop | StudyKind::VisWeightSweep => 50,
            StudyKind::OccluderSweep => 20,
            StudyKind::Semantic => 30,
        }
    }

    /// The methods compared when `--methods` is not given.
    pub fn default_methods(self) -> Vec<Method> {
        match self {
            StudyKind::Shelf | StudyKind::Tabletop => vec![Method::Uc, Method::Effort, Method::Mc],
            StudyKind::OccluderSweep | StudyKind::Semantic => vec![Method::Uc, Method::Mc],
            StudyKind::VisWeightSweep => vec![Method::Mc],
        }
    }

    /// The scene family.
    pub fn scenario(self) -> ScenarioKind {
        match self {
            StudyKind::Tabletop => ScenarioKind::Tabletop,
            StudyKind::Semantic => ScenarioKind::Clusters,
            _ => ScenarioKind::Shelf,
        }
    }
}

impl fmt::Display for StudyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Parses a comma-separated method list (`uc,effort,mc`).
pub fn parse_methods(text: &str) -> Result<Vec<Method>, StudyError> {
    let mut methods = Vec::new();
    for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let method = Method::parse(name).ok_or_else(|| StudyError::UnknownMethod(name.into()))?;
        if methods.contains(&method) {
            return Err(StudyError::DuplicateMethod(method.name().into()));
        }
        methods.push(method);
    }
    if methods.is_empty() {
        return Err(StudyError::NoMethods);
    }
    Ok(methods)
}

/// A semantic scorer a variant runs with: `simulated:ACC` or `openai` (configured by the
/// run config's `[semantic]` keys, e.g. through `--set semantic.endpoint=…`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "scorer", rename_all = "lowercase")]
pub enum ScorerSpec {
    /// The seeded stand-in for a VLM of known accuracy.
    Simulated {
        /// Probability of naming the true cluster.
        accuracy: f64,
    },
    /// An OpenAI-compatible endpoint.
    Openai,
}

impl ScorerSpec {
    /// The name tables and records use (`simulated:0.9`, `openai`).
    pub fn name(&self) -> String {
        match self {
            ScorerSpec::Simulated { accuracy } => format!("simulated:{accuracy}"),
            ScorerSpec::Openai => "openai".into(),
        }
    }

    fn overrides(&self) -> Vec<(&'static str, String)> {
        match self {
            ScorerSpec::Simulated { accuracy } => vec![
                ("semantic.scorer", "simulated".into()),
                ("semantic.accuracy", format!("{accuracy:?}")),
            ],
            ScorerSpec::Openai => vec![("semantic.scorer", "openai".into())],
        }
    }
}

impl FromStr for ScorerSpec {
    type Err = StudyError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let text = text.trim();
        if text.eq_ignore_ascii_case("openai") {
            return Ok(ScorerSpec::Openai);
        }
        let bad = || StudyError::BadScorer(text.into());
        let (name, accuracy) = text.split_once(':').ok_or_else(bad)?;
        if !name.eq_ignore_ascii_case("simulated") {
            return Err(bad());
        }
        let accuracy: f64 = accuracy.trim().parse().map_err(|_| bad())?;
        if !(0.0..=1.0).contains(&accuracy) {
            return Err(bad());
        }
        Ok(ScorerSpec::Simulated { accuracy })
    }
}

/// Parses a comma-separated scorer list (`simulated:0.5,simulated:0.9`).
pub fn parse_scorers(text: &str) -> Result<Vec<ScorerSpec>, StudyError> {
    let scorers: Vec<ScorerSpec> = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    if scorers.is_empty() {
        return Err(StudyError::BadScorer(text.into()));
    }
    Ok(scorers)
}

/// Parses a comma-separated list of numbers for a level option.
pub fn parse_list<T: FromStr>(what: &'static str, text: &str) -> Result<Vec<T>, StudyError> {
    let values: Vec<T> = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse().map_err(|_| StudyError::BadLevels {
                what,
                message: format!("`{s}` is not a number"),
            })
        })
        .collect::<Result<_, _>>()?;
    if values.is_empty() {
        return Err(StudyError::BadLevels {
            what,
            message: "the list is empty".into(),
        });
    }
    Ok(values)
}

/// What a user asked for: the study, its size and seed, and what it compares.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudySpec {
    /// The study.
    pub kind: StudyKind,
    /// Scenes (per occluder level for the occluder sweep).
    pub trials: usize,
    /// The study seed every scene seed derives from.
    pub seed: u64,
    /// The methods compared (the vis-weight sweep runs `mc`).
    #[serde(with = "names::methods")]
    pub methods: Vec<Method>,
    /// Occluder counts (occluder sweep).
    pub occluder_levels: Vec<usize>,
    /// λ_vis values (vis-weight sweep).
    pub weights: Vec<f64>,
    /// Semantic scorers (semantic study), each run with every method.
    pub scorers: Vec<ScorerSpec>,
    /// `--set KEY=VALUE` overrides applied to every trial of every variant.
    pub overrides: Vec<String>,
}

impl StudySpec {
    /// The paper's defaults for `kind` with `seed`.
    pub fn paper(kind: StudyKind, seed: u64) -> StudySpec {
        StudySpec {
            kind,
            trials: kind.default_trials(),
            seed,
            methods: kind.default_methods(),
            occluder_levels: if kind == StudyKind::OccluderSweep {
                SWEEP_OCCLUDERS.to_vec()
            } else {
                Vec::new()
            },
            weights: if kind == StudyKind::VisWeightSweep {
                SWEEP_WEIGHTS.to_vec()
            } else {
                Vec::new()
            },
            scorers: if kind == StudyKind::Semantic {
                vec![ScorerSpec::Simulated { accuracy: 0.9 }]
            } else {
                Vec::new()
            },
            overrides: Vec::new(),
        }
    }
}

/// One variant: what runs on every scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    /// Unique key (`mc`, `mc:vis=0.5`, `uc+simulated:0.9`), used in the CSV and for merging.
    pub key: String,
    /// The method.
    #[serde(with = "names::method")]
    pub method: Method,
    /// λ_vis set for this variant (vis-weight sweep), else the config's.
    pub lambda_vis: Option<f64>,
    /// The semantic scorer (semantic study); `None` runs without shaping.
    pub scorer: Option<ScorerSpec>,
}

impl Variant {
    /// The config overrides that make a generated scene's config run this variant, after the
    /// study-wide `common` ones.
    pub fn overrides(&self, common: &[ConfigOverride]) -> Vec<ConfigOverride> {
        let mut all = common.to_vec();
        let mut push = |key: &str, value: String| {
            all.push(ConfigOverride {
                key: key.into(),
                value,
            })
        };
        push("planner.method", self.method.name().into());
        if let Some(w) = self.lambda_vis {
            push("planner.lambda_vis", format!("{w:?}"));
            push("planner.lambda_effort", "1.0".into());
        }
        match &self.scorer {
            Some(s) => {
                for (k, v) in s.overrides() {
                    push(k, v);
                }
            }
            None => push("semantic.scorer", "none".into()),
        }
        all
    }

    /// The `solve` flags that run this variant (after the study's `--set`s).
    pub fn solve_flags(&self) -> String {
        let mut flags = format!("--method {}", self.method.name());
        if let Some(w) = self.lambda_vis {
            flags.push_str(&format!(
                " --set planner.lambda_vis={w:?} --set planner.lambda_effort=1.0"
            ));
        }
        if let Some(s) = &self.scorer {
            flags.push_str(&format!(" --semantic {}", s.name()));
        }
        flags
    }
}

/// One scene of a study.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlannedScene {
    /// Index in the study, from 0.
    pub index: usize,
    /// Index of its level (occluder sweep), else 0.
    pub level: usize,
    /// The scene family.
    #[serde(with = "names::scenario")]
    pub scenario: ScenarioKind,
    /// Occluders placed.
    pub occluders: usize,
    /// Generator and planner seed.
    pub seed: u64,
}

impl PlannedScene {
    /// The folder name of its generated files.
    pub fn folder_name(&self) -> String {
        format!("scene-{:04}", self.index)
    }

    /// The command that writes this scene to `dir`.
    pub fn generate_command(&self, dir: &str) -> String {
        format!(
            "imagine-tamp generate {} --occluders {} --seed {} --out {dir}",
            self.scenario, self.occluders, self.seed
        )
    }
}

/// A `--shard I/N`: the I-th (from 1) of N disjoint slices of a study's scenes; every
/// variant of a scene runs in the same slice, so pairs stay together.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which slice, `1..=count`.
    pub index: usize,
    /// How many slices.
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Whether scene `index` belongs to this slice (round-robin, so slices are balanced).
    pub fn holds(&self, scene: usize) -> bool {
        scene % self.count == self.index - 1
    }
}

impl FromStr for Shard {
    type Err = StudyError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let bad = || StudyError::BadShard(text.into());
        let (i, n) = text.trim().split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A validated study: its scenes and variants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyPlan {
    /// What was asked for.
    pub spec: StudySpec,
    /// Every scene of the study, in index order.
    pub scenes: Vec<PlannedScene>,
    /// Every variant, in table order.
    pub variants: Vec<Variant>,
}

/// One trial: a scene and a variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlannedTrial<'p> {
    /// Index in the study: `scene * variants + variant`.
    pub index: usize,
    /// The scene.
    pub scene: &'p PlannedScene,
    /// The variant's index.
    pub variant: usize,
}

impl StudyPlan {
    /// Checks `spec` and lays out its scenes and variants.
    pub fn new(spec: StudySpec) -> Result<StudyPlan, StudyError> {
        if spec.trials == 0 {
            return Err(StudyError::ZeroTrials);
        }
        if spec.methods.is_empty() {
            return Err(StudyError::NoMethods);
        }
        for (i, m) in spec.methods.iter().enumerate() {
            if spec.methods[..i].contains(m) {
                return Err(StudyError::DuplicateMethod(m.name().into()));
            }
        }
        for o in &spec.overrides {
            ConfigOverride::parse(o)
                .ok_or_else(|| StudyError::BadOverride(format!("expected KEY=VALUE, got `{o}`")))?;
        }
        let scenario = spec.kind.scenario();
        let scene = |index: usize, level: usize, occluders: Option<usize>| {
            // 32 bits: run configs hold seeds as TOML integers (i64), and short seeds are
            // easier to type into `generate --seed`.
            let seed = derive_seed(spec.seed, index as u64) >> 32;
            let occluders = occluders.unwrap_or_else(|| match scenario {
                ScenarioKind::Clusters => scenario.default_occluders(),
                _ => {
                    let span = (DENSE_MAX_OCCLUDERS - DENSE_MIN_OCCLUDERS + 1) as u64;
                    DENSE_MIN_OCCLUDERS + (derive_seed(seed, OCCLUDER_DRAW) % span) as usize
                }
            });
            PlannedScene {
                index,
                level,
                scenario,
                occluders,
                seed,
            }
        };
        let mut scenes = Vec::new();
        if spec.kind == StudyKind::OccluderSweep {
            if spec.occluder_levels.is_empty() {
                return Err(StudyError::BadLevels {
                    what: "--levels",
                    message: "no occluder count given".into(),
                });
            }
            for (level, &n) in spec.occluder_levels.iter().enumerate() {
                scenario
                    .check_occluders(n)
                    .map_err(|e| StudyError::BadLevels {
                        what: "--levels",
                        message: e.to_string(),
                    })?;
                if spec.occluder_levels[..level].contains(&n) {
                    return Err(StudyError::BadLevels {
                        what: "--levels",
                        message: format!("{n} is listed twice"),
                    });
                }
                for _ in 0..spec.trials {
                    let index = scenes.len();
                    scenes.push(scene(index, level, Some(n)));
                }
            }
        } else {
            for i in 0..spec.trials {
                scenes.push(scene(i, 0, None));
            }
        }
        let variants = variants(&spec)?;
        Ok(StudyPlan {
            spec,
            scenes,
            variants,
        })
    }

    /// Every trial in index order.
    pub fn trials(&self) -> impl Iterator<Item = PlannedTrial<'_>> + '_ {
        let v = self.variants.len();
        self.scenes.iter().flat_map(move |scene| {
            (0..v).map(move |variant| PlannedTrial {
                index: scene.index * v + variant,
                scene,
                variant,
            })
        })
    }

    /// The number of trials.
    pub fn trial_count(&self) -> usize {
        self.scenes.len() * self.variants.len()
    }

    /// The study-wide overrides, parsed.
    pub fn common_overrides(&self) -> Vec<ConfigOverride> {
        self.spec
            .overrides
            .iter()
            .filter_map(|o| ConfigOverride::parse(o))
            .collect()
    }

    /// The `--set` flags of the study-wide overrides, for rerun commands.
    pub fn common_flags(&self) -> String {
        self.spec
            .overrides
            .iter()
            .map(|o| format!(" --set {o}"))
            .collect()
    }
}

/// Methods and scene kinds in results.json by their CLI names.
mod names {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serializer};

    use crate::config::Method;

    fn parse<'de, D: Deserializer<'de>>(d: D) -> Result<Method, D::Error> {
        let text = String::deserialize(d)?;
        Method::parse(&text).ok_or_else(|| D::Error::custom(format!("unknown method `{text}`")))
    }

    pub mod method {
        use super::*;

        pub fn serialize<S: Serializer>(m: &Method, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_str(m.name())
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Method, D::Error> {
            parse(d)
        }
    }

    pub mod methods {
        use super::*;

        pub fn serialize<S: Serializer>(m: &[Method], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(m.iter().map(|m| m.name()))
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Method>, D::Error> {
            Vec::<String>::deserialize(d)?
                .iter()
                .map(|t| {
                    Method::parse(t)
                        .ok_or_else(|| D::Error::custom(format!("unknown method `{t}`")))
                })
                .collect()
        }
    }

    pub mod scenario {
        use super::*;
        use crate::scenario::ScenarioKind;

        pub fn serialize<S: Serializer>(k: &ScenarioKind, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_str(k.name())
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ScenarioKind, D::Error> {
            String::deserialize(d)?.parse().map_err(D::Error::custom)
        }
    }
}

fn variants(spec: &StudySpec) -> Result<Vec<Variant>, StudyError> {
    let plain = |m: Method| Variant {
        key: m.name().into(),
        method: m,
        lambda_vis: None,
        scorer: None,
    };
    Ok(match spec.kind {
        StudyKind::Shelf | StudyKind::Tabletop | StudyKind::OccluderSweep => {
            spec.methods.iter().copied().map(plain).collect()
        }
        StudyKind::VisWeightSweep => {
            if spec.weights.is_empty() {
                return Err(StudyError::BadLevels {
                    what: "--weights",
                    message: "no λ_vis given".into(),
                });
            }
            let mut out: Vec<Variant> = Vec::new();
            for &m in &spec.methods {
                for &w in &spec.weights {
                    if !(w.is_finite() && w >= 0.0) {
                        return Err(StudyError::BadLevels {
                            what: "--weights",
                            message: format!("{w} is not a non-negative number"),
                        });
                    }
                    let key = format!("{}:vis={w:?}", m.name());
                    if out.iter().any(|v| v.key == key) {
                        return Err(StudyError::BadLevels {
                            what: "--weights",
                            message: format!("{w} is listed twice"),
                        });
                    }
                    out.push(Variant {
                        key,
                        method: m,
                        lambda_vis: Some(w),
                        scorer: None,
                    });
                }
            }
            out
        }
        StudyKind::Semantic => {
            let mut out = Vec::new();
            for &m in &spec.methods {
                out.push(plain(m));
                for s in &spec.scorers {
                    let key = format!("{}+{}", m.name(), s.name());
                    if out.iter().any(|v: &Variant| v.key == key) {
                        return Err(StudyError::BadScorer(s.name()));
                    }
                    out.push(Variant {
                        key,
                        method: m,
                        lambda_vis: None,
                        scorer: Some(s.clone()),
                    });
                }
            }
            out
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition_the_scenes() {
        assert_eq!(
            "2/4".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 4 }
        );
        for bad in ["0/4", "5/4", "1/0", "2", "a/b", "", "-1/3", "1/2/3"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.to_string().contains("I/N"), "{bad}: {e}");
        }
        let shards: Vec<Shard> = (1..=3).map(|i| Shard { index: i, count: 3 }).collect();
        for scene in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.holds(scene)).count(), 1);
        }
    }

    #[test]
    fn methods_and_scorers_parse_with_clear_errors() {
        assert_eq!(
            parse_methods("uc, MC").unwrap(),
            vec![Method::Uc, Method::Mc]
        );
        assert!(matches!(parse_methods("uc,foo"), Err(StudyError::UnknownMethod(m)) if m == "foo"));
        assert!(matches!(
            parse_methods("uc,uc"),
            Err(StudyError::DuplicateMethod(_))
        ));
        assert!(matches!(parse_methods(" , "), Err(StudyError::NoMethods)));
        assert_eq!(
            parse_scorers("simulated:0.5,openai").unwrap(),
            vec![ScorerSpec::Simulated { accuracy: 0.5 }, ScorerSpec::Openai]
        );
        for bad in ["simulated:1.5", "simulated", "gemini", "simulated:x"] {
            assert!(parse_scorers(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_list::<f64>("w", "0, 2.5").unwrap(), vec![0.0, 2.5]);
        assert!(parse_list::<usize>("l", "5,x").is_err());
    }

    #[test]
    fn scenes_follow_the_protocol_and_are_shared_by_shelf_studies() {
        let shelf = StudyPlan::new(StudySpec::paper(StudyKind::Shelf, 7)).unwrap();
        assert_eq!(shelf.scenes.len(), 50);
        assert_eq!(shelf.trial_count(), 150);
        assert!(shelf.scenes.iter().all(|s| (9..=15).contains(&s.occluders)));
        // Not all the same count: the draw varies.
        assert!(
            shelf
                .scenes
                .iter()
                .any(|s| s.occluders != shelf.scenes[0].occluders)
        );
        let vis = StudyPlan::new(StudySpec::paper(StudyKind::VisWeightSweep, 7)).unwrap();
        assert_eq!(
            vis.scenes, shelf.scenes,
            "Table III reuses the Table I shelves"
        );
        assert_eq!(vis.variants.len(), 5);
        let sweep = StudyPlan::new(StudySpec::paper(StudyKind::OccluderSweep, 7)).unwrap();
        assert_eq!(sweep.scenes.len(), 80);
        assert_eq!(sweep.scenes[20].occluders, 8);
        assert_eq!(sweep.scenes[20].level, 1);
        let semantic = StudyPlan::new(StudySpec::paper(StudyKind::Semantic, 7)).unwrap();
        let keys: Vec<&str> = semantic.variants.iter().map(|v| v.key.as_str()).collect();
        assert_eq!(keys, ["uc", "uc+simulated:0.9", "mc", "mc+simulated:0.9"]);
        // Trial indices are dense and ordered.
        let indices: Vec<usize> = semantic.trials().map(|t| t.index).collect();
        assert_eq!(indices, (0..semantic.trial_count()).collect::<Vec<_>>());
        let other_seed = StudyPlan::new(StudySpec::paper(StudyKind::Shelf, 8)).unwrap();
        assert_ne!(other_seed.scenes[0].seed, shelf.scenes[0].seed);
    }

    #[test]
    fn bad_specs_are_refused() {
        let mut spec = StudySpec::paper(StudyKind::Shelf, 0);
        spec.trials = 0;
        assert!(matches!(StudyPlan::new(spec), Err(StudyError::ZeroTrials)));
        let mut spec = StudySpec::paper(StudyKind::OccluderSweep, 0);
        spec.occluder_levels = vec![5, 40];
        let e = StudyPlan::new(spec).unwrap_err().to_string();
        assert!(e.contains("--levels") && e.contains("40"), "{e}");
        let mut spec = StudySpec::paper(StudyKind::VisWeightSweep, 0);
        spec.weights = vec![-1.0];
        assert!(StudyPlan::new(spec).is_err());
        let mut spec = StudySpec::paper(StudyKind::Shelf, 0);
        spec.overrides = vec!["planner.k".into()];
        assert!(matches!(
            StudyPlan::new(spec),
            Err(StudyError::BadOverride(_))
        ));
    }

    #[test]
    fn variants_override_what_they_vary() {
        let vis = StudyPlan::new(StudySpec::paper(StudyKind::VisWeightSweep, 0)).unwrap();
        let o = vis.variants[1].overrides(&[]);
        let find = |k: &str| o.iter().find(|x| x.key == k).map(|x| x.value.clone());
        assert_eq!(find("planner.method").as_deref(), Some("mc"));
        assert_eq!(find("planner.lambda_vis").as_deref(), Some("0.5"));
        assert_eq!(find("planner.lambda_effort").as_deref(), Some("1.0"));
        assert_eq!(
            vis.variants[1].solve_flags(),
            "--method mc --set planner.lambda_vis=0.5 --set planner.lambda_effort=1.0"
        );
        let sem = StudyPlan::new(StudySpec::paper(StudyKind::Semantic, 0)).unwrap();
        assert_eq!(
            sem.variants[1].solve_flags(),
            "--method uc --semantic simulated:0.9"
        );
    }
}
