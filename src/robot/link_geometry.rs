//! Geometry attached to a link: primitives and convex hulls, each with its pose in the link frame.

use nalgebra::{Isometry3, Point3, Vector3};

/// A collision or visual shape, expressed in its own frame (see [`LinkGeometry::origin`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A sphere centred at the origin.
    Sphere {
        /// Radius in metres.
        radius: f64,
    },
    /// A box centred at the origin.
    Cuboid {
        /// Half the edge lengths along x, y, z.
        half_extents: Vector3<f64>,
    },
    /// A cylinder along z, centred at the origin.
    Cylinder {
        /// Radius in metres.
        radius: f64,
        /// Full length along z.
        length: f64,
    },
    /// A capsule along z (a cylinder of `length` with hemispherical caps), centred at the origin.
    Capsule {
        /// Radius in metres.
        radius: f64,
        /// Length of the cylindrical part along z.
        length: f64,
    },
    /// The convex hull of these points (a mesh reduced to its hull, already scaled).
    ConvexHull {
        /// Hull vertices.
        points: Vec<Point3<f64>>,
    },
}

impl Shape {
    /// Radius of the smallest origin-centred sphere that contains the shape.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Sphere { radius } => *radius,
            Shape::Cuboid { half_extents } => half_extents.norm(),
            Shape::Cylinder { radius, length } => radius.hypot(length / 2.0),
            Shape::Capsule { radius, length } => radius + length / 2.0,
            Shape::ConvexHull { points } => {
                points.iter().map(|p| p.coords.norm()).fold(0.0, f64::max)
            }
        }
    }
}

/// Where a piece of geometry came from.
#[derive(Debug, Clone, PartialEq)]
pub enum GeometrySource {
    /// A primitive (`<box>`, `<cylinder>`, `<sphere>`, `<capsule>`) written in the URDF.
    Primitive,
    /// The convex hull of a mesh file that was read.
    Mesh {
        /// The resolved file.
        path: std::path::PathBuf,
    },
    /// A bounding primitive standing in for a mesh that could not be found
    /// (only with `MeshPolicy::FallbackToPrimitive`).
    MeshFallback {
        /// The filename as written in the URDF.
        uri: String,
    },
}

/// One `<visual>` or `<collision>` element of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGeometry {
    /// Pose of the shape's frame in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
    /// Where the shape came from.
    pub source: GeometrySource,
}
