//! Static fixtures (shelf, table), described by a few parameters and expanded into boxes.

use nalgebra::{Translation3, UnitQuaternion, Vector3};

use super::colour::Colour;
use super::pose::Pose;
use super::shape::Shape;

/// A shelf: horizontal boards at given heights between optional side walls and a back wall.
///
/// Local frame: origin on the floor at the centre of the footprint between the walls, +x out
/// of the open front (towards the robot), y across the width, z up.
#[derive(Clone, Debug, PartialEq)]
pub struct Shelf {
    /// Inner width between the side walls (y).
    pub width: f64,
    /// Depth of the boards (x).
    pub depth: f64,
    /// Height of each board's top surface above the floor, ascending.
    pub tiers: Vec<f64>,
    /// Thickness of the boards.
    pub board_thickness: f64,
    /// Thickness of the walls.
    pub wall_thickness: f64,
    /// Whether there are left and right walls.
    pub side_walls: bool,
    /// Whether there is a back wall.
    pub back_wall: bool,
    /// Height of the walls.
    pub height: f64,
}

/// A table: a top board on four legs.
///
/// Local frame: origin on the floor under the centre of the top, z up.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Size of the top along x.
    pub length: f64,
    /// Size of the top along y.
    pub width: f64,
    /// Height of the top surface above the floor.
    pub height: f64,
    /// Thickness of the top.
    pub thickness: f64,
    /// Side of the square legs (0: no legs).
    pub leg_width: f64,
}

/// The kinds of fixture.
#[derive(Clone, Debug, PartialEq)]
pub enum FixtureKind {
    /// A shelf.
    Shelf(Shelf),
    /// A table.
    Table(Table),
}

/// A static piece of furniture placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Fixture {
    /// Unique name; its parts are named `name/part`.
    pub name: String,
    /// Pose of the fixture's local frame.
    pub pose: Pose,
    /// Colour of every part.
    pub colour: Colour,
    /// Shape parameters.
    pub kind: FixtureKind,
}

/// One box of an expanded fixture.
#[derive(Clone, Debug, PartialEq)]
pub struct FixturePart {
    /// `fixture/part`, e.g. `shelf/board0`.
    pub name: String,
    /// The box.
    pub shape: Shape,
    /// World pose.
    pub pose: Pose,
}

/// A horizontal surface objects can stand on, e.g. a shelf tier or a table top.
#[derive(Clone, Debug, PartialEq)]
pub struct SupportSurface {
    /// `fixture.surface`, e.g. `shelf.tier0` or `table.top`.
    pub name: String,
    /// Centre of the surface at its height; local z is the surface normal.
    pub pose: Pose,
    /// Half of the surface's sizes along its local x and y.
    pub half_extents: [f64; 2],
    /// Free height above the surface (the next board), infinite when open.
    pub clearance: f64,
}

impl Fixture {
    /// The fixture as world-placed boxes.
    pub fn parts(&self) -> Vec<FixturePart> {
        let mut parts = Vec::new();
        let mut add = |part: &str, size: Vector3<f64>, center: Vector3<f64>| {
            parts.push(FixturePart {
                name: format!("{}/{part}", self.name),
                shape: Shape::Box {
                    half_extents: size * 0.5,
                },
                pose: self.pose
                    * Pose::from_parts(Translation3::from(center), UnitQuaternion::identity()),
            });
        };
        match &self.kind {
            FixtureKind::Shelf(s) => {
                for (i, top) in s.tiers.iter().enumerate() {
                    add(
                        &format!("board{i}"),
                        Vector3::new(s.depth, s.width, s.board_thickness),
                        Vector3::new(0.0, 0.0, top - s.board_thickness * 0.5),
                    );
                }
                let wt = s.wall_thickness;
                if s.side_walls {
                    // Side walls also cover the back wall's edge so the corners are closed.
                    let depth = s.depth + if s.back_wall { wt } else { 0.0 };
                    let x = if s.back_wall { -wt * 0.5 } else { 0.0 };
                    for (part, side) in [("left_wall", 1.0), ("right_wall", -1.0)] {
                        add(
                            part,
                            Vector3::new(depth, wt, s.height),
                            Vector3::new(x, side * (s.width + wt) * 0.5, s.height * 0.5),
                        );
                    }
                }
                if s.back_wall {
                    add(
                        "back_wall",
                        Vector3::new(wt, s.width, s.height),
                        Vector3::new(-(s.depth + wt) * 0.5, 0.0, s.height * 0.5),
                    );
                }
            }
            FixtureKind::Table(t) => {
                add(
                    "top",
                    Vector3::new(t.length, t.width, t.thickness),
                    Vector3::new(0.0, 0.0, t.height - t.thickness * 0.5),
                );
                let leg_height = t.height - t.thickness;
                if t.leg_width > 0.0 && leg_height > 0.0 {
                    let dx = (t.length - t.leg_width) * 0.5;
                    let dy = (t.width - t.leg_width) * 0.5;
                    for (i, (sx, sy)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
                        .into_iter()
                        .enumerate()
                    {
                        add(
                            &format!("leg{i}"),
                            Vector3::new(t.leg_width, t.leg_width, leg_height),
                            Vector3::new(sx * dx, sy * dy, leg_height * 0.5),
                        );
                    }
                }
            }
        }
        parts
    }

    /// The surfaces objects can be placed on (shelf: `tier0`, `tier1`, …; table: `top`).
    pub fn surfaces(&self) -> Vec<SupportSurface> {
        let surface =
            |name: String, z: f64, half_extents: [f64; 2], clearance: f64| SupportSurface {
                name,
                pose: self.pose
                    * Pose::from_parts(Translation3::new(0.0, 0.0, z), UnitQuaternion::identity()),
                half_extents,
                clearance,
            };
        match &self.kind {
            FixtureKind::Shelf(s) => s
                .tiers
                .iter()
                .enumerate()
                .map(|(i, top)| {
                    // The top board is open above (walls do not limit what stands on it).
                    let ceiling = s
                        .tiers
                        .get(i + 1)
                        .map_or(f64::INFINITY, |next| next - s.board_thickness);
                    surface(
                        format!("{}.tier{i}", self.name),
                        *top,
                        [s.depth * 0.5, s.width * 0.5],
                        ceiling - top,
                    )
                })
                .collect(),
            FixtureKind::Table(t) => vec![surface(
                format!("{}.top", self.name),
                t.height,
                [t.length * 0.5, t.width * 0.5],
                f64::INFINITY,
            )],
        }
    }

    /// The kind as the scene file spells it.
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            FixtureKind::Shelf(_) => "shelf",
            FixtureKind::Table(_) => "table",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_translation;

    fn shelf() -> Fixture {
        Fixture {
            name: "shelf".into(),
            pose: pose_from_translation(1.0, 0.0, 0.0),
            colour: Colour::WOOD,
            kind: FixtureKind::Shelf(Shelf {
                width: 0.8,
                depth: 0.35,
                tiers: vec![0.5, 0.9],
                board_thickness: 0.02,
                wall_thickness: 0.02,
                side_walls: true,
                back_wall: true,
                height: 0.92,
            }),
        }
    }

    #[test]
    fn shelf_expands_into_boards_and_walls() {
        let parts = shelf().parts();
        let names: Vec<_> = parts.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "shelf/board0",
                "shelf/board1",
                "shelf/left_wall",
                "shelf/right_wall",
                "shelf/back_wall"
            ]
        );
        let board = parts[0].shape.aabb(&parts[0].pose);
        assert!((board.maxs.z - 0.5).abs() < 1e-12);
        assert!((board.mins.x - 0.825).abs() < 1e-12);
        let back = parts[4].shape.aabb(&parts[4].pose);
        assert!(
            (back.maxs.x - 0.825).abs() < 1e-12,
            "back wall touches the boards' back"
        );
    }

    #[test]
    fn tier_clearance_reaches_the_next_board() {
        let surfaces = shelf().surfaces();
        assert_eq!(surfaces[0].name, "shelf.tier0");
        assert!((surfaces[0].clearance - 0.38).abs() < 1e-12);
        assert!(surfaces[1].clearance.is_infinite());
    }
}
