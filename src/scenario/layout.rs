//! The fixed furniture of each scenario kind: where the clutter stands, where removed
//! occluders go, and the initial view.
//!
//! The Panda's root frame stands at the world origin facing `+x` (as in the shipped
//! `problems/shelf/scene.toml`). Every kind has two side tables, one on each side of the
//! robot (`side_table` on its right around (0.15, −0.6), `left_table` on its left around
//! (0.15, 0.6), each top 0.4 m high and 0.3 m × 0.3 m): the only placement regions, so a
//! removed occluder never lands back in the clutter. Together they hold about ten groceries,
//! enough for the removals a crowded shelf needs (the paper's Motion-Cost removes two to four
//! occluders per trial on average; clearing a grasp after detection can take as many again).
//!
//! - **Shelf**: a 0.8 m wide, 0.35 m deep shelf whose front faces the robot, the tier at
//!   0.5 m under a second board at 0.88 m (viewpoints can only come from the front), the
//!   tier spanning world x 0.525–0.875, y ±0.4.
//! - **Tabletop**: a 0.45 m × 0.9 m table, top at 0.5 m, spanning x 0.425–0.875 (the
//!   shelf tier's depth range, plus 10 cm towards the robot).
//! - **Clusters**: a 0.5 m × 1.0 m table, top at 0.5 m, spanning x 0.35–0.85, for three
//!   clusters 0.3 m apart; the overview camera stands 0.65 m in front of it (behind the
//!   robot's base, as a fixed scene camera would) so the image holds all three.

use nalgebra::{Translation3, UnitQuaternion, Vector2};

use super::error::ScenarioError;
use super::initial_view::InitialView;
use super::kind::ScenarioKind;
use crate::geometry::pose::{pose_from_position_yaw, pose_from_translation};
use crate::geometry::{
    CameraSettings, Colour, Fixture, FixtureKind, PlacementRegion, Pose, Scene, Shelf,
    SupportSurface, Table,
};

/// Names of the placement regions for removed occluders, the robot's right one first.
pub const PLACE_REGIONS: [&str; 2] = ["side_table", "left_table"];
/// Centres (world x, y) of the side tables under [`PLACE_REGIONS`].
const SIDE_TABLE_CENTRES: [[f64; 2]; 2] = [[0.15, -0.6], [0.15, 0.6]];
/// Distance every object keeps from the edges of its support (and the shelf's walls), m.
pub const EDGE_MARGIN: f64 = 0.01;
/// Initial view: distance in front of the support's front edge, metres.
pub const VIEW_STANDOFF: f64 = 0.3;
/// Initial view: eye height above the support, metres.
pub const VIEW_HEIGHT: f64 = 0.15;
/// Initial view: height above the support's centre the camera aims at, metres.
pub const VIEW_AIM_HEIGHT: f64 = 0.05;
/// Cluster overview camera: distance in front of the table's front edge, metres.
pub const OVERVIEW_STANDOFF: f64 = 0.65;
/// Cluster overview camera: eye height above the table, metres.
pub const OVERVIEW_HEIGHT: f64 = 0.22;

/// The furniture of one scenario kind, before any object is placed.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Fixtures, the placement region and camera settings; no objects.
    pub scene: Scene,
    /// The surface the clutter (and the target) stands on.
    pub support: SupportSurface,
    /// Where the first observation is taken from.
    pub initial_view: InitialView,
}

impl Layout {
    /// The furniture of `kind`.
    pub fn of(kind: ScenarioKind) -> Result<Layout, ScenarioError> {
        let mut scene = Scene::new(kind.name());
        scene.set_camera(CameraSettings::default());
        let (main, standoff, height) = match kind {
            ScenarioKind::Shelf => (
                Fixture {
                    name: "shelf".into(),
                    pose: pose_from_position_yaw([0.7, 0.0, 0.0], std::f64::consts::PI),
                    colour: Colour::WOOD,
                    kind: FixtureKind::Shelf(Shelf {
                        width: 0.8,
                        depth: 0.35,
                        tiers: vec![0.5, 0.88],
                        board_thickness: 0.02,
                        wall_thickness: 0.02,
                        side_walls: true,
                        back_wall: true,
                        height: 0.9,
                    }),
                },
                VIEW_STANDOFF,
                VIEW_HEIGHT,
            ),
            ScenarioKind::Tabletop => (
                table("table", [0.65, 0.0], 0.45, 0.9, 0.5),
                VIEW_STANDOFF,
                VIEW_HEIGHT,
            ),
            ScenarioKind::Clusters => (
                table("table", [0.6, 0.0], 0.5, 1.0, 0.5),
                OVERVIEW_STANDOFF,
                OVERVIEW_HEIGHT,
            ),
        };
        // The clutter's surface: the shelf's lowest tier or the table's top.
        let support = main.surfaces().into_iter().next().ok_or_else(|| {
            ScenarioError::Layout(format!("fixture `{}` has no surface", main.name))
        })?;
        scene.insert_fixture(main)?;
        for (name, centre) in PLACE_REGIONS.iter().zip(SIDE_TABLE_CENTRES) {
            let side = table(name, centre, 0.3, 0.3, 0.4);
            let side_surface = side.surfaces().into_iter().next();
            scene.insert_fixture(side)?;
            if let Some(surface) = side_surface {
                scene.insert_region(PlacementRegion {
                    name: (*name).into(),
                    surface: surface.name.clone(),
                    pose: surface.pose,
                    half_extents: surface.half_extents,
                    height_range: [0.0, 0.3],
                })?;
            }
        }
        // The view faces the support from the robot: the support's local +x must point at
        // the robot for the shelf (its open front) and for the tables (turned below).
        let facing = facing_robot(&support, scene.robot_base());
        let initial_view = InitialView::in_front_of(&facing, standoff, height, VIEW_AIM_HEIGHT);
        Ok(Layout {
            scene,
            support: facing,
            initial_view,
        })
    }

    /// Half sizes of the area objects may occupy on the support (surface-local x, y).
    pub fn usable_half_extents(&self) -> Vector2<f64> {
        Vector2::new(self.support.half_extents[0], self.support.half_extents[1])
    }
}

fn table(name: &str, xy: [f64; 2], length: f64, width: f64, height: f64) -> Fixture {
    Fixture {
        name: name.into(),
        pose: pose_from_translation(xy[0], xy[1], 0.0),
        colour: Colour::new(0.75, 0.7, 0.6),
        kind: FixtureKind::Table(Table {
            length,
            width,
            height,
            thickness: 0.04,
            leg_width: 0.05,
        }),
    }
}

/// The surface turned about its normal by a multiple of 90° so that its local `+x` points
/// towards the robot's base (a table's frame is arbitrary; a shelf's already faces it).
fn facing_robot(surface: &SupportSurface, base: &Pose) -> SupportSurface {
    let to_base = base.translation.vector - surface.pose.translation.vector;
    let local = surface.pose.rotation.inverse() * to_base;
    let quarter_turns = if local.x.abs() >= local.y.abs() {
        if local.x >= 0.0 { 0 } else { 2 }
    } else if local.y >= 0.0 {
        1
    } else {
        3
    };
    let angle = f64::from(quarter_turns) * std::f64::consts::FRAC_PI_2;
    let half = if quarter_turns % 2 == 1 {
        [surface.half_extents[1], surface.half_extents[0]]
    } else {
        surface.half_extents
    };
    SupportSurface {
        name: surface.name.clone(),
        pose: surface.pose
            * Pose::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_euler_angles(0.0, 0.0, angle),
            ),
        half_extents: half,
        clearance: surface.clearance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn supports_face_the_robot_and_views_look_at_them() {
        for kind in ScenarioKind::ALL {
            let layout = Layout::of(kind).unwrap();
            let front = layout.support.pose.rotation * nalgebra::Vector3::x();
            assert!(
                front.x < -0.99,
                "{kind}: the support's front faces -x (the robot)"
            );
            let [ex, _, ez] = layout.initial_view.eye;
            let [lx, _, lz] = layout.initial_view.look_at;
            assert!(
                ex < lx && ez > lz,
                "{kind}: the camera looks forward and down"
            );
            for region in PLACE_REGIONS {
                assert!(layout.scene.region(region).is_some(), "{kind}: {region}");
            }
        }
        let shelf = Layout::of(ScenarioKind::Shelf).unwrap();
        assert_eq!(shelf.support.name, "shelf.tier0");
        assert!((shelf.support.pose.translation.z - 0.5).abs() < 1e-12);
        assert!((shelf.support.half_extents[1] - 0.4).abs() < 1e-12);
        let eye = shelf.initial_view.eye;
        assert!((eye[0] - 0.225).abs() < 1e-9 && (eye[2] - 0.65).abs() < 1e-9);
    }
}
