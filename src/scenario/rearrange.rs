//! Rearrangement scenes for the TAMP engine (`imagine-tamp generate rearrange`): N objects
//! (5 cm cubes and 6 cm × 10 cm cans, mixed) on a table, each to be put into its own goal
//! region; M of those regions are filled by a blocker that may only be set aside in a side
//! region, so it has to be moved first.
//!
//! The layout (world frame; the Panda at the origin facing `+x`) is the examples' table: top
//! 0.4 m high over x 0.3–0.8, y −0.5–0.5 (`problems/blocked-region/scene.toml`), and keeps
//! what the arm must reach within about 0.75 m of its base.
//! - `side`, where blockers go, lies on the robot's right: 0.28 m × 0.20 m (x 0.31–0.59,
//!   y −0.47…−0.27) for up to three blockers, 0.36 m × 0.20 m (x 0.31–0.67) for more; it
//!   exists only when there is a blocker.
//! - The goal regions `goal1`… (squares of 10–12 cm) take N of eight slots in two rows
//!   (x ≈ 0.38 and 0.66) of four columns (y ≈ −0.19 … 0.26).
//! - The objects `obj1`… start in N of eight slots: six along the lane between the rows
//!   (x ≈ 0.53, y −0.21 … 0.305, about 10 cm apart, so the hand fits between neighbours) and
//!   two beyond the regions' last column (y ≈ 0.39), outside every region.
//! - A blocker stands at its goal region's centre, where no cube or can fits beside it.
//!
//! Every draw (slots, region sizes, positions, yaws, shapes) is jittered and then checked on
//! the scene as read back from the file's text: footprints keep [`OBJECT_GAP`] from each other
//! and [`REGION_GAP`] from the regions they do not belong to, everything rests on the table
//! (pose z = top + half height + 1 mm), object centres stay within x 0.35–0.75 and |y| ≤ 0.4,
//! and the engine's own grasp and IK streams ([`PickCheck`]) pick every object and blocker
//! where it stands among the others, put every object down at its goal's centre (its blocker
//! gone) with a grasp that picked it, and every blocker at the side region's centre the same
//! way and at its corners with some grasp. An attempt that fails a check is discarded and the
//! next one continues the same random stream (one `ChaCha8Rng` seeded with the spec's seed),
//! so a seed always gives the same files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Translation3, UnitQuaternion, Vector2};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::clutter::most_common;
use super::error::ScenarioError;
use super::footprint::Footprint;
use super::pick_check::PickCheck;
use super::quantize::{quantize_angle, quantize_length, quantize_size};
use super::rearrange_text::{
    PICK_AND_PLACE_DOMAIN, PICK_AND_PLACE_STREAMS, PROBLEM_FILE, RegionText, SceneItemText,
    config_text, problem_text, scene_body,
};
use super::run_config_text::{CONFIG_FILE, DOMAIN_FILE, SCENE_FILE, STREAMS_FILE};
use super::write_folder;
use crate::geometry::pose::{pose_from_position_yaw, pose_from_translation};
use crate::geometry::{Colour, Fixture, FixtureKind, PlacementRegion, Pose, Scene, Shape, Table};
use crate::robot::derive_seed;
use crate::streams::Grasp;

/// Name of the table fixture and of its top surface.
pub const TABLE: &str = "table";
/// The table top's surface name.
pub const TABLE_TOP: &str = "table.top";

/// Most objects a rearrangement holds (one per goal-region slot).
pub const MAX_OBJECTS: usize = 8;
/// Side of a cube, metres.
pub const CUBE_SIDE: f64 = 0.05;
/// Diameter of a can, metres.
pub const CAN_DIAMETER: f64 = 0.06;
/// Height of a can, metres.
pub const CAN_HEIGHT: f64 = 0.10;
/// Height of the table top above the floor, metres.
pub const TABLE_HEIGHT: f64 = 0.4;
/// Gap between a resting object's lowest point and the table, metres (as `sample-placement`).
pub const REST_LIFT: f64 = 0.001;
/// Free space kept between two objects' footprints, metres.
pub const OBJECT_GAP: f64 = 0.02;
/// Free space kept between a footprint and a region it does not belong to, metres.
pub const REGION_GAP: f64 = 0.015;
/// Name of the region blockers are set aside in.
pub const SIDE_REGION: &str = "side";
/// Smallest and largest side of a goal region, metres.
pub const GOAL_SIZE: (f64, f64) = (0.10, 0.12);
/// Where object centres may start, world x (inclusive).
pub const CENTRE_X: (f64, f64) = (0.35, 0.75);
/// Where object centres may start, largest world |y|.
pub const CENTRE_Y: f64 = 0.4;

/// Attempts before giving up.
const MAX_ATTEMPTS: usize = 50;
/// Grasps that pick an object where it stands kept as the ones it may be put down with.
const TRANSFER_GRASPS: usize = 6;
/// Jittered draws per object slot before the attempt is discarded.
const SLOT_TRIES: usize = 20;
/// Table centre (world x), size along x and along y, top thickness, metres.
const TABLE_X: f64 = 0.55;
const TABLE_LENGTH: f64 = 0.5;
const TABLE_WIDTH: f64 = 1.0;
const TABLE_THICKNESS: f64 = 0.04;
/// The side region for up to [`SMALL_SIDE_BLOCKERS`] blockers: world centre and size, metres.
const SIDE_CENTRE: [f64; 2] = [0.45, -0.37];
const SIDE_SIZE: [f64; 2] = [0.28, 0.20];
/// The side region for more blockers: world centre and size, metres.
const WIDE_SIDE_CENTRE: [f64; 2] = [0.49, -0.37];
const WIDE_SIDE_SIZE: [f64; 2] = [0.36, 0.20];
/// Most blockers the small side region is used for.
const SMALL_SIDE_BLOCKERS: usize = 3;
/// Goal-region slots: row centres (world x) and column centres (world y), metres.
const GOAL_ROWS: [f64; 2] = [0.38, 0.66];
const GOAL_COLUMNS: [f64; 4] = [-0.19, -0.04, 0.11, 0.26];
/// Largest shift of a goal region from its slot, metres.
const GOAL_JITTER: f64 = 0.005;
/// Object slots (world x, y): the lane between the rows, then beyond the last column.
const OBJECT_SLOTS: [[f64; 2]; MAX_OBJECTS] = [
    [0.53, -0.21],
    [0.53, -0.107],
    [0.53, -0.004],
    [0.53, 0.099],
    [0.53, 0.202],
    [0.53, 0.305],
    [0.40, 0.39],
    [0.50, 0.39],
];
/// Largest shift of an object from its slot, metres.
const OBJECT_JITTER: f64 = 0.008;
/// Largest shift of a blocker from its region's centre, metres.
const BLOCKER_JITTER: f64 = 0.005;
/// Object colours, one per object index (blockers are grey).
const PALETTE: [[f32; 3]; MAX_OBJECTS] = [
    [0.85, 0.2, 0.15],
    [0.2, 0.35, 0.85],
    [0.2, 0.7, 0.3],
    [0.9, 0.75, 0.15],
    [0.6, 0.25, 0.75],
    [0.95, 0.5, 0.15],
    [0.15, 0.7, 0.75],
    [0.85, 0.4, 0.6],
];
const BLOCKER_COLOUR: [f32; 3] = [0.35, 0.35, 0.38];

/// A validated request for one rearrangement.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RearrangeSpec {
    /// Objects to put into their goal regions (1 to [`MAX_OBJECTS`]).
    pub objects: usize,
    /// Goal regions filled by a blocker (0 to `objects`).
    pub obstructions: usize,
    /// Seed of every random choice (at most `i64::MAX`: the run config holds it as a TOML
    /// integer).
    pub seed: u64,
}

impl RearrangeSpec {
    /// A request, rejected when a count is out of range.
    pub fn new(objects: usize, obstructions: usize, seed: u64) -> Result<Self, ScenarioError> {
        if !(1..=MAX_OBJECTS).contains(&objects) {
            return Err(ScenarioError::ObjectCount {
                given: objects,
                max: MAX_OBJECTS,
            });
        }
        if i64::try_from(seed).is_err() {
            return Err(ScenarioError::SeedTooLarge { given: seed });
        }
        if obstructions > objects {
            return Err(ScenarioError::ObstructionCount {
                given: obstructions,
                objects,
            });
        }
        Ok(Self {
            objects,
            obstructions,
            seed,
        })
    }

    /// The command line that generates this scene.
    pub fn command_line(&self) -> String {
        format!(
            "imagine-tamp generate rearrange --objects {} --obstructions {} --seed {}",
            self.objects, self.obstructions, self.seed
        )
    }
}

/// The two kinds of object.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RearrangeItem {
    /// A 5 cm cube.
    Cube,
    /// A can 6 cm across and 10 cm tall.
    Can,
}

impl RearrangeItem {
    /// Its shape, upright.
    pub fn shape(self) -> Shape {
        match self {
            RearrangeItem::Cube => Shape::cuboid(CUBE_SIDE, CUBE_SIDE, CUBE_SIDE),
            RearrangeItem::Can => Shape::cylinder(CAN_DIAMETER, CAN_HEIGHT),
        }
    }

    /// Its semantic label.
    pub fn label(self) -> &'static str {
        match self {
            RearrangeItem::Cube => "cube",
            RearrangeItem::Can => "can",
        }
    }

    fn draw(rng: &mut impl Rng) -> Self {
        if rng.random_bool(0.5) {
            RearrangeItem::Cube
        } else {
            RearrangeItem::Can
        }
    }
}

/// An object and the goal region it must end in.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GoalAssignment {
    /// The object (`obj1`, …).
    pub object: String,
    /// Its kind.
    pub item: RearrangeItem,
    /// Its goal region (`goal1`, …).
    pub region: String,
}

/// A blocker and the goal region it fills.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Blocker {
    /// The blocker (`blocker1`, …).
    pub name: String,
    /// Its kind.
    pub item: RearrangeItem,
    /// The goal region it stands in.
    pub region: String,
}

/// A generated rearrangement: the scene and what the problem asks of it.
#[derive(Clone, Debug)]
pub struct GeneratedRearrangement {
    /// What was asked for.
    pub spec: RearrangeSpec,
    /// The table, the regions, the objects and the blockers, as read back from
    /// [`Self::scene_body`].
    pub scene: Scene,
    /// The scene file's text after its header.
    pub scene_body: String,
    /// Object `i` and its goal region, in object order.
    pub goals: Vec<GoalAssignment>,
    /// The blockers, in name order.
    pub blockers: Vec<Blocker>,
}

impl GeneratedRearrangement {
    /// `scene.toml`: a header naming the command, then [`Self::scene_body`].
    pub fn scene_toml(&self) -> String {
        format!(
            "# Generated by `{}`.\n\
             # Each objK must end in goalK; each blocker fills a goal region and may only be set\n\
             # aside in `{SIDE_REGION}`. The robot is the built-in Panda at the origin, facing +x.\n\n{}",
            self.spec.command_line(),
            self.scene_body
        )
    }

    /// `problem.pddl`.
    pub fn problem_pddl(&self) -> String {
        problem_text(self)
    }

    /// `config.toml`.
    pub fn config_toml(&self) -> String {
        config_text(self)
    }

    /// Every file of the output folder: (file name, contents), in writing order.
    pub fn files(&self) -> Vec<(&'static str, String)> {
        vec![
            (SCENE_FILE, self.scene_toml()),
            (PROBLEM_FILE, self.problem_pddl()),
            (CONFIG_FILE, self.config_toml()),
            (DOMAIN_FILE, PICK_AND_PLACE_DOMAIN.to_owned()),
            (STREAMS_FILE, PICK_AND_PLACE_STREAMS.to_owned()),
        ]
    }

    /// Writes [`Self::files`] into `dir` (created when missing). A folder that exists and is
    /// not empty is refused unless `force`, which overwrites the generated files in it and
    /// leaves other files alone. Returns the written paths.
    pub fn write_to(&self, dir: &Path, force: bool) -> Result<Vec<PathBuf>, ScenarioError> {
        write_folder(dir, force, self.files())
    }
}

/// Generates the rearrangement `spec` asks for.
pub fn generate_rearrangement(
    spec: &RearrangeSpec,
) -> Result<GeneratedRearrangement, ScenarioError> {
    let spec = RearrangeSpec::new(spec.objects, spec.obstructions, spec.seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let base = base_scene(&spec)?;
    let check = PickCheck::panda(&base)?;
    let mut failures: BTreeMap<&'static str, usize> = BTreeMap::new();
    for _ in 0..MAX_ATTEMPTS {
        match attempt(&spec, &base, &check, &mut rng)? {
            Ok(generated) => return Ok(generated),
            Err(reason) => *failures.entry(reason).or_default() += 1,
        }
    }
    Err(ScenarioError::RearrangeExhausted {
        objects: spec.objects,
        obstructions: spec.obstructions,
        seed: spec.seed,
        attempts: MAX_ATTEMPTS,
        reason: most_common(&failures),
    })
}

/// The table and, when there is a blocker, the side region.
fn base_scene(spec: &RearrangeSpec) -> Result<Scene, ScenarioError> {
    let mut scene = Scene::new(format!(
        "rearrange-n{}-m{}-s{}",
        spec.objects, spec.obstructions, spec.seed
    ));
    scene.insert_fixture(Fixture {
        name: TABLE.into(),
        pose: pose_from_translation(TABLE_X, 0.0, 0.0),
        colour: Colour::new(0.75, 0.7, 0.6),
        kind: FixtureKind::Table(Table {
            length: TABLE_LENGTH,
            width: TABLE_WIDTH,
            height: TABLE_HEIGHT,
            thickness: TABLE_THICKNESS,
            leg_width: 0.05,
        }),
    })?;
    if spec.obstructions > 0 {
        scene.insert_region(side_region(spec.obstructions).region)?;
    }
    Ok(scene)
}

/// A region laid out on the table top.
#[derive(Clone, Debug)]
struct LaidOut {
    /// Centre in the table top's frame (as the scene file writes it).
    local: [f64; 2],
    /// Side lengths.
    size: [f64; 2],
    /// The region as the scene file defines it.
    region: PlacementRegion,
}

/// The region `name` centred at table-local `local` with sides `size`, composed as the scene
/// file's reader composes it (the surface's pose, then the local offset).
fn region(name: &str, local: [f64; 2], size: [f64; 2]) -> LaidOut {
    let surface = pose_from_translation(TABLE_X, 0.0, 0.0)
        * Pose::from_parts(
            Translation3::new(0.0, 0.0, TABLE_HEIGHT),
            UnitQuaternion::identity(),
        );
    LaidOut {
        local,
        size,
        region: PlacementRegion {
            name: name.into(),
            surface: TABLE_TOP.into(),
            pose: surface
                * Pose::from_parts(
                    Translation3::new(local[0], local[1], 0.0),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, 0.0),
                ),
            half_extents: [size[0] * 0.5, size[1] * 0.5],
            // What the reader gives a region on a table top when the file names no range.
            height_range: [0.0, 0.5],
        },
    }
}

/// The side region for `blockers` blockers.
fn side_region(blockers: usize) -> LaidOut {
    let (centre, size) = if blockers <= SMALL_SIDE_BLOCKERS {
        (SIDE_CENTRE, SIDE_SIZE)
    } else {
        (WIDE_SIDE_CENTRE, WIDE_SIDE_SIZE)
    };
    region(
        SIDE_REGION,
        [quantize_length(centre[0] - TABLE_X), centre[1]],
        size,
    )
}

/// A region's footprint on the table.
fn region_footprint(r: &PlacementRegion) -> Footprint {
    Footprint::Rect {
        center: r.pose.translation.vector.xy(),
        half: Vector2::new(r.half_extents[0], r.half_extents[1]),
        yaw: 0.0,
    }
}

/// Whether `footprint` lies inside `r` (with `margin` from its edges).
fn inside(footprint: &Footprint, r: &PlacementRegion, margin: f64) -> bool {
    footprint.inside_rect(
        &r.pose.translation.vector.xy(),
        &Vector2::new(r.half_extents[0], r.half_extents[1]),
        0.0,
        margin,
    )
}

/// An object placed by the generator.
struct Placed {
    name: String,
    item: RearrangeItem,
    position: [f64; 3],
    yaw: f64,
    pose: Pose,
    footprint: Footprint,
    colour: [f32; 3],
}

/// `item` resting on the table at world `(x, y)` turned by `yaw`, rounded as written.
fn resting(
    name: String,
    item: RearrangeItem,
    x: f64,
    y: f64,
    yaw: f64,
    colour: [f32; 3],
) -> Placed {
    let shape = item.shape();
    let yaw = match item {
        // A round footprint does not turn; keep the identity in the file.
        RearrangeItem::Can => 0.0,
        RearrangeItem::Cube => quantize_angle(yaw),
    };
    let position = [
        quantize_length(x),
        quantize_length(y),
        quantize_length(TABLE_HEIGHT + shape.half_height_z() + REST_LIFT),
    ];
    let pose = pose_from_position_yaw(position, yaw);
    Placed {
        footprint: Footprint::of(&shape, &pose),
        name,
        item,
        position,
        yaw,
        pose,
        colour,
    }
}

/// A uniform draw in `[-half, half]`.
fn jitter(rng: &mut impl Rng, half: f64) -> f64 {
    rng.random_range(-half..=half)
}

/// A cube's yaw (its footprint repeats every quarter turn).
fn cube_yaw(rng: &mut impl Rng) -> f64 {
    rng.random_range(-std::f64::consts::FRAC_PI_4..std::f64::consts::FRAC_PI_4)
}

/// One attempt: `Ok(Ok(scene))` on success, `Ok(Err(reason))` when it must be retried.
fn attempt(
    spec: &RearrangeSpec,
    base: &Scene,
    check: &PickCheck,
    rng: &mut ChaCha8Rng,
) -> Result<Result<GeneratedRearrangement, &'static str>, ScenarioError> {
    let n = spec.objects;
    let items: Vec<RearrangeItem> = (0..n).map(|_| RearrangeItem::draw(rng)).collect();
    let blocker_items: Vec<RearrangeItem> = (0..spec.obstructions)
        .map(|_| RearrangeItem::draw(rng))
        .collect();

    // Goal regions: N of the eight slots, each jittered and sized.
    let mut slots: Vec<[f64; 2]> = GOAL_ROWS
        .iter()
        .flat_map(|x| GOAL_COLUMNS.iter().map(move |y| [*x, *y]))
        .collect();
    slots.shuffle(rng);
    let laid_out: Vec<LaidOut> = slots
        .iter()
        .take(n)
        .enumerate()
        .map(|(i, [x, y])| {
            let size = quantize_size(rng.random_range(GOAL_SIZE.0..=GOAL_SIZE.1));
            let local = [
                quantize_length(x - TABLE_X + jitter(rng, GOAL_JITTER)),
                quantize_length(y + jitter(rng, GOAL_JITTER)),
            ];
            region(&format!("goal{}", i + 1), local, [size, size])
        })
        .collect();
    let goals: Vec<PlacementRegion> = laid_out.iter().map(|l| l.region.clone()).collect();

    // Blockers: M of the goal regions, each filled at its centre.
    let mut blocked: Vec<usize> = (0..n).collect();
    blocked.shuffle(rng);
    blocked.truncate(spec.obstructions);
    blocked.sort_unstable();
    let mut blockers: Vec<Placed> = Vec::new();
    for (j, (&g, &item)) in blocked.iter().zip(&blocker_items).enumerate() {
        let Some(r) = goals.get(g) else {
            return Ok(Err("a blocker names no goal region"));
        };
        let c = r.pose.translation.vector;
        let placed = resting(
            format!("blocker{}", j + 1),
            item,
            c.x + jitter(rng, BLOCKER_JITTER),
            c.y + jitter(rng, BLOCKER_JITTER),
            cube_yaw(rng),
            BLOCKER_COLOUR,
        );
        if !inside(&placed.footprint, r, 0.0) {
            return Ok(Err("a blocker sticks out of its goal region"));
        }
        blockers.push(placed);
    }

    // Objects: N of the eight slots outside the regions.
    let mut object_slots = OBJECT_SLOTS.to_vec();
    object_slots.shuffle(rng);
    let mut objects: Vec<Placed> = Vec::new();
    for (i, (&item, [x, y])) in items.iter().zip(&object_slots).enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let mut chosen = None;
        for _ in 0..SLOT_TRIES {
            let candidate = resting(
                format!("obj{}", i + 1),
                item,
                x + jitter(rng, OBJECT_JITTER),
                y + jitter(rng, OBJECT_JITTER),
                cube_yaw(rng),
                colour,
            );
            if object_fits(&candidate, &objects, &blockers, &goals, base) {
                chosen = Some(candidate);
                break;
            }
        }
        let Some(placed) = chosen else {
            return Ok(Err("no room for an object in its slot"));
        };
        objects.push(placed);
    }

    let goal_list: Vec<GoalAssignment> = objects
        .iter()
        .zip(&goals)
        .map(|(p, r)| GoalAssignment {
            object: p.name.clone(),
            item: p.item,
            region: r.name.clone(),
        })
        .collect();
    let blocker_list: Vec<Blocker> = blockers
        .iter()
        .zip(&blocked)
        .filter_map(|(b, &g)| {
            goals.get(g).map(|r| Blocker {
                name: b.name.clone(),
                item: b.item,
                region: r.name.clone(),
            })
        })
        .collect();

    // The file's text, and the scene read back from it: what is written is what was checked.
    let side = base
        .region(SIDE_REGION)
        .map(|_| side_region(spec.obstructions));
    let mut regions: Vec<RegionText> = Vec::new();
    if let Some(side) = &side {
        let r = &side.region;
        let c = r.pose.translation.vector;
        regions.push(RegionText {
            comment: format!(
                "Where blockers are set aside: world x {}..{}, y {}..{}.",
                fmt_m(c.x - r.half_extents[0]),
                fmt_m(c.x + r.half_extents[0]),
                fmt_m(c.y - r.half_extents[1]),
                fmt_m(c.y + r.half_extents[1])
            ),
            name: r.name.clone(),
            center: side.local,
            size: side.size,
        });
    }
    for (l, a) in laid_out.iter().zip(&goal_list) {
        let c = l.region.pose.translation.vector;
        let filled = blocker_list
            .iter()
            .find(|b| b.region == a.region)
            .map(|b| format!(", filled by {}", b.name))
            .unwrap_or_default();
        regions.push(RegionText {
            comment: format!(
                "{}'s goal: a {} cm square at world ({}, {}){filled}.",
                a.object,
                fmt_m(l.size[0] * 100.0),
                fmt_m(c.x),
                fmt_m(c.y)
            ),
            name: l.region.name.clone(),
            center: l.local,
            size: l.size,
        });
    }
    let items: Vec<SceneItemText> = objects
        .iter()
        .chain(&blockers)
        .map(|p| SceneItemText {
            name: p.name.clone(),
            item: p.item,
            position: p.position,
            yaw: p.yaw,
            colour: p.colour,
        })
        .collect();
    let body = scene_body(base.name(), &regions, &items);
    let scene = Scene::from_toml_str(&body, SCENE_FILE)?;

    // The engine must be able to pick every object and blocker where it stands, every
    // object at its goal and every blocker across the side region.
    if let Some(reason) = pick_failure(check, &scene, spec.seed, &goal_list, &blocker_list)? {
        return Ok(Err(reason));
    }
    Ok(Ok(GeneratedRearrangement {
        spec: spec.clone(),
        scene,
        scene_body: body,
        goals: goal_list,
        blockers: blocker_list,
    }))
}

/// Metres (or centimetres) as written in comments: at most four decimals, no float noise.
fn fmt_m(v: f64) -> String {
    format!("{:?}", quantize_length(v))
}

/// Whether an object starting at `candidate` keeps its gaps, stays on the table and outside
/// every region, with its centre in the allowed area.
fn object_fits(
    candidate: &Placed,
    objects: &[Placed],
    blockers: &[Placed],
    goals: &[PlacementRegion],
    base: &Scene,
) -> bool {
    let c = candidate.pose.translation.vector;
    let centre_ok = (CENTRE_X.0..=CENTRE_X.1).contains(&c.x) && c.y.abs() <= CENTRE_Y;
    let on_table = candidate.footprint.inside_rect(
        &Vector2::new(TABLE_X, 0.0),
        &Vector2::new(TABLE_LENGTH * 0.5, TABLE_WIDTH * 0.5),
        0.0,
        0.01,
    );
    let clear_of_objects = objects
        .iter()
        .chain(blockers)
        .all(|o| candidate.footprint.clearance(&o.footprint) >= OBJECT_GAP);
    let clear_of_regions = goals
        .iter()
        .chain(base.regions())
        .all(|r| candidate.footprint.clearance(&region_footprint(r)) >= REGION_GAP);
    centre_ok && on_table && clear_of_objects && clear_of_regions
}

/// Why the engine could not work `scene`, if it could not: an object or blocker it cannot
/// pick where it stands, an object it cannot pick at its goal's centre (that region's blocker
/// gone), or a blocker it cannot pick at the centre or a corner of the side region.
fn pick_failure(
    check: &PickCheck,
    scene: &Scene,
    seed: u64,
    goals: &[GoalAssignment],
    blockers: &[Blocker],
) -> Result<Option<&'static str>, ScenarioError> {
    let seed_of = |k: u64| derive_seed(seed, k);
    // The grasps that pick each object where it stands: it keeps one of them to its goal.
    let mut start_grasps: BTreeMap<String, Vec<Grasp>> = BTreeMap::new();
    for (k, o) in scene.movable_objects().enumerate() {
        let grasps = check.pick_grasps(scene, o.name(), seed_of(k as u64), TRANSFER_GRASPS)?;
        if grasps.is_empty() {
            return Ok(Some("an object cannot be picked where it stands"));
        }
        start_grasps.insert(o.name().to_string(), grasps);
    }
    for (k, a) in goals.iter().enumerate() {
        let Some(r) = scene.region(&a.region) else {
            return Ok(Some("a goal region is missing"));
        };
        let mut moved = scene.clone();
        if let Some(b) = blockers.iter().find(|b| b.region == a.region)
            && let Some(id) = moved.find(&b.name).map(|o| o.id())
        {
            moved.remove(id);
        }
        let c = r.pose.translation.vector;
        let grasps = start_grasps.get(&a.object).map_or(&[][..], Vec::as_slice);
        if !move_to(&mut moved, &a.object, a.item, c.x, c.y)?
            || !check.placeable_with(&moved, &a.object, grasps, seed_of(100 + k as u64))?
        {
            return Ok(Some(
                "an object cannot be put down at its goal with a grasp that picks it",
            ));
        }
    }
    if let Some(side) = scene.region(SIDE_REGION) {
        for (k, b) in blockers.iter().enumerate() {
            let grasps = start_grasps.get(&b.name).map_or(&[][..], Vec::as_slice);
            for (j, (x, y)) in side_probes(side, b.item).into_iter().enumerate() {
                let mut moved = scene.clone();
                let probe_seed = seed_of(200 + 8 * k as u64 + j as u64);
                if !move_to(&mut moved, &b.name, b.item, x, y)? {
                    return Ok(Some("a blocker is missing"));
                }
                // Its centre with a grasp that picks it, the corners with any grasp.
                let fits = if j == 0 {
                    check.placeable_with(&moved, &b.name, grasps, probe_seed)?
                } else {
                    check.pickable(&moved, &b.name, probe_seed)?
                };
                if !fits {
                    return Ok(Some("a blocker cannot be put down in the side region"));
                }
            }
        }
    }
    Ok(None)
}

/// Moves `object` (an `item`) in `scene` to rest at world `(x, y)`; false when there is none.
fn move_to(
    scene: &mut Scene,
    object: &str,
    item: RearrangeItem,
    x: f64,
    y: f64,
) -> Result<bool, ScenarioError> {
    let Some(id) = scene.find(object).map(|o| o.id()) else {
        return Ok(false);
    };
    let shape = item.shape();
    let pose = pose_from_position_yaw(
        [x, y, TABLE_HEIGHT + shape.half_height_z() + REST_LIFT],
        0.0,
    );
    scene.set_pose(id, pose)?;
    Ok(true)
}

/// Where blockers are probed in the side region for `item`: its centre and the four corners
/// of the area its centre may take (1 cm inside the edges, as `sample-placement` keeps).
fn side_probes(side: &PlacementRegion, item: RearrangeItem) -> Vec<(f64, f64)> {
    let c = side.pose.translation.vector;
    let footprint = Footprint::of(&item.shape(), &Pose::identity()).bounding_radius();
    let hx = side.half_extents[0] - footprint - 0.01;
    let hy = side.half_extents[1] - footprint - 0.01;
    let mut probes = vec![(c.x, c.y)];
    for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        probes.push((c.x + sx * hx, c.y + sy * hy));
    }
    probes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_checked() {
        assert!(RearrangeSpec::new(0, 0, 1).is_err());
        assert!(RearrangeSpec::new(9, 0, 1).is_err());
        assert!(RearrangeSpec::new(3, 4, 1).is_err());
        assert!(RearrangeSpec::new(8, 8, 1).is_ok());
        assert!(RearrangeSpec::new(8, 8, i64::MAX as u64).is_ok());
        assert!(RearrangeSpec::new(8, 8, i64::MAX as u64 + 1).is_err());
        let message = RearrangeSpec::new(2, 3, 0).unwrap_err().to_string();
        assert!(
            message.contains("0 to 2") && message.contains("got 3"),
            "{message}"
        );
    }

    #[test]
    fn slots_keep_their_gaps_without_jitter() {
        // The slot layout alone keeps every gap; jitter only has to stay within the slack.
        let side = side_region(1).region;
        let biggest = GOAL_SIZE.1 + 2.0 * GOAL_JITTER;
        let goal = |x: f64, y: f64| region("g", [x - TABLE_X, y], [biggest, biggest]).region;
        let wide = side_region(MAX_OBJECTS).region;
        let cube = |[x, y]: [f64; 2]| {
            resting("c".into(), RearrangeItem::Cube, x, y, 0.785, [0.0; 3]).footprint
        };
        // A cube turned by 45° is the widest footprint; jitter moves it at most OBJECT_JITTER
        // along each axis.
        let slack = OBJECT_JITTER;
        for (k, slot) in OBJECT_SLOTS.iter().enumerate() {
            for row in GOAL_ROWS {
                for column in GOAL_COLUMNS {
                    let gap = cube(*slot).clearance(&region_footprint(&goal(row, column)));
                    assert!(gap >= REGION_GAP + slack, "slot {k}: {gap}");
                }
            }
            for s in [&side, &wide] {
                let gap = cube(*slot).clearance(&region_footprint(s));
                assert!(
                    gap >= REGION_GAP + OBJECT_JITTER - 1e-9,
                    "slot {k}, side: {gap}"
                );
            }
            for (j, other) in OBJECT_SLOTS.iter().enumerate().skip(k + 1) {
                let gap = cube(*slot).clearance(&cube(*other));
                assert!(gap >= OBJECT_GAP, "slots {k} and {j}: {gap}");
            }
            let [x, y] = *slot;
            assert!((CENTRE_X.0..=CENTRE_X.1).contains(&x) && y.abs() + OBJECT_JITTER <= CENTRE_Y);
        }
        // Regions never overlap each other or the side region.
        let slots: Vec<(f64, f64)> = GOAL_ROWS
            .iter()
            .flat_map(|x| GOAL_COLUMNS.map(|y| (*x, y)))
            .collect();
        for (i, a) in slots.iter().enumerate() {
            let fa = region_footprint(&goal(a.0, a.1));
            assert!(
                fa.clearance(&region_footprint(&wide)) > 0.0,
                "slot {i} and side"
            );
            for b in slots.iter().skip(i + 1) {
                assert!(fa.clearance(&region_footprint(&goal(b.0, b.1))) > 0.0);
            }
        }
    }
}
