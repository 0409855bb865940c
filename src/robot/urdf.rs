//! URDF loading: structure checks on the XML, typed parse with `urdf-rs`, mesh
//! resolution (`package://`, `file://`, relative paths) and conversion to [`RobotModel`].
//!
//! Tags other than `<link>`, `<joint>` and `<material>` (`<transmission>`, `<gazebo>`,
//! `<ros2_control>` …) are ignored. Collision meshes become convex hulls; a missing or
//! unreadable collision mesh is an error unless [`MeshPolicy::FallbackToPrimitive`] is
//! set, and a visual mesh problem is always downgraded to a warning (visuals do not
//! affect planning).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::error::RobotError;
use super::link_geometry::{GeometrySource, LinkGeometry, Shape};
use super::mesh::{convex_hull_points, read_mesh_vertices};
use super::model::{JointKind, JointLimits, JointSpec, LinkSpec, RobotModel};

/// What to do when a collision mesh cannot be found or read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeshPolicy {
    /// Fail with an error naming the link and the path.
    #[default]
    Require,
    /// Replace the mesh by a bounding sphere around the link's frame, its child joints
    /// and the geometry origin, and record a warning.
    FallbackToPrimitive,
}

/// A loaded model with the loader's warnings (mesh fallbacks, skipped visuals).
#[derive(Debug, Clone)]
pub struct LoadedRobot {
    /// The model.
    pub model: RobotModel,
    /// Human-readable warnings, one per substituted or skipped geometry.
    pub warnings: Vec<String>,
}

/// Configurable URDF loader.
#[derive(Debug, Clone, Default)]
pub struct UrdfLoader {
    package_roots: Vec<PathBuf>,
    mesh_policy: MeshPolicy,
}

impl UrdfLoader {
    /// A loader with no extra package roots and [`MeshPolicy::Require`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a directory searched for `package://NAME/...` (either the package folder
    /// `NAME` itself or a folder containing it) and for relative mesh paths.
    pub fn package_root(mut self, root: impl Into<PathBuf>) -> Self {
        self.package_roots.push(root.into());
        self
    }

    /// Sets the missing-mesh policy.
    pub fn mesh_policy(mut self, policy: MeshPolicy) -> Self {
        self.mesh_policy = policy;
        self
    }

    /// Reads and converts a URDF file; meshes resolve against its directory and ancestors.
    pub fn load_file(&self, path: impl AsRef<Path>) -> Result<LoadedRobot, RobotError> {
        let path = path.as_ref();
        let text =
            crate::bounded_read::read_bounded_string(path, crate::bounded_read::MAX_TEXT_BYTES)
                .map_err(|source| RobotError::Io {
                    file: path.to_path_buf(),
                    source,
                })?;
        self.load_str(&text, &path.display().to_string(), path.parent())
    }

    /// Converts URDF text. `source` labels errors; `base_dir` anchors relative mesh paths.
    pub fn load_str(
        &self,
        text: &str,
        source: &str,
        base_dir: Option<&Path>,
    ) -> Result<LoadedRobot, RobotError> {
        check_structure(text, source)?;
        let robot = urdf_rs::read_from_string(text).map_err(|e| RobotError::Malformed {
            file: source.to_string(),
            message: e.to_string(),
        })?;
        let mut warnings = Vec::new();
        let joint_specs = robot
            .joints
            .iter()
            .map(|j| joint_spec(j, source))
            .collect::<Result<Vec<_>, _>>()?;
        let mut link_specs = Vec::with_capacity(robot.links.len());
        for link in &robot.links {
            let child_offsets: Vec<Vector3<f64>> = robot
                .joints
                .iter()
                .filter(|j| j.parent.link == link.name)
                .map(|j| Vector3::from(j.origin.xyz.0))
                .collect();
            let context = GeometryContext {
                source,
                link: &link.name,
                base_dir,
                child_offsets: &child_offsets,
            };
            let mut collisions = Vec::with_capacity(link.collision.len());
            for c in &link.collision {
                collisions.push(self.convert_geometry(
                    &context,
                    &c.geometry,
                    &c.origin,
                    self.mesh_policy,
                    &mut warnings,
                )?);
            }
            let mut visuals = Vec::with_capacity(link.visual.len());
            for v in &link.visual {
                visuals.push(self.convert_geometry(
                    &context,
                    &v.geometry,
                    &v.origin,
                    MeshPolicy::FallbackToPrimitive,
                    &mut warnings,
                )?);
            }
            link_specs.push(LinkSpec {
                name: link.name.clone(),
                visuals,
                collisions,
            });
        }
        let model = RobotModel::from_specs(&robot.name, link_specs, joint_specs, source)?;
        Ok(LoadedRobot { model, warnings })
    }

    fn convert_geometry(
        &self,
        context: &GeometryContext<'_>,
        geometry: &urdf_rs::Geometry,
        origin: &urdf_rs::Pose,
        policy: MeshPolicy,
        warnings: &mut Vec<String>,
    ) -> Result<LinkGeometry, RobotError> {
        let invalid = |message: String| RobotError::InvalidGeometry {
            file: context.source.to_string(),
            link: context.link.to_string(),
            message,
        };
        let origin = pose_from_urdf(origin)
            .ok_or_else(|| invalid("geometry origin is not finite".into()))?;
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(invalid(format!(
                    "{name} must be positive and finite, got {v}"
                )))
            }
        };
        let primitive = |shape| LinkGeometry {
            origin,
            shape,
            source: GeometrySource::Primitive,
        };
        Ok(match geometry {
            urdf_rs::Geometry::Sphere { radius } => primitive(Shape::Sphere {
                radius: positive("sphere radius", *radius)?,
            }),
            urdf_rs::Geometry::Box { size } => {
                let [x, y, z] = size.0;
                primitive(Shape::Cuboid {
                    half_extents: Vector3::new(
                        positive("box size x", x)? / 2.0,
                        positive("box size y", y)? / 2.0,
                        positive("box size z", z)? / 2.0,
                    ),
                })
            }
            urdf_rs::Geometry::Cylinder { radius, length } => primitive(Shape::Cylinder {
                radius: positive("cylinder radius", *radius)?,
                length: positive("cylinder length", *length)?,
            }),
            urdf_rs::Geometry::Capsule { radius, length } => primitive(Shape::Capsule {
                radius: positive("capsule radius", *radius)?,
                length: length.max(0.0),
            }),
            urdf_rs::Geometry::Mesh { filename, scale } => {
                let scale = scale.map_or(Vector3::new(1.0, 1.0, 1.0), |s| Vector3::from(s.0));
                if !scale.iter().all(|v| v.is_finite()) {
                    return Err(invalid(format!("mesh `{filename}` has a non-finite scale")));
                }
                let candidates = self.mesh_candidates(filename, context.base_dir);
                let found = candidates.iter().find(|p| p.is_file());
                let problem = match found {
                    Some(path) => match read_mesh_vertices(path, scale) {
                        Ok(vertices) => {
                            return Ok(LinkGeometry {
                                origin,
                                shape: Shape::ConvexHull {
                                    points: convex_hull_points(&vertices),
                                },
                                source: GeometrySource::Mesh { path: path.clone() },
                            });
                        }
                        Err(message) => RobotError::MeshUnreadable {
                            file: context.source.to_string(),
                            link: context.link.to_string(),
                            path: path.clone(),
                            message,
                        },
                    },
                    None => RobotError::MeshNotFound {
                        file: context.source.to_string(),
                        link: context.link.to_string(),
                        uri: filename.clone(),
                        tried: candidates
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", "),
                    },
                };
                match policy {
                    MeshPolicy::Require => return Err(problem),
                    MeshPolicy::FallbackToPrimitive => {
                        let radius = fallback_radius(&origin, context.child_offsets);
                        let what = match &problem {
                            RobotError::MeshNotFound {
                                file,
                                link,
                                uri,
                                tried,
                            } => format!(
                                "{file}: link `{link}`: mesh `{uri}` not found (looked in: {tried})"
                            ),
                            other => other.to_string(),
                        };
                        warnings.push(format!(
                            "{what}; using a bounding sphere of radius {radius:.3} m instead"
                        ));
                        let center = fallback_center(&origin, context.child_offsets);
                        LinkGeometry {
                            origin: Isometry3::from_parts(
                                Translation3::from(center.coords),
                                UnitQuaternion::identity(),
                            ),
                            shape: Shape::Sphere { radius },
                            source: GeometrySource::MeshFallback {
                                uri: filename.clone(),
                            },
                        }
                    }
                }
            }
        })
    }

    /// Candidate files for a mesh reference, in search order.
    pub fn mesh_candidates(&self, uri: &str, base_dir: Option<&Path>) -> Vec<PathBuf> {
        let mut out = Vec::new();
        if let Some(rest) = uri.strip_prefix("package://") {
            let (package, relative) = rest.split_once('/').unwrap_or((rest, ""));
            for root in &self.package_roots {
                if root.file_name().and_then(|n| n.to_str()) == Some(package) {
                    out.push(root.join(relative));
                }
                out.push(root.join(package).join(relative));
            }
            if let Some(dir) = base_dir {
                for ancestor in dir.ancestors() {
                    if ancestor.file_name().and_then(|n| n.to_str()) == Some(package) {
                        out.push(ancestor.join(relative));
                    }
                    let nested = ancestor.join(package);
                    if nested.is_dir() {
                        out.push(nested.join(relative));
                    }
                }
            }
        } else if let Some(absolute) = uri.strip_prefix("file://") {
            out.push(PathBuf::from(absolute));
        } else {
            let path = Path::new(uri);
            if path.is_absolute() {
                out.push(path.to_path_buf());
            } else {
                if let Some(dir) = base_dir {
                    out.push(dir.join(path));
                }
                for root in &self.package_roots {
                    out.push(root.join(path));
                }
            }
        }
        out.dedup();
        out
    }
}

struct GeometryContext<'a> {
    source: &'a str,
    link: &'a str,
    base_dir: Option<&'a Path>,
    child_offsets: &'a [Vector3<f64>],
}

/// Points the fallback sphere must cover: the link origin, the geometry origin and the
/// child joint origins (a link's shell spans from its own joint to its children's).
fn fallback_points(origin: &Isometry3<f64>, child_offsets: &[Vector3<f64>]) -> Vec<Point3<f64>> {
    let mut points = vec![Point3::origin(), Point3::from(origin.translation.vector)];
    points.extend(child_offsets.iter().map(|v| Point3::from(*v)));
    points
}

fn fallback_center(origin: &Isometry3<f64>, child_offsets: &[Vector3<f64>]) -> Point3<f64> {
    let points = fallback_points(origin, child_offsets);
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in &points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    Point3::from((lo + hi) / 2.0)
}

/// Margin added around the covered points: typical link shells are 5-7 cm in radius.
const FALLBACK_MARGIN_M: f64 = 0.06;

fn fallback_radius(origin: &Isometry3<f64>, child_offsets: &[Vector3<f64>]) -> f64 {
    let center = fallback_center(origin, child_offsets);
    fallback_points(origin, child_offsets)
        .iter()
        .map(|p| (p - center).norm())
        .fold(0.0, f64::max)
        + FALLBACK_MARGIN_M
}

fn pose_from_urdf(pose: &urdf_rs::Pose) -> Option<Isometry3<f64>> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    if ![x, y, z, roll, pitch, yaw].iter().all(|v| v.is_finite()) {
        return None;
    }
    // URDF rpy: fixed-axis roll (x), pitch (y), yaw (z), i.e. R = Rz(yaw) Ry(pitch) Rx(roll).
    Some(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    ))
}

fn joint_spec(joint: &urdf_rs::Joint, source: &str) -> Result<JointSpec, RobotError> {
    let kind = match joint.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        ref other => {
            return Err(RobotError::UnsupportedJointType {
                file: source.to_string(),
                joint: joint.name.clone(),
                kind: format!("{other:?}").to_ascii_lowercase(),
            });
        }
    };
    let origin = pose_from_urdf(&joint.origin).ok_or_else(|| RobotError::InvalidJoint {
        file: source.to_string(),
        joint: joint.name.clone(),
        message: "origin is not finite".into(),
    })?;
    Ok(JointSpec {
        name: joint.name.clone(),
        kind,
        parent: joint.parent.link.clone(),
        child: joint.child.link.clone(),
        origin,
        axis: Vector3::from(joint.axis.xyz.0),
        limits: JointLimits {
            lower: joint.limit.lower,
            upper: joint.limit.upper,
            velocity: joint.limit.velocity,
            effort: joint.limit.effort,
        },
        mimic: joint.mimic.as_ref().map(|m| {
            (
                m.joint.clone(),
                m.multiplier.unwrap_or(1.0),
                m.offset.unwrap_or(0.0),
            )
        }),
    })
}

const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Checks what `urdf-rs` would report vaguely: well-formed XML (with line and column), a
/// `<robot>` root, and every `<link>`/`<joint>` carrying the attributes it needs.
fn check_structure(text: &str, source: &str) -> Result<(), RobotError> {
    let malformed = |message: String| RobotError::Malformed {
        file: source.to_string(),
        message,
    };
    let root: rusty_xml::Element = text.parse().map_err(|e| malformed(format!("{e}")))?;
    if root.name != "robot" {
        return Err(malformed(format!(
            "the root element is <{}>, expected <robot>",
            root.name
        )));
    }
    for (index, link) in root.get_children("link", None).enumerate() {
        if link.get_attribute("name", None).is_none() {
            return Err(malformed(format!(
                "<link> number {} has no name",
                index + 1
            )));
        }
    }
    for (index, joint) in root.get_children("joint", None).enumerate() {
        let Some(name) = joint.get_attribute("name", None) else {
            return Err(malformed(format!(
                "<joint> number {} has no name",
                index + 1
            )));
        };
        let Some(kind) = joint.get_attribute("type", None) else {
            return Err(malformed(format!("joint `{name}` has no type attribute")));
        };
        if !JOINT_TYPES.contains(&kind) {
            return Err(RobotError::UnsupportedJointType {
                file: source.to_string(),
                joint: name.to_string(),
                kind: kind.to_string(),
            });
        }
        for role in ["parent", "child"] {
            let link = joint
                .get_child(role, None)
                .and_then(|e| e.get_attribute("link", None));
            if link.is_none() {
                return Err(malformed(format!(
                    "joint `{name}` has no <{role} link=\"...\"/> element"
                )));
            }
        }
        let needs_limit = matches!(kind, "revolute" | "prismatic");
        if needs_limit && joint.get_child("limit", None).is_none() {
            return Err(RobotError::InvalidJoint {
                file: source.to_string(),
                joint: name.to_string(),
                message: format!("a {kind} joint needs a <limit> element"),
            });
        }
        if let Some(limit) = joint.get_child("limit", None) {
            if limit.get_attribute("velocity", None).is_none() {
                return Err(RobotError::InvalidJoint {
                    file: source.to_string(),
                    joint: name.to_string(),
                    message: "<limit> needs a velocity attribute".into(),
                });
            }
        }
    }
    Ok(())
}
