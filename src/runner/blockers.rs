//! Which known objects stand in the way of grasping another: for each grasp the arm can
//! reach with every movable object gone, the movable bodies the arm or hand would hit there.
//!
//! Occluders alone (what covers the ghost's pixels) are not enough to offer the search: on a
//! crowded shelf the target at the back, and the occluders in front of it, can often be
//! grasped only after a neighbour is cleared. Offering those neighbours, with the sets of
//! them that clear each grasp, lets the search order the removals so that every pick in a
//! skeleton can refine, and lets pricing compare skeletons that differ in what they expose
//! rather than in which of them carries an infeasible pick.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::geometry::collision::{CollisionWorld, RobotCollisionChecker, robot_spheres_at};
use crate::geometry::{ObjectId, Pose, Scene, Shape};
use crate::scenario::reach::object_seed;
use crate::streams::{RobotContext, StreamContext, StreamId, StreamParams, StreamSet, Value};

use super::error::RunError;

/// The stream that proposes grasps of an object (the object-search domain's).
pub const GRASP_STREAM: &str = "sample-grasp";
/// The stream that solves a grasp's arm configuration (the object-search domain's).
pub const IK_STREAM: &str = "inverse-kinematics";
/// Most grasps drawn per object.
const MAX_GRASPS: usize = 64;
/// Most grasps whose obstructions are collected per object, in the sampler's order.
const MAX_OPTION_GRASPS: usize = 16;
/// How deep blockers of blockers are followed.
const MAX_DEPTH: usize = 3;
/// Most objects a fetchability test may plan to move (the loop offers at most six).
const FETCH_OFFER: usize = 6;
/// Objects whose centres lie farther apart than this (horizontally, metres) are taken not
/// to change each other's grasps: an object's options are remembered while it and the
/// objects nearer than this stay put.
const NEIGHBOURHOOD: f64 = 0.4;
/// Distances behind a grasp's TCP, along its approach, at which the hand is checked too
/// (the hand comes in from there), metres.
const APPROACH_OFFSETS: [f64; 2] = [0.05, 0.1];
/// A box around the Panda hand in the TCP frame (palm and finger roots), half extents and
/// centre, metres.
const HAND_HALF_EXTENTS: [f64; 3] = [0.035, 0.11, 0.05];
const HAND_CENTRE_Z: f64 = -0.07;

/// An object's pose and the poses of the movable objects near it, to the millimetre: while
/// these stay put, so do its grasp options.
type NeighbourhoodKey = (String, Vec<(String, [i64; 3])>);

/// Finds grasp blockers with the grasp and IK streams that refinement uses, remembering
/// each object's options while its neighbourhood stays put.
pub struct GraspBlockers<'s> {
    streams: &'s StreamSet,
    grasp: StreamId,
    ik: StreamId,
    params: StreamParams,
    options: HashMap<NeighbourhoodKey, Option<GraspOptions>>,
}

impl<'s> GraspBlockers<'s> {
    /// Blockers found with `streams`' grasp and IK streams ([`GRASP_STREAM`], [`IK_STREAM`])
    /// under `params`.
    pub fn new(streams: &'s StreamSet, params: &StreamParams) -> Result<Self, RunError> {
        let id = |name: &str| {
            streams.id(name).ok_or_else(|| {
                RunError::Setup(format!(
                    "object search needs the stream `{name}` to find what blocks a grasp"
                ))
            })
        };
        Ok(GraspBlockers {
            streams,
            grasp: id(GRASP_STREAM)?,
            ik: id(IK_STREAM)?,
            params: params.clone(),
            options: HashMap::new(),
        })
    }

    /// The ways `object` can be grasped in `scene` by `robot`: `[[]]` when the IK stream
    /// reaches one of its grasps as things stand; otherwise, for each grasp it reaches with
    /// every other movable object gone, the movable objects the arm or hand would hit
    /// there (nearest the robot first), the minimal such sets, smallest first. `None` when
    /// no grasp is reachable even then (or there is no such object).
    pub fn grasp_options_of(
        &mut self,
        scene: &Scene,
        world: &CollisionWorld,
        robot: &RobotContext,
        object: &str,
    ) -> Option<GraspOptions> {
        let key = neighbourhood_key(scene, object)?;
        if let Some(known) = self.options.get(&key) {
            return known.clone();
        }
        let found = self.options_now(scene, world, robot, object);
        self.options.insert(key, found.clone());
        found
    }

    /// Whether `target` can be fetched in `scene`: a grasp reaches it as things stand, or
    /// one of its grasp options can be cleared by moving objects that can themselves be
    /// picked (in some order). An object hidden behind one no grasp reaches, say, cannot.
    pub fn fetchable(&mut self, scene: &Scene, robot: &RobotContext, target: &str) -> bool {
        let world = CollisionWorld::new(scene);
        match self.grasp_options_of(scene, &world, robot, target) {
            None => false,
            Some(options) if options.iter().any(Vec::is_empty) => true,
            Some(_) => self
                .obstructions(scene, robot, target, &[], FETCH_OFFER)
                .options
                .iter()
                .any(|(o, _)| o == target),
        }
    }

    /// [`GraspBlockers::grasp_options_of`] without the memory.
    fn options_now(
        &self,
        scene: &Scene,
        world: &CollisionWorld,
        robot: &RobotContext,
        object: &str,
    ) -> Option<GraspOptions> {
        let o = scene.find(object)?;
        let (id, pose) = (o.id(), *o.pose());
        let seed = object_seed(object, &pose);
        let here = StreamContext {
            scene: Some(scene),
            collision: Some(world),
            robot: Some(robot),
            fluents: &[],
            params: &self.params,
            seed,
        };
        let symbol = Value::Symbol(object.to_string());
        let grasps: Vec<Value> = self
            .streams
            .call(self.grasp, std::slice::from_ref(&symbol), &here, MAX_GRASPS)
            .ok()?
            .into_iter()
            .filter_map(|out| out.values.into_iter().next())
            .collect();
        let configuration = |grasp: &Value, ctx: &StreamContext<'_>| {
            let inputs = [symbol.clone(), Value::Pose(pose), grasp.clone()];
            let out = self.streams.call(self.ik, &inputs, ctx, 1).ok()?;
            match out.into_iter().next()?.values.into_iter().next()? {
                Value::Conf(q) => Some(q),
                _ => None,
            }
        };
        if grasps.iter().any(|g| configuration(g, &here).is_some()) {
            return Some(vec![Vec::new()]);
        }
        // Alone with the fixtures: which grasps the arm reaches at all, and what it would
        // hit there among the objects now gone.
        let mut bare = scene.clone();
        let others: Vec<ObjectId> = scene
            .movable_objects()
            .map(|m| m.id())
            .filter(|m| *m != id)
            .collect();
        for other in &others {
            bare.remove(*other);
        }
        let bare_world = CollisionWorld::new(&bare);
        let alone = here.with_scene(&bare, &bare_world);
        let checker = RobotCollisionChecker::new(&robot.model, world, robot.world_from_base)
            .ignoring_objects([id]);
        let hand = Shape::Box {
            half_extents: nalgebra::Vector3::from(HAND_HALF_EXTENTS),
        };
        let mut sets: Vec<Vec<ObjectId>> = Vec::new();
        for grasp in &grasps {
            if sets.len() >= MAX_OPTION_GRASPS {
                break;
            }
            let (Value::Grasp(g), Some(q)) = (grasp, configuration(grasp, &alone)) else {
                continue;
            };
            let Ok((spheres, _)) = robot_spheres_at(&robot.model, &robot.world_from_base, &q)
            else {
                continue;
            };
            let mut hit: Vec<ObjectId> = checker.scene_bodies_hit_by(&spheres);
            let tcp = pose * g.object_from_tcp;
            for back in APPROACH_OFFSETS {
                let palm = tcp * nalgebra::Translation3::new(0.0, 0.0, HAND_CENTRE_Z - back);
                hit.extend(world.shape_contacts(&hand, &palm, &[id]));
            }
            hit.sort();
            hit.dedup();
            hit.retain(|b| scene.object(*b).is_some_and(|o| o.is_movable()));
            sets.push(hit);
        }
        if sets.is_empty() {
            return None;
        }
        let robot_xy = robot.world_from_base.translation.vector;
        let named = |set: &[ObjectId]| {
            let mut named: Vec<(f64, String)> = set
                .iter()
                .filter_map(|b| scene.object(*b))
                .map(|o| {
                    let distance = (o.pose().translation.vector - robot_xy).xy().norm();
                    (distance, o.name().to_string())
                })
                .collect();
            // Nearest the robot first: those come off the shelf first.
            named.sort_by(|a, b| a.0.total_cmp(&b.0).then_with(|| a.1.cmp(&b.1)));
            named.into_iter().map(|(_, n)| n).collect::<Vec<String>>()
        };
        Some(minimal_sets(sets.iter().map(|s| named(s)).collect()))
    }

    /// The objects to offer the search as movable: `occluders` (most occluding first) and,
    /// before each of them and before `target`, what blocks its grasps, blockers of blockers
    /// up to a small depth; at most `max`, prerequisites before what they clear. With them,
    /// how each offered object and `target` can be cleared for a grasp
    /// ([`Obstructions::options`]).
    pub fn obstructions(
        &mut self,
        scene: &Scene,
        robot: &RobotContext,
        target: &str,
        occluders: &[String],
        max: usize,
    ) -> Obstructions {
        let world = CollisionWorld::new(scene);
        let mut roots: Vec<&str> = vec![target];
        roots.extend(occluders.iter().map(String::as_str));
        // The roots' options do not depend on one another: those not remembered are found in
        // parallel. Deeper blockers are found as the walk meets them.
        let missing: Vec<(&str, NeighbourhoodKey)> = roots
            .iter()
            .filter_map(|&root| Some((root, neighbourhood_key(scene, root)?)))
            .filter(|(_, key)| !self.options.contains_key(key))
            .collect();
        let this = &*self;
        let found: Vec<(NeighbourhoodKey, Option<GraspOptions>)> = missing
            .into_par_iter()
            .map(|(root, key)| (key, this.options_now(scene, &world, robot, root)))
            .collect();
        self.options.extend(found);
        let mut known: HashMap<String, Option<GraspOptions>> = HashMap::new();
        let mut offered: Vec<String> = Vec::new();
        let mut visiting: Vec<String> = Vec::new();
        for root in roots {
            let mut walk = Walk {
                scene,
                world: &world,
                robot,
                target,
                visiting: &mut visiting,
                offered: &mut offered,
                known: &mut known,
            };
            self.visit(&mut walk, root, 0);
        }
        offered.truncate(max);
        let (options, stuck) = clearable_options(&offered, target, &known);
        // A skeleton that picks one of these carries the infeasibility penalty whatever
        // else it does, and crowds out of the K skeletons those that could work.
        offered.retain(|o| !stuck.contains(o));
        Obstructions { offered, options }
    }

    fn visit(&mut self, walk: &mut Walk<'_>, object: &str, depth: usize) {
        if walk.offered.iter().any(|o| o == object) || walk.visiting.iter().any(|o| o == object) {
            return;
        }
        walk.visiting.push(object.to_string());
        // Every offered object's options are known, even where the walk stops following
        // blockers: one taken for free would make a pick that no grasp reaches look feasible
        // to the search, and every skeleton through it would carry the penalty.
        let options = match walk.known.get(object) {
            Some(known) => known.clone(),
            None => {
                let found = self.grasp_options_of(walk.scene, walk.world, walk.robot, object);
                walk.known.insert(object.to_string(), found.clone());
                found
            }
        };
        if depth < MAX_DEPTH {
            for b in options.iter().flatten().flatten() {
                self.visit(walk, b, depth + 1);
            }
        }
        walk.visiting.pop();
        if object != walk.target && !walk.offered.iter().any(|o| o == object) {
            walk.offered.push(object.to_string());
        }
    }
}

/// The ways to clear one object for a grasp: each a set of objects that must all be moved
/// first (an empty set: nothing is in the way).
pub type GraspOptions = Vec<Vec<String>>;

/// The key under which `object`'s options are remembered in `scene`.
fn neighbourhood_key(scene: &Scene, object: &str) -> Option<NeighbourhoodKey> {
    let o = scene.find(object)?;
    let at = o.pose().translation.vector;
    let mm = |p: &Pose| {
        let t = p.translation.vector;
        [t.x, t.y, t.z].map(|c| (c * 1e3).round() as i64)
    };
    let mut near: Vec<(String, [i64; 3])> = scene
        .movable_objects()
        .filter(|m| (m.pose().translation.vector - at).xy().norm() < NEIGHBOURHOOD)
        .map(|m| (m.name().to_string(), mm(m.pose())))
        .collect();
    near.sort();
    Some((object.to_string(), near))
}

/// The sets of `sets` that contain no other (each once), smallest first, then by name.
fn minimal_sets(mut sets: Vec<Vec<String>>) -> GraspOptions {
    sets.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    sets.dedup();
    let mut kept: GraspOptions = Vec::new();
    for set in sets {
        if !kept.iter().any(|k| k.iter().all(|o| set.contains(o))) {
            kept.push(set);
        }
    }
    kept
}

/// The objects offered to the search as movable, and what stands in the way of what.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Obstructions {
    /// The offered objects, prerequisites before what they clear.
    pub offered: Vec<String>,
    /// For each offered object (and the target) that no grasp reaches as things stand, the
    /// ways to clear it: sets of offered objects to move first, any one set enough. Only
    /// sets that can themselves be cleared in some order are kept, so a plan exists that
    /// honours them; a target with none is left unconstrained (its pick is priced, and
    /// fails, as it stands), and an offered object with none is not offered.
    pub options: Vec<(String, GraspOptions)>,
}

impl Obstructions {
    /// The offered objects, each with what must be moved before it can be grasped, and the
    /// same for the target: `a, b (after a), target (after a + b | c)`.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = Vec::new();
        let described = |o: &str| match self.options.iter().find(|(n, _)| n == o) {
            Some((_, options)) => {
                let sets: Vec<String> = options.iter().map(|s| s.join(" + ")).collect();
                format!("{o} (after {})", sets.join(" | "))
            }
            None => o.to_string(),
        };
        parts.extend(self.offered.iter().map(|o| described(o)));
        for (o, _) in &self.options {
            if !self.offered.contains(o) {
                parts.push(described(o));
            }
        }
        if parts.is_empty() {
            "none".into()
        } else {
            parts.join(", ")
        }
    }
}

/// The grasp options of `offered` and `target` that a plan can honour, and the offered
/// objects no plan can pick. The objects that can be cleared are found as a least fixpoint:
/// one whose options are unknown (not looked at) counts as clear, since nothing better is
/// known of it; an offered object that no grasp reaches even with every other movable
/// object gone (the same 64 grasps and IK that pricing tries) cannot be cleared, nor can
/// one whose every option needs an object that cannot be cleared or is not offered. Each
/// constrained object keeps the options made of clear objects alone. The target is never
/// ruled out: its pick is the goal, and an unreachable ghost is priced, not dropped.
fn clearable_options(
    offered: &[String],
    target: &str,
    known: &HashMap<String, Option<GraspOptions>>,
) -> (Vec<(String, GraspOptions)>, Vec<String>) {
    let movable = |o: &str| o != target && offered.iter().any(|x| x == o);
    let subjects: Vec<&str> = offered.iter().map(String::as_str).chain([target]).collect();
    // Each subject's options restricted to offered objects; `None` when it is free.
    let restricted: Vec<(&str, Option<GraspOptions>)> = subjects
        .iter()
        .map(|&o| match known.get(o) {
            Some(None) if o != target => (o, Some(GraspOptions::new())),
            Some(Some(options)) if !options.iter().any(Vec::is_empty) => {
                let usable: GraspOptions = options
                    .iter()
                    .filter(|set| set.iter().all(|b| movable(b)))
                    .cloned()
                    .collect();
                (o, Some(usable))
            }
            _ => (o, None),
        })
        .collect();
    let mut clear: Vec<&str> = restricted
        .iter()
        .filter(|(_, r)| r.is_none())
        .map(|(o, _)| *o)
        .collect();
    loop {
        let before = clear.len();
        for (o, r) in &restricted {
            if clear.contains(o) {
                continue;
            }
            if r.iter()
                .flatten()
                .any(|set| set.iter().all(|b| clear.contains(&b.as_str())))
            {
                clear.push(o);
            }
        }
        if clear.len() == before {
            break;
        }
    }
    let stuck: Vec<String> = subjects
        .iter()
        .filter(|o| **o != target && !clear.contains(o))
        .map(|o| o.to_string())
        .collect();
    let options = restricted
        .into_iter()
        .filter_map(|(o, r)| {
            let kept: GraspOptions = r?
                .into_iter()
                .filter(|set| set.iter().all(|b| clear.contains(&b.as_str())))
                .collect();
            (!kept.is_empty()).then(|| (o.to_string(), kept))
        })
        .collect();
    (options, stuck)
}

/// Where the walk over blockers of blockers stands: the objects on the current path, those
/// offered so far, and the blockers found so far in this scene.
struct Walk<'w> {
    scene: &'w Scene,
    world: &'w CollisionWorld,
    robot: &'w RobotContext,
    target: &'w str,
    visiting: &'w mut Vec<String>,
    offered: &'w mut Vec<String>,
    known: &'w mut HashMap<String, Option<GraspOptions>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn known(entries: &[(&str, Option<&[&[&str]]>)]) -> HashMap<String, Option<GraspOptions>> {
        entries
            .iter()
            .map(|(o, options)| {
                let options = options.map(|sets| {
                    sets.iter()
                        .map(|set| set.iter().map(|b| b.to_string()).collect())
                        .collect()
                });
                (o.to_string(), options)
            })
            .collect()
    }

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn regression_unpickable_occluders_were_offered_as_free() {
        // `bottle` no grasp reaches even alone; `box` needs `bottle` moved first; `can` needs
        // `jar`, which is not offered; `cup` is free. The target needs `cup` or `box`.
        let known = known(&[
            ("bottle", None),
            ("box", Some(&[&["bottle"]])),
            ("can", Some(&[&["jar"]])),
            ("cup", Some(&[&[]])),
            ("target", Some(&[&["cup"], &["box"]])),
        ]);
        let offered = names(&["bottle", "box", "can", "cup"]);
        let (options, stuck) = clearable_options(&offered, "target", &known);
        assert_eq!(stuck, names(&["bottle", "box", "can"]));
        assert_eq!(options, vec![("target".to_string(), vec![names(&["cup"])])]);
    }

    #[test]
    fn an_unreachable_target_is_priced_not_ruled_out() {
        let known = known(&[("target", None), ("cup", Some(&[&[]]))]);
        let (options, stuck) = clearable_options(&names(&["cup"]), "target", &known);
        assert!(options.is_empty() && stuck.is_empty());
    }
}
