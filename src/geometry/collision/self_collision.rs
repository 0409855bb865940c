//! Robot self-collision between spheres on different links, with an ignore list of link pairs.

use std::sync::Arc;

use super::sphere::WorldSphere;
use crate::robot::{LinkId, LinkSphere, RobotModel};

/// The sphere pairs worth testing: spheres on different links whose link pair is not ignored
/// (adjacent links touch by design). Shared: a model computes its pairs once.
#[derive(Clone, Debug)]
pub struct SelfCollisionPairs {
    pairs: Arc<[(u32, u32)]>,
}

impl Default for SelfCollisionPairs {
    fn default() -> Self {
        Self {
            pairs: Arc::from(Vec::new()),
        }
    }
}

/// Two robot spheres closer than the margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfContact {
    /// Index of the first sphere.
    pub a: usize,
    /// Index of the second sphere.
    pub b: usize,
    /// Surface-to-surface distance (negative: overlap).
    pub distance: f64,
}

impl SelfCollisionPairs {
    /// Pairs of `spheres` (in the order the world spheres will come in) on different links,
    /// skipping link pairs for which `ignored(a, b)` holds.
    pub fn new(spheres: &[LinkSphere], ignored: impl Fn(LinkId, LinkId) -> bool) -> Self {
        Self {
            pairs: crate::robot::sphere_pairs(spheres, ignored).into(),
        }
    }

    /// The pairs for a robot model's spheres and its ignore list (the model's own, computed
    /// once per model).
    pub fn for_model(model: &RobotModel) -> Self {
        Self {
            pairs: model.self_collision_sphere_pairs(),
        }
    }

    /// Number of sphere pairs tested.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether no pair is tested.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Whether any tested pair is closer than `margin` (0: overlapping).
    pub fn collides(&self, spheres: &[WorldSphere], margin: f64) -> bool {
        self.pairs.iter().any(
            |&(i, j)| match (spheres.get(i as usize), spheres.get(j as usize)) {
                (Some(a), Some(b)) => {
                    let reach = a.radius + b.radius + margin;
                    (a.center - b.center).norm_squared() < reach * reach
                }
                _ => false,
            },
        )
    }

    /// Every tested pair closer than `margin`, appended to `out` (cleared first).
    pub fn contacts(&self, spheres: &[WorldSphere], margin: f64, out: &mut Vec<SelfContact>) {
        out.clear();
        for &(i, j) in self.pairs.iter() {
            if let (Some(a), Some(b)) = (spheres.get(i as usize), spheres.get(j as usize)) {
                let distance = (a.center - b.center).norm() - a.radius - b.radius;
                if distance < margin {
                    out.push(SelfContact {
                        a: i as usize,
                        b: j as usize,
                        distance,
                    });
                }
            }
        }
    }
}
