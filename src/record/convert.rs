//! The project's types in Foxglove's message types: poses, points, colours and run times.

use foxglove::messages::{Color, Point3, Pose, Quaternion, Timestamp, Vector3};
use nalgebra::{Isometry3, UnitQuaternion};

use crate::geometry::Colour;

/// Largest run time a log can stamp: `u32` seconds, as a Foxglove `Timestamp` holds them.
const MAX_RUN_TIME_SECONDS: f64 = u32::MAX as f64;

/// A run time in seconds as a Foxglove time stamp and MCAP log time (nanoseconds); `None`
/// when `seconds` is negative, not finite or too large.
pub(crate) fn run_time(seconds: f64) -> Option<(Timestamp, u64)> {
    if !(seconds.is_finite() && (0.0..MAX_RUN_TIME_SECONDS).contains(&seconds)) {
        return None;
    }
    // Whole nanoseconds: the same instant must give the same stamp on every topic.
    let nanos = (seconds * 1e9).round() as u64;
    let sec = u32::try_from(nanos / 1_000_000_000).ok()?;
    let nsec = (nanos % 1_000_000_000) as u32;
    Some((Timestamp::new(sec, nsec), nanos))
}

/// A rigid transform as a Foxglove pose.
pub(crate) fn pose(isometry: &Isometry3<f64>) -> Pose {
    Pose {
        position: Some(vector(&isometry.translation.vector)),
        orientation: Some(quaternion(&isometry.rotation)),
    }
}

/// A vector as a Foxglove vector.
pub(crate) fn vector(v: &nalgebra::Vector3<f64>) -> Vector3 {
    Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

/// A point as a Foxglove point.
pub(crate) fn point(p: &nalgebra::Point3<f64>) -> Point3 {
    Point3 {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// A rotation as a Foxglove quaternion.
pub(crate) fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

/// A scene colour with the given opacity.
pub(crate) fn colour(colour: Colour, alpha: f64) -> Color {
    Color {
        r: f64::from(colour.r),
        g: f64::from(colour.g),
        b: f64::from(colour.b),
        a: alpha,
    }
}

/// An 8-bit RGB colour with the given opacity.
pub(crate) fn rgb8(rgb: [u8; 3], alpha: f64) -> Color {
    let c = |v: u8| f64::from(v) / 255.0;
    Color {
        r: c(rgb[0]),
        g: c(rgb[1]),
        b: c(rgb[2]),
        a: alpha,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_times_round_to_whole_nanoseconds() {
        let (stamp, nanos) = run_time(1.25).unwrap();
        assert_eq!(nanos, 1_250_000_000);
        assert_eq!((stamp.sec(), stamp.nsec()), (1, 250_000_000));
        assert_eq!(run_time(0.0).unwrap().1, 0);
        assert!(run_time(-1e-9).is_none());
        assert!(run_time(f64::NAN).is_none());
        assert!(run_time(f64::INFINITY).is_none());
        assert!(run_time(5e9).is_none());
    }
}
