//! The sphere model used for fast robot collision checks, and the self-collision ignore list.

use nalgebra::Point3;

use super::model::LinkId;

/// One collision sphere rigidly attached to a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkSphere {
    /// The link carrying the sphere.
    pub link: LinkId,
    /// Centre in the link frame.
    pub center: Point3<f64>,
    /// Radius in metres.
    pub radius: f64,
}

/// Orders a pair so that the smaller id comes first: ignore lists store pairs this way.
pub fn ordered_pair(a: LinkId, b: LinkId) -> (LinkId, LinkId) {
    if a.0 <= b.0 { (a, b) } else { (b, a) }
}
