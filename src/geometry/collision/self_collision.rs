//! Robot self-collision between spheres on different links, with an ignore list of link pairs.

use std::sync::Arc;

use nalgebra::{Point3, Vector3};

use super::sphere::WorldSphere;
use super::world::SphereGroup;
use crate::robot::{LinkId, LinkSphere, RobotModel, SelfCollisionTable};

/// The sphere pairs worth testing: spheres on different links whose link pair is not ignored
/// (adjacent links touch by design). Shared: a model computes its pairs once.
#[derive(Clone, Debug, Default)]
pub struct SelfCollisionPairs {
    table: Arc<SelfCollisionTable>,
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
            table: Arc::new(SelfCollisionTable::new(spheres, ignored)),
        }
    }

    /// The pairs for a robot model's spheres and its ignore list (the model's own, computed
    /// once per model).
    pub fn for_model(model: &RobotModel) -> Self {
        Self {
            table: model.self_collision_table(),
        }
    }

    /// Number of links carrying spheres.
    pub fn links(&self) -> usize {
        self.table.links().len()
    }

    /// Number of sphere pairs tested.
    pub fn len(&self) -> usize {
        self.table.pairs().len()
    }

    /// Whether no pair is tested.
    pub fn is_empty(&self) -> bool {
        self.table.pairs().is_empty()
    }

    /// Whether any tested pair is closer than `margin` (0: overlapping).
    ///
    /// A link pair's sphere pairs are tested only when the balls bounding the two links are
    /// within `margin` of each other; the answer is the one testing every pair gives.
    pub fn collides(&self, spheres: &[WorldSphere], margin: f64) -> bool {
        let mut groups = Vec::new();
        if !self.link_groups(spheres, &mut groups) {
            return self.collides_flat(spheres, margin);
        }
        self.collides_grouped(spheres, &groups, margin)
    }

    /// Each link's spheres of `spheres` (in the model's order) under a ball around their
    /// centroid, in [`SelfCollisionTable::links`] order, written to `out` (cleared first);
    /// false when `spheres` lacks one of them (a link without a pose).
    ///
    /// [`SelfCollisionTable::links`]: crate::robot::SelfCollisionTable::links
    pub fn link_groups<'s>(
        &'s self,
        spheres: &[WorldSphere],
        out: &mut Vec<SphereGroup<'s>>,
    ) -> bool {
        out.clear();
        for bound in self.table.links() {
            let mut sum = Vector3::zeros();
            for &i in &bound.spheres {
                match spheres.get(i as usize) {
                    Some(s) => sum += s.center.coords,
                    None => return false,
                }
            }
            out.push(SphereGroup {
                center: Point3::from(sum / bound.spheres.len().max(1) as f64),
                radius: bound.radius,
                members: &bound.spheres,
            });
        }
        true
    }

    /// [`SelfCollisionPairs::collides`] given the groups [`SelfCollisionPairs::link_groups`]
    /// made of `spheres`.
    pub fn collides_grouped(
        &self,
        spheres: &[WorldSphere],
        groups: &[SphereGroup<'_>],
        margin: f64,
    ) -> bool {
        self.collides_in_groups(spheres, groups, margin, |_, _| true)
    }

    /// [`SelfCollisionPairs::collides_grouped`] over the link pairs of which at least one
    /// link is `moved` (indexed by `LinkId`): the others cannot have changed since a test
    /// that found them free.
    pub fn collides_grouped_moved(
        &self,
        spheres: &[WorldSphere],
        groups: &[SphereGroup<'_>],
        moved: &[bool],
        margin: f64,
    ) -> bool {
        let links = self.table.links();
        let has_moved = |bound: u32| {
            links
                .get(bound as usize)
                .is_none_or(|b| moved.get(b.link.0).copied().unwrap_or(true))
        };
        self.collides_in_groups(spheres, groups, margin, |a, b| has_moved(a) || has_moved(b))
    }

    /// Whether a pair of the link pairs `(a, b)` (indices into the table's links) that
    /// `tested` keeps is closer than `margin`, the links' balls tested first.
    fn collides_in_groups(
        &self,
        spheres: &[WorldSphere],
        groups: &[SphereGroup<'_>],
        margin: f64,
        tested: impl Fn(u32, u32) -> bool,
    ) -> bool {
        let pairs = self.table.grouped_pairs();
        self.table.groups().iter().any(|g| {
            if !tested(g.a, g.b) {
                return false;
            }
            let (Some(a), Some(b)) = (groups.get(g.a as usize), groups.get(g.b as usize)) else {
                return false;
            };
            let reach = a.radius + b.radius + margin;
            (a.center - b.center).norm_squared() < reach * reach
                && pairs[g.start as usize..g.end as usize]
                    .iter()
                    .any(|&(i, j)| pair_within(spheres, i, j, margin))
        })
    }

    /// [`SelfCollisionPairs::collides`] by testing every pair.
    fn collides_flat(&self, spheres: &[WorldSphere], margin: f64) -> bool {
        self.table
            .pairs()
            .iter()
            .any(|&(i, j)| pair_within(spheres, i, j, margin))
    }

    /// Every tested pair closer than `margin`, appended to `out` (cleared first).
    pub fn contacts(&self, spheres: &[WorldSphere], margin: f64, out: &mut Vec<SelfContact>) {
        out.clear();
        for &(i, j) in self.table.pairs() {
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

/// Whether spheres `i` and `j` are closer than `margin` (false when either is missing).
fn pair_within(spheres: &[WorldSphere], i: u32, j: u32, margin: f64) -> bool {
    match (spheres.get(i as usize), spheres.get(j as usize)) {
        (Some(a), Some(b)) => {
            let reach = a.radius + b.radius + margin;
            (a.center - b.center).norm_squared() < reach * reach
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::super::sphere::spheres_in_world;
    use super::*;
    use crate::geometry::Pose;

    #[test]
    fn link_bounds_never_change_the_answer_of_testing_every_pair() {
        let model = RobotModel::panda();
        let pairs = SelfCollisionPairs::for_model(&model);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut spheres = Vec::new();
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..2000 {
            let q = model.random_configuration(&mut rng);
            let poses = model.link_poses(&q).unwrap();
            spheres_in_world(
                &Pose::identity(),
                &poses,
                model.collision_spheres(),
                &mut spheres,
            );
            for margin in [0.0, 0.02, 0.1] {
                let flat = pairs.collides_flat(&spheres, margin);
                assert_eq!(pairs.collides(&spheres, margin), flat, "{q:?} at {margin}");
                if flat { hits += 1 } else { misses += 1 }
            }
        }
        // Both answers were exercised.
        assert!(
            hits > 100 && misses > 100,
            "{hits} colliding, {misses} free"
        );
    }
}
