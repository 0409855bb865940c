//! The scene file format (TOML, see `docs/scene-format.md`): serde structs, validation with
//! key paths and `line:column` positions, and writing a scene back.

use std::path::Path;

use crate::toml_source::{Check, KeyPath, TomlDocument, TomlProblem, invalid};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::camera::CameraSettings;
use super::colour::Colour;
use super::error::SceneError;
use super::fixture::{Fixture, FixtureKind, Shelf, Table};
use super::mesh::ConvexMesh;
use super::object::SceneObject;
use super::object_set::is_valid_object_name;
use super::pose::{
    Pose, pose_from_position_rpy, position_of, quaternion_xyzw_of, unit_quaternion_from_xyzw,
};
use super::region::PlacementRegion;
use super::scene::Scene;
use super::shape::Shape;

// ---------------------------------------------------------------------------------------------
// The file's structure.

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scene: Option<RawHeader>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    robot: Option<RawRobot>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    camera: Option<RawCamera>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    target: Option<RawTarget>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    fixtures: Vec<RawFixture>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    regions: Vec<RawRegion>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    objects: Vec<RawObject>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawHeader {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    urdf: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    base: Option<RawPose>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fov_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    resolution: Option<[u32; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    near: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    far: Option<f64>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    object: String,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawPose {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    position: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    quaternion: Option<[f64; 4]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rpy: Option<[f64; 3]>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawFixture {
    #[serde(rename = "type")]
    kind: String,
    name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    colour: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    width: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    depth: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    height: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tiers: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    board_thickness: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    wall_thickness: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    side_walls: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    back_wall: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    thickness: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    leg_width: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pose: Option<RawPose>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawRegion {
    name: String,
    surface: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    center: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    size: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    yaw: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    height_range: Option<[f64; 2]>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: String,
    shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    label: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    colour: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    movable: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mesh: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scale: Option<RawScale>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    size: Option<RawSize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pose: Option<RawPose>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawSize {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    x: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    y: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    z: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    height: Option<f64>,
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(untagged)]
enum RawScale {
    Uniform(f64),
    PerAxis([f64; 3]),
}

// ---------------------------------------------------------------------------------------------
// Parsing.

pub(crate) fn parse_scene(text: &str, origin: &str, base_dir: &Path) -> Result<Scene, SceneError> {
    let document = TomlDocument::parse(text, origin).map_err(scene_error)?;
    let raw: RawScene = document.deserialize().map_err(scene_error)?;
    build_scene(raw, base_dir).map_err(|e| scene_error(document.problem(e)))
}

fn scene_error(problem: TomlProblem) -> SceneError {
    match problem {
        TomlProblem::Syntax { location, message } => SceneError::Syntax { location, message },
        TomlProblem::Invalid {
            location,
            key,
            message,
        } => SceneError::Invalid {
            location,
            key,
            message,
        },
    }
}

fn finite(path: &KeyPath, value: f64) -> Check<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(invalid(
            path,
            format!("must be finite, found {}", show(value)),
        ))
    }
}

fn positive(path: &KeyPath, value: f64) -> Check<f64> {
    finite(path, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(invalid(
            path,
            format!("must be positive, found {}", show(value)),
        ))
    }
}

fn non_negative(path: &KeyPath, value: f64) -> Check<f64> {
    finite(path, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(invalid(
            path,
            format!("must not be negative, found {}", show(value)),
        ))
    }
}

fn show(value: f64) -> String {
    if value.is_nan() {
        "NaN".into()
    } else if value.is_infinite() {
        if value > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{value}")
    }
}

fn finite_array<const N: usize>(path: &KeyPath, values: [f64; N]) -> Check<[f64; N]> {
    for (i, v) in values.iter().enumerate() {
        finite(&path.index(i), *v)?;
    }
    Ok(values)
}

fn required<T: Copy>(path: &KeyPath, key: &str, value: Option<T>, context: &str) -> Check<T> {
    value.ok_or_else(|| invalid(path, format!("missing `{key}` ({context})")))
}

fn pose(path: &KeyPath, raw: Option<&RawPose>) -> Check<Pose> {
    let Some(raw) = raw else {
        return Ok(Pose::identity());
    };
    let position = finite_array(&path.key("position"), raw.position.unwrap_or([0.0; 3]))?;
    let rotation = match (raw.quaternion, raw.rpy) {
        (Some(_), Some(_)) => {
            return Err(invalid(path, "give either `quaternion` or `rpy`, not both"));
        }
        (Some(q), None) => {
            let qpath = path.key("quaternion");
            let q = finite_array(&qpath, q)?;
            unit_quaternion_from_xyzw(q).ok_or_else(|| {
                let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                invalid(
                    &qpath,
                    format!(
                        "cannot be normalised (norm {}), expected [x, y, z, w]",
                        show(norm)
                    ),
                )
            })?
        }
        (None, Some(rpy)) => {
            let rpy = finite_array(&path.key("rpy"), rpy)?;
            pose_from_position_rpy([0.0; 3], rpy).rotation
        }
        (None, None) => UnitQuaternion::identity(),
    };
    let [x, y, z] = position;
    Ok(Pose::from_parts(Translation3::new(x, y, z), rotation))
}

fn colour(path: &KeyPath, raw: Option<[f64; 3]>, default: Colour) -> Check<Colour> {
    let Some(rgb) = raw else { return Ok(default) };
    for (i, c) in rgb.iter().enumerate() {
        let p = path.index(i);
        finite(&p, *c)?;
        if !(0.0..=1.0).contains(c) {
            return Err(invalid(&p, format!("must be in [0, 1], found {c}")));
        }
    }
    Ok(Colour::new(rgb[0] as f32, rgb[1] as f32, rgb[2] as f32))
}

fn build_scene(raw: RawScene, base_dir: &Path) -> Check<Scene> {
    let root = KeyPath::default();
    let mut scene = Scene::new(raw.scene.and_then(|h| h.name).unwrap_or_default());

    if let Some(robot) = &raw.robot {
        let path = root.key("robot");
        scene.robot_base = pose(&path.key("base"), robot.base.as_ref())?;
        scene.robot_urdf = robot.urdf.as_ref().map(|u| base_dir.join(u));
        scene.robot_urdf_as_written = robot.urdf.clone();
    }
    if let Some(camera) = &raw.camera {
        scene.camera = camera_settings(&root.key("camera"), camera)?;
    }

    for (i, f) in raw.fixtures.iter().enumerate() {
        let path = root.key("fixtures").index(i);
        let fixture = fixture(&path, f)?;
        if let Some(first) = raw.fixtures.iter().position(|o| o.name == f.name)
            && first < i
        {
            return Err(invalid(
                &path.key("name"),
                format!(
                    "duplicate fixture name `{}`, first used by fixtures[{first}]",
                    f.name
                ),
            ));
        }
        scene
            .insert_fixture(fixture)
            .map_err(|e| invalid(&path.key("name"), e.to_string()))?;
    }

    let surfaces = scene.surfaces();
    for (i, r) in raw.regions.iter().enumerate() {
        let path = root.key("regions").index(i);
        if let Some(first) = raw.regions.iter().position(|o| o.name == r.name)
            && first < i
        {
            return Err(invalid(
                &path.key("name"),
                format!(
                    "duplicate region name `{}`, first used by regions[{first}]",
                    r.name
                ),
            ));
        }
        let surface = surfaces
            .iter()
            .find(|s| s.name == r.surface)
            .ok_or_else(|| {
                let known: Vec<_> = surfaces.iter().map(|s| s.name.as_str()).collect();
                invalid(
                    &path.key("surface"),
                    format!(
                        "no support surface `{}` (known: {})",
                        r.surface,
                        known.join(", ")
                    ),
                )
            })?;
        let [cx, cy] = finite_array(&path.key("center"), r.center.unwrap_or([0.0; 2]))?;
        let full = [surface.half_extents[0] * 2.0, surface.half_extents[1] * 2.0];
        let size = r.size.unwrap_or(full);
        for (k, s) in size.iter().enumerate() {
            positive(&path.key("size").index(k), *s)?;
        }
        let yaw = finite(&path.key("yaw"), r.yaw.unwrap_or(0.0))?;
        let default_top = if surface.clearance.is_finite() {
            surface.clearance
        } else {
            0.5
        };
        let [lo, hi] = finite_array(
            &path.key("height_range"),
            r.height_range.unwrap_or([0.0, default_top]),
        )?;
        if lo > hi {
            return Err(invalid(
                &path.key("height_range"),
                format!("must be [min, max] with min ≤ max, found [{lo}, {hi}]"),
            ));
        }
        scene.regions.push(PlacementRegion {
            name: r.name.clone(),
            surface: r.surface.clone(),
            pose: surface.pose
                * Pose::from_parts(
                    Translation3::new(cx, cy, 0.0),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
                ),
            half_extents: [size[0] * 0.5, size[1] * 0.5],
            height_range: [lo, hi],
        });
    }

    for (i, o) in raw.objects.iter().enumerate() {
        let path = root.key("objects").index(i);
        if !is_valid_object_name(&o.name) {
            return Err(invalid(
                &path.key("name"),
                format!(
                    "`{}` is not a valid name: use letters, digits, `_`, `-`, `.` or spaces",
                    o.name
                ),
            ));
        }
        if let Some(first) = raw.objects.iter().position(|other| other.name == o.name)
            && first < i
        {
            return Err(invalid(
                &path.key("name"),
                format!(
                    "duplicate object name `{}`, first used by objects[{first}]",
                    o.name
                ),
            ));
        }
        let object = object(&path, o, base_dir)?;
        scene
            .insert(object)
            .map_err(|e| invalid(&path.key("name"), e.to_string()))?;
    }

    if let Some(target) = &raw.target {
        let path = root.key("target").key("object");
        let found = scene
            .find(&target.object)
            .map(SceneObject::id)
            .ok_or_else(|| invalid(&path, format!("no object named `{}`", target.object)))?;
        scene.target = Some(found);
    }
    Ok(scene)
}

fn camera_settings(path: &KeyPath, raw: &RawCamera) -> Check<CameraSettings> {
    let mut camera = CameraSettings::default();
    if let Some(fov) = raw.fov_deg {
        let p = path.key("fov_deg");
        finite(&p, fov)?;
        if !(fov > 0.0 && fov < 180.0) {
            return Err(invalid(
                &p,
                format!("must be in (0, 180) degrees, found {fov}"),
            ));
        }
        camera.fov_deg = fov;
    }
    if let Some([w, h]) = raw.resolution {
        for (k, v) in [w, h].into_iter().enumerate() {
            if v == 0 {
                return Err(invalid(
                    &path.key("resolution").index(k),
                    "must be positive, found 0",
                ));
            }
        }
        camera.width = w;
        camera.height = h;
    }
    if let Some(near) = raw.near {
        camera.near = positive(&path.key("near"), near)?;
    }
    if let Some(far) = raw.far {
        camera.far = positive(&path.key("far"), far)?;
    }
    if camera.far <= camera.near {
        return Err(invalid(
            &path.key("far"),
            format!("must exceed near ({}), found {}", camera.near, camera.far),
        ));
    }
    Ok(camera)
}

fn reject_keys(path: &KeyPath, kind: &str, present: &[(&str, bool)]) -> Check<()> {
    match present.iter().find(|(_, here)| *here) {
        Some((key, _)) => Err(invalid(
            &path.key(key),
            format!("not a parameter of a {kind}"),
        )),
        None => Ok(()),
    }
}

fn fixture(path: &KeyPath, raw: &RawFixture) -> Check<Fixture> {
    let pose = pose(&path.key("pose"), raw.pose.as_ref())?;
    let colour = colour(&path.key("colour"), raw.colour, Colour::WOOD)?;
    let kind = match raw.kind.as_str() {
        "shelf" => {
            reject_keys(
                path,
                "shelf",
                &[
                    ("length", raw.length.is_some()),
                    ("thickness", raw.thickness.is_some()),
                    ("leg_width", raw.leg_width.is_some()),
                ],
            )?;
            let need = "a shelf needs width, depth and tiers";
            let width = positive(
                &path.key("width"),
                required(path, "width", raw.width, need)?,
            )?;
            let depth = positive(
                &path.key("depth"),
                required(path, "depth", raw.depth, need)?,
            )?;
            let tiers = raw
                .tiers
                .clone()
                .ok_or_else(|| invalid(path, format!("missing `tiers` ({need})")))?;
            if tiers.is_empty() {
                return Err(invalid(
                    &path.key("tiers"),
                    "needs at least one tier height",
                ));
            }
            let board = positive(
                &path.key("board_thickness"),
                raw.board_thickness.unwrap_or(0.02),
            )?;
            let wall = positive(
                &path.key("wall_thickness"),
                raw.wall_thickness.unwrap_or(0.02),
            )?;
            let mut previous = f64::NEG_INFINITY;
            for (i, t) in tiers.iter().enumerate() {
                let p = path.key("tiers").index(i);
                positive(&p, *t)?;
                if *t < board {
                    return Err(invalid(
                        &p,
                        format!("must be at least board_thickness ({board}), found {t}"),
                    ));
                }
                if *t - board <= previous {
                    return Err(invalid(
                        &p,
                        format!("must be above the previous tier plus board_thickness, found {t}"),
                    ));
                }
                previous = *t;
            }
            let top = previous;
            let height = positive(&path.key("height"), raw.height.unwrap_or(top))?;
            if height < top {
                return Err(invalid(
                    &path.key("height"),
                    format!("must reach the highest tier ({top}), found {height}"),
                ));
            }
            FixtureKind::Shelf(Shelf {
                width,
                depth,
                tiers,
                board_thickness: board,
                wall_thickness: wall,
                side_walls: raw.side_walls.unwrap_or(true),
                back_wall: raw.back_wall.unwrap_or(true),
                height,
            })
        }
        "table" => {
            reject_keys(
                path,
                "table",
                &[
                    ("depth", raw.depth.is_some()),
                    ("tiers", raw.tiers.is_some()),
                    ("board_thickness", raw.board_thickness.is_some()),
                    ("wall_thickness", raw.wall_thickness.is_some()),
                    ("side_walls", raw.side_walls.is_some()),
                    ("back_wall", raw.back_wall.is_some()),
                ],
            )?;
            let need = "a table needs length, width and height";
            let length = positive(
                &path.key("length"),
                required(path, "length", raw.length, need)?,
            )?;
            let width = positive(
                &path.key("width"),
                required(path, "width", raw.width, need)?,
            )?;
            let height = positive(
                &path.key("height"),
                required(path, "height", raw.height, need)?,
            )?;
            let thickness = positive(&path.key("thickness"), raw.thickness.unwrap_or(0.04))?;
            if thickness > height {
                return Err(invalid(
                    &path.key("thickness"),
                    format!("must not exceed height ({height}), found {thickness}"),
                ));
            }
            let leg_width = non_negative(&path.key("leg_width"), raw.leg_width.unwrap_or(0.05))?;
            if leg_width * 2.0 > length.min(width) {
                return Err(invalid(
                    &path.key("leg_width"),
                    format!("legs do not fit under the top, found {leg_width}"),
                ));
            }
            FixtureKind::Table(Table {
                length,
                width,
                height,
                thickness,
                leg_width,
            })
        }
        other => {
            return Err(invalid(
                &path.key("type"),
                format!("unknown fixture type `{other}`, expected one of shelf, table"),
            ));
        }
    };
    Ok(Fixture {
        name: raw.name.clone(),
        pose,
        colour,
        kind,
    })
}

fn object(path: &KeyPath, raw: &RawObject, base_dir: &Path) -> Check<SceneObject> {
    let pose = pose(&path.key("pose"), raw.pose.as_ref())?;
    let colour = colour(&path.key("colour"), raw.colour, Colour::GREY)?;
    let shape = shape(path, raw, base_dir)?;
    let mut object = SceneObject::new(raw.name.clone(), shape, pose)
        .with_colour(colour)
        .with_movable(raw.movable.unwrap_or(true));
    if let Some(label) = &raw.label {
        object = object.with_label(label.clone());
    }
    Ok(object)
}

fn shape(path: &KeyPath, raw: &RawObject, base_dir: &Path) -> Check<Shape> {
    let size_path = path.key("size");
    let empty = RawSize::default();
    let size = raw.size.as_ref().unwrap_or(&empty);
    let present = [
        ("x", size.x.is_some()),
        ("y", size.y.is_some()),
        ("z", size.z.is_some()),
        ("radius", size.radius.is_some()),
        ("height", size.height.is_some()),
    ];
    // Each primitive accepts exactly its own size keys.
    let only = |allowed: &[&str], kind: &str| -> Check<()> {
        if let Some((key, _)) = present
            .iter()
            .find(|(k, here)| *here && !allowed.contains(k))
        {
            return Err(invalid(
                &size_path.key(key),
                format!("not a size of a {kind} (expected {})", allowed.join(", ")),
            ));
        }
        Ok(())
    };
    let need = |key: &str, value: Option<f64>, kind: &str, all: &str| -> Check<f64> {
        let v = value.ok_or_else(|| {
            invalid(
                &size_path,
                format!("missing `{key}` (a {kind} needs {all})"),
            )
        })?;
        positive(&size_path.key(key), v)
    };
    if raw.shape != "mesh" {
        for (key, here) in [("mesh", raw.mesh.is_some()), ("scale", raw.scale.is_some())] {
            if here {
                return Err(invalid(
                    &path.key(key),
                    format!("only a mesh has `{key}`, this is a {}", raw.shape),
                ));
            }
        }
    }
    match raw.shape.as_str() {
        "box" => {
            only(&["x", "y", "z"], "box")?;
            let x = need("x", size.x, "box", "x, y, z")?;
            let y = need("y", size.y, "box", "x, y, z")?;
            let z = need("z", size.z, "box", "x, y, z")?;
            Ok(Shape::cuboid(x, y, z))
        }
        "cylinder" => {
            only(&["radius", "height"], "cylinder")?;
            let radius = need("radius", size.radius, "cylinder", "radius, height")?;
            let height = need("height", size.height, "cylinder", "radius, height")?;
            Ok(Shape::Cylinder {
                radius,
                half_height: height * 0.5,
            })
        }
        "sphere" => {
            only(&["radius"], "sphere")?;
            Ok(Shape::Sphere {
                radius: need("radius", size.radius, "sphere", "radius")?,
            })
        }
        "capsule" => {
            only(&["radius", "height"], "capsule")?;
            let radius = need("radius", size.radius, "capsule", "radius, height")?;
            let height = need("height", size.height, "capsule", "radius, height")?;
            Ok(Shape::Capsule {
                radius,
                half_height: height * 0.5,
            })
        }
        "mesh" => {
            if raw.size.is_some() {
                return Err(invalid(
                    &size_path,
                    "a mesh takes its size from the file (use `scale`)",
                ));
            }
            let file = raw.mesh.as_ref().ok_or_else(|| {
                invalid(
                    path,
                    "missing `mesh` (a mesh needs the path of an .obj or .stl file)",
                )
            })?;
            let scale_path = path.key("scale");
            let scale = match &raw.scale {
                None => Vector3::repeat(1.0),
                Some(RawScale::Uniform(s)) => Vector3::repeat(positive(&scale_path, *s)?),
                Some(RawScale::PerAxis(s)) => {
                    for (k, v) in s.iter().enumerate() {
                        positive(&scale_path.index(k), *v)?;
                    }
                    Vector3::new(s[0], s[1], s[2])
                }
            };
            let mesh_path = path.key("mesh");
            let resolved = base_dir.join(file);
            let points = super::mesh::read_mesh_vertices(&resolved).map_err(|e| match e {
                super::error::MeshError::Io { source, .. } => invalid(
                    &mesh_path,
                    format!("mesh file `{file}` cannot be read: {source}"),
                ),
                other => invalid(
                    &mesh_path,
                    format!("mesh file `{file}`: {}", innermost(&other)),
                ),
            })?;
            let scaled: Vec<_> = points
                .iter()
                .map(|p| Point3::from(p.coords.component_mul(&scale)))
                .collect();
            let mesh = ConvexMesh::from_points(&scaled)
                .map_err(|e| invalid(&mesh_path, format!("mesh file `{file}`: {e}")))?
                .with_source(resolved, scale);
            Ok(Shape::ConvexMesh(mesh))
        }
        other => Err(invalid(
            &path.key("shape"),
            format!(
                "unknown shape `{other}`, expected one of box, cylinder, sphere, capsule, mesh"
            ),
        )),
    }
}

fn innermost(error: &super::error::MeshError) -> String {
    match error {
        super::error::MeshError::InFile { source, .. } => innermost(source),
        other => other.to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// Writing.

/// Rounds away the last bits of composed-pose arithmetic (1e-12 m or rad) so written files
/// read `-0.2`, not `-0.20000000000000004`, and writing a re-read scene is stable.
fn tidy(v: f64) -> f64 {
    let r = (v * 1e12).round() / 1e12;
    if r == 0.0 { 0.0 } else { r }
}

fn tidy_array<const N: usize>(values: [f64; N]) -> [f64; N] {
    values.map(tidy)
}

fn raw_pose(pose: &Pose) -> Option<RawPose> {
    if *pose == Pose::identity() {
        return None;
    }
    let q = tidy_array(quaternion_xyzw_of(pose));
    Some(RawPose {
        position: Some(tidy_array(position_of(pose))),
        quaternion: (q != [0.0, 0.0, 0.0, 1.0]).then_some(q),
        rpy: None,
    })
}

fn raw_colour(c: Colour) -> Option<[f64; 3]> {
    // Through the shortest decimal of the f32 so files read `0.8`, not `0.800000011920929`.
    let f = |v: f32| v.to_string().parse::<f64>().unwrap_or(v as f64);
    Some([f(c.r), f(c.g), f(c.b)])
}

pub(crate) fn write_scene(scene: &Scene) -> String {
    let camera = scene.camera();
    let mut raw = RawScene {
        scene: (!scene.name().is_empty()).then(|| RawHeader {
            name: Some(scene.name().to_owned()),
        }),
        robot: Some(RawRobot {
            urdf: scene.robot_urdf_as_written.clone(),
            base: raw_pose(scene.robot_base()),
        }),
        camera: Some(RawCamera {
            fov_deg: Some(camera.fov_deg),
            resolution: Some([camera.width, camera.height]),
            near: Some(camera.near),
            far: Some(camera.far),
        }),
        target: scene.target().map(|t| RawTarget {
            object: t.name().to_owned(),
        }),
        ..RawScene::default()
    };
    for fixture in scene.fixtures() {
        let mut f = RawFixture {
            kind: fixture.kind_name().to_owned(),
            name: fixture.name.clone(),
            colour: raw_colour(fixture.colour),
            pose: raw_pose(&fixture.pose),
            ..RawFixture::default()
        };
        match &fixture.kind {
            FixtureKind::Shelf(s) => {
                f.width = Some(s.width);
                f.depth = Some(s.depth);
                f.tiers = Some(s.tiers.clone());
                f.board_thickness = Some(s.board_thickness);
                f.wall_thickness = Some(s.wall_thickness);
                f.side_walls = Some(s.side_walls);
                f.back_wall = Some(s.back_wall);
                f.height = Some(s.height);
            }
            FixtureKind::Table(t) => {
                f.length = Some(t.length);
                f.width = Some(t.width);
                f.height = Some(t.height);
                f.thickness = Some(t.thickness);
                f.leg_width = Some(t.leg_width);
            }
        }
        raw.fixtures.push(f);
    }
    let surfaces = scene.surfaces();
    for region in scene.regions() {
        let Some(surface) = surfaces.iter().find(|s| s.name == region.surface) else {
            continue;
        };
        let local = surface.pose.inverse() * region.pose;
        let [_, _, yaw] = super::pose::rpy_of(&local);
        raw.regions.push(RawRegion {
            name: region.name.clone(),
            surface: region.surface.clone(),
            center: Some(tidy_array([
                local.translation.vector.x,
                local.translation.vector.y,
            ])),
            size: Some(tidy_array([
                region.half_extents[0] * 2.0,
                region.half_extents[1] * 2.0,
            ])),
            yaw: (tidy(yaw) != 0.0).then_some(tidy(yaw)),
            height_range: Some(tidy_array(region.height_range)),
        });
    }
    for object in scene.objects().filter(|o| !o.is_fixture()) {
        let mut o = RawObject {
            name: object.name().to_owned(),
            shape: object.shape().kind_name().to_owned(),
            label: object.label().map(str::to_owned),
            colour: raw_colour(object.colour()),
            movable: Some(object.is_movable()),
            pose: raw_pose(object.pose()),
            ..RawObject::default()
        };
        match object.shape() {
            Shape::Box { half_extents } => {
                o.size = Some(RawSize {
                    x: Some(half_extents.x * 2.0),
                    y: Some(half_extents.y * 2.0),
                    z: Some(half_extents.z * 2.0),
                    ..RawSize::default()
                });
            }
            Shape::Cylinder {
                radius,
                half_height,
            }
            | Shape::Capsule {
                radius,
                half_height,
            } => {
                o.size = Some(RawSize {
                    radius: Some(*radius),
                    height: Some(half_height * 2.0),
                    ..RawSize::default()
                });
            }
            Shape::Sphere { radius } => {
                o.size = Some(RawSize {
                    radius: Some(*radius),
                    ..RawSize::default()
                });
            }
            Shape::ConvexMesh(mesh) => {
                o.mesh = mesh.source().map(|p| p.display().to_string());
                let s = mesh.source_scale();
                o.scale = Some(RawScale::PerAxis([s.x, s.y, s.z]));
            }
        }
        raw.objects.push(o);
    }
    // Serialising these plain structs cannot fail; an empty string would only hide a bug.
    toml::to_string_pretty(&raw).unwrap_or_default()
}
