//! The sphere pairs a self-collision check tests, grouped by link pair with a bounding
//! sphere per link, so that a check tests a link pair's sphere pairs only when the two links'
//! bounds come within reach of each other.
//!
//! On the Panda most tested pairs lie on links that are far apart in almost every
//! configuration (the hand against the shoulder, say); a bound test per link pair replaces
//! tens of sphere tests. The bound is exact in the sense that matters: a link pair is skipped
//! only when none of its sphere pairs can be within the margin.

use super::collision_model::LinkSphere;
use super::model::LinkId;

/// One link's spheres and the radius of a ball around their centroid that holds them all.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkBound {
    /// The link.
    pub link: LinkId,
    /// Indices of its spheres in the model's sphere list.
    pub spheres: Vec<u32>,
    /// Largest distance from the centroid of the sphere centres to a sphere's surface.
    ///
    /// Distances between points of one link do not change as it moves, so a ball of this
    /// radius around the (moved) centroid holds the (moved) spheres in any configuration.
    pub radius: f64,
}

/// The sphere pairs of two links, tested together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkPairGroup {
    /// Index of the first link's bound in [`SelfCollisionTable::links`].
    pub a: u32,
    /// Index of the second link's bound.
    pub b: u32,
    /// The group's pairs: a range of [`SelfCollisionTable::grouped_pairs`].
    pub start: u32,
    /// One past the group's last pair.
    pub end: u32,
}

/// The self-collision sphere pairs of a sphere model, flat and grouped by link pair.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SelfCollisionTable {
    pairs: Vec<(u32, u32)>,
    links: Vec<LinkBound>,
    groups: Vec<LinkPairGroup>,
    grouped: Vec<(u32, u32)>,
}

/// Slack added to every bound: rounding in the world transform must never make a bound
/// smaller than the spheres it holds.
const BOUND_SLACK: f64 = 1e-9;

impl SelfCollisionTable {
    /// The pairs of `spheres` on different links, skipping link pairs for which
    /// `ignored(a, b)` holds.
    pub fn new(spheres: &[LinkSphere], ignored: impl Fn(LinkId, LinkId) -> bool) -> Self {
        let pairs = sphere_pairs(spheres, ignored);
        let mut links: Vec<LinkBound> = Vec::new();
        let mut bound_of = vec![0u32; spheres.len()];
        for (i, s) in spheres.iter().enumerate() {
            let slot = match links.iter().position(|l| l.link == s.link) {
                Some(slot) => slot,
                None => {
                    links.push(LinkBound {
                        link: s.link,
                        spheres: Vec::new(),
                        radius: 0.0,
                    });
                    links.len() - 1
                }
            };
            links[slot].spheres.push(i as u32);
            bound_of[i] = slot as u32;
        }
        for bound in &mut links {
            let members: Vec<&LinkSphere> = bound
                .spheres
                .iter()
                .map(|&i| &spheres[i as usize])
                .collect();
            let centroid = members
                .iter()
                .fold(nalgebra::Vector3::zeros(), |sum, s| sum + s.center.coords)
                / members.len() as f64;
            bound.radius = members
                .iter()
                .map(|s| (s.center.coords - centroid).norm() + s.radius)
                .fold(0.0, f64::max)
                + BOUND_SLACK;
        }
        let mut keyed: Vec<((u32, u32), (u32, u32))> = pairs
            .iter()
            .map(|&(i, j)| {
                let (a, b) = (bound_of[i as usize], bound_of[j as usize]);
                ((a.min(b), a.max(b)), (i, j))
            })
            .collect();
        // Stable: within a group the pairs keep the flat order.
        keyed.sort_by_key(|(key, _)| *key);
        let mut groups: Vec<LinkPairGroup> = Vec::new();
        for (index, ((a, b), _)) in keyed.iter().enumerate() {
            match groups.last_mut() {
                Some(g) if g.a == *a && g.b == *b => g.end = index as u32 + 1,
                _ => groups.push(LinkPairGroup {
                    a: *a,
                    b: *b,
                    start: index as u32,
                    end: index as u32 + 1,
                }),
            }
        }
        SelfCollisionTable {
            pairs,
            links,
            groups,
            grouped: keyed.into_iter().map(|(_, pair)| pair).collect(),
        }
    }

    /// Every tested pair `(i, j)`, `i < j`, in index order.
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }

    /// The links that carry spheres, each with its bound.
    pub fn links(&self) -> &[LinkBound] {
        &self.links
    }

    /// The link pairs with at least one tested sphere pair.
    pub fn groups(&self) -> &[LinkPairGroup] {
        &self.groups
    }

    /// The tested pairs ordered by group ([`LinkPairGroup::start`]..[`LinkPairGroup::end`]).
    pub fn grouped_pairs(&self) -> &[(u32, u32)] {
        &self.grouped
    }
}

/// Index pairs `(i, j)`, `i < j`, of `spheres` on different links, skipping link pairs for
/// which `ignored(a, b)` holds: the pairs a self-collision check tests.
pub fn sphere_pairs(
    spheres: &[LinkSphere],
    ignored: impl Fn(LinkId, LinkId) -> bool,
) -> Vec<(u32, u32)> {
    let mut pairs = Vec::new();
    for (i, a) in spheres.iter().enumerate() {
        for (j, b) in spheres.iter().enumerate().skip(i + 1) {
            if a.link != b.link && !ignored(a.link, b.link) {
                pairs.push((i as u32, j as u32));
            }
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use nalgebra::Point3;

    use super::*;

    fn sphere(link: usize, x: f64, radius: f64) -> LinkSphere {
        LinkSphere {
            link: LinkId(link),
            center: Point3::new(x, 0.0, 0.0),
            radius,
        }
    }

    #[test]
    fn groups_hold_every_pair_once_by_link_pair() {
        // Links interleaved in the sphere list: 0, 1, 0, 2, 1.
        let spheres = [
            sphere(0, 0.0, 0.1),
            sphere(1, 1.0, 0.1),
            sphere(0, 0.2, 0.1),
            sphere(2, 2.0, 0.1),
            sphere(1, 1.4, 0.2),
        ];
        let table = SelfCollisionTable::new(&spheres, |a, b| a.0 + b.0 == 3);
        assert_eq!(
            table.pairs(),
            &[(0, 1), (0, 3), (0, 4), (1, 2), (2, 3), (2, 4)]
        );
        let mut regrouped: Vec<(u32, u32)> = table.grouped_pairs().to_vec();
        regrouped.sort_unstable();
        assert_eq!(regrouped, table.pairs());
        for g in table.groups() {
            let (la, lb) = (&table.links()[g.a as usize], &table.links()[g.b as usize]);
            for &(i, j) in &table.grouped_pairs()[g.start as usize..g.end as usize] {
                let on = |bound: &LinkBound, k: u32| bound.spheres.contains(&k);
                assert!((on(la, i) && on(lb, j)) || (on(la, j) && on(lb, i)));
            }
        }
        // Link 1 (ignored with link 2) pairs only with link 0; link 0 with 1 and 2.
        assert_eq!(table.groups().len(), 2);
    }

    #[test]
    fn a_link_bound_holds_its_spheres() {
        let spheres = [sphere(4, 0.0, 0.1), sphere(4, 0.2, 0.05)];
        let table = SelfCollisionTable::new(&spheres, |_, _| false);
        let bound = &table.links()[0];
        // Centroid at x = 0.1: the first sphere reaches 0.1 + 0.1 from it.
        assert!((bound.radius - 0.2).abs() < 1e-6, "{}", bound.radius);
        assert!(bound.radius >= 0.2);
    }
}
