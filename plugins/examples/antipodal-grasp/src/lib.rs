//! `sample-grasp-antipodal`: an example imagine-tamp plugin providing a continuous antipodal
//! grasp sampler for a parallel-jaw gripper.
//!
//! The built-in `sample-grasp` enumerates a fixed fan of top and side grasps. This sampler
//! draws from the continuous set instead: any closing axis with facing contacts (opposite box
//! faces, cylinder and ball diameters within the friction cone, a short cylinder's caps),
//! any approach direction perpendicular to it that does not come from below, any insertion
//! depth the palm allows and any lateral offset that keeps the finger pads on the contact
//! region. That finds grasps of tilted objects and of objects in tight spots that the fixed
//! fan misses, at the price of less predictable grasps. It does not check the hand against
//! other bodies: the IK and collision streams downstream do.
//!
//! Draws come in rounds of [`ROUND`], each yielded best first by [`reach_score`]: most
//! uniformly drawn approaches come from beside or behind the object, where an arm standing
//! in front of it cannot reach, and a planner tries only the first few grasps of an object
//! (`planner.samples_per_action`, 8 by default), so those should be the ones it can reach.
//!
//! Bind it in a run config:
//!
//! ```toml
//! [streams]
//! sample-grasp = { plugin = "target/release/libantipodal_grasp.so", stream = "sample-grasp-antipodal" }
//! ```

pub mod antipodal;
pub mod rng;

use imagine_tamp_plugin_sdk::{
    Context, Grasp, Inputs, Pose, Shape, Stream, StreamArity, StreamError, StreamInstance,
    StreamKind, StreamOutput, Value, export_plugin,
};

use antipodal::{Gripper, reach_score, sample, ungraspable_reason};
use rng::SplitMix64;

/// The stream: `(?o) → (?g)`, grasps of the scene object named `?o`.
#[derive(Debug, Clone)]
pub struct AntipodalGraspSampler {
    gripper: Gripper,
    max_grasps: usize,
    attempts_per_grasp: usize,
}

impl Default for AntipodalGraspSampler {
    fn default() -> Self {
        AntipodalGraspSampler::new(Gripper::panda(), 64, 200)
    }
}

impl AntipodalGraspSampler {
    /// Grasps for `gripper`: at most `max_grasps` per object, each found within
    /// `attempts_per_grasp` draws or the instance is exhausted.
    pub fn new(gripper: Gripper, max_grasps: usize, attempts_per_grasp: usize) -> Self {
        AntipodalGraspSampler {
            gripper,
            max_grasps,
            attempts_per_grasp: attempts_per_grasp.max(1),
        }
    }
}

/// Grasps drawn per round, before they are ranked.
pub const ROUND: usize = 16;

/// The grasps of one object, drawn lazily, a round at a time.
struct Grasps {
    shape: Shape,
    pose: Pose,
    /// Where the robot's base stands, world frame.
    base: [f64; 3],
    gripper: Gripper,
    rng: SplitMix64,
    /// Grasps still to be drawn.
    remaining: usize,
    attempts: usize,
    /// The current round, worst first (yielded from the back).
    round: Vec<Grasp>,
}

impl Grasps {
    /// Draws the next round: up to [`ROUND`] grasps (fewer when `remaining` or the attempts
    /// run out), ranked.
    fn refill(&mut self) {
        let wanted = ROUND.min(self.remaining);
        let mut drawn: Vec<(f64, Grasp)> = Vec::with_capacity(wanted);
        let mut exhausted = false;
        while drawn.len() < wanted {
            let found = (0..self.attempts)
                .find_map(|_| sample(&self.shape, &self.pose, &self.gripper, &mut self.rng));
            match found {
                Some(c) => drawn.push((reach_score(&c.grasp, &self.pose, self.base), c.grasp)),
                // Nothing in a long run of draws: the feasible set is tiny, stop rather than
                // spin.
                None => {
                    exhausted = true;
                    break;
                }
            }
        }
        self.remaining = if exhausted {
            0
        } else {
            self.remaining - drawn.len()
        };
        // Best first, ties in draw order; stored reversed so `pop` yields the best.
        drawn.sort_by(|a, b| b.0.total_cmp(&a.0));
        self.round = drawn.into_iter().rev().map(|(_, g)| g).collect();
    }
}

impl StreamInstance for Grasps {
    fn next(&mut self) -> Result<Option<StreamOutput>, StreamError> {
        if self.round.is_empty() && self.remaining > 0 {
            self.refill();
        }
        Ok(self.round.pop().map(|g| StreamOutput::one(Value::Grasp(g))))
    }
}

impl Stream for AntipodalGraspSampler {
    fn name(&self) -> &str {
        "sample-grasp-antipodal"
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Sampler
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(1, 1)
    }

    fn description(&self) -> &str {
        "antipodal parallel-jaw grasps of a scene object, sampled over approach, depth and offset"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        ctx: &Context<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        let name = inputs.symbol(0)?;
        if !ctx.has_scene() {
            return Err(StreamError::failed(
                "needs the scene in its context to know the object's shape and pose",
            ));
        }
        let object = ctx.object(name).ok_or_else(|| {
            let known: Vec<&str> = ctx.objects().map(|o| o.name).collect();
            StreamError::bad_input(
                0,
                format!(
                    "`{name}` is not an object of the scene (objects: {})",
                    known.join(", ")
                ),
            )
        })?;
        let shape = object.shape.ok_or_else(|| {
            StreamError::bad_input(0, format!("`{name}` has a shape this plugin does not know"))
        })?;
        if let Some(reason) = ungraspable_reason(&shape, &self.gripper) {
            return Err(StreamError::failed(format!(
                "cannot grasp `{name}`: {reason}"
            )));
        }
        Ok(Box::new(Grasps {
            shape,
            pose: object.pose,
            base: ctx.robot_base().position,
            gripper: self.gripper.clone(),
            rng: SplitMix64::for_input(ctx.seed(), name),
            remaining: self.max_grasps,
            attempts: self.attempts_per_grasp,
            round: Vec::new(),
        }))
    }
}

export_plugin!("antipodal-grasp", [AntipodalGraspSampler::default()]);

#[cfg(test)]
mod tests {
    use super::*;
    use imagine_tamp_plugin_sdk::{GraspKind, OwnedContext};

    fn scene() -> OwnedContext {
        OwnedContext::new(11)
            .with_object(
                "soup-can",
                Shape::Cylinder {
                    radius: 0.033,
                    half_height: 0.05,
                },
                Pose::from_translation([0.6, 0.1, 0.55]),
                true,
            )
            .with_object(
                "crate",
                Shape::Box {
                    half_extents: [0.15, 0.1, 0.1],
                },
                Pose::from_translation([0.3, -0.3, 0.1]),
                true,
            )
    }

    fn grasps(ctx: &OwnedContext, object: &str) -> Result<Vec<StreamOutput>, StreamError> {
        let stream = AntipodalGraspSampler::default();
        let mut instance = stream.instantiate(&[Value::Symbol(object.into())], &ctx.context())?;
        let mut out = Vec::new();
        while let Some(o) = instance.next()? {
            out.push(o);
        }
        Ok(out)
    }

    #[test]
    fn draws_its_full_budget_of_grasps_deterministically() {
        let ctx = scene();
        let first = grasps(&ctx, "soup-can").unwrap();
        assert_eq!(first.len(), 64);
        assert_eq!(first, grasps(&ctx, "soup-can").unwrap());
        let kinds: Vec<GraspKind> = first
            .iter()
            .filter_map(|o| o.values[0].as_grasp().map(|g| g.kind))
            .collect();
        assert!(kinds.contains(&GraspKind::Top) && kinds.contains(&GraspKind::Side));
    }

    #[test]
    fn each_round_comes_best_first_for_an_arm_behind_the_object() {
        // The arm stands 0.6 m behind the can along -x: the best side grasps come along +x.
        let can = Pose::from_translation([0.6, 0.1, 0.55]);
        let base = Pose::from_translation([0.0, 0.1, 0.0]);
        let ctx = scene().with_robot(vec![0.0; 7], base);
        let all = grasps(&ctx, "soup-can").unwrap();
        assert_eq!(all.len(), 64);
        let scores: Vec<f64> = all
            .iter()
            .map(|o| reach_score(o.values[0].as_grasp().unwrap(), &can, base.position))
            .collect();
        for round in scores.chunks(ROUND) {
            assert!(round.windows(2).all(|w| w[0] >= w[1]), "{round:?}");
        }
        // Uniform draws would put half the side grasps behind the can; the planner's first
        // picks come from the arm's side.
        assert!(
            scores[..8].iter().all(|&s| s >= antipodal::TOP_GRASP_SCORE),
            "{scores:?}"
        );
        assert!(scores.iter().any(|&s| s < 0.0), "{scores:?}");
    }

    #[test]
    fn explains_objects_it_cannot_grasp_or_find() {
        let ctx = scene();
        let Err(StreamError::Failed(reason)) = grasps(&ctx, "crate") else {
            panic!("the crate is too big to grasp");
        };
        assert!(reason.starts_with("cannot grasp `crate`: the object is 0.300 × 0.200 × 0.200 m"));
        let Err(StreamError::BadInput { index: 0, reason }) = grasps(&ctx, "mug") else {
            panic!("there is no mug");
        };
        assert_eq!(
            reason,
            "`mug` is not an object of the scene (objects: soup-can, crate)"
        );
        let empty = OwnedContext::new(1);
        assert!(matches!(
            grasps(&empty, "soup-can"),
            Err(StreamError::Failed(_))
        ));
    }
}
