//! Skeleton evaluation on the shipped shelf: the soup can hides behind the cereal box. Unit
//! cost prefers detecting at once; the visibility-aware cost prices each detect in the scene
//! its prefix leaves, so a detect after moving the cereal box costs less than one before.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::sync::Arc;

use imagine_tamp::evaluate::{
    CostTerm, EvaluationProblem, GeometricEvaluator, Skeleton, SkeletonEvaluator,
    UnitCostEvaluator, cheapest,
};
use imagine_tamp::geometry::Scene;
use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem, lower_stream, read_source};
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

/// The shipped shelf's problem, grounded and searched for ten skeletons, with its streams
/// bound by `resolver`.
struct Shelf {
    domain: imagine_tamp::pddl::ast::Domain,
    task: imagine_tamp::task::GroundTask,
    optimistic: imagine_tamp::task::optimistic::OptimisticProblem,
    set: StreamSet,
    values: ValueTable,
    scene: Scene,
    robot: RobotContext,
    params: StreamParams,
    skeletons: Vec<Skeleton>,
}

impl Shelf {
    fn problem(&self) -> EvaluationProblem<'_> {
        EvaluationProblem {
            domain: &self.domain,
            task: &self.task,
            placeholders: &self.optimistic.placeholders,
            streams: &self.set,
            values: &self.values,
            scene: &self.scene,
            robot: &self.robot,
            params: &self.params,
            pose_fluent: "at-pose",
            samples_per_action: 4,
            seed: 1,
        }
    }
}

fn shelf(resolver: &dyn StreamResolver) -> Shelf {
    let (domain, _) =
        lower_domain(&read_source(&path("domains/object-search/domain.pddl")).unwrap()).unwrap();
    let (problem, _) = lower_problem(
        &read_source(&path("problems/object-search/shelf-hidden-soup.pddl")).unwrap(),
    )
    .unwrap();
    check_problem(&domain, &problem).unwrap();
    let (streams, _) =
        lower_stream(&read_source(&path("streams/object-search.pddl")).unwrap()).unwrap();
    let optimistic =
        instantiate(&domain, &problem, &streams, &OptimisticOptions::default()).unwrap();
    let task = ground(&domain, &optimistic.problem).unwrap();
    let result = search(
        &task,
        &SearchConfig {
            k: 10,
            ..SearchConfig::default()
        },
    )
    .unwrap();
    let skeletons: Vec<Skeleton> = result
        .plans
        .iter()
        .map(|p| Skeleton::from_plan(p, &task))
        .collect();

    let set = StreamSet::bind(&streams, &BindingTable::new(), resolver).unwrap();
    let scene = Scene::load(&path("problems/shelf/scene.toml")).unwrap();
    let mut values = ValueTable::new();
    for name in ["soup_can", "cereal_box", "tea_box"] {
        values.insert(
            format!("p-{name}"),
            Value::Pose(*scene.find(name).unwrap().pose()),
        );
    }
    let model = RobotModel::panda();
    let tcp = model.require_link(PANDA_TCP_LINK).unwrap();
    let mut conf = PANDA_READY_ARM.to_vec();
    conf.push(0.04);
    let robot = RobotContext::new(model, tcp, *scene.robot_base(), conf).unwrap();
    Shelf {
        domain,
        task,
        optimistic,
        set,
        values,
        scene,
        robot,
        params: StreamParams::default(),
        skeletons,
    }
}

#[test]
fn detects_are_priced_in_the_scene_their_prefix_leaves() {
    let shelf = shelf(&BuiltinResolver);
    let (skeletons, problem) = (&shelf.skeletons, shelf.problem());
    let uc = UnitCostEvaluator.evaluate(skeletons, &problem);
    let uc_best = &skeletons[cheapest(&uc).unwrap()];
    assert_eq!(
        uc_best.actions[0].schema, "detect",
        "unit cost detects at once"
    );

    let mc = GeometricEvaluator::effort_and_visibility().evaluate(skeletons, &problem);
    // The detect of π1 sees the can hidden; the detect after the move sees it exposed.
    let pi1 = mc
        .iter()
        .zip(skeletons)
        .find(|(_, s)| s.len() == 2)
        .unwrap()
        .0;
    let detect_first = pi1.actions[0].cost;
    assert_eq!(pi1.actions[0].term, CostTerm::View);
    let detect_after = |occluder: &str| {
        let (estimate, _) = mc
            .iter()
            .zip(skeletons)
            .find(|(_, s)| {
                s.len() == 4 && s.actions[0].schema == "pick" && s.actions[0].args[0] == occluder
            })
            .unwrap();
        let detect = estimate
            .actions
            .iter()
            .find(|a| a.term == CostTerm::View)
            .unwrap();
        assert!(detect.feasible);
        detect.cost
    };
    // Moving the cereal box (in front of the can) exposes it most; the tea box helps less.
    let after_cereal = detect_after("cereal_box");
    let after_tea = detect_after("tea_box");
    assert!(after_cereal < after_tea, "{after_cereal} vs {after_tea}");
    assert!(after_tea < detect_first, "{after_tea} vs {detect_first}");
    // c_view is a convex combination of terms in [0, 1].
    for c in [detect_first, after_cereal, after_tea] {
        assert!((0.0..=1.0).contains(&c), "{c}");
    }

    // Same seed, same numbers.
    let again = GeometricEvaluator::effort_and_visibility().evaluate(skeletons, &problem);
    assert_eq!(
        mc.iter().map(|e| e.total).collect::<Vec<_>>(),
        again.iter().map(|e| e.total).collect::<Vec<_>>()
    );
}

/// `sample-viewpoint` without its promise that its outputs come best first by
/// `visibility-cost`: evaluation then draws |Θ| viewpoints per detect and keeps the cheapest.
struct UnrankedViewpoints(Arc<dyn Stream>);

impl Stream for UnrankedViewpoints {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn kind(&self) -> StreamKind {
        self.0.kind()
    }
    fn arity(&self) -> StreamArity {
        self.0.arity()
    }
    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        self.0.instantiate(inputs, ctx)
    }
    fn call(
        &self,
        inputs: &[Value],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Result<Vec<StreamOutput>, StreamError> {
        self.0.call(inputs, ctx, max_outputs)
    }
}

struct WithoutViewpointRanking;

impl StreamResolver for WithoutViewpointRanking {
    fn resolve(&self, declared: &str, binding: &Binding) -> Result<Arc<dyn Stream>, BindError> {
        let stream = BuiltinResolver.resolve(declared, binding)?;
        Ok(if stream.name() == "sample-viewpoint" {
            Arc::new(UnrankedViewpoints(stream))
        } else {
            stream
        })
    }
}

#[test]
fn a_detect_priced_from_the_best_viewpoint_alone_costs_what_the_cheapest_of_all_costs() {
    // sample-viewpoint hands out viewpoints best first by c_view, so evaluation draws one
    // per detect; drawing |Θ| and keeping the cheapest must give the same costs and bindings.
    let ranked = shelf(&BuiltinResolver);
    let unranked = shelf(&WithoutViewpointRanking);
    for evaluator in [
        GeometricEvaluator::effort_and_visibility(),
        GeometricEvaluator::effort_only(),
    ] {
        let one = evaluator.evaluate(&ranked.skeletons, &ranked.problem());
        let all = evaluator.evaluate(&unranked.skeletons, &unranked.problem());
        assert_eq!(one.len(), all.len());
        let mut detects = 0;
        for (a, b) in one.iter().zip(&all) {
            assert_eq!(a.total, b.total);
            assert_eq!(a.bindings, b.bindings);
            for (x, y) in a.actions.iter().zip(&b.actions) {
                assert_eq!((x.cost, x.feasible), (y.cost, y.feasible), "{}", x.action);
                if x.term == CostTerm::View && x.feasible {
                    detects += 1;
                    assert_eq!(x.candidates, 1, "{}", x.action);
                    assert!(y.candidates > 1, "{}: {}", y.action, y.candidates);
                }
            }
        }
        assert!(detects > 0, "no feasible detect was priced");
    }
}
