//! The search entry point: optimal A* for one plan, bounded-graph enumeration for the K
//! cheapest loop-free plans.

use hashbrown::HashMap;

use super::error::SearchError;
use super::heuristic::{Heuristic, HeuristicKind};
use super::limits::{Budget, SearchLimits};
use super::plan::{Plan, SearchResult, SearchStats, SearchStatus};
use super::plan_identity::PlanIdentity;
use super::prune::disable_idle_moves;
use super::queue::within;
use super::race::race;
use super::simplify::simplify_derived;
use super::state_space::{ExploreStop, StateSpace};
use super::top_k::{enumerate, goal_distances};
use crate::task::{ActionId, Conjunction, GroundTask};

/// Expansions into the last cost layer of a top-K round before its partial graph is first
/// enumerated.
const FIRST_LOOK_EXPANSIONS: usize = 256;

/// The heuristic to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HeuristicChoice {
    /// Race A* under LM-cut against blind A* (equal shares of one thread) and keep the
    /// search that finishes first; the statistics describe that search.
    #[default]
    Auto,
    /// A fixed choice.
    Fixed(HeuristicKind),
}

impl HeuristicChoice {
    /// The choices by name, as configs and the CLI spell them.
    pub const NAMES: [&'static str; 4] = ["auto", "lmcut", "hmax", "blind"];

    /// Parses `auto`, `lmcut`, `hmax` or `blind`.
    pub fn parse(text: &str) -> Option<HeuristicChoice> {
        match text.to_ascii_lowercase().as_str() {
            "auto" => Some(HeuristicChoice::Auto),
            "lmcut" => Some(HeuristicChoice::Fixed(HeuristicKind::LmCut)),
            "hmax" => Some(HeuristicChoice::Fixed(HeuristicKind::HMax)),
            "blind" => Some(HeuristicChoice::Fixed(HeuristicKind::Blind)),
            _ => None,
        }
    }

    /// The choice's name (the inverse of [`HeuristicChoice::parse`]).
    pub fn name(self) -> &'static str {
        match self {
            HeuristicChoice::Auto => "auto",
            HeuristicChoice::Fixed(kind) => kind.name(),
        }
    }
}

impl serde::Serialize for HeuristicChoice {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// What to search for.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchConfig {
    /// Number of plans wanted (1: one optimal plan).
    pub k: usize,
    /// Budgets.
    pub limits: SearchLimits,
    /// The heuristic.
    pub heuristic: HeuristicChoice,
    /// When two of the K plans count as one.
    pub identity: PlanIdentity,
}

impl Default for SearchConfig {
    fn default() -> Self {
        SearchConfig {
            k: 1,
            limits: SearchLimits::default(),
            heuristic: HeuristicChoice::Auto,
            identity: PlanIdentity::Sequence,
        }
    }
}

impl SearchConfig {
    /// A configuration asking for the `k` cheapest plans.
    pub fn top_k(k: usize) -> Self {
        SearchConfig {
            k,
            ..SearchConfig::default()
        }
    }
}

/// Finds the `config.k` cheapest distinct loop-free plans of `task`, in nondecreasing cost
/// (length in unit-cost tasks). With `k = 1` the plan is optimal.
pub fn search(task: &GroundTask, config: &SearchConfig) -> Result<SearchResult, SearchError> {
    validate(task)?;
    if config.k == 0 {
        return Err(SearchError::ZeroPlansRequested(0));
    }
    let budget = Budget::new(config.limits.clone());
    // Plans index actions, which simplification keeps in place.
    let simplified = simplify_derived(task);
    let original = task;
    let task = simplified.as_ref().unwrap_or(original);
    // Pruning that keeps an optimal plan but not every plan: only for k = 1.
    let pruned = (config.k == 1).then(|| disable_idle_moves(task)).flatten();
    let task = pruned.as_ref().unwrap_or(task);
    let labels = duplicate_labels(original);
    let top_k = config.k > 1;
    let new_space = |kind| StateSpace::new(task, Heuristic::new(task, kind), top_k, labels.clone());
    let (first, others, standby) = match config.heuristic {
        HeuristicChoice::Auto => {
            // LM-cut's cost per state grows with the operators conditional effects and
            // axioms add to the relaxation (on citycar an expansion takes milliseconds
            // where h_max takes microseconds): there h_max waits on standby, and joins the
            // race when LM-cut's measured cost per expansion shows it (see `race`).
            let standby = (has_conditional_effects(task) || task.has_axioms())
                .then(|| new_space(HeuristicKind::HMax));
            (
                new_space(HeuristicKind::LmCut),
                vec![new_space(HeuristicKind::Blind)],
                standby,
            )
        }
        HeuristicChoice::Fixed(kind) => (new_space(kind), Vec::new(), None),
    };
    // Phase 1: A* to the cheapest goal (racing the heuristics when the choice is automatic).
    let (mut space, phase_one) = race(first, others, standby, &budget);
    let mut stats = SearchStats {
        ground_actions: original.actions.len(),
        heuristic: Some(space.heuristic_kind()),
        initial_h: space.initial_h,
        ..SearchStats::default()
    };
    let finish = |space: &StateSpace<'_>, mut stats: SearchStats, plans, status| {
        stats.expanded = space.expanded;
        stats.generated = space.generated;
        stats.reopened = space.reopened;
        stats.states = space.num_states();
        stats.time = budget.elapsed();
        Ok(SearchResult {
            plans,
            status,
            stats,
        })
    };
    let goal = match phase_one {
        Err(cut) => return finish(&space, stats, Vec::new(), SearchStatus::Cut(cut)),
        Ok(ExploreStop::Goal(s)) => s,
        Ok(_) => return finish(&space, stats, Vec::new(), SearchStatus::NoPlan),
    };
    let optimal = space.g(goal);
    stats.bound = optimal;
    if !top_k {
        let plan = Plan {
            actions: space.path_to(goal),
            cost: optimal,
        };
        return finish(&space, stats, vec![plan], SearchStatus::Found);
    }

    // Phase 2: grow the bound until the bounded graph holds k loop-free plans. Within the
    // last cost layer (every open node at the bound) the plans cheaper than the bound are
    // all in the graph already, so the partial graph is enumerated now and then: ties at
    // the bound may be broken by whichever plans are found first.
    let mut bound = optimal;
    let mut best: Vec<Plan> = Vec::new();
    let mut look_after = FIRST_LOOK_EXPANSIONS.max(space.expanded);
    let mut new_bound = true;
    loop {
        if new_bound {
            stats.rounds += 1;
            stats.bound = bound;
            new_bound = false;
        }
        let explored = match space.explore_for(bound, false, &budget, look_after) {
            Ok(stop) => stop,
            Err(cut) => return finish(&space, stats, best, SearchStatus::Cut(cut)),
        };
        if explored.is_none() {
            let in_last_layer = space.open_min_f().is_none_or(|f| within(bound, f));
            if !in_last_layer {
                continue;
            }
        }
        let dist = goal_distances(&space);
        // Plans that observe nothing (no observing transition lies in the bounded graph) are
        // told apart by their sequences, under either identity.
        let observing = config
            .identity
            .observing()
            .filter(|o| observes_somewhere(&space, o.flags));
        let round = enumerate(
            &space,
            &dist,
            bound,
            config.k,
            labels.as_deref(),
            observing,
            &budget,
        );
        stats.prefixes = round.prefixes;
        if round.plans.len() >= best.len() {
            best = round
                .plans
                .into_iter()
                .map(|(actions, cost)| Plan { actions, cost })
                .collect();
        }
        if let Some(cut) = round.cut {
            return finish(&space, stats, best, SearchStatus::Cut(cut));
        }
        if best.len() >= config.k {
            return finish(&space, stats, best, SearchStatus::Found);
        }
        let Some(explored) = explored else {
            // Looks double in spacing, so they cost at most as much as the final one.
            look_after = look_after.saturating_mul(2);
            continue;
        };
        let open_f = match explored {
            ExploreStop::Bounded(f) => f,
            _ => f64::INFINITY,
        };
        let candidate = open_f.min(round.next_bound);
        if !candidate.is_finite() {
            // The graph is complete and no pruned extension remains.
            return finish(&space, stats, best, SearchStatus::AllPlansFound);
        }
        // The first rounds step to the next candidate exactly; afterwards the gap to the
        // optimum doubles, so many distinct cost values cost few rounds.
        bound = if stats.rounds < 4 {
            candidate
        } else {
            candidate.max(optimal + 2.0 * (bound - optimal))
        };
        new_bound = true;
        if let Err(cut) = budget.check_time() {
            return finish(&space, stats, best, SearchStatus::Cut(cut));
        }
    }
}

/// Whether some recorded transition of `space` is an observing action.
fn observes_somewhere(space: &StateSpace<'_>, observing: &[bool]) -> bool {
    (0..space.num_states()).any(|s| {
        space
            .transitions(crate::search::StateId(s as u32))
            .iter()
            .any(|tr| observing.get(tr.action.index()).copied().unwrap_or(false))
    })
}

/// True when some action has an effect with a condition.
fn has_conditional_effects(task: &GroundTask) -> bool {
    task.actions
        .iter()
        .any(|a| a.effects.iter().any(|e| !e.condition.is_empty()))
}

/// When some actions print identically, a label per action naming the first such action.
fn duplicate_labels(task: &GroundTask) -> Option<Vec<u32>> {
    let mut first: HashMap<String, u32> = HashMap::with_capacity(task.actions.len());
    let mut labels = Vec::with_capacity(task.actions.len());
    let mut any = false;
    for (i, a) in task.actions.iter().enumerate() {
        let l = *first.entry(a.pddl()).or_insert(i as u32);
        any |= l != i as u32;
        labels.push(l);
    }
    any.then_some(labels)
}

/// Rejects tasks search cannot run on safely (grounding never produces them, but a task
/// may be built by hand).
fn validate(task: &GroundTask) -> Result<(), SearchError> {
    let n = task.atoms.len();
    let expected = n.div_ceil(64);
    if task.init.words().len() != expected {
        return Err(SearchError::InitialStateSize {
            words: task.init.words().len(),
            expected,
            atoms: n,
        });
    }
    let check = |c: &Conjunction, context: &dyn Fn() -> String| match c
        .pos
        .iter()
        .chain(&c.neg)
        .find(|a| a.index() >= n)
    {
        Some(a) => Err(SearchError::AtomOutOfRange {
            context: context(),
            atom: a.0,
            atoms: n,
        }),
        None => Ok(()),
    };
    check(&task.goal, &|| "the goal".to_string())?;
    for a in &task.actions {
        let ctx = || format!("action `{}`", a.pddl());
        check(&a.precondition, &ctx)?;
        for e in &a.effects {
            check(&e.condition, &ctx)?;
            let ids = Conjunction {
                pos: e.add.clone(),
                neg: e.del.clone(),
            };
            check(&ids, &ctx)?;
        }
        if !(a.cost.is_finite() && a.cost >= 0.0) && task.has_costs {
            return Err(SearchError::InvalidActionCost {
                action: a.pddl(),
                cost: a.cost,
            });
        }
    }
    for ax in task.axiom_layers.iter().flatten() {
        let ctx = || format!("the axiom for atom #{}", ax.head.0);
        check(&ax.body, &ctx)?;
        let head = Conjunction {
            pos: vec![ax.head],
            neg: Vec::new(),
        };
        check(&head, &ctx)?;
    }
    Ok(())
}

/// Checks that `actions` is applicable from the initial state and reaches the goal,
/// returning its cost, or the index of the first inapplicable action (`Err(len)` when the
/// goal fails at the end).
pub fn plan_cost(task: &GroundTask, actions: &[ActionId]) -> Result<f64, usize> {
    let mut state = task.initial_state();
    let mut cost = 0.0;
    for (i, a) in actions.iter().enumerate() {
        let Some(action) = task.actions.get(a.index()) else {
            return Err(i);
        };
        if !task.applicable(action, &state) {
            return Err(i);
        }
        state = task.apply(action, &state);
        cost += super::successors::action_cost(task, action);
    }
    if task.is_goal(&state) {
        Ok(cost)
    } else {
        Err(actions.len())
    }
}

#[cfg(test)]
#[path = "planner_tests.rs"]
mod tests;
