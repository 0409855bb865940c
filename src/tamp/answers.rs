//! How the engine answers stream instances while instantiating a problem
//! ([`InstanceAnswers`]): optimistically with tests on known values evaluated at once, with
//! the values one refinement bound, or on the world as observed.

use hashbrown::{HashMap, HashSet};

use crate::geometry::Scene;
use crate::geometry::collision::CollisionWorld;
use crate::streams::{RobotContext, StreamContext, StreamParams, StreamSet, Value, ValueTable};
use crate::task::optimistic::{InstanceAnswers, InstanceQuery, OptimisticProblem};

use super::symbolic_memo::EagerAnswer;

/// Evaluates tests and test predicates on values, in one scene.
pub struct TestEvaluator<'a> {
    /// The bound streams.
    pub streams: &'a StreamSet,
    /// The scene the tests look at (regions, object shapes).
    pub scene: &'a Scene,
    /// Its collision world.
    pub world: &'a CollisionWorld,
    /// The robot.
    pub robot: &'a RobotContext,
    /// Stream parameters.
    pub params: &'a StreamParams,
    /// Seed of the calls.
    pub seed: u64,
}

impl TestEvaluator<'_> {
    /// Whether `stream` holds on `inputs`; `None` when no stream of that name is bound (the
    /// caller keeps its optimistic reading). An erring test does not hold.
    pub fn holds(&self, stream: &str, inputs: &[Value]) -> Option<bool> {
        let id = self.streams.id(stream)?;
        let ctx = StreamContext::symbolic(self.params, self.seed)
            .with_scene(self.scene, self.world)
            .with_robot(self.robot);
        Some(
            self.streams
                .call(id, inputs, &ctx, 1)
                .is_ok_and(|outputs| !outputs.is_empty()),
        )
    }
}

/// The value of object `name`: its bound value, or itself as a symbol.
fn value_of(name: &str, tables: &[&ValueTable]) -> Value {
    tables
        .iter()
        .find_map(|t| t.get(name).cloned())
        .unwrap_or_else(|| Value::Symbol(name.to_string()))
}

/// The test streams that only judge known values: every fact they certify is also certified
/// by a stream with outputs, which is the optimistic source of that fact for sampled values
/// (`test-contained` beside `sample-placement`). Optimistically they hold only on problem
/// objects, where they are evaluated; a sampled value gets the fact from its sampler.
pub fn judging_tests(streams: &crate::pddl::ast::StreamFile) -> HashSet<String> {
    let sampled: HashSet<&str> = streams
        .streams
        .iter()
        .filter(|s| !s.outputs.is_empty())
        .flat_map(|s| s.certified.iter().map(|a| a.predicate.as_str()))
        .collect();
    streams
        .streams
        .iter()
        .filter(|s| {
            s.outputs.is_empty()
                && !s.certified.is_empty()
                && s.certified
                    .iter()
                    .all(|a| sampled.contains(a.predicate.as_str()))
        })
        .map(|s| s.name.text.clone())
        .collect()
}

/// Optimistic answers, except that a test whose inputs are all objects of the problem (no
/// placeholder) is evaluated at once, a judging test ([`judging_tests`]) does not hold on
/// placeholders, and blocked instances fail.
pub struct EagerTests<'a> {
    /// The tests.
    pub evaluator: &'a TestEvaluator<'a>,
    /// The problem's values.
    pub values: &'a ValueTable,
    /// Keys of instances that failed on real values.
    pub blocked: &'a HashSet<String>,
    /// The judging tests.
    pub judging: &'a HashSet<String>,
    /// Tests evaluated so far, by key: each is called once per problem.
    pub memo: HashMap<String, bool>,
    /// Keys of the tests found false.
    pub failed: Vec<String>,
    /// Every test evaluated, with its answer, in the order asked.
    pub asked: Vec<EagerAnswer>,
}

impl<'a> EagerTests<'a> {
    /// Answers over `values` with `blocked` instances failing.
    pub fn new(
        evaluator: &'a TestEvaluator<'a>,
        values: &'a ValueTable,
        blocked: &'a HashSet<String>,
        judging: &'a HashSet<String>,
    ) -> Self {
        EagerTests {
            evaluator,
            values,
            blocked,
            judging,
            memo: HashMap::new(),
            failed: Vec::new(),
            asked: Vec::new(),
        }
    }
}

/// Whether `name` is a placeholder of an optimistic problem.
pub fn is_placeholder(name: &str) -> bool {
    name.starts_with('#')
}

impl InstanceAnswers for EagerTests<'_> {
    fn outputs(&mut self, instance: &InstanceQuery<'_>) -> Option<Vec<Vec<String>>> {
        self.blocked.contains(instance.key).then(Vec::new)
    }

    fn holds(&mut self, instance: &InstanceQuery<'_>) -> bool {
        if self.blocked.contains(instance.key) {
            return false;
        }
        if instance.inputs.iter().any(|i| is_placeholder(i)) {
            return !self.judging.contains(instance.stream);
        }
        if let Some(&known) = self.memo.get(instance.key) {
            return known;
        }
        let inputs: Vec<Value> = instance
            .inputs
            .iter()
            .map(|n| value_of(n, &[self.values]))
            .collect();
        let holds = self
            .evaluator
            .holds(instance.stream, &inputs)
            .unwrap_or(true);
        self.memo.insert(instance.key.to_string(), holds);
        self.asked.push(EagerAnswer {
            stream: instance.stream.to_string(),
            inputs: instance.inputs.to_vec(),
            holds,
        });
        if !holds {
            self.failed.push(instance.key.to_string());
        }
        holds
    }
}

/// `(stream, inputs)` → the placeholders of that instance, by output index.
type InstanceOutputs = HashMap<(String, Vec<String>), Vec<(usize, String)>>;

/// The answers of one refinement: samplers answer with the placeholders it bound, tests
/// and test predicates are evaluated on the bound values.
pub struct BoundAnswers<'a> {
    evaluator: &'a TestEvaluator<'a>,
    values: &'a ValueTable,
    bindings: &'a ValueTable,
    outputs: InstanceOutputs,
    /// Keys of the tests found false on bound values whose inputs are all problem objects.
    pub failed_on_objects: Vec<String>,
}

impl<'a> BoundAnswers<'a> {
    /// Answers for the values `bindings` gives the placeholders of `optimistic`.
    pub fn new(
        evaluator: &'a TestEvaluator<'a>,
        values: &'a ValueTable,
        optimistic: &OptimisticProblem,
        bindings: &'a ValueTable,
    ) -> Self {
        let mut outputs = InstanceOutputs::new();
        for p in &optimistic.placeholders {
            outputs
                .entry((p.stream.clone(), p.inputs.clone()))
                .or_default()
                .push((p.output_index, p.name.clone()));
        }
        BoundAnswers {
            evaluator,
            values,
            bindings,
            outputs,
            failed_on_objects: Vec::new(),
        }
    }
}

impl InstanceAnswers for BoundAnswers<'_> {
    fn outputs(&mut self, instance: &InstanceQuery<'_>) -> Option<Vec<Vec<String>>> {
        let key = (instance.stream.to_string(), instance.inputs.to_vec());
        let Some(mut made) = self.outputs.get(&key).cloned() else {
            return Some(Vec::new());
        };
        made.sort();
        let bound = made
            .iter()
            .all(|(_, name)| self.bindings.get(name).is_some());
        Some(if bound {
            vec![made.into_iter().map(|(_, name)| name).collect()]
        } else {
            Vec::new()
        })
    }

    fn holds(&mut self, instance: &InstanceQuery<'_>) -> bool {
        let inputs: Vec<Value> = instance
            .inputs
            .iter()
            .map(|n| value_of(n, &[self.bindings, self.values]))
            .collect();
        let holds = self
            .evaluator
            .holds(instance.stream, &inputs)
            .unwrap_or(true);
        if !holds && !instance.inputs.iter().any(|i| is_placeholder(i)) {
            self.failed_on_objects.push(instance.key.to_string());
        }
        holds
    }

    fn evaluates_predicates(&self) -> bool {
        true
    }
}

/// The answers of the world as observed: no sampler runs, every test and test predicate is
/// evaluated on the problem's values.
pub struct ObservedAnswers<'a> {
    /// The tests.
    pub evaluator: &'a TestEvaluator<'a>,
    /// The observed values.
    pub values: &'a ValueTable,
}

impl InstanceAnswers for ObservedAnswers<'_> {
    fn outputs(&mut self, _instance: &InstanceQuery<'_>) -> Option<Vec<Vec<String>>> {
        Some(Vec::new())
    }

    fn holds(&mut self, instance: &InstanceQuery<'_>) -> bool {
        let inputs: Vec<Value> = instance
            .inputs
            .iter()
            .map(|n| value_of(n, &[self.values]))
            .collect();
        self.evaluator
            .holds(instance.stream, &inputs)
            .unwrap_or(false)
    }

    fn evaluates_predicates(&self) -> bool {
        true
    }
}
