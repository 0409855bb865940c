//! The automatic heuristic choice: optimal searches under different admissible heuristics
//! take turns on one thread, and the first to prove a result wins. Turns are measured in
//! deterministic work units ([`StateSpace::work`]), not wall time, so the winner and hence
//! the plans never depend on machine load.
//!
//! Which heuristic pays off cannot be told in advance: LM-cut prunes most states in
//! logistics-like tasks but costs far more per state than it saves in tasks like termes or
//! optical telegraphs, where blind search is an order of magnitude faster. Every lane is
//! optimal, so whichever finishes first answers correctly. A search is done when its
//! smallest open `f` reaches the optimal cost, so the lane whose smallest open `f` is
//! strictly highest (the leader) gets [`LEADER_SHARE`] times the others' work together: the
//! race costs 4/3 of the faster search when that one leads, however many lanes race.

use super::limits::{Budget, LimitReached};
use super::state_space::{ExploreStop, StateSpace};

/// Work one turn aims at (about a millisecond): short enough that a lane that would finish
/// quickly is not held up long, long enough that switching costs nothing measurable.
const TURN_WORK: u64 = 500_000;

/// Expansions of a lane's first turn (later turns adapt to `TURN_WORK`).
const FIRST_TURN_EXPANSIONS: usize = 16;

/// Most expansions of one turn.
const MAX_TURN_EXPANSIONS: usize = 1 << 20;

/// Time share of the lane whose smallest open `f` is strictly the highest, against all the
/// other lanes together.
const LEADER_SHARE: u64 = 3;

/// How many times the standby lane's work per expansion the first lane's must reach for
/// the standby lane to join. LM-cut under conditional effects (citycar) costs far more per
/// expansion than h_max; on assembly, where a third lane only slows the race, they are
/// within a few times of each other. Set on those two tasks.
const STANDBY_RATIO: u64 = 20;

/// Expansions of the first lane before its cost per expansion is judged.
const STANDBY_JUDGED_AFTER: usize = 256;

struct Lane<'t> {
    space: StateSpace<'t>,
    /// Waiting to join (takes no turns).
    standby: bool,
    /// Work done so far.
    used: u64,
    expansions: usize,
    failed: Option<LimitReached>,
    /// Smallest open `f` after the last turn (the lower bound this lane has proved).
    bound: f64,
}

/// Runs A* to the first goal (or exhaustion) in `first` and every space of `others` by
/// turns and returns the space that finished first with its result. A lane that hits a
/// state limit drops out while another continues; a time limit ends the race. With every
/// lane out, the first lane's space and its limit are returned.
///
/// A `standby` space takes one short turn to measure its cost per expansion, then waits
/// until the first lane's cost per expansion (after [`STANDBY_JUDGED_AFTER`] expansions)
/// is [`STANDBY_RATIO`] times its own, and then races like the others.
pub(crate) fn race<'t>(
    first: StateSpace<'t>,
    others: Vec<StateSpace<'t>>,
    standby: Option<StateSpace<'t>>,
    budget: &Budget,
) -> (StateSpace<'t>, Result<ExploreStop, LimitReached>) {
    if others.is_empty() && standby.is_none() {
        let mut space = first;
        let result = space.explore(f64::INFINITY, true, budget);
        return (space, result);
    }
    let lane = |space| Lane {
        space,
        standby: false,
        used: 0,
        expansions: FIRST_TURN_EXPANSIONS,
        failed: None,
        bound: 0.0,
    };
    let mut lanes: Vec<Lane<'t>> = std::iter::once(first).chain(others).map(lane).collect();
    if let Some(space) = standby {
        let mut waiting = lane(space);
        let before = waiting.space.work();
        match waiting
            .space
            .explore_for(f64::INFINITY, true, budget, FIRST_TURN_EXPANSIONS)
        {
            Ok(Some(stop)) => return (waiting.space, Ok(stop)),
            Ok(None) => {}
            Err(why) => waiting.failed = Some(why),
        }
        waiting.used = waiting.space.work().saturating_sub(before);
        waiting.standby = true;
        lanes.push(waiting);
    }
    for lane in &mut lanes {
        lane.bound = lane.space.open_min_f().unwrap_or(f64::INFINITY);
    }
    loop {
        wake_standby(&mut lanes);
        let live = || lanes.iter().filter(|l| l.failed.is_none() && !l.standby);
        let top = live().map(|l| l.bound).fold(f64::NEG_INFINITY, f64::max);
        let leaders = live().filter(|l| l.bound == top).count();
        let Some(i) = lanes
            .iter()
            .enumerate()
            .filter(|(_, l)| l.failed.is_none() && !l.standby)
            .min_by_key(|(_, l)| {
                if leaders == 1 && l.bound == top {
                    // The leader's share of the time stays LEADER_SHARE : 1 against all the
                    // others together, however many race.
                    l.used / (LEADER_SHARE * (live().count() as u64).saturating_sub(1).max(1))
                } else {
                    l.used
                }
            })
            .map(|(i, _)| i)
        else {
            let first = lanes.swap_remove(0);
            let why = first.failed.unwrap_or(LimitReached::States(0));
            return (first.space, Err(why));
        };
        let lane = &mut lanes[i];
        let before = lane.space.work();
        let result = lane
            .space
            .explore_for(f64::INFINITY, true, budget, lane.expansions);
        let took = lane.space.work().saturating_sub(before);
        lane.used += took;
        lane.bound = lane.space.open_min_f().unwrap_or(f64::INFINITY);
        match result {
            Ok(Some(stop)) => return (lanes.swap_remove(i).space, Ok(stop)),
            Ok(None) => {
                // Aim the next turn at `TURN_WORK`, changing by at most 4× per turn.
                let per = took / lane.expansions as u64;
                let want = match per {
                    0 => lane.expansions * 4,
                    per => (TURN_WORK / per) as usize,
                };
                lane.expansions = want
                    .clamp(lane.expansions / 4, lane.expansions.saturating_mul(4))
                    .clamp(1, MAX_TURN_EXPANSIONS);
            }
            Err(why @ LimitReached::Time(_)) => {
                return (lanes.swap_remove(i).space, Err(why));
            }
            Err(why) => lane.failed = Some(why),
        }
    }
}

/// Lets a standby lane join once the first lane's work per expansion reaches
/// [`STANDBY_RATIO`] times the standby lane's (both measured on their own turns so far).
fn wake_standby(lanes: &mut [Lane<'_>]) {
    let per = |l: &Lane<'_>| l.used / (l.space.expanded as u64).max(1);
    let Some(first_per) = lanes
        .first()
        .filter(|f| f.space.expanded >= STANDBY_JUDGED_AFTER)
        .map(per)
    else {
        return;
    };
    // A lane that joins starts level with the least-served racer, not far behind all.
    let least = lanes
        .iter()
        .filter(|l| l.failed.is_none() && !l.standby)
        .map(|l| l.used)
        .min()
        .unwrap_or(0);
    for lane in lanes.iter_mut().skip(1) {
        if lane.standby && first_per > STANDBY_RATIO.saturating_mul(per(lane).max(1)) {
            lane.standby = false;
            lane.used = lane.used.max(least);
        }
    }
}
