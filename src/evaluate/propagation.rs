//! Walking a skeleton through hypothetical states: each action is priced in the scene that
//! the actions before it leave behind (the paper's Sec. IV-H), so a detect after an occluder
//! is moved sees the target the move exposed.

use hashbrown::HashMap;

use crate::geometry::collision::CollisionWorld;
use crate::geometry::{Pose, Scene};
use crate::robot::derive_seed;
use crate::streams::{
    RobotContext, StreamContext, StreamError, StreamId, StreamKind, StreamOutput, StreamParams,
    Value, ValueTable, ViewpointOrder,
};
use crate::task::StateBits;
use crate::task::optimistic::Placeholder;

use super::estimate::{ActionEstimate, CostTerm};
use super::problem::{CostArg, EvaluationProblem, cost_kind};
use super::skeleton::SkeletonAction;

/// Where held objects wait in a hypothetical scene: far below the workspace, where they
/// neither occlude nor collide (the evaluation does not model the carried object).
const PARKED_Z: f64 = -100.0;

/// The hypothetical world after a prefix of a skeleton.
#[derive(Clone)]
pub(crate) struct Hypothesis {
    pub state: StateBits,
    pub scene: Scene,
    pub world: CollisionWorld,
    pub robot: RobotContext,
    pub bindings: ValueTable,
    pub estimates: Vec<ActionEstimate>,
    pub total: f64,
}

impl Hypothesis {
    pub(crate) fn initial(problem: &EvaluationProblem<'_>) -> Hypothesis {
        let mut state = problem.task.initial_state();
        problem.task.complete_derived(&mut state);
        Hypothesis {
            state,
            scene: problem.scene.clone(),
            world: CollisionWorld::new(problem.scene),
            robot: problem.robot.clone(),
            bindings: ValueTable::new(),
            estimates: Vec::new(),
            total: 0.0,
        }
    }
}

/// When none of an action's |Θ| sampled values completes, its sampler is asked for this many
/// times |Θ| in all before the action counts as infeasible.
pub(crate) const EXTRA_DRAWS_FACTOR: usize = 8;

/// How many candidates an action's sampler is asked for.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Draw {
    /// |Θ| (`samples_per_action`), as refinement walks them.
    All,
    /// Enough to find the cheapest: one when the sampler hands out its outputs best first by
    /// the action's cost, |Θ| otherwise (evaluation keeps only the cheapest).
    Cheapest,
}

/// The priced candidate bindings of one action's free parameters.
#[derive(Clone, Debug)]
pub(crate) struct RankedCandidates {
    /// Which cost term prices the action.
    pub term: CostTerm,
    /// How many candidates the streams produced (priced or not).
    pub sampled: usize,
    /// The priced candidates, cheapest first.
    pub candidates: Vec<(f64, ValueTable)>,
}

/// Prices one action in `hypothesis` and advances it past the action.
pub(crate) struct Stepper<'p, 'a> {
    pub problem: &'p EvaluationProblem<'a>,
    pub params: &'p StreamParams,
    pub cost_terms: &'p HashMap<String, (String, Vec<CostArg>)>,
    pub placeholders: HashMap<&'a str, &'a Placeholder>,
}

impl<'p, 'a> Stepper<'p, 'a> {
    pub(crate) fn new(
        problem: &'p EvaluationProblem<'a>,
        params: &'p StreamParams,
        cost_terms: &'p HashMap<String, (String, Vec<CostArg>)>,
    ) -> Self {
        Stepper {
            problem,
            params,
            cost_terms,
            placeholders: problem
                .placeholders
                .iter()
                .map(|p| (p.name.as_str(), p))
                .collect(),
        }
    }

    fn value_of(&self, name: &str, h: &Hypothesis, partial: &ValueTable) -> Option<Value> {
        partial
            .get(name)
            .or_else(|| h.bindings.get(name))
            .or_else(|| self.problem.values.get(name))
            .cloned()
            .or_else(|| {
                (!self.placeholders.contains_key(name)).then(|| Value::Symbol(name.to_string()))
            })
    }

    /// The free placeholders of `args`, each after the placeholders its producer needs.
    fn free_placeholders(&self, args: &[String], h: &Hypothesis) -> Vec<&'a Placeholder> {
        let mut order: Vec<&'a Placeholder> = Vec::new();
        let mut stack: Vec<(&str, bool)> = args.iter().rev().map(|a| (a.as_str(), false)).collect();
        while let Some((name, expanded)) = stack.pop() {
            let Some(&ph) = self.placeholders.get(name) else {
                continue;
            };
            if h.bindings.get(name).is_some() || order.iter().any(|p| p.name == name) {
                continue;
            }
            if expanded {
                order.push(ph);
            } else {
                stack.push((name, true));
                for input in ph.inputs.iter().rev() {
                    stack.push((input.as_str(), false));
                }
            }
        }
        order
    }

    /// Candidate bindings of `free`: the first sampler draws `samples` values (|Θ|), later
    /// streams one per candidate. When none of them completes (every grasp's IK fails, say)
    /// and the sampler had more to give, it is asked for up to
    /// [`EXTRA_DRAWS_FACTOR`]` × samples` in all, and the values beyond the first `samples`
    /// are tried: a sampler's best-first order is a guess, and a feasible value further down
    /// is what refinement would otherwise never see.
    fn candidates(
        &self,
        free: &[&'a Placeholder],
        h: &Hypothesis,
        ctx: &StreamContext<'_>,
        samples: usize,
    ) -> Vec<ValueTable> {
        let samples = samples.max(1);
        let (found, drawn) = self.candidates_from(free, h, ctx, samples, 0);
        if !found.is_empty() || drawn < samples {
            return found;
        }
        self.candidates_from(free, h, ctx, samples * EXTRA_DRAWS_FACTOR, samples)
            .0
    }

    /// [`Stepper::candidates`] with the first sampler asked for `samples` values and the first
    /// `skip` of its outputs left out; also how many values it gave (most over its calls).
    fn candidates_from(
        &self,
        free: &[&'a Placeholder],
        h: &Hypothesis,
        ctx: &StreamContext<'_>,
        samples: usize,
        skip: usize,
    ) -> (Vec<ValueTable>, usize) {
        let mut current = vec![ValueTable::new()];
        let mut sampled = false;
        let mut drawn = 0;
        for ph in free {
            let Some(id) = self.problem.streams.id(&ph.stream) else {
                return (Vec::new(), 0);
            };
            let first_sampler = !sampled;
            let (draws, skipped) = match self
                .problem
                .streams
                .get(id)
                .map(|b| b.implementation.kind())
            {
                Some(StreamKind::Sampler) if !sampled => {
                    sampled = true;
                    (samples.max(1), skip)
                }
                _ => (1, 0),
            };
            let kind = self
                .problem
                .streams
                .get(id)
                .map(|b| b.implementation.kind());
            let mut next = Vec::new();
            let mut pending: Vec<(ValueTable, Vec<Value>)> = Vec::new();
            for partial in current {
                if partial.get(&ph.name).is_some() {
                    next.push(partial);
                    continue;
                }
                let inputs: Option<Vec<Value>> = ph
                    .inputs
                    .iter()
                    .map(|i| self.value_of(i, h, &partial))
                    .collect();
                let Some(inputs) = inputs else { continue };
                pending.push((partial, inputs));
            }
            // A function (IK) on several candidates goes through the stream's batch entry,
            // whose results equal one call per tuple (the built-in solves them on rayon).
            let results: Vec<Result<Vec<StreamOutput>, StreamError>> =
                if kind == Some(StreamKind::Function) && pending.len() > 1 {
                    let tuples: Vec<Vec<Value>> = pending.iter().map(|(_, i)| i.clone()).collect();
                    self.problem.streams.call_batch(id, &tuples, ctx, draws)
                } else {
                    pending
                        .iter()
                        .map(|(_, inputs)| self.problem.streams.call(id, inputs, ctx, draws))
                        .collect()
                };
            for ((partial, _), result) in pending.into_iter().zip(results) {
                let Ok(outputs) = result else {
                    continue;
                };
                if first_sampler && sampled {
                    drawn = drawn.max(outputs.len());
                }
                for out in outputs.into_iter().skip(skipped) {
                    let mut extended = partial.clone();
                    for sibling in self.siblings(ph) {
                        if let Some(v) = out.values.get(sibling.output_index) {
                            extended.insert(sibling.name.clone(), v.clone());
                        }
                    }
                    next.push(extended);
                }
            }
            current = next;
            if current.is_empty() {
                break;
            }
        }
        (current, drawn)
    }

    /// Whether the one free placeholder of `action` comes from a sampler whose outputs come
    /// best first by the action's own cost function applied to the sampler's inputs and one
    /// output ([`Stream::ranks_outputs_by`]): the first output is then the cheapest candidate
    /// of any number drawn, so pricing needs no other.
    ///
    /// [`Stream::ranks_outputs_by`]: crate::streams::Stream::ranks_outputs_by
    fn sampled_best_first(
        &self,
        free: &[&'a Placeholder],
        action: &SkeletonAction,
        cost_stream: Option<StreamId>,
        args: &[CostArg],
    ) -> bool {
        let ([ph], Some(cost)) = (
            free,
            cost_stream.and_then(|id| self.problem.streams.get(id)),
        ) else {
            return false;
        };
        let Some(sampler) = self
            .problem
            .streams
            .id(&ph.stream)
            .and_then(|id| self.problem.streams.get(id))
        else {
            return false;
        };
        if sampler.implementation.kind() != StreamKind::Sampler
            || sampler.implementation.ranks_outputs_by() != Some(cost.implementation.name())
        {
            return false;
        }
        let mut outputs: Vec<&Placeholder> = self.siblings(ph).collect();
        outputs.sort_by_key(|p| p.output_index);
        let expected = ph
            .inputs
            .iter()
            .map(String::as_str)
            .chain(outputs.iter().map(|p| p.name.as_str()));
        let given = args.iter().map(|a| match a {
            CostArg::Param(i) => action.args.get(*i).map(String::as_str),
            CostArg::Object(o) => Some(o.as_str()),
        });
        args.len() == ph.inputs.len() + outputs.len()
            && expected.zip(given).all(|(e, g)| g == Some(e))
    }

    fn siblings(&self, ph: &'a Placeholder) -> impl Iterator<Item = &'a Placeholder> + '_ {
        self.problem
            .placeholders
            .iter()
            .filter(move |p| p.stream == ph.stream && p.inputs == ph.inputs)
    }

    /// Prices `action` in `h` and returns the hypothesis after it.
    pub(crate) fn step(&self, h: &Hypothesis, action: &SkeletonAction, salt: u64) -> Hypothesis {
        let ranked = self.ranked_with(h, action, salt, Draw::Cheapest);
        let best = ranked.candidates.first().cloned();
        self.advance(h, action, &ranked, best)
    }

    /// Every candidate binding of `action`'s free parameters in `h` that its cost stream
    /// (or its constant cost) prices, cheapest first; ties keep the sampling order.
    pub(crate) fn ranked_candidates(
        &self,
        h: &Hypothesis,
        action: &SkeletonAction,
        salt: u64,
    ) -> RankedCandidates {
        self.ranked_with(h, action, salt, Draw::All)
    }

    fn ranked_with(
        &self,
        h: &Hypothesis,
        action: &SkeletonAction,
        salt: u64,
        draw: Draw,
    ) -> RankedCandidates {
        let seed = derive_seed(self.problem.seed, salt);
        let ctx = StreamContext::symbolic(self.params, seed)
            .with_scene(&h.scene, &h.world)
            .with_robot(&h.robot);
        let free = self.free_placeholders(&action.args, h);
        let term = self.cost_terms.get(&action.schema);
        let cost_stream: Option<StreamId> = term.and_then(|(f, _)| self.problem.streams.id(f));
        let first_is_cheapest = draw == Draw::Cheapest
            && term
                .is_some_and(|(_, args)| self.sampled_best_first(&free, action, cost_stream, args));
        let candidates = if free.is_empty() {
            vec![ValueTable::new()]
        } else if first_is_cheapest {
            self.candidates(&free, h, &ctx, 1)
        } else {
            self.candidates(&free, h, &ctx, self.problem.samples_per_action)
        };
        let kind = term.map_or(CostTerm::Constant, |(f, _)| {
            cost_kind(self.problem.streams, f)
        });
        let constant = self
            .problem
            .task
            .actions
            .get(action.id.index())
            .map_or(1.0, |a| a.cost);
        let sampled = candidates.len();
        let mut priced: Vec<(f64, ValueTable)> = Vec::with_capacity(sampled);
        match (term, cost_stream) {
            (Some((_, args)), Some(id)) => {
                // Every candidate's cost in one batch: a visibility cost renders all the
                // viewpoints of one hypothesis together.
                let inputs: Vec<Option<Vec<Value>>> = candidates
                    .iter()
                    .map(|candidate| {
                        args.iter()
                            .map(|a| match a {
                                CostArg::Param(i) => action
                                    .args
                                    .get(*i)
                                    .and_then(|n| self.value_of(n, h, candidate)),
                                CostArg::Object(o) => self.value_of(o, h, candidate),
                            })
                            .collect()
                    })
                    .collect();
                let tuples: Vec<Vec<Value>> = inputs.iter().flatten().cloned().collect();
                let mut costs = self
                    .problem
                    .streams
                    .call_batch(id, &tuples, &ctx, 1)
                    .into_iter()
                    .map(|r| {
                        r.ok()
                            .and_then(|outputs| outputs.first().and_then(|o| o.cost))
                    });
                for (candidate, input) in candidates.into_iter().zip(&inputs) {
                    if input.is_some()
                        && let Some(c) = costs.next().flatten()
                    {
                        priced.push((c, candidate));
                    }
                }
            }
            _ => priced.extend(candidates.into_iter().map(|c| (constant, c))),
        }
        // The first output alone stands for the sampler's best only when it is priced.
        if first_is_cheapest && priced.is_empty() && sampled > 0 {
            return self.ranked_with(h, action, salt, Draw::All);
        }
        // A stable sort keeps the streams' own best-first order among equal costs. Viewpoints
        // handed out in sampling order are tried in that order: ranking them by their price
        // would bring back the nearest-first choice the baselines must not make.
        let sampling_order = kind == CostTerm::View
            && matches!(self.params.viewpoint_order, ViewpointOrder::Sampled { .. });
        if !sampling_order {
            priced.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        RankedCandidates {
            term: kind,
            sampled,
            candidates: priced,
        }
    }

    /// The hypothesis after `action` with `chosen` (a candidate of `ranked`) bound; `None`
    /// prices the action at the infeasibility penalty and binds nothing.
    pub(crate) fn advance(
        &self,
        h: &Hypothesis,
        action: &SkeletonAction,
        ranked: &RankedCandidates,
        chosen: Option<(f64, ValueTable)>,
    ) -> Hypothesis {
        let mut next = h.clone();
        let feasible = chosen.is_some();
        let cost = match chosen {
            Some((c, chosen)) => {
                for p in self.problem.placeholders {
                    if let Some(v) = chosen.get(&p.name) {
                        next.bindings.insert(p.name.clone(), v.clone());
                    }
                }
                c
            }
            None => self.params.infeasible_penalty,
        };
        next.total += cost;
        next.estimates.push(ActionEstimate {
            action: action.pddl(),
            term: ranked.term,
            cost,
            candidates: ranked.sampled,
            feasible,
        });
        if let Some(ground) = self.problem.task.actions.get(action.id.index()) {
            next.state = self.problem.task.apply(ground, &h.state);
        }
        self.update_geometry(&mut next, action);
        next
    }

    /// Moves objects to where the pose fluent now says they rest (held ones are parked) and
    /// the robot to the action's configuration.
    fn update_geometry(&self, h: &mut Hypothesis, action: &SkeletonAction) {
        let mut resting: HashMap<&str, Option<&str>> = HashMap::new();
        for (i, atom) in self.problem.task.atoms.iter().enumerate() {
            if atom.predicate != self.problem.pose_fluent || atom.args.len() != 2 {
                continue;
            }
            let entry = resting.entry(atom.args[0].as_str()).or_insert(None);
            if h.state.contains(i) {
                *entry = Some(atom.args[1].as_str());
            }
        }
        let mut moved = false;
        for (object, pose_name) in resting {
            let Some(id) = h.scene.find(object).map(|o| o.id()) else {
                continue;
            };
            let pose = match pose_name {
                Some(p) => match self.value_of(p, h, &ValueTable::new()) {
                    Some(Value::Pose(pose)) => pose,
                    _ => continue,
                },
                None => parked(h.scene.find(object).map(|o| *o.pose())),
            };
            if h.scene.find(object).is_some_and(|o| *o.pose() != pose)
                && h.scene.set_pose(id, pose).is_ok()
            {
                moved = true;
            }
        }
        if moved {
            h.world = CollisionWorld::new(&h.scene);
        }
        if let Some(q) = action
            .args
            .iter()
            .rev()
            .filter_map(|a| h.bindings.get(a).or_else(|| self.problem.values.get(a)))
            .find_map(|v| v.as_conf().map(<[f64]>::to_vec))
            && q.len() == h.robot.conf.len()
        {
            h.robot.conf = q;
        }
    }
}

/// Where a held object waits in a hypothetical scene: `current` moved far below the
/// workspace, where it neither occludes nor collides but streams still find its shape.
pub fn parked(current: Option<Pose>) -> Pose {
    let mut pose = current.unwrap_or_else(Pose::identity);
    pose.translation.vector.z = PARKED_Z;
    pose
}
