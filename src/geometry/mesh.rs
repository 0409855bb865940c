//! Mesh files (OBJ, STL) and their convex hulls, the collision shape of mesh objects.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use parry3d::shape::ConvexPolyhedron;

use super::aabb::Aabb;
use super::convert;
use super::error::MeshError;

/// A convex polytope in its local frame: the hull of a mesh's vertices.
///
/// Cheap to clone (shared). Holds `f64` vertices, outward face planes (used for exact
/// inside distances), triangles (for renderers) and parry's polyhedron (outside projection).
#[derive(Clone, Debug)]
pub struct ConvexMesh {
    data: Arc<ConvexMeshData>,
}

#[derive(Clone, Debug)]
struct ConvexMeshData {
    vertices: Vec<Point3<f64>>,
    triangles: Vec<[u32; 3]>,
    planes: Vec<(Vector3<f64>, f64)>,
    polyhedron: ConvexPolyhedron,
    local_aabb: Aabb,
    source: Option<PathBuf>,
    source_scale: Vector3<f64>,
}

impl PartialEq for ConvexMesh {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.data, &other.data)
            || (self.data.vertices == other.data.vertices
                && self.data.triangles == other.data.triangles)
    }
}

impl ConvexMesh {
    /// The convex hull of `points` (at least 4 points not all in one plane).
    pub fn from_points(points: &[Point3<f64>]) -> Result<Self, MeshError> {
        if let Some(bad) = points
            .iter()
            .position(|p| !p.coords.iter().all(|c| c.is_finite()))
        {
            return Err(MeshError::NonFinite { vertex: bad });
        }
        let parry_points: Vec<_> = points.iter().map(convert::point_to_parry).collect();
        let (hull_points, triangles) = parry3d::transformation::try_convex_hull(&parry_points)
            .map_err(|e| MeshError::DegenerateHull {
                reason: format!("{e:?}"),
            })?;
        if triangles.len() < 4 {
            return Err(MeshError::DegenerateHull {
                reason: "the points are coplanar".into(),
            });
        }
        let vertices: Vec<Point3<f64>> =
            hull_points.iter().map(convert::point_from_parry).collect();
        let local_aabb = Aabb::from_points(&vertices).ok_or(MeshError::DegenerateHull {
            reason: "no vertices".into(),
        })?;
        let centroid = vertices
            .iter()
            .fold(Vector3::zeros(), |acc, p| acc + p.coords)
            / vertices.len() as f64;
        // Parry returns a flat, two-sided hull for coplanar input: reject it by its volume.
        let volume: f64 = triangles
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.map(|i| vertices.get(i as usize).map(|v| v.coords - centroid));
                Some(a?.dot(&b?.cross(&c?)) / 6.0)
            })
            .sum::<f64>()
            .abs();
        let extent = local_aabb.half_extents().max() * 2.0;
        if volume <= 1e-9 * extent.powi(3) {
            return Err(MeshError::DegenerateHull {
                reason: "the points are coplanar or collinear".into(),
            });
        }
        let mut planes = Vec::with_capacity(triangles.len());
        for tri in &triangles {
            let [a, b, c] = tri.map(|i| vertices.get(i as usize).copied());
            let (Some(a), Some(b), Some(c)) = (a, b, c) else {
                return Err(MeshError::DegenerateHull {
                    reason: "hull triangle refers to a missing vertex".into(),
                });
            };
            let normal = (b - a).cross(&(c - a));
            let len = normal.norm();
            if len <= 1e-14 {
                continue; // sliver triangle: its neighbours carry the plane
            }
            let mut n = normal / len;
            if n.dot(&(a.coords - centroid)) < 0.0 {
                n = -n;
            }
            planes.push((n, n.dot(&a.coords)));
        }
        let polyhedron = ConvexPolyhedron::from_convex_mesh(hull_points, &triangles).ok_or(
            MeshError::DegenerateHull {
                reason: "hull is not a closed convex polyhedron".into(),
            },
        )?;
        Ok(Self {
            data: Arc::new(ConvexMeshData {
                vertices,
                triangles,
                planes,
                polyhedron,
                local_aabb,
                source: None,
                source_scale: Vector3::repeat(1.0),
            }),
        })
    }

    /// Reads an OBJ or STL file (by extension), scales it and returns its convex hull.
    pub fn load(path: &Path, scale: Vector3<f64>) -> Result<Self, MeshError> {
        let points = read_mesh_vertices(path)?;
        let scaled: Vec<_> = points
            .iter()
            .map(|p| Point3::from(p.coords.component_mul(&scale)))
            .collect();
        let mesh = Self::from_points(&scaled).map_err(|e| MeshError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })?;
        Ok(mesh.with_source(path.to_path_buf(), scale))
    }

    /// Records the file and scale the hull was made from (kept for writing scenes back).
    pub fn with_source(mut self, path: PathBuf, scale: Vector3<f64>) -> Self {
        let data = Arc::make_mut(&mut self.data);
        data.source = Some(path);
        data.source_scale = scale;
        self
    }

    /// Hull vertices in the local frame.
    pub fn vertices(&self) -> &[Point3<f64>] {
        &self.data.vertices
    }

    /// Hull triangles (indices into [`Self::vertices`]), for rendering.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.data.triangles
    }

    /// Outward unit normals `n` and offsets `d` of the hull planes (`n·p = d` on the face).
    pub fn planes(&self) -> &[(Vector3<f64>, f64)] {
        &self.data.planes
    }

    /// Parry's polyhedron of the hull (single-precision), for queries parry does best.
    pub fn parry_polyhedron(&self) -> &ConvexPolyhedron {
        &self.data.polyhedron
    }

    /// Box around the hull in the local frame.
    pub fn local_aabb(&self) -> Aabb {
        self.data.local_aabb
    }

    /// Distance between the hull's two supporting planes normal to the local unit vector
    /// `dir` (its width across a gripper closing along `dir`).
    pub fn extent_along(&self, dir: &Vector3<f64>) -> f64 {
        let (lo, hi) = self
            .vertices()
            .iter()
            .map(|v| v.coords.dot(dir))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        if hi >= lo { hi - lo } else { 0.0 }
    }

    /// The file the mesh was read from, when it came from one.
    pub fn source(&self) -> Option<&Path> {
        self.data.source.as_deref()
    }

    /// The scale applied to the file's vertices (1 when not from a file).
    pub fn source_scale(&self) -> Vector3<f64> {
        self.data.source_scale
    }
}

/// Reads the vertex positions of an OBJ (`v x y z` lines) or STL (ASCII or binary) file.
pub fn read_mesh_vertices(path: &Path) -> Result<Vec<Point3<f64>>, MeshError> {
    let bytes = crate::bounded_read::read_bounded(path, crate::bounded_read::MAX_MESH_BYTES)
        .map_err(|source| MeshError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let points = match extension.as_deref() {
        Some("obj") => parse_obj(&bytes),
        Some("stl") => parse_stl(&bytes),
        _ => Err(MeshError::UnsupportedFormat {
            path: path.to_path_buf(),
        }),
    };
    points.map_err(|e| match e {
        MeshError::UnsupportedFormat { .. } => e,
        other => MeshError::InFile {
            path: path.to_path_buf(),
            source: Box::new(other),
        },
    })
}

/// Vertex positions of a Wavefront OBJ text (`v x y z [w]`); faces are not needed for a hull.
pub fn parse_obj(bytes: &[u8]) -> Result<Vec<Point3<f64>>, MeshError> {
    let text = std::str::from_utf8(bytes).map_err(|_| MeshError::Malformed {
        line: 0,
        reason: "OBJ file is not UTF-8 text".into(),
    })?;
    let mut points = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let mut fields = line.split_whitespace();
        if fields.next() != Some("v") {
            continue;
        }
        let coords: Vec<f64> = fields.take(3).filter_map(|f| f.parse().ok()).collect();
        match coords.as_slice() {
            [x, y, z] => points.push(Point3::new(*x, *y, *z)),
            _ => {
                return Err(MeshError::Malformed {
                    line: index + 1,
                    reason: format!("vertex line needs three numbers: `{}`", line.trim()),
                });
            }
        }
    }
    Ok(points)
}

/// Vertex positions of an STL file, ASCII (`vertex x y z`) or binary (50-byte facets).
pub fn parse_stl(bytes: &[u8]) -> Result<Vec<Point3<f64>>, MeshError> {
    const HEADER: usize = 80;
    const FACET: usize = 50;
    if let Some(count) = bytes.get(HEADER..HEADER + 4) {
        let n = u32::from_le_bytes([count[0], count[1], count[2], count[3]]) as usize;
        if n.checked_mul(FACET).and_then(|b| b.checked_add(HEADER + 4)) == Some(bytes.len()) {
            return Ok(parse_binary_stl(&bytes[HEADER + 4..]));
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| MeshError::Malformed {
        line: 0,
        reason: "neither a binary STL (size does not match the facet count) nor ASCII text".into(),
    })?;
    let mut points = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let mut fields = line.split_whitespace();
        if fields.next() != Some("vertex") {
            continue;
        }
        let coords: Vec<f64> = fields.take(3).filter_map(|f| f.parse().ok()).collect();
        match coords.as_slice() {
            [x, y, z] => points.push(Point3::new(*x, *y, *z)),
            _ => {
                return Err(MeshError::Malformed {
                    line: index + 1,
                    reason: format!("vertex line needs three numbers: `{}`", line.trim()),
                });
            }
        }
    }
    Ok(points)
}

fn parse_binary_stl(facets: &[u8]) -> Vec<Point3<f64>> {
    let float = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64;
    let mut points = Vec::with_capacity(facets.len() / 50 * 3);
    for facet in facets.chunks_exact(50) {
        // 12 bytes of normal, then three vertices of 12 bytes each, then 2 attribute bytes.
        for vertex in facet[12..48].chunks_exact(12) {
            points.push(Point3::new(
                float(&vertex[0..4]),
                float(&vertex[4..8]),
                float(&vertex[8..12]),
            ));
        }
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_points() -> Vec<Point3<f64>> {
        let mut pts = Vec::new();
        for x in [-1.0, 1.0] {
            for y in [-1.0, 1.0] {
                for z in [-1.0, 1.0] {
                    pts.push(Point3::new(x, y, z));
                }
            }
        }
        pts.push(Point3::origin()); // interior point must vanish from the hull
        pts
    }

    #[test]
    fn hull_of_cube_has_eight_vertices_and_outward_planes() {
        let mesh = ConvexMesh::from_points(&cube_points()).unwrap();
        assert_eq!(mesh.vertices().len(), 8);
        for (n, d) in mesh.planes() {
            assert!((d - 1.0).abs() < 1e-6, "plane offset {d}, normal {n}");
        }
    }

    #[test]
    fn coplanar_points_are_rejected() {
        let pts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
        ];
        assert!(matches!(
            ConvexMesh::from_points(&pts),
            Err(MeshError::DegenerateHull { .. })
        ));
    }

    #[test]
    fn obj_and_ascii_stl_vertices_are_read() {
        let obj = b"# cube\nv 0 0 0\nv 1 0 0\nvn 0 0 1\nv 0 1 0\nf 1 2 3\n";
        assert_eq!(parse_obj(obj).unwrap().len(), 3);
        assert!(matches!(
            parse_obj(b"v 1 2\n"),
            Err(MeshError::Malformed { line: 1, .. })
        ));
        let stl = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        assert_eq!(parse_stl(stl).unwrap().len(), 3);
    }

    #[test]
    fn binary_stl_vertices_are_read() {
        let mut bytes = vec![0u8; 80];
        bytes.extend_from_slice(&1u32.to_le_bytes());
        bytes.extend_from_slice(&[0u8; 12]);
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]] {
            for c in v {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0u8; 2]);
        let pts = parse_stl(&bytes).unwrap();
        assert_eq!(pts.len(), 3);
        assert_eq!(pts[2], Point3::new(0.0, 2.0, 0.0));
    }
}
