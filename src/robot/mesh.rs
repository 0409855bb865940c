//! Minimal mesh readers (Wavefront OBJ, ASCII and binary STL) that keep only vertices,
//! and their reduction to a convex hull for collision geometry.

use std::path::Path;

use nalgebra::{Point3, Vector3};

/// Mesh formats the loader reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront `.obj` (only `v` lines matter).
    Obj,
    /// `.stl`, ASCII or binary.
    Stl,
}

impl MeshFormat {
    /// The format implied by a file's extension (case-insensitive), if supported.
    pub fn from_path(path: &Path) -> Option<MeshFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(MeshFormat::Obj),
            "stl" => Some(MeshFormat::Stl),
            _ => None,
        }
    }
}

/// Reads the vertices of a mesh file, scaled component-wise by `scale`.
pub fn read_mesh_vertices(path: &Path, scale: Vector3<f64>) -> Result<Vec<Point3<f64>>, String> {
    let format = MeshFormat::from_path(path)
        .ok_or_else(|| "unsupported mesh format (supported: .obj, .stl)".to_string())?;
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let mut vertices = match format {
        MeshFormat::Obj => parse_obj(&String::from_utf8_lossy(&bytes))?,
        MeshFormat::Stl => parse_stl(&bytes)?,
    };
    if vertices.is_empty() {
        return Err("the mesh has no vertices".into());
    }
    for v in &mut vertices {
        *v = Point3::from(v.coords.component_mul(&scale));
    }
    Ok(vertices)
}

/// Parses the `v x y z` lines of an OBJ file.
pub fn parse_obj(text: &str) -> Result<Vec<Point3<f64>>, String> {
    let mut vertices = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let mut fields = line.split_whitespace();
        if fields.next() != Some("v") {
            continue;
        }
        let coords: Vec<f64> = fields
            .take(3)
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|e| format!("line {}: bad vertex coordinate: {e}", number + 1))?;
        match coords.as_slice() {
            [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => {
                vertices.push(Point3::new(*x, *y, *z))
            }
            _ => {
                return Err(format!(
                    "line {}: a vertex needs three finite coordinates",
                    number + 1
                ));
            }
        }
    }
    Ok(vertices)
}

/// Parses an STL file, binary or ASCII.
pub fn parse_stl(bytes: &[u8]) -> Result<Vec<Point3<f64>>, String> {
    // Binary files may also begin with "solid", so the size test decides.
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if count.checked_mul(50).and_then(|n| n.checked_add(84)) == Some(bytes.len()) {
            return Ok(parse_binary_stl(&bytes[84..], count));
        }
    }
    let text = std::str::from_utf8(bytes)
        .map_err(|_| "neither a binary STL (size mismatch) nor ASCII text".to_string())?;
    if !text.trim_start().starts_with("solid") {
        return Err(
            "not an STL file (no `solid` header, size does not match binary layout)".into(),
        );
    }
    let mut vertices = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let mut fields = line.split_whitespace();
        if fields.next() != Some("vertex") {
            continue;
        }
        let coords: Vec<f64> = fields
            .take(3)
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|e| format!("line {}: bad vertex coordinate: {e}", number + 1))?;
        match coords.as_slice() {
            [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => {
                vertices.push(Point3::new(*x, *y, *z))
            }
            _ => {
                return Err(format!(
                    "line {}: a vertex needs three finite coordinates",
                    number + 1
                ));
            }
        }
    }
    Ok(vertices)
}

fn parse_binary_stl(body: &[u8], count: usize) -> Vec<Point3<f64>> {
    let mut vertices = Vec::with_capacity(count * 3);
    for triangle in body.chunks_exact(50).take(count) {
        // 12 bytes of normal, then three vertices of 3 little-endian f32 each.
        for corner in 0..3 {
            let base = 12 + corner * 12;
            let read = |k: usize| {
                let o = base + 4 * k;
                f32::from_le_bytes([
                    triangle[o],
                    triangle[o + 1],
                    triangle[o + 2],
                    triangle[o + 3],
                ]) as f64
            };
            let p = Point3::new(read(0), read(1), read(2));
            if p.coords.iter().all(|v| v.is_finite()) {
                vertices.push(p);
            }
        }
    }
    vertices
}

/// Reduces a point set to its convex hull's vertices. Degenerate sets (flat or fewer
/// than four distinct points) are returned deduplicated, since their hull is the set itself.
pub fn convex_hull_points(points: &[Point3<f64>]) -> Vec<Point3<f64>> {
    use parry3d::math::Vector3 as V;
    let input: Vec<V> = points
        .iter()
        .map(|p| V::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    match parry3d::transformation::try_convex_hull(&input) {
        Ok((hull, _faces)) if hull.len() >= 4 => hull
            .iter()
            .map(|v| Point3::new(v.x as f64, v.y as f64, v.z as f64))
            .collect(),
        _ => {
            let mut unique: Vec<Point3<f64>> = Vec::new();
            for p in points {
                if !unique.iter().any(|u| (u - p).norm() < 1e-9) {
                    unique.push(*p);
                }
            }
            unique
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obj_vertices_are_read_and_bad_coordinates_reported_with_line() {
        let points = parse_obj("# c\nv 1 2 3\nvn 0 0 1\nv -1 0 0.5\nf 1 2 1\n").expect("valid");
        assert_eq!(
            points,
            vec![Point3::new(1.0, 2.0, 3.0), Point3::new(-1.0, 0.0, 0.5)]
        );
        let err = parse_obj("v 1 2 3\nv 1 x 3\n").expect_err("bad number");
        assert!(err.starts_with("line 2"), "{err}");
        assert!(parse_obj("v 1 2\n").is_err());
    }

    #[test]
    fn ascii_stl_is_read_and_garbage_rejected() {
        let text = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                    vertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        assert_eq!(parse_stl(text.as_bytes()).expect("valid").len(), 3);
        assert!(parse_stl(b"not a mesh at all").is_err());
    }

    #[test]
    fn binary_stl_starting_with_solid_is_read_as_binary() {
        let mut bytes = b"solid but binary".to_vec();
        bytes.resize(80, b' ');
        bytes.extend_from_slice(&1u32.to_le_bytes());
        bytes.extend_from_slice(&[0u8; 12]);
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]] {
            for c in v {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0, 0]);
        let points = parse_stl(&bytes).expect("binary");
        assert_eq!(points[2], Point3::new(0.0, 2.0, 0.0));
    }

    #[test]
    fn hull_drops_interior_points() {
        let mut points: Vec<Point3<f64>> = [-1.0, 1.0]
            .iter()
            .flat_map(|&x| [-1.0, 1.0].map(move |y| (x, y)))
            .flat_map(|(x, y)| [-1.0, 1.0].map(move |z| Point3::new(x, y, z)))
            .collect();
        points.push(Point3::origin());
        points.push(Point3::new(0.2, 0.1, -0.3));
        assert_eq!(convex_hull_points(&points).len(), 8);
    }
}
