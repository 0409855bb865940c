//! A plan that starts with the hand already holding an object (the loop replans after the
//! simulator refused a carry) plans its first motion carrying that object. It used to plan it
//! for an empty hand, so the box in the hand swept through its neighbours and the simulator
//! refused the same carry at every replan until the budget ran out.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::sync::{Arc, Mutex};

use imagine_tamp::evaluate::{EvaluationProblem, Skeleton};
use imagine_tamp::geometry::Scene;
use imagine_tamp::pddl::{
    SourceFile, check_problem, lower_domain, lower_problem, lower_stream, read_source,
};
use imagine_tamp::refine::{Refiner, RefinerConfig};
use imagine_tamp::robot::RobotModel;
use imagine_tamp::robot::panda::{PANDA_READY_ARM, PANDA_TCP_LINK};
use imagine_tamp::search::{SearchConfig, search};
use imagine_tamp::streams::{
    BindError, Binding, BindingTable, BuiltinResolver, RobotContext, Stream, StreamArity,
    StreamContext, StreamError, StreamInstance, StreamKind, StreamOutput, StreamParams,
    StreamResolver, StreamSet, Value, ValueTable,
};
use imagine_tamp::task::ground;
use imagine_tamp::task::optimistic::{OptimisticOptions, instantiate};

fn path(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The shipped 12-occluder shelf with the soup can's ghost where the scene puts it and the
/// chips can, which the README's run moves first, the one occluder; with `holding`, the hand
/// holds it with grasp `g-chips` (it was picked and its carry refused).
fn problem_text(holding: bool) -> String {
    problem_with(if holding {
        "(grasp chips_can g-chips) (holding chips_can g-chips) (held chips_can)"
    } else {
        "(at-pose chips_can p-chips_can) (hand-empty)"
    })
}

/// The same shelf with `chips` the chips can's and the hand's facts.
fn problem_with(chips: &str) -> String {
    format!(
        "(define (problem shelf-12)
  (:domain object-search)
  (:objects soup_can chips_can side_table p-soup_can p-chips_can g-chips)
  (:init (target soup_can) (pickable soup_can) (region side_table)
    (pose soup_can p-soup_can) (at-pose soup_can p-soup_can)
    (pickable chips_can) (occluder chips_can) (located chips_can) (pose chips_can p-chips_can)
    {chips}
    (= (total-cost) 0))
  (:goal (held soup_can))
  (:metric minimize (total-cost)))"
    )
}

/// `plan-motion` that writes down which objects each call's fluents say the hand holds.
struct RecordingMotion {
    inner: Arc<dyn Stream>,
    held: Arc<Mutex<Vec<Vec<String>>>>,
}

impl Stream for RecordingMotion {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn kind(&self) -> StreamKind {
        self.inner.kind()
    }
    fn arity(&self) -> StreamArity {
        self.inner.arity()
    }
    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        self.inner.instantiate(inputs, ctx)
    }
    fn call(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        let held = ctx
            .fluents
            .iter()
            .filter(|f| f.predicate == "holding")
            .filter_map(|f| match f.args.first() {
                Some(Value::Symbol(o)) => Some(o.clone()),
                _ => None,
            })
            .collect();
        self.held.lock().unwrap().push(held);
        self.inner.call(inputs, ctx, max_outputs)
    }
}

struct Recording(Arc<Mutex<Vec<Vec<String>>>>);

impl StreamResolver for Recording {
    fn resolve(&self, declared: &str, binding: &Binding) -> Result<Arc<dyn Stream>, BindError> {
        let stream = BuiltinResolver.resolve(declared, binding)?;
        Ok(if stream.name() == "plan-motion" {
            Arc::new(RecordingMotion {
                inner: stream,
                held: Arc::clone(&self.0),
            })
        } else {
            stream
        })
    }
}

/// Everything refinement reads, for one problem text on the shipped 12-occluder shelf.
struct Shelf {
    domain: imagine_tamp::pddl::ast::Domain,
    task: imagine_tamp::task::GroundTask,
    optimistic: imagine_tamp::task::optimistic::OptimisticProblem,
    skeletons: Vec<Skeleton>,
    set: StreamSet,
    scene: Scene,
}

impl Shelf {
    /// The problem refinement works on, with `values` bound and the arm as in `robot`.
    fn evaluation<'a>(
        &'a self,
        values: &'a ValueTable,
        robot: &'a RobotContext,
        params: &'a StreamParams,
    ) -> EvaluationProblem<'a> {
        EvaluationProblem {
            domain: &self.domain,
            task: &self.task,
            placeholders: &self.optimistic.placeholders,
            streams: &self.set,
            values,
            scene: &self.scene,
            robot,
            params,
            pose_fluent: "at-pose",
            samples_per_action: 4,
            seed: 1,
        }
    }
}

fn shelf(problem: Arc<SourceFile>, resolver: &dyn StreamResolver) -> Shelf {
    let (domain, _) =
        lower_domain(&read_source(&path("domains/object-search/domain.pddl")).unwrap()).unwrap();
    let (problem, _) = lower_problem(&problem).unwrap();
    check_problem(&domain, &problem).unwrap();
    let (streams, _) =
        lower_stream(&read_source(&path("streams/object-search.pddl")).unwrap()).unwrap();
    let optimistic =
        instantiate(&domain, &problem, &streams, &OptimisticOptions::default()).unwrap();
    let task = ground(&domain, &optimistic.problem).unwrap();
    let plans = search(&task, &SearchConfig::top_k(10)).unwrap().plans;
    let skeletons = plans
        .iter()
        .map(|p| Skeleton::from_plan(p, &task))
        .collect();
    let set = StreamSet::bind(&streams, &BindingTable::new(), resolver).unwrap();
    let scene = Scene::load(&path("problems/object-search/shelf-12/scene.toml")).unwrap();
    Shelf {
        domain,
        task,
        optimistic,
        skeletons,
        set,
        scene,
    }
}

fn poses(scene: &Scene, names: &[&str]) -> ValueTable {
    let mut values = ValueTable::new();
    for name in names {
        values.insert(
            format!("p-{name}"),
            Value::Pose(*scene.find(name).unwrap().pose()),
        );
    }
    values
}

#[test]
fn regression_a_refused_carry_was_replanned_for_an_empty_hand() {
    let model = RobotModel::panda();
    let tcp = model.require_link(PANDA_TCP_LINK).unwrap();
    let params = StreamParams::default();

    // The chips can's pick as refinement binds it: its grasp and the arm there.
    let start = shelf(
        SourceFile::new("shelf-12.pddl", problem_text(false)),
        &BuiltinResolver,
    );
    let mut ready = PANDA_READY_ARM.to_vec();
    ready.push(0.04);
    let at_ready = RobotContext::new(model.clone(), tcp, *start.scene.robot_base(), ready).unwrap();
    let values = poses(&start.scene, &["soup_can", "chips_can"]);
    let evaluation = start.evaluation(&values, &at_ready, &params);
    let picks_first: Vec<usize> = (0..start.skeletons.len())
        .filter(|&i| start.skeletons[i].outline().starts_with("pick"))
        .collect();
    let refiner = Refiner::new(&evaluation, params.clone(), RefinerConfig::default()).unwrap();
    let plan = refiner
        .refine_first(&start.skeletons, &picks_first)
        .0
        .expect("moving the chips can refines on the shipped shelf");
    let pick = &plan.actions[0];
    let grasp = pick
        .values
        .iter()
        .flatten()
        .find(|v| matches!(v, Value::Grasp(_)));
    let conf = pick.values.iter().flatten().find_map(|v| match v {
        Value::Conf(q) => Some(q.clone()),
        _ => None,
    });
    let (Some(grasp), Some(conf)) = (grasp.cloned(), conf) else {
        panic!(
            "the pick bound no grasp or configuration: {:?}",
            pick.values
        );
    };

    // The same hand, holding it, replanning.
    let recorded = Arc::new(Mutex::new(Vec::new()));
    let holding = shelf(
        SourceFile::new("shelf-12-holding.pddl", problem_text(true)),
        &Recording(Arc::clone(&recorded)),
    );
    assert!(
        holding.skeletons[0].outline().starts_with("place"),
        "{}",
        holding.skeletons[0].outline()
    );
    let robot = RobotContext::new(model, tcp, *holding.scene.robot_base(), conf).unwrap();
    let mut values = poses(&holding.scene, &["soup_can"]);
    let holding_grasp = grasp.clone();
    values.insert("g-chips".to_string(), grasp);
    let evaluation = holding.evaluation(&values, &robot, &params);
    let refiner = Refiner::new(&evaluation, params.clone(), RefinerConfig::default()).unwrap();
    let _ = refiner.refine_first(&holding.skeletons, &[0]);

    let calls = recorded.lock().unwrap().clone();
    let first = calls.first().expect("refinement planned no motion");
    assert_eq!(
        first,
        &vec!["chips_can".to_string()],
        "the first motion must carry the held chips can (all calls: {calls:?})"
    );

    // A known grasp is not a held object: with the hand empty and `(grasp chips_can g-chips)`
    // a static fact of the problem, the first motion carries nothing.
    let recorded = Arc::new(Mutex::new(Vec::new()));
    let empty_hand = shelf(
        SourceFile::new(
            "shelf-12-known-grasp.pddl",
            problem_with("(at-pose chips_can p-chips_can) (hand-empty) (grasp chips_can g-chips)"),
        ),
        &Recording(Arc::clone(&recorded)),
    );
    let mut values = poses(&empty_hand.scene, &["soup_can", "chips_can"]);
    values.insert("g-chips".to_string(), holding_grasp);
    let evaluation = empty_hand.evaluation(&values, &at_ready, &params);
    let refiner = Refiner::new(&evaluation, params.clone(), RefinerConfig::default()).unwrap();
    let _ = refiner.refine_first(&empty_hand.skeletons, &[0]);
    let calls = recorded.lock().unwrap().clone();
    assert!(!calls.is_empty(), "refinement planned no motion");
    assert!(
        calls.iter().all(|held| held.is_empty()),
        "nothing is held before a pick: {calls:?}"
    );
}
