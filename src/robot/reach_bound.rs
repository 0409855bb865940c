//! A necessary condition for a tool pose to be reachable: the arm's shoulder-to-wrist span.
//!
//! On arms like the Panda the second joint's frame sits on the first joint's axis (the
//! *shoulder* S never moves), and the distance from S to the origin of the next-to-last
//! joint's frame (the *wrist* W) depends on one joint only (the *elbow*): the joints between
//! rotate about axes through S or through W. So every configuration puts W within
//! `[min, max]` of S, the range the elbow's limits allow. Given a tool pose, W lies on a
//! circle fixed to the tool (the last joint turns it about its own axis), so a pose whose
//! circle stays outside that spherical shell cannot be reached at any configuration. DLS IK
//! needs every restart to fail to say the same thing; this says it in a few dozen flops.
//!
//! Nothing about a particular robot is assumed: the bound is derived from the chain and
//! kept only if the claims above hold numerically at seeded random configurations; a chain
//! of another shape gets no bound and IK behaves exactly as without one.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::chain::{ChainJointKind, KinematicChain};
use super::model::sample_in;

/// Configurations at which the bound's claims are checked.
const CHECKS: usize = 64;
/// Elbow values at which the span is sampled.
const SPAN_SAMPLES: usize = 1024;
/// Largest disagreement tolerated in a numerical check, metres.
const CHECK_TOLERANCE: f64 = 1e-9;

/// The shoulder-to-wrist span of a chain and the wrist circle in the tool frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachBound {
    shoulder: Point3<f64>,
    /// The wrist circle's centre in the tool frame.
    centre: Point3<f64>,
    /// Its normal (the last joint's axis) in the tool frame.
    normal: Unit<Vector3<f64>>,
    radius: f64,
    min: f64,
    max: f64,
}

/// How far a tool pose's wrist circle is from the reachable shell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachCheck {
    /// Nearest and farthest distance from the shoulder to the wrist circle, metres.
    pub wrist: (f64, f64),
    /// Distances from the shoulder the wrist can take, metres.
    pub span: (f64, f64),
}

impl ReachBound {
    /// The bound of `chain`, or `None` when the chain is not of the shape the bound needs.
    pub fn of_chain(chain: &KinematicChain) -> Option<ReachBound> {
        let joints = chain.joints();
        let n = joints.len();
        if n < 4
            || joints
                .iter()
                .any(|j| j.kind != ChainJointKind::Rotate || j.multiplier != 1.0)
        {
            return None;
        }
        let limits = chain.limits();
        let mut rng = ChaCha8Rng::seed_from_u64(0x0072_6561_6368);
        let random = |rng: &mut ChaCha8Rng| -> Vec<f64> {
            limits
                .iter()
                .map(|&(lo, hi)| sample_in(rng, lo, hi))
                .collect()
        };
        let q0 = random(&mut rng);
        let shoulder = frames(chain, &q0).shoulder;
        let span = |q: &[f64]| {
            let f = frames(chain, q);
            (f.wrist - f.shoulder).norm()
        };
        // The one variable the span depends on.
        let mut elbow = None;
        for v in 0..limits.len() {
            let moved = (0..CHECKS).any(|_| {
                let mut q = random(&mut rng);
                let before = span(&q);
                q[v] = sample_in(&mut rng, limits[v].0, limits[v].1);
                (span(&q) - before).abs() > CHECK_TOLERANCE
            });
            if moved {
                if elbow.is_some() {
                    return None;
                }
                elbow = Some(v);
            }
        }
        let elbow = elbow?;
        let last = &joints[n - 1];
        // The wrist in the last joint's frame before its motion, then as the tool sees it.
        let wrist_in_joint = last.origin.inverse() * Point3::origin();
        let axis = last.axis.into_inner();
        let along = wrist_in_joint.coords.dot(&axis);
        let tool_from_joint = chain.tip_offset().inverse();
        let centre = tool_from_joint * Point3::from(axis * along);
        let normal = Unit::new_normalize(tool_from_joint.rotation * axis);
        let radius = (wrist_in_joint.coords - axis * along).norm();
        for _ in 0..CHECKS {
            let q = random(&mut rng);
            let f = frames(chain, &q);
            if (f.shoulder - shoulder).norm() > CHECK_TOLERANCE {
                return None;
            }
            // The wrist must lie on the circle the tool pose carries.
            let local = f.tool.inverse() * f.wrist;
            let offset = local - centre;
            let height = offset.dot(&normal);
            let across = (offset - normal.into_inner() * height).norm();
            if height.abs() > CHECK_TOLERANCE || (across - radius).abs() > CHECK_TOLERANCE {
                return None;
            }
        }
        let (lo, hi) = limits[elbow];
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return None;
        }
        let mut q = q0;
        let mut min = f64::INFINITY;
        let mut max: f64 = 0.0;
        let step = (hi - lo) / (SPAN_SAMPLES - 1) as f64;
        let mut lever: f64 = 0.0;
        for k in 0..SPAN_SAMPLES {
            q[elbow] = lo + step * k as f64;
            let f = frames(chain, &q);
            let d = (f.wrist - f.shoulder).norm();
            min = min.min(d);
            max = max.max(d);
            lever = lever.max((f.wrist - f.elbow[elbow]).norm());
        }
        // Between samples the span changes by at most the wrist's speed about the elbow
        // axis (its distance from the elbow's origin) times half a step.
        let pad = lever * step * 0.5 + CHECK_TOLERANCE;
        Some(ReachBound {
            shoulder,
            centre,
            normal,
            radius,
            min: (min - pad).max(0.0),
            max: max + pad,
        })
    }

    /// The wrist's distances from the shoulder for tool pose `tool` (chain base frame).
    pub fn check(&self, tool: &Isometry3<f64>) -> ReachCheck {
        let centre = tool * self.centre;
        let normal = tool.rotation * self.normal.into_inner();
        let v = self.shoulder - centre;
        let height = v.dot(&normal);
        let across = (v - normal * height).norm();
        let near = (height * height + (across - self.radius).powi(2)).sqrt();
        let far = (height * height + (across + self.radius).powi(2)).sqrt();
        ReachCheck {
            wrist: (near, far),
            span: (self.min, self.max),
        }
    }

    /// Whether some configuration might reach within `position` metres and `angle` radians
    /// of `tool`; `false` proves none does.
    pub fn admits(&self, tool: &Isometry3<f64>, position: f64, angle: f64) -> bool {
        let check = self.check(tool);
        // A tool pose within the tolerances moves each wrist point by at most the position
        // tolerance plus the angle (as a chord) times the point's distance from the tool.
        let slack = position + angle * (self.centre.coords.norm() + self.radius);
        check.wrist.0 <= self.max + slack && check.wrist.1 >= self.min - slack
    }

    /// Distances from the shoulder the wrist can take, metres.
    pub fn span(&self) -> (f64, f64) {
        (self.min, self.max)
    }
}

/// Points of a chain at one configuration, in the chain's base frame.
struct Frames {
    shoulder: Point3<f64>,
    wrist: Point3<f64>,
    /// Each joint's origin.
    elbow: Vec<Point3<f64>>,
    tool: Isometry3<f64>,
}

fn frames(chain: &KinematicChain, q: &[f64]) -> Frames {
    let joints = chain.joints();
    let n = joints.len();
    let mut frame = Isometry3::identity();
    let mut origins = Vec::with_capacity(n);
    let mut variable_origin = vec![Point3::origin(); chain.limits().len()];
    for joint in joints {
        frame *= joint.origin;
        let origin = frame * Point3::origin();
        origins.push(origin);
        if let Some(slot) = variable_origin.get_mut(joint.variable) {
            *slot = origin;
        }
        frame *= joint.motion(q.get(joint.variable).copied().unwrap_or(0.0));
    }
    Frames {
        shoulder: origins[1],
        wrist: origins[n - 2],
        elbow: variable_origin,
        tool: frame * chain.tip_offset(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::RobotModel;

    fn panda_bound() -> (KinematicChain, ReachBound) {
        let model = RobotModel::panda();
        let tcp = model.link_id("panda_hand_tcp").expect("tcp");
        let chain = model.chain_to(tcp).expect("chain");
        let bound = ReachBound::of_chain(&chain).expect("the Panda has a shoulder and wrist");
        (chain, bound)
    }

    #[test]
    fn panda_span_matches_its_link_lengths() {
        let (_, bound) = panda_bound();
        let (min, max) = bound.span();
        // Upper arm √(0.316² + 0.0825²), forearm √(0.384² + 0.0825²): the span cannot exceed
        // their sum, and joint 4 stops short of folding them together.
        let sum = (0.316f64.hypot(0.0825)) + (0.384f64.hypot(0.0825));
        assert!(max <= sum + 1e-3 && max > sum - 0.02, "max {max} vs {sum}");
        assert!(min > 0.05 && min < max, "min {min}");
    }

    #[test]
    fn every_configuration_reached_is_admitted() {
        let (chain, bound) = panda_bound();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..2000 {
            let q: Vec<f64> = chain
                .limits()
                .iter()
                .map(|&(lo, hi)| sample_in(&mut rng, lo, hi))
                .collect();
            let tool = chain.pose(&q).expect("pose");
            assert!(bound.admits(&tool, 0.0, 0.0), "{:?}", bound.check(&tool));
        }
    }

    #[test]
    fn poses_beyond_the_span_are_refused() {
        let (_, bound) = panda_bound();
        let far = Isometry3::translation(1.2, 0.0, 0.4);
        assert!(!bound.admits(&far, 1e-3, 1f64.to_radians()));
        let check = bound.check(&far);
        assert!(check.wrist.0 > check.span.1);
    }
}
