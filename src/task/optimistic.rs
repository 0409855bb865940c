//! Optimistic stream instantiation: planning with streams before any stream has run.
//!
//! A stream file describes samplers (`(:stream ...)` with outputs), tests (streams without
//! outputs, `(:predicate ...)`), cost functions (`(:function ...)`) and rules. Instead of
//! calling them, the planner first assumes every stream succeeds: each applicable stream
//! instance yields fresh *placeholder* objects (`#g0`, `#q1`, ...) standing for the values it
//! would produce, and its certified facts are added to the initial state. The ordinary
//! grounder and search then find *skeletons*, plans whose continuous parameters are
//! placeholders; refinement later binds each placeholder by running the stream instance
//! recorded in [`Placeholder`].
//!
//! Growth is bounded two ways. A placeholder's *level* is the depth of its placeholder
//! ancestry: 1 when every input of the instance that made it is a real object, otherwise one
//! more than the deepest placeholder input. An instance with outputs is created only if the
//! deepest level among its inputs is at most [`OptimisticOptions::max_level`]; and at most
//! [`OptimisticOptions::max_instances`] stream instances are created in all. Hitting either
//! bound sets [`OptimisticProblem::truncated`] instead of failing: the skeletons found are
//! still valid, only longer chains of sampled values are missing.
//!
//! Evaluation is semi-naive: each round joins every declaration's domain against the facts,
//! keeping only matches that use at least one fact added in the previous round, so every
//! instance is created exactly once and rounds end when nothing new is certified. Within a
//! round, declarations run in file order and matches in the order of the facts they use, so
//! placeholder names are deterministic.

use hashbrown::{HashMap, HashSet};

use crate::pddl::ast::{
    Atom, Condition, ConditionKind, Domain, FunctionTerm, InitValue, Name, ObjectDecl, Problem,
    StreamFile, Term, TypeRef,
};
use crate::pddl::diagnostic::Diagnostics;
use crate::pddl::source::Span;
use crate::pddl::stream_file::{check_streams_with_problem, cost_uses};
use crate::pddl::types::TypeTable;

/// Bounds and defaults of [`instantiate`].
#[derive(Clone, Debug, PartialEq)]
pub struct OptimisticOptions {
    /// Deepest placeholder level an instance with outputs may take as input (default 2).
    pub max_level: usize,
    /// Most stream instances created in all (default 10,000).
    pub max_instances: usize,
    /// Optimistic value of a stream cost function where the problem gives none (default 1):
    /// a lower bound on what the real stream will compute, so cheaper skeletons come first.
    pub default_cost: f64,
    /// When to give up ([`OptimisticError::TimeLimit`]); checked while domains are joined,
    /// not only between rounds.
    pub deadline: Option<std::time::Instant>,
}

impl Default for OptimisticOptions {
    fn default() -> Self {
        OptimisticOptions {
            max_level: 2,
            max_instances: 10_000,
            default_cost: 1.0,
            deadline: None,
        }
    }
}

/// A placeholder object and the stream instance that will produce its value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Placeholder {
    /// Object name, `#` + the first letter of the output variable + a per-letter counter.
    pub name: String,
    /// The stream that produces it.
    pub stream: String,
    /// The instance's input objects (real objects or other placeholders), in `:inputs` order.
    pub inputs: Vec<String>,
    /// Which of the stream's `:outputs` it is.
    pub output_index: usize,
    /// Depth of its placeholder ancestry (1 when all inputs are real objects).
    pub level: usize,
}

/// A stream instance as [`InstanceAnswers`] is asked about it.
#[derive(Clone, Copy, Debug)]
pub struct InstanceQuery<'q> {
    /// The stream (or test predicate) name.
    pub stream: &'q str,
    /// Its input objects: problem objects or placeholders, in `:inputs` order.
    pub inputs: &'q [String],
    /// The instance's identity whatever the placeholders are called: the stream applied to
    /// its inputs, each placeholder spelled out as the instance that makes it
    /// (`inverse-kinematics(a,sample-grasp(a)#0)`). Blocking keys on it.
    pub key: &'q str,
}

/// How instantiation answers the stream instances it creates.
///
/// Optimistic instantiation ([`Optimistic`]) assumes every instance succeeds and names its
/// outputs with fresh placeholders. The same saturation run with other answers certifies the
/// facts of a *bound* problem: samplers answer with the objects a refinement bound, tests are
/// evaluated on real values (see `tamp::bound_problem`).
pub trait InstanceAnswers {
    /// The outputs of `instance`, a stream with outputs: `None` makes one tuple of fresh
    /// placeholders (the optimistic answer); `Some(tuples)` names the outputs, one name per
    /// `:outputs` variable in each tuple (no tuple: the instance produced nothing).
    fn outputs(&mut self, instance: &InstanceQuery<'_>) -> Option<Vec<Vec<String>>>;

    /// Whether `instance`, a stream without outputs or a test predicate, holds.
    fn holds(&mut self, instance: &InstanceQuery<'_>) -> bool;

    /// Whether test predicates (`:predicate`) are evaluated through [`InstanceAnswers::holds`]
    /// wherever they match. When false (the optimistic reading) a predicate used only
    /// positively is assumed true and one used negatively is assumed false.
    fn evaluates_predicates(&self) -> bool {
        false
    }
}

/// The optimistic answers: every instance succeeds, except those whose
/// [`InstanceQuery::key`] is in `blocked` (instances that failed on real values).
#[derive(Clone, Copy, Debug)]
pub struct Optimistic<'b> {
    /// Keys of instances that produce nothing and of tests that fail.
    pub blocked: &'b HashSet<String>,
}

impl InstanceAnswers for Optimistic<'_> {
    fn outputs(&mut self, instance: &InstanceQuery<'_>) -> Option<Vec<Vec<String>>> {
        self.blocked.contains(instance.key).then(Vec::new)
    }

    fn holds(&mut self, instance: &InstanceQuery<'_>) -> bool {
        !self.blocked.contains(instance.key)
    }
}

/// A test instance that was answered true, with the facts it certified.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TestInstance {
    /// The stream (or test predicate).
    pub stream: String,
    /// Its inputs.
    pub inputs: Vec<String>,
    /// Its key ([`InstanceQuery::key`]).
    pub key: String,
    /// The facts it certified, as `(predicate, args)`.
    pub certified: Vec<(String, Vec<String>)>,
}

/// A problem augmented with placeholder objects and optimistically certified facts.
#[derive(Clone, Debug)]
pub struct OptimisticProblem {
    /// The original problem plus placeholder objects, optimistic facts and cost values.
    pub problem: Problem,
    /// Every placeholder, in creation order.
    pub placeholders: Vec<Placeholder>,
    /// Number of stream instances created (samplers and tests).
    pub instances: usize,
    /// True when a bound of [`OptimisticOptions`] stopped the growth.
    pub truncated: bool,
    /// Instances created per relevant stream, in file order (streams that never fired
    /// have 0).
    pub stream_instances: Vec<(String, usize)>,
    /// Streams not instantiated because no action, goal, derived predicate or relevant
    /// stream uses what they certify (e.g. a motion planner the runner calls directly).
    pub irrelevant_streams: Vec<String>,
    /// Every test instance answered true, in creation order.
    pub tests: Vec<TestInstance>,
    /// The key ([`InstanceQuery::key`]) of the instance making each placeholder, same order
    /// as `placeholders`.
    pub placeholder_keys: Vec<String>,
}

impl OptimisticProblem {
    /// The placeholder called `name`, if it is one.
    pub fn placeholder(&self, name: &str) -> Option<&Placeholder> {
        self.placeholders.iter().find(|p| p.name == name)
    }
}

/// Why optimistic instantiation could not start.
#[derive(Debug, thiserror::Error)]
pub enum OptimisticError {
    /// The stream file does not fit the domain and problem (see the diagnostics).
    #[error("the stream file does not fit the domain and problem:\n{0}")]
    Streams(Diagnostics),
    /// [`OptimisticOptions::deadline`] passed.
    #[error(
        "the time limit was reached during optimistic stream instantiation, after {instances} stream instances"
    )]
    TimeLimit {
        /// Stream instances created by then.
        instances: usize,
    },
    /// An option is out of range.
    #[error("invalid optimistic option `{key}`: {reason}")]
    InvalidOption {
        /// The option's name.
        key: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
}

/// Streams of `optimistic` that produced no instance: their domain never matched, which
/// usually means a missing static fact in the problem.
pub fn idle_streams(optimistic: &OptimisticProblem) -> Vec<String> {
    optimistic
        .stream_instances
        .iter()
        .filter(|(_, n)| *n == 0)
        .map(|(s, _)| s.clone())
        .collect()
}

/// Builds the optimistic problem of `problem` under `streams` (see the module docs).
///
/// The stream file is first checked against the domain and problem
/// ([`check_streams_with_problem`]); its errors are returned as [`OptimisticError::Streams`].
pub fn instantiate(
    domain: &Domain,
    problem: &Problem,
    streams: &StreamFile,
    opts: &OptimisticOptions,
) -> Result<OptimisticProblem, OptimisticError> {
    instantiate_with(
        domain,
        problem,
        streams,
        opts,
        &mut Optimistic {
            blocked: &HashSet::new(),
        },
    )
}

/// [`instantiate`] with every instance answered by `answers`: [`Optimistic`] with blocked
/// instances, or the bound values of a refinement.
pub fn instantiate_with(
    domain: &Domain,
    problem: &Problem,
    streams: &StreamFile,
    opts: &OptimisticOptions,
    answers: &mut dyn InstanceAnswers,
) -> Result<OptimisticProblem, OptimisticError> {
    if !opts.default_cost.is_finite() || opts.default_cost < 0.0 {
        return Err(OptimisticError::InvalidOption {
            key: "default_cost",
            reason: format!("{} is not a finite non-negative cost", opts.default_cost),
        });
    }
    check_streams_with_problem(domain, Some(problem), streams).map_err(OptimisticError::Streams)?;
    let mut run = Run::new(
        domain,
        problem,
        streams,
        opts,
        answers.evaluates_predicates(),
    );
    run.saturate(answers);
    if run.limit.cut == Some(MatchCut::Time) {
        return Err(OptimisticError::TimeLimit {
            instances: run.instances,
        });
    }
    Ok(run.finish())
}

/// A predicate or object number.
type Id = u32;

/// A compiled domain atom: predicate and, per argument, a variable slot or a fixed object.
struct Pattern {
    predicate: Id,
    args: Vec<Arg>,
}

#[derive(Clone, Copy)]
enum Arg {
    Slot(usize),
    Object(Id),
}

/// Why a join stopped before it had found every match.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MatchCut {
    /// It found as many matches as one join may keep.
    Cap,
    /// The deadline passed.
    Time,
}

/// Bounds every join checks as it works: the matches one join may keep (a bounded amount of
/// work and memory past the instance limit, which only the matches' instances count) and
/// the deadline.
struct MatchLimit {
    cap: usize,
    deadline: Option<std::time::Instant>,
    steps: usize,
    cut: Option<MatchCut>,
}

/// Join steps between two looks at the clock.
const CLOCK_EVERY: usize = 1 << 14;

impl MatchLimit {
    /// Counts one join step with `found` matches kept; false when the join must stop.
    fn step(&mut self, found: usize) -> bool {
        if self.cut.is_some() {
            return false;
        }
        self.steps += 1;
        if found >= self.cap {
            self.cut = Some(MatchCut::Cap);
        } else if self.steps % CLOCK_EVERY == 0
            && self
                .deadline
                .is_some_and(|d| std::time::Instant::now() >= d)
        {
            self.cut = Some(MatchCut::Time);
        }
        self.cut.is_none()
    }

    /// Ends one join: a cap applies per join; a passed deadline ends them all.
    fn end_join(&mut self) -> Option<MatchCut> {
        let cut = self.cut;
        if cut == Some(MatchCut::Cap) {
            self.cut = None;
        }
        cut
    }
}

/// Names to numbers, in first-seen order.
#[derive(Default)]
struct Interner {
    names: Vec<String>,
    index: HashMap<String, Id>,
}

impl Interner {
    fn intern(&mut self, name: &str) -> Id {
        if let Some(&id) = self.index.get(name) {
            return id;
        }
        let id = self.names.len() as Id;
        self.names.push(name.to_string());
        self.index.insert(name.to_string(), id);
        id
    }

    fn name(&self, id: Id) -> &str {
        self.names.get(id as usize).map_or("", String::as_str)
    }
}

/// The growing set of ground facts, in insertion order.
#[derive(Default)]
struct Facts {
    list: Vec<(Id, Box<[Id]>)>,
    set: HashSet<(Id, Box<[Id]>)>,
    /// For each predicate, its facts' positions in `list`, ascending.
    by_predicate: HashMap<Id, Vec<usize>>,
}

impl Facts {
    fn insert(&mut self, predicate: Id, args: Box<[Id]>) -> bool {
        if !self.set.insert((predicate, args.clone())) {
            return false;
        }
        self.by_predicate
            .entry(predicate)
            .or_default()
            .push(self.list.len());
        self.list.push((predicate, args));
        true
    }

    /// Every binding of `slots` variables under which all `patterns` are facts, using at
    /// least one fact at a position in `fresh` (and only facts before `fresh.end`), sorted by
    /// the positions of the facts used.
    fn new_matches(
        &self,
        patterns: &[Pattern],
        slots: usize,
        fresh: std::ops::Range<usize>,
        first_round: bool,
        limit: &mut MatchLimit,
    ) -> Vec<Vec<Id>> {
        if patterns.is_empty() {
            // A declaration without domain applies once, in the first round.
            return if first_round {
                vec![Vec::new()]
            } else {
                Vec::new()
            };
        }
        let mut found: Vec<(Vec<usize>, Vec<Id>)> = Vec::new();
        // Semi-naive: pattern `k` takes a fresh fact, earlier ones old facts, later ones any.
        for k in 0..patterns.len() {
            let ranges: Vec<std::ops::Range<usize>> = (0..patterns.len())
                .map(|i| match i.cmp(&k) {
                    std::cmp::Ordering::Less => 0..fresh.start,
                    std::cmp::Ordering::Equal => fresh.clone(),
                    std::cmp::Ordering::Greater => 0..fresh.end,
                })
                .collect();
            self.join(patterns, slots, &ranges, &mut found, limit);
            if limit.cut.is_some() {
                break;
            }
        }
        found.sort();
        found.into_iter().map(|(_, binding)| binding).collect()
    }

    /// Depth-first join with an explicit stack (domains can be long).
    fn join(
        &self,
        patterns: &[Pattern],
        slots: usize,
        ranges: &[std::ops::Range<usize>],
        found: &mut Vec<(Vec<usize>, Vec<Id>)>,
        limit: &mut MatchLimit,
    ) {
        let empty: Vec<usize> = Vec::new();
        let candidates: Vec<&[usize]> = patterns
            .iter()
            .zip(ranges)
            .map(|(p, r)| {
                let all = self.by_predicate.get(&p.predicate).unwrap_or(&empty);
                let lo = all.partition_point(|&i| i < r.start);
                let hi = all.partition_point(|&i| i < r.end);
                all.get(lo..hi).unwrap_or(&[])
            })
            .collect();
        if candidates.iter().any(|c| c.is_empty()) {
            return;
        }
        let mut binding: Vec<Option<Id>> = vec![None; slots];
        // Per depth: next candidate to try, slots bound at that depth, fact used.
        let mut cursor = vec![0usize; patterns.len()];
        let mut bound_here: Vec<Vec<usize>> = vec![Vec::new(); patterns.len()];
        let mut used = vec![0usize; patterns.len()];
        let mut depth = 0usize;
        loop {
            if !limit.step(found.len()) {
                return;
            }
            for &s in &bound_here[depth] {
                binding[s] = None;
            }
            bound_here[depth].clear();
            let mut advanced = false;
            while let Some(&fact) = candidates[depth].get(cursor[depth]) {
                cursor[depth] += 1;
                if let Some(newly) = self.unify(&patterns[depth], fact, &mut binding) {
                    bound_here[depth] = newly;
                    used[depth] = fact;
                    advanced = true;
                    break;
                }
            }
            if advanced {
                if depth + 1 == patterns.len() {
                    if let Some(b) = binding.iter().copied().collect::<Option<Vec<Id>>>() {
                        found.push((used.clone(), b));
                    }
                    continue; // try the next candidate at the same depth
                }
                depth += 1;
                cursor[depth] = 0;
                continue;
            }
            if depth == 0 {
                return;
            }
            depth -= 1;
        }
    }

    /// Binds the slots of `pattern` to fact `fact`; returns the slots it bound, or `None`
    /// (leaving `binding` unchanged) when the fact does not fit.
    fn unify(
        &self,
        pattern: &Pattern,
        fact: usize,
        binding: &mut [Option<Id>],
    ) -> Option<Vec<usize>> {
        let (_, args) = self.list.get(fact)?;
        if args.len() != pattern.args.len() {
            return None;
        }
        let mut newly = Vec::new();
        for (arg, &value) in pattern.args.iter().zip(args.iter()) {
            let ok = match *arg {
                Arg::Object(o) => o == value,
                Arg::Slot(s) => match binding.get(s).copied().flatten() {
                    Some(v) => v == value,
                    None => {
                        if let Some(b) = binding.get_mut(s) {
                            *b = Some(value);
                            newly.push(s);
                        }
                        true
                    }
                },
            };
            if !ok {
                for &s in &newly {
                    binding[s] = None;
                }
                return None;
            }
        }
        Some(newly)
    }
}

/// A compiled stream: domain and certified patterns over slots `inputs ++ outputs`.
struct CompiledStream {
    name: String,
    /// False when nothing the planner can use depends on its certified facts.
    relevant: bool,
    inputs: usize,
    outputs: Vec<OutputSpec>,
    domain: Vec<Pattern>,
    certified: Vec<Pattern>,
}

/// What a placeholder for one output is called and typed.
struct OutputSpec {
    letter: char,
    ty: TypeRef,
}

/// A compiled rule, test predicate or cost function: domain over slots, then a consequence.
struct CompiledRule {
    slots: usize,
    domain: Vec<Pattern>,
    certified: Vec<Pattern>,
    /// For a test predicate, its name: the answers decide whether it holds.
    test: Option<String>,
}

struct CompiledFunction {
    name: String,
    slots: usize,
    domain: Vec<Pattern>,
}

/// The state of one instantiation.
struct Run<'a> {
    problem: &'a Problem,
    opts: &'a OptimisticOptions,
    predicates: Interner,
    objects: Interner,
    /// Placeholder level per object (0 for real objects).
    levels: Vec<usize>,
    facts: Facts,
    /// Facts of the problem's own `:init` (not re-added to the output).
    init_facts: usize,
    streams: Vec<CompiledStream>,
    rules: Vec<CompiledRule>,
    functions: Vec<CompiledFunction>,
    counters: HashMap<char, usize>,
    placeholders: Vec<Placeholder>,
    placeholder_types: Vec<TypeRef>,
    per_stream: Vec<usize>,
    instances: usize,
    truncated: bool,
    valued: HashSet<(String, Vec<String>)>,
    values: Vec<InitValue>,
    /// Per object id: its name for a problem object, its instance key for a placeholder.
    canonical: Vec<String>,
    placeholder_keys: Vec<String>,
    tests: Vec<TestInstance>,
    evaluate_predicates: bool,
    limit: MatchLimit,
}

impl<'a> Run<'a> {
    fn new(
        domain: &'a Domain,
        problem: &'a Problem,
        streams: &'a StreamFile,
        opts: &'a OptimisticOptions,
        evaluate_predicates: bool,
    ) -> Run<'a> {
        let mut run = Run {
            limit: MatchLimit {
                // Four times the instance limit: room for blocked instances and tests that
                // fail, a bounded join past the limit.
                cap: opts.max_instances.saturating_mul(4).max(1),
                deadline: opts.deadline,
                steps: 0,
                cut: None,
            },
            canonical: Vec::new(),
            placeholder_keys: Vec::new(),
            tests: Vec::new(),
            evaluate_predicates,
            problem,
            opts,
            predicates: Interner::default(),
            objects: Interner::default(),
            levels: Vec::new(),
            facts: Facts::default(),
            init_facts: 0,
            streams: Vec::new(),
            rules: Vec::new(),
            functions: Vec::new(),
            counters: HashMap::new(),
            placeholders: Vec::new(),
            placeholder_types: Vec::new(),
            per_stream: vec![0; streams.streams.len()],
            instances: 0,
            truncated: false,
            valued: problem
                .init_values
                .iter()
                .map(|v| {
                    (
                        v.function.name.text.clone(),
                        v.function
                            .args
                            .iter()
                            .map(|t| t.name().text.clone())
                            .collect(),
                    )
                })
                .collect(),
            values: Vec::new(),
        };
        for o in domain.constants.iter().chain(&problem.objects) {
            run.object(o.name.as_str());
        }
        for atom in &problem.init {
            let p = run.predicates.intern(atom.predicate.as_str());
            let args: Box<[Id]> = atom
                .args
                .iter()
                .map(|t| run.object(t.name().as_str()))
                .collect();
            run.facts.insert(p, args);
        }
        run.init_facts = run.facts.list.len();
        run.compile(domain, problem, streams);
        run
    }

    fn object(&mut self, name: &str) -> Id {
        let id = self.objects.intern(name);
        if self.levels.len() <= id as usize {
            self.levels.resize(id as usize + 1, 0);
        }
        while self.canonical.len() <= id as usize {
            let next = self.objects.name(self.canonical.len() as Id).to_string();
            self.canonical.push(next);
        }
        id
    }

    /// The key of `stream` applied to `inputs` ([`InstanceQuery::key`]).
    fn instance_key(&self, stream: &str, inputs: &[Id]) -> String {
        let mut key = format!("{stream}(");
        for (i, &o) in inputs.iter().enumerate() {
            if i > 0 {
                key.push(',');
            }
            key.push_str(self.canonical.get(o as usize).map_or("", String::as_str));
        }
        key.push(')');
        key
    }

    fn pattern(&mut self, atom: &Atom, slots: &[&str]) -> Pattern {
        let predicate = self.predicates.intern(atom.predicate.as_str());
        let args = atom
            .args
            .iter()
            .map(|t| match t {
                Term::Variable(v) => match slots.iter().position(|s| *s == v.as_str()) {
                    Some(i) => Arg::Slot(i),
                    // Lowering rejects unbound variables; an unknown one matches nothing.
                    None => Arg::Object(Id::MAX),
                },
                Term::Constant(c) => Arg::Object(self.object(c.as_str())),
            })
            .collect();
        Pattern { predicate, args }
    }

    fn patterns(&mut self, atoms: &[Atom], slots: &[&str]) -> Vec<Pattern> {
        atoms.iter().map(|a| self.pattern(a, slots)).collect()
    }

    fn compile(&mut self, domain: &Domain, problem: &Problem, streams: &StreamFile) {
        let types = TypeTable::new(domain);
        let relevant = relevant_streams(domain, problem, streams);
        for s in &streams.streams {
            let slots: Vec<&str> = s
                .inputs
                .iter()
                .chain(&s.outputs)
                .map(Name::as_str)
                .collect();
            let outputs = s
                .outputs
                .iter()
                .map(|o| OutputSpec {
                    letter: placeholder_letter(o.as_str()),
                    ty: output_type(domain, &types, &s.certified, o.as_str()),
                })
                .collect();
            let compiled = CompiledStream {
                name: s.name.text.clone(),
                relevant: relevant.contains(s.name.as_str()),
                inputs: s.inputs.len(),
                outputs,
                domain: self.patterns(&s.domain, &slots),
                certified: self.patterns(&s.certified, &slots),
            };
            self.streams.push(compiled);
        }
        for r in &streams.rules {
            let slots: Vec<&str> = r.inputs.iter().map(Name::as_str).collect();
            let compiled = CompiledRule {
                slots: slots.len(),
                domain: self.patterns(&r.domain, &slots),
                certified: self.patterns(&r.certified, &slots),
                test: None,
            };
            self.rules.push(compiled);
        }
        let positive = optimistically_true(domain, problem);
        for p in &streams.predicates {
            // A test used negatively (e.g. a collision through `(not (Unsafe ?t))`) is
            // optimistically false: adding nothing is the optimistic assumption.
            if !self.evaluate_predicates && !positive.contains(p.head.predicate.as_str()) {
                continue;
            }
            let slots: Vec<&str> = p.head.args.iter().map(|t| t.name().as_str()).collect();
            let compiled = CompiledRule {
                slots: slots.len(),
                domain: self.patterns(&p.domain, &slots),
                certified: vec![self.pattern(&p.head, &slots)],
                test: Some(p.head.predicate.text.clone()),
            };
            self.rules.push(compiled);
        }
        // Only functions some action uses get values: the grounder rejects values of
        // functions the domain never mentions.
        let used: HashSet<&str> = cost_uses(domain)
            .iter()
            .map(|(_, f)| f.name.as_str())
            .collect();
        for f in &streams.functions {
            if !used.contains(f.head.name.as_str()) {
                continue;
            }
            let slots: Vec<&str> = f.head.args.iter().map(|t| t.name().as_str()).collect();
            let compiled = CompiledFunction {
                name: f.head.name.text.clone(),
                slots: slots.len(),
                domain: self.patterns(&f.domain, &slots),
            };
            self.functions.push(compiled);
        }
    }

    fn saturate(&mut self, answers: &mut dyn InstanceAnswers) {
        let mut fresh = 0..self.facts.list.len();
        let mut first = true;
        loop {
            for i in 0..self.streams.len() {
                self.fire_stream(i, fresh.clone(), first, answers);
                if self.limit.cut == Some(MatchCut::Time) {
                    return;
                }
            }
            for i in 0..self.rules.len() {
                let rule = &self.rules[i];
                let matches = self.facts.new_matches(
                    &rule.domain,
                    rule.slots,
                    fresh.clone(),
                    first,
                    &mut self.limit,
                );
                if !self.joined() {
                    return;
                }
                for binding in matches {
                    self.certify_rule(i, &binding, answers);
                }
            }
            for i in 0..self.functions.len() {
                let f = &self.functions[i];
                let matches = self.facts.new_matches(
                    &f.domain,
                    f.slots,
                    fresh.clone(),
                    first,
                    &mut self.limit,
                );
                if !self.joined() {
                    return;
                }
                for binding in matches {
                    self.value(i, &binding);
                }
            }
            let next = fresh.end..self.facts.list.len();
            if next.is_empty() {
                break;
            }
            fresh = next;
            first = false;
        }
    }

    /// After a join: a cap marks the result truncated (its matches are kept); false when
    /// the deadline passed and instantiation must stop.
    fn joined(&mut self) -> bool {
        match self.limit.end_join() {
            Some(MatchCut::Time) => {
                self.limit.cut = Some(MatchCut::Time);
                false
            }
            Some(MatchCut::Cap) => {
                self.truncated = true;
                true
            }
            None => true,
        }
    }

    fn fire_stream(
        &mut self,
        index: usize,
        fresh: std::ops::Range<usize>,
        first: bool,
        answers: &mut dyn InstanceAnswers,
    ) {
        let Some(stream) = self.streams.get(index).filter(|s| s.relevant) else {
            return;
        };
        let matches =
            self.facts
                .new_matches(&stream.domain, stream.inputs, fresh, first, &mut self.limit);
        if !self.joined() {
            return;
        }
        for inputs in matches {
            let stream = &self.streams[index];
            let level_in = inputs
                .iter()
                .map(|&o| self.levels.get(o as usize).copied().unwrap_or(0))
                .max()
                .unwrap_or(0);
            if !stream.outputs.is_empty() && level_in > self.opts.max_level {
                self.truncated = true;
                continue;
            }
            if self.instances >= self.opts.max_instances {
                self.truncated = true;
                return;
            }
            let stream_name = stream.name.clone();
            let input_names: Vec<String> = inputs
                .iter()
                .map(|&o| self.objects.name(o).to_string())
                .collect();
            let key = self.instance_key(&stream_name, &inputs);
            let query = InstanceQuery {
                stream: &stream_name,
                inputs: &input_names,
                key: &key,
            };
            let outputs: Vec<(char, TypeRef)> = stream
                .outputs
                .iter()
                .map(|o| (o.letter, o.ty.clone()))
                .collect();
            if outputs.is_empty() {
                if !answers.holds(&query) {
                    continue;
                }
                self.count_instance(index);
                let certified = self.certify(index, &inputs);
                self.tests.push(TestInstance {
                    stream: stream_name,
                    inputs: input_names,
                    key,
                    certified,
                });
                continue;
            }
            let tuples: Vec<Vec<String>> = match answers.outputs(&query) {
                Some(tuples) => tuples
                    .into_iter()
                    .filter(|t| t.len() == outputs.len())
                    .collect(),
                None => {
                    let names = outputs.iter().map(|(l, _)| self.fresh_name(*l)).collect();
                    vec![names]
                }
            };
            if tuples.is_empty() {
                continue;
            }
            self.count_instance(index);
            for tuple in tuples {
                let mut slots = inputs.clone();
                for (output_index, (name, (_, ty))) in tuple.iter().zip(&outputs).enumerate() {
                    let known = self.objects.index.contains_key(name.as_str());
                    let id = self.object(name);
                    if !known {
                        if let Some(l) = self.levels.get_mut(id as usize) {
                            *l = level_in + 1;
                        }
                        if let Some(c) = self.canonical.get_mut(id as usize) {
                            *c = format!("{key}#{output_index}");
                        }
                        self.placeholders.push(Placeholder {
                            name: name.clone(),
                            stream: stream_name.clone(),
                            inputs: input_names.clone(),
                            output_index,
                            level: level_in + 1,
                        });
                        self.placeholder_keys.push(key.clone());
                        self.placeholder_types.push(ty.clone());
                    }
                    slots.push(id);
                }
                self.certify(index, &slots);
            }
        }
    }

    fn count_instance(&mut self, index: usize) {
        self.instances += 1;
        if let Some(n) = self.per_stream.get_mut(index) {
            *n += 1;
        }
    }

    /// Adds the certified facts of stream `index` under `slots`; returns them as names.
    fn certify(&mut self, index: usize, slots: &[Id]) -> Vec<(String, Vec<String>)> {
        let certified: Vec<(Id, Box<[Id]>)> = self.streams[index]
            .certified
            .iter()
            .filter_map(|p| ground(p, slots))
            .collect();
        let named = certified
            .iter()
            .map(|(p, args)| {
                (
                    self.predicates.name(*p).to_string(),
                    args.iter()
                        .map(|&o| self.objects.name(o).to_string())
                        .collect(),
                )
            })
            .collect();
        for (p, args) in certified {
            self.facts.insert(p, args);
        }
        named
    }

    fn certify_rule(&mut self, index: usize, binding: &[Id], answers: &mut dyn InstanceAnswers) {
        let Some(rule) = self.rules.get(index) else {
            return;
        };
        if let Some(name) = &rule.test {
            let name = name.clone();
            let inputs: Vec<String> = binding
                .iter()
                .map(|&o| self.objects.name(o).to_string())
                .collect();
            let key = self.instance_key(&name, binding);
            let query = InstanceQuery {
                stream: &name,
                inputs: &inputs,
                key: &key,
            };
            if !answers.holds(&query) {
                return;
            }
        }
        let Some(rule) = self.rules.get(index) else {
            return;
        };
        let certified: Vec<(Id, Box<[Id]>)> = rule
            .certified
            .iter()
            .filter_map(|p| ground(p, binding))
            .collect();
        for (p, args) in certified {
            self.facts.insert(p, args);
        }
    }

    /// An optimistic value for one cost-function application, unless one is known.
    fn value(&mut self, index: usize, binding: &[Id]) {
        let Some(f) = self.functions.get(index) else {
            return;
        };
        let args: Vec<String> = binding
            .iter()
            .map(|&o| self.objects.name(o).to_string())
            .collect();
        let key = (f.name.clone(), args);
        if self.valued.contains(&key) {
            return;
        }
        let function = FunctionTerm {
            name: Name::new(key.0.clone(), Span::default()),
            args: key
                .1
                .iter()
                .map(|a| Term::Constant(Name::new(a.clone(), Span::default())))
                .collect(),
            span: Span::default(),
        };
        self.values.push(InitValue {
            function,
            value: self.opts.default_cost,
            span: Span::default(),
        });
        self.valued.insert(key);
    }

    /// `#<letter><n>` with the smallest per-letter `n` not naming an existing object.
    fn fresh_name(&mut self, letter: char) -> String {
        let counter = self.counters.entry(letter).or_insert(0);
        loop {
            let name = format!("#{letter}{counter}");
            *counter += 1;
            if !self.objects.index.contains_key(&name) {
                return name;
            }
        }
    }

    fn finish(self) -> OptimisticProblem {
        let mut problem = self.problem.clone();
        for (p, ty) in self.placeholders.iter().zip(&self.placeholder_types) {
            problem.objects.push(ObjectDecl {
                name: Name::new(p.name.clone(), Span::default()),
                ty: ty.clone(),
            });
        }
        for (predicate, args) in self.facts.list.iter().skip(self.init_facts) {
            problem.init.push(Atom {
                predicate: Name::new(self.predicates.name(*predicate), Span::default()),
                args: args
                    .iter()
                    .map(|&o| Term::Constant(Name::new(self.objects.name(o), Span::default())))
                    .collect(),
                span: Span::default(),
            });
        }
        problem.init_values.extend(self.values);
        OptimisticProblem {
            problem,
            placeholders: self.placeholders,
            instances: self.instances,
            truncated: self.truncated,
            stream_instances: self
                .streams
                .iter()
                .zip(self.per_stream)
                .filter(|(s, _)| s.relevant)
                .map(|(s, n)| (s.name.clone(), n))
                .collect(),
            irrelevant_streams: self
                .streams
                .iter()
                .filter(|s| !s.relevant)
                .map(|s| s.name.clone())
                .collect(),
            tests: self.tests,
            placeholder_keys: self.placeholder_keys,
        }
    }
}

/// The ground fact of `pattern` under `slots` (`None` if a slot is unbound).
fn ground(pattern: &Pattern, slots: &[Id]) -> Option<(Id, Box<[Id]>)> {
    let args = pattern
        .args
        .iter()
        .map(|a| match *a {
            Arg::Object(o) => Some(o),
            Arg::Slot(s) => slots.get(s).copied(),
        })
        .collect::<Option<Box<[Id]>>>()?;
    Some((pattern.predicate, args))
}

/// `?grasp` → `g`; anything but an ASCII letter or digit → `x`.
fn placeholder_letter(var: &str) -> char {
    var.trim_start_matches('?')
        .chars()
        .next()
        .filter(char::is_ascii_alphanumeric)
        .map_or('x', |c| c.to_ascii_lowercase())
}

/// The type a placeholder for `output` must have so that every certified fact about it is
/// well typed: the most specific types the predicates' parameters demand (an `either` when
/// they demand several unrelated ones), `object` when the domain is untyped.
fn output_type(domain: &Domain, types: &TypeTable, certified: &[Atom], output: &str) -> TypeRef {
    let mut wanted: Vec<Name> = Vec::new();
    for atom in certified {
        let Some(decl) = domain
            .predicates
            .iter()
            .find(|p| p.name.text == atom.predicate.text)
        else {
            continue;
        };
        for (arg, param) in atom.args.iter().zip(&decl.params) {
            let Term::Variable(v) = arg else { continue };
            if v.as_str() != output {
                continue;
            }
            let names: Vec<&Name> = match &param.ty {
                TypeRef::Object => Vec::new(),
                TypeRef::Named(n) => vec![n],
                // An `either` parameter is satisfied by its first member.
                TypeRef::Either(ns) => ns.first().into_iter().collect(),
            };
            for n in names {
                if !wanted.iter().any(|w| w.text == n.text) {
                    wanted.push(Name::new(n.text.clone(), Span::default()));
                }
            }
        }
    }
    // Keep only the most specific: drop a type another wanted type is a subtype of.
    let specific: Vec<Name> = wanted
        .iter()
        .filter(|t| {
            !wanted
                .iter()
                .any(|u| u.text != t.text && types.is_subtype(&u.text, &t.text))
        })
        .cloned()
        .collect();
    match specific.len() {
        0 => TypeRef::Object,
        1 => specific
            .into_iter()
            .next()
            .map_or(TypeRef::Object, TypeRef::Named),
        _ => TypeRef::Either(specific),
    }
}

/// Predicates that the domain (and goal) only ever use positively, following derived
/// predicates: a test predicate inside the body of a derived predicate that is used negated
/// counts as used negatively.
/// Streams whose certified facts can matter to a plan: a predicate matters when a goal,
/// precondition, effect condition or derived body mentions it, or when it is in the domain of
/// a cost function some action uses or of a stream (or rule) that matters, to a fixpoint.
fn relevant_streams(domain: &Domain, problem: &Problem, streams: &StreamFile) -> HashSet<String> {
    let mut needed: HashSet<String> = predicate_polarity(domain, problem).into_keys().collect();
    let used: HashSet<&str> = cost_uses(domain)
        .iter()
        .map(|(_, f)| f.name.as_str())
        .collect();
    for f in streams
        .functions
        .iter()
        .filter(|f| used.contains(f.head.name.as_str()))
    {
        needed.extend(f.domain.iter().map(|a| a.predicate.text.clone()));
    }
    for p in &streams.predicates {
        if needed.contains(p.head.predicate.as_str()) {
            needed.extend(p.domain.iter().map(|a| a.predicate.text.clone()));
        }
    }
    let producers: Vec<(Option<&str>, &[Atom], &[Atom])> = streams
        .streams
        .iter()
        .map(|s| (Some(s.name.as_str()), &s.certified[..], &s.domain[..]))
        .chain(
            streams
                .rules
                .iter()
                .map(|r| (None, &r.certified[..], &r.domain[..])),
        )
        .collect();
    let mut relevant = HashSet::new();
    let mut done = vec![false; producers.len()];
    loop {
        let mut changed = false;
        for (i, (name, certified, inputs)) in producers.iter().enumerate() {
            if done[i]
                || !certified
                    .iter()
                    .any(|a| needed.contains(a.predicate.as_str()))
            {
                continue;
            }
            done[i] = true;
            changed = true;
            if let Some(n) = name {
                relevant.insert(n.to_string());
            }
            needed.extend(inputs.iter().map(|a| a.predicate.text.clone()));
        }
        if !changed {
            return relevant;
        }
    }
}

fn optimistically_true(domain: &Domain, problem: &Problem) -> HashSet<String> {
    predicate_polarity(domain, problem)
        .into_iter()
        .filter(|(_, (pos, neg))| *pos && !*neg)
        .map(|(p, _)| p)
        .collect()
}

/// Whether each predicate a goal, precondition, effect condition or derived body mentions is
/// used positively, negatively, or both.
fn predicate_polarity(domain: &Domain, problem: &Problem) -> HashMap<String, (bool, bool)> {
    // (positive, negative) uses of each predicate.
    let mut polarity: HashMap<String, (bool, bool)> = HashMap::new();
    let mut direct: Vec<(&Condition, bool)> = vec![(&problem.goal, true)];
    for action in &domain.actions {
        direct.push((&action.precondition, true));
        let mut effects = vec![&action.effect];
        while let Some(e) = effects.pop() {
            use crate::pddl::ast::EffectKind;
            match &e.kind {
                EffectKind::And(parts) => effects.extend(parts),
                EffectKind::Forall(_, inner) => effects.push(inner),
                EffectKind::When(c, inner) => {
                    direct.push((c, true));
                    effects.push(inner);
                }
                _ => {}
            }
        }
    }
    for (c, sign) in direct {
        for (p, s) in atom_uses(c, sign) {
            mark(&mut polarity, p, s);
        }
    }
    // Propagate through derived bodies to a fixpoint (finite lattice, so it terminates).
    let bodies: Vec<(&str, Vec<(&str, bool)>)> = domain
        .derived
        .iter()
        .map(|d| (d.predicate.as_str(), atom_uses(&d.body, true)))
        .collect();
    loop {
        let mut changed = false;
        for (head, uses) in &bodies {
            let (pos, neg) = polarity.get(*head).copied().unwrap_or((false, false));
            for &(p, s) in uses {
                if pos {
                    changed |= mark(&mut polarity, p, s);
                }
                if neg {
                    changed |= mark(&mut polarity, p, !s);
                }
            }
        }
        if !changed {
            break;
        }
    }
    polarity
}

/// Records a use; true if it was new.
fn mark(polarity: &mut HashMap<String, (bool, bool)>, predicate: &str, positive: bool) -> bool {
    let entry = polarity
        .entry(predicate.to_string())
        .or_insert((false, false));
    let slot = if positive { &mut entry.0 } else { &mut entry.1 };
    let new = !*slot;
    *slot = true;
    new
}

/// The atoms of `condition` with their polarity (`sign` for the whole condition).
fn atom_uses(condition: &Condition, sign: bool) -> Vec<(&str, bool)> {
    let mut out = Vec::new();
    let mut stack = vec![(condition, sign)];
    while let Some((c, s)) = stack.pop() {
        match &c.kind {
            ConditionKind::True | ConditionKind::Equal(..) => {}
            ConditionKind::Atom(a) => out.push((a.predicate.as_str(), s)),
            ConditionKind::Not(inner) => stack.push((inner, !s)),
            ConditionKind::And(parts) | ConditionKind::Or(parts) => {
                stack.extend(parts.iter().map(|p| (p, s)));
            }
            ConditionKind::Imply(a, b) => {
                stack.push((a, !s));
                stack.push((b, s));
            }
            ConditionKind::Exists(_, inner) | ConditionKind::Forall(_, inner) => {
                stack.push((inner, s));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::{SourceFile, lower_domain, lower_problem, lower_stream};

    fn setup(domain: &str, problem: &str, streams: &str) -> (Domain, Problem, StreamFile) {
        let (d, _) = lower_domain(&SourceFile::new("d.pddl", domain)).unwrap();
        let (p, _) = lower_problem(&SourceFile::new("p.pddl", problem)).unwrap();
        let (s, _) = lower_stream(&SourceFile::new("s.pddl", streams)).unwrap();
        (d, p, s)
    }

    fn init(opt: &OptimisticProblem) -> Vec<String> {
        opt.problem
            .init
            .iter()
            .map(|a| {
                let args: Vec<&str> = a.args.iter().map(|t| t.name().as_str()).collect();
                format!("({} {})", a.predicate.text, args.join(" "))
            })
            .collect()
    }

    const TYPED_DOMAIN: &str = "(define (domain d) (:requirements :typing :negative-preconditions :derived-predicates :existential-preconditions)
        (:types block pose conf)
        (:predicates (at ?b - block ?p - pose) (pose-of ?b - block ?p - pose) (conf ?q - conf)
                     (kin ?b - block ?p - pose ?q - conf) (clear ?p - pose) (blocked ?p - pose)
                     (collides ?p - pose ?q - conf) (done ?b - block) (free ?q - conf))
        (:derived (blocked ?p - pose) (exists (?q - conf) (and (conf ?q) (collides ?p ?q))))
        (:action put :parameters (?b - block ?p - pose ?q - conf)
          :precondition (and (kin ?b ?p ?q) (clear ?p) (not (blocked ?p)))
          :effect (done ?b)))";

    const TYPED_PROBLEM: &str =
        "(define (problem p) (:domain d) (:objects b1 - block p0 #p0 - pose)
        (:init (pose-of b1 p0)) (:goal (done b1)))";

    const TYPED_STREAMS: &str = "(define (stream s)
        (:stream sample :inputs (?b) :domain (pose-of ?b p0) :outputs (?p) :certified (pose-of ?b ?p))
        (:stream ik :inputs (?b ?p) :domain (pose-of ?b ?p) :outputs (?q) :certified (and (kin ?b ?p ?q) (conf ?q)))
        (:stream test-clear :inputs (?b ?p) :domain (pose-of ?b ?p) :certified (clear ?p))
        (:predicate (collides ?p ?q) (and (pose-of ?b0 ?p) (conf ?q))))";

    #[test]
    fn placeholders_are_typed_named_around_existing_objects_and_grounded() {
        // `?b0` in the test predicate's domain is not a parameter: lowering rejects it.
        assert!(lower_stream(&SourceFile::new("s.pddl", TYPED_STREAMS)).is_err());
        let streams = TYPED_STREAMS.replace("(pose-of ?b0 ?p)", "(clear ?p)");
        let (d, p, s) = setup(TYPED_DOMAIN, TYPED_PROBLEM, &streams);
        let opt = instantiate(&d, &p, &s, &OptimisticOptions::default()).unwrap();
        // `#p0` is a problem object, so the first sampled pose is `#p1`.
        assert_eq!(opt.placeholders[0].name, "#p1");
        let decl = opt
            .problem
            .objects
            .iter()
            .find(|o| o.name.text == "#p1")
            .unwrap();
        assert_eq!(decl.ty, TypeRef::Named(Name::new("pose", Span::default())));
        let q = opt
            .problem
            .objects
            .iter()
            .find(|o| o.name.text == "#q0")
            .unwrap();
        assert_eq!(q.ty, TypeRef::Named(Name::new("conf", Span::default())));
        let facts = init(&opt);
        assert!(facts.contains(&"(kin b1 #p1 #q1)".to_string()), "{facts:?}");
        assert!(facts.contains(&"(clear #p1)".to_string()), "{facts:?}");
        // `collides` is only used under `(not (blocked ?p))`: optimistically false.
        assert!(
            facts.iter().all(|f| !f.starts_with("(collides")),
            "{facts:?}"
        );
        let task = crate::task::ground(&d, &opt.problem).unwrap();
        let actions: Vec<String> = task.actions.iter().map(|a| a.pddl()).collect();
        assert!(
            actions.contains(&"(put b1 #p1 #q1)".to_string()),
            "{actions:?}"
        );
    }

    #[test]
    fn positively_used_test_predicate_is_optimistically_true() {
        let domain = TYPED_DOMAIN.replace("(not (blocked ?p))", "(blocked ?p)");
        let streams = TYPED_STREAMS.replace("(pose-of ?b0 ?p)", "(clear ?p)");
        let (d, p, s) = setup(&domain, TYPED_PROBLEM, &streams);
        let opt = instantiate(&d, &p, &s, &OptimisticOptions::default()).unwrap();
        let facts = init(&opt);
        assert!(
            facts.contains(&"(collides #p1 #q1)".to_string()),
            "{facts:?}"
        );
    }

    #[test]
    fn domainless_stream_fires_once_and_idle_streams_are_listed() {
        // Streams are instantiated only when an action or the goal uses what they certify.
        let domain = "(define (domain d) (:predicates (v ?x) (w ?x) (never ?x))
            (:action use :parameters (?x) :precondition (and (v ?x) (w ?x) (never ?x)) :effect (and)))";
        let problem = "(define (problem p) (:domain d) (:objects) (:init) (:goal (and)))";
        let streams = "(define (stream s)
            (:stream make :outputs (?x) :certified (v ?x))
            (:stream copy :inputs (?x) :domain (v ?x) :certified (w ?x))
            (:stream stuck :inputs (?x) :domain (never ?x) :outputs (?y) :certified (v ?y)))";
        let (d, p, s) = setup(domain, problem, streams);
        let opt = instantiate(&d, &p, &s, &OptimisticOptions::default()).unwrap();
        assert_eq!(opt.placeholders.len(), 1);
        assert_eq!(opt.placeholders[0].name, "#x0");
        assert_eq!(init(&opt), ["(v #x0)", "(w #x0)"]);
        assert_eq!(opt.instances, 2);
        assert_eq!(idle_streams(&opt), ["stuck"]);
    }

    #[test]
    fn stream_certifying_unused_facts_is_not_instantiated() {
        let domain = "(define (domain d) (:predicates (v ?x) (motion ?x ?t))
            (:action use :parameters (?x) :precondition (v ?x) :effect (and)))";
        let problem = "(define (problem p) (:domain d) (:objects a) (:init (v a)) (:goal (and)))";
        let streams = "(define (stream s)
            (:stream plan :inputs (?x) :domain (v ?x) :outputs (?t) :certified (motion ?x ?t)))";
        let (d, p, s) = setup(domain, problem, streams);
        let opt = instantiate(&d, &p, &s, &OptimisticOptions::default()).unwrap();
        assert_eq!(opt.irrelevant_streams, ["plan"]);
        assert!(opt.placeholders.is_empty());
        assert_eq!(opt.instances, 0);
        assert!(opt.stream_instances.is_empty());
    }

    #[test]
    fn self_feeding_stream_stops_at_the_level_bound() {
        let domain = "(define (domain d) (:predicates (v ?x) (next ?x ?y))
            (:action step :parameters (?x ?y) :precondition (next ?x ?y) :effect (and)))";
        let problem = "(define (problem p) (:domain d) (:objects a) (:init (v a)) (:goal (and)))";
        let streams = "(define (stream s)
            (:stream succ :inputs (?x) :domain (v ?x) :outputs (?y) :certified (and (v ?y) (next ?x ?y))))";
        let (d, p, s) = setup(domain, problem, streams);
        for max_level in 0..4 {
            let opts = OptimisticOptions {
                max_level,
                ..OptimisticOptions::default()
            };
            let opt = instantiate(&d, &p, &s, &opts).unwrap();
            // a -> #y0 (level 1) -> #y1 (level 2) ...: one per admitted input level.
            assert_eq!(opt.placeholders.len(), max_level + 1);
            assert!(opt.truncated);
            assert_eq!(opt.placeholders.last().unwrap().level, max_level + 1);
        }
    }

    /// A four-input test over 60 objects matches 60⁴ = 13 million input tuples.
    fn wide_join() -> (Domain, Problem, StreamFile) {
        let domain = "(define (domain d) (:predicates (v ?x) (t ?a ?b ?c ?d))
            (:action go :parameters (?a ?b ?c ?d) :precondition (t ?a ?b ?c ?d) :effect (and)))";
        let objects: Vec<String> = (0..60).map(|i| format!("o{i}")).collect();
        let problem = format!(
            "(define (problem p) (:domain d) (:objects {}) (:init {}) (:goal (and)))",
            objects.join(" "),
            objects
                .iter()
                .map(|o| format!("(v {o})"))
                .collect::<String>()
        );
        let streams = "(define (stream s) (:stream test :inputs (?a ?b ?c ?d)
            :domain (and (v ?a) (v ?b) (v ?c) (v ?d)) :certified (t ?a ?b ?c ?d)))";
        setup(domain, &problem, streams)
    }

    #[test]
    fn a_join_past_the_instance_limit_stops_while_it_enumerates() {
        let (d, p, s) = wide_join();
        let opts = OptimisticOptions {
            max_instances: 100,
            ..OptimisticOptions::default()
        };
        let opt = instantiate(&d, &p, &s, &opts).unwrap();
        assert!(opt.truncated);
        assert_eq!(opt.instances, 100);
    }

    #[test]
    fn a_passed_deadline_stops_instantiation_inside_a_join() {
        let (d, p, s) = wide_join();
        let opts = OptimisticOptions {
            max_instances: usize::MAX / 8,
            deadline: Some(std::time::Instant::now()),
            ..OptimisticOptions::default()
        };
        let err = instantiate(&d, &p, &s, &opts).unwrap_err();
        assert!(matches!(err, OptimisticError::TimeLimit { .. }), "{err}");
    }

    #[test]
    fn invalid_default_cost_is_rejected() {
        let domain = "(define (domain d) (:predicates (v ?x)))";
        let problem = "(define (problem p) (:domain d) (:objects a) (:init (v a)) (:goal (and)))";
        let (d, p, s) = setup(domain, problem, "(define (stream s))");
        for bad in [f64::NAN, -1.0, f64::INFINITY] {
            let opts = OptimisticOptions {
                default_cost: bad,
                ..OptimisticOptions::default()
            };
            let err = instantiate(&d, &p, &s, &opts).unwrap_err();
            assert!(matches!(
                err,
                OptimisticError::InvalidOption {
                    key: "default_cost",
                    ..
                }
            ));
        }
    }

    #[test]
    fn stream_file_errors_are_reported_before_instantiating() {
        let domain = "(define (domain d) (:predicates (v ?x)))";
        let problem = "(define (problem p) (:domain d) (:objects a) (:init (v a)) (:goal (and)))";
        let streams =
            "(define (stream s) (:stream t :inputs (?x) :domain (v ?x) :certified (v ?x ghost)))";
        let (d, p, s) = setup(domain, problem, streams);
        let err = instantiate(&d, &p, &s, &OptimisticOptions::default()).unwrap_err();
        let OptimisticError::Streams(diags) = err else {
            panic!("expected stream diagnostics");
        };
        assert!(
            diags
                .first_error()
                .unwrap()
                .message
                .contains("wrong number of arguments")
        );
    }
}
