//! Where the target can be: support surfaces (and the free volume above them up to their
//! clearance) on which an upright target can stand.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::Rng;

use super::error::BeliefError;
use super::target_model::TargetModel;
use crate::geometry::collision::CollisionWorld;
use crate::geometry::{ObjectId, PlacementRegion, Pose, Scene, SupportSurface};

/// How far above its support a hypothetical target is lifted for the collision test, so that
/// resting contact with the support itself does not count as a collision.
pub const SUPPORT_CONTACT_CLEARANCE: f64 = 1e-3;

/// Tolerance on the footprint and height tests (metres), far below any object size.
const CONTAINMENT_TOLERANCE: f64 = 1e-9;

/// Which supports the particles are spread over.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub enum SupportSelection {
    /// Every support surface of every fixture (shelf tiers, table tops), with the free
    /// volume above each up to its clearance.
    #[default]
    Surfaces,
    /// The scene's placement regions (rectangles with a height band).
    Regions,
    /// The named surfaces (`shelf.tier0`) or placement regions (`shelf_left`).
    Named(Vec<String>),
}

/// One rectangle the target may stand on, with the free height above it.
#[derive(Clone, Debug, PartialEq)]
pub struct SupportArea {
    /// The surface's or region's name.
    pub name: String,
    /// Centre of the rectangle at the surface; local z is the surface normal.
    pub pose: Pose,
    /// Half sizes of the rectangle along its local x and y.
    pub half_extents: [f64; 2],
    /// Largest height above the surface the target's top may reach (infinite when open).
    pub clearance: f64,
}

impl SupportArea {
    /// A fixture's support surface.
    pub fn from_surface(surface: &SupportSurface) -> Self {
        Self {
            name: surface.name.clone(),
            pose: surface.pose,
            half_extents: surface.half_extents,
            clearance: surface.clearance,
        }
    }

    /// A placement region; its height band's top is the clearance.
    pub fn from_region(region: &PlacementRegion) -> Self {
        Self {
            name: region.name.clone(),
            pose: region.pose,
            half_extents: region.half_extents,
            clearance: region.height_range[1],
        }
    }

    /// Area of the rectangle in m².
    pub fn area(&self) -> f64 {
        4.0 * self.half_extents[0] * self.half_extents[1]
    }

    /// The pose of an upright target standing at local `(x, y)` turned by `yaw`.
    pub fn standing_pose(&self, target: &TargetModel, x: f64, y: f64, yaw: f64) -> Pose {
        self.pose
            * Pose::from_parts(
                Translation3::new(x, y, target.rest_height()),
                UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            )
    }

    /// Whether the target at `pose` stands within the rectangle (no overhang) and below the
    /// clearance.
    pub fn holds(&self, target: &TargetModel, pose: &Pose) -> bool {
        let local = self.pose.inverse() * pose;
        let aabb = target.shape().aabb(&local);
        let [hx, hy] = self.half_extents;
        let tol = CONTAINMENT_TOLERANCE;
        aabb.mins.x >= -hx - tol
            && aabb.maxs.x <= hx + tol
            && aabb.mins.y >= -hy - tol
            && aabb.maxs.y <= hy + tol
            && aabb.mins.z >= -tol
            && aabb.maxs.z <= self.clearance + tol
    }

    /// Local `(x, y, yaw)` of `pose` on this rectangle.
    pub fn local_coordinates(&self, pose: &Pose) -> (f64, f64, f64) {
        let local = self.pose.inverse() * pose;
        let (_, _, yaw) = local.rotation.euler_angles();
        (local.translation.x, local.translation.y, yaw)
    }

    fn is_usable(&self) -> bool {
        self.half_extents.iter().all(|h| h.is_finite() && *h > 0.0)
            && !self.clearance.is_nan()
            && self
                .pose
                .translation
                .vector
                .iter()
                .chain(self.pose.rotation.coords.iter())
                .all(|c| c.is_finite())
    }
}

/// The supports a belief spreads its particles over, with area-proportional sampling.
#[derive(Clone, Debug, PartialEq)]
pub struct SupportSet {
    areas: Vec<SupportArea>,
    /// Running sum of the areas, for sampling a support proportionally to its area.
    cumulative_area: Vec<f64>,
}

impl SupportSet {
    /// The supports of `scene` chosen by `selection` that can hold `target` upright (its
    /// footprint fits and its height is below their clearance).
    pub fn from_scene(
        scene: &Scene,
        selection: &SupportSelection,
        target: &TargetModel,
    ) -> Result<Self, BeliefError> {
        let candidates: Vec<SupportArea> = match selection {
            SupportSelection::Surfaces => scene
                .surfaces()
                .iter()
                .map(SupportArea::from_surface)
                .collect(),
            SupportSelection::Regions => scene
                .regions()
                .iter()
                .map(SupportArea::from_region)
                .collect(),
            SupportSelection::Named(names) => {
                let surfaces = scene.surfaces();
                names
                    .iter()
                    .map(|name| {
                        surfaces
                            .iter()
                            .find(|s| &s.name == name)
                            .map(SupportArea::from_surface)
                            .or_else(|| scene.region(name).map(SupportArea::from_region))
                            .ok_or_else(|| BeliefError::UnknownSupport { name: name.clone() })
                    })
                    .collect::<Result<_, _>>()?
            }
        };
        Self::new(candidates, target)
    }

    /// The given areas that can hold `target` upright in some orientation.
    pub fn new(candidates: Vec<SupportArea>, target: &TargetModel) -> Result<Self, BeliefError> {
        let offered = candidates.len();
        let areas: Vec<SupportArea> = candidates
            .into_iter()
            .filter(|a| a.is_usable() && can_ever_hold(a, target))
            .collect();
        if areas.is_empty() {
            return Err(BeliefError::NoSupport {
                target: target.name().to_owned(),
                reason: if offered == 0 {
                    "the scene has no support surface or region of the selected kind".into()
                } else {
                    format!(
                        "none of the {offered} candidate(s) is large enough or has enough \
                         clearance for it"
                    )
                },
            });
        }
        let mut total = 0.0;
        let cumulative_area = areas
            .iter()
            .map(|a| {
                total += a.area();
                total
            })
            .collect();
        Ok(Self {
            areas,
            cumulative_area,
        })
    }

    /// The supports.
    pub fn areas(&self) -> &[SupportArea] {
        &self.areas
    }

    /// The support with this index.
    pub fn get(&self, index: usize) -> Option<&SupportArea> {
        self.areas.get(index)
    }

    /// Total area in m².
    pub fn total_area(&self) -> f64 {
        self.cumulative_area.last().copied().unwrap_or(0.0)
    }

    /// The first support that holds the target at `pose`.
    pub fn locate(&self, target: &TargetModel, pose: &Pose) -> Option<usize> {
        self.areas.iter().position(|a| a.holds(target, pose))
    }

    /// A candidate location drawn uniformly over the union of the rectangles (support chosen
    /// with probability proportional to its area) with a uniform yaw (none for
    /// yaw-symmetric targets). It may overhang or collide: callers reject those, which keeps
    /// the accepted locations uniform over the free supported set.
    pub fn propose(&self, target: &TargetModel, rng: &mut impl Rng) -> (usize, Pose) {
        let total = self.total_area();
        let pick = rng.random::<f64>() * total;
        let index = self
            .cumulative_area
            .iter()
            .position(|c| pick < *c)
            .unwrap_or(self.areas.len().saturating_sub(1));
        let yaw = if target.is_yaw_symmetric() {
            0.0
        } else {
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
        };
        let Some(area) = self.areas.get(index) else {
            return (0, Pose::identity());
        };
        let [hx, hy] = area.half_extents;
        let x = rng.random_range(-hx..=hx);
        let y = rng.random_range(-hy..=hy);
        (index, area.standing_pose(target, x, y, yaw))
    }
}

/// Whether the target fits on the rectangle in its most compact orientation.
fn can_ever_hold(area: &SupportArea, target: &TargetModel) -> bool {
    let local = target.shape().local_aabb();
    let [hx, hy] = area.half_extents;
    let he = local.half_extents();
    let footprint_fits = (he.x <= hx && he.y <= hy) || (he.y <= hx && he.x <= hy);
    footprint_fits && local.maxs.z - local.mins.z <= area.clearance
}

/// Decides whether a target pose is a free supported location: standing on its support and
/// not intersecting any known object.
#[derive(Clone, Copy, Debug)]
pub struct FreeSpace<'a> {
    /// The known objects.
    pub world: &'a CollisionWorld,
    /// Objects to disregard (the scene's own copy of the hidden target).
    pub ignored: &'a [ObjectId],
}

impl FreeSpace<'_> {
    /// Whether the target at `pose` on support `area` stands within it and is collision-free.
    pub fn is_free(&self, target: &TargetModel, area: &SupportArea, pose: &Pose) -> bool {
        if !area.holds(target, pose) {
            return false;
        }
        let lift = area.pose.rotation * Vector3::z() * SUPPORT_CONTACT_CLEARANCE;
        let lifted = Pose::from_parts(
            Translation3::from(pose.translation.vector + lift),
            pose.rotation,
        );
        !self
            .world
            .shape_collides(target.shape(), &lifted, self.ignored)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::geometry::pose::pose_from_translation;
    use rand::SeedableRng;

    fn area(name: &str, half: [f64; 2], clearance: f64) -> SupportArea {
        SupportArea {
            name: name.into(),
            pose: pose_from_translation(0.0, 0.0, 0.5),
            half_extents: half,
            clearance,
        }
    }

    #[test]
    fn holds_checks_overhang_and_clearance() {
        let can = TargetModel::new("can", Shape::cylinder(0.066, 0.1)).unwrap();
        let a = area("a", [0.2, 0.1], 0.3);
        assert!(a.holds(&can, &a.standing_pose(&can, 0.0, 0.0, 0.0)));
        assert!(a.holds(&can, &a.standing_pose(&can, 0.2 - 0.033, 0.0, 0.0)));
        assert!(!a.holds(&can, &a.standing_pose(&can, 0.19, 0.0, 0.0)));
        let low = area("low", [0.2, 0.1], 0.08);
        assert!(!low.holds(&can, &low.standing_pose(&can, 0.0, 0.0, 0.0)));
        let standing = a.standing_pose(&can, 0.0, 0.0, 0.0);
        assert!((standing.translation.z - 0.55).abs() < 1e-12);
    }

    #[test]
    fn unusable_supports_are_dropped_and_sampling_follows_area() {
        let can = TargetModel::new("can", Shape::cylinder(0.066, 0.1)).unwrap();
        let set = SupportSet::new(
            vec![
                area("big", [0.3, 0.1], f64::INFINITY),
                area("small", [0.1, 0.1], f64::INFINITY),
                area("tiny", [0.01, 0.01], f64::INFINITY),
                area("low", [0.3, 0.3], 0.05),
            ],
            &can,
        )
        .unwrap();
        let names: Vec<_> = set.areas().iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["big", "small"]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let draws = 20_000;
        let big = (0..draws)
            .filter(|_| set.propose(&can, &mut rng).0 == 0)
            .count();
        // Areas 0.12 and 0.04 m²: the big one is drawn 3 / 4 of the time.
        let share = big as f64 / draws as f64;
        assert!((share - 0.75).abs() < 0.015, "{share}");
        assert!(SupportSet::new(vec![area("tiny", [0.01, 0.01], 1.0)], &can).is_err());
    }
}
