//! The values a plugin stream consumes and produces, and their encoding as [`ImtValue`]s.
//!
//! These mirror the host's `imagine_tamp::streams::Value` variant for variant, with plain
//! arrays instead of nalgebra types so a plugin needs no geometry crate.

use crate::abi::{self, ImtStr, ImtValue};

/// A rigid transform: a translation and a unit quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Translation in metres.
    pub position: [f64; 3],
    /// Rotation as a unit quaternion, `[x, y, z, w]` (ROS order).
    pub orientation: [f64; 4],
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}

impl Pose {
    /// No translation, no rotation.
    pub const IDENTITY: Pose = Pose {
        position: [0.0; 3],
        orientation: [0.0, 0.0, 0.0, 1.0],
    };

    /// A pose at `position` with rotation `orientation` (`[x, y, z, w]`, normalised here; an
    /// all-zero quaternion becomes the identity).
    pub fn new(position: [f64; 3], orientation: [f64; 4]) -> Pose {
        let [x, y, z, w] = orientation;
        let norm = (x * x + y * y + z * z + w * w).sqrt();
        let orientation = if norm > 1e-12 && norm.is_finite() {
            [x / norm, y / norm, z / norm, w / norm]
        } else {
            [0.0, 0.0, 0.0, 1.0]
        };
        Pose {
            position,
            orientation,
        }
    }

    /// A pure translation.
    pub fn from_translation(position: [f64; 3]) -> Pose {
        Pose {
            position,
            ..Pose::IDENTITY
        }
    }

    /// A rotation of `angle` radians about the unit `axis`, at `position`.
    pub fn from_axis_angle(position: [f64; 3], axis: [f64; 3], angle: f64) -> Pose {
        let (s, c) = (angle * 0.5).sin_cos();
        Pose::new(position, [axis[0] * s, axis[1] * s, axis[2] * s, c])
    }

    /// A pose whose rotation has the given columns (the rotated x, y and z axes), which must
    /// be orthonormal and right-handed.
    pub fn from_axes(position: [f64; 3], x: [f64; 3], y: [f64; 3], z: [f64; 3]) -> Pose {
        // Shepperd's method: pick the largest diagonal term for a stable square root.
        let (m00, m11, m22) = (x[0], y[1], z[2]);
        let trace = m00 + m11 + m22;
        let q = if trace > 0.0 {
            let s = (trace + 1.0).sqrt() * 2.0;
            [
                (y[2] - z[1]) / s,
                (z[0] - x[2]) / s,
                (x[1] - y[0]) / s,
                0.25 * s,
            ]
        } else if m00 > m11 && m00 > m22 {
            let s = (1.0 + m00 - m11 - m22).sqrt() * 2.0;
            [
                0.25 * s,
                (y[0] + x[1]) / s,
                (z[0] + x[2]) / s,
                (y[2] - z[1]) / s,
            ]
        } else if m11 > m22 {
            let s = (1.0 + m11 - m00 - m22).sqrt() * 2.0;
            [
                (y[0] + x[1]) / s,
                0.25 * s,
                (z[1] + y[2]) / s,
                (z[0] - x[2]) / s,
            ]
        } else {
            let s = (1.0 + m22 - m00 - m11).sqrt() * 2.0;
            [
                (z[0] + x[2]) / s,
                (z[1] + y[2]) / s,
                0.25 * s,
                (x[1] - y[0]) / s,
            ]
        };
        Pose::new(position, q)
    }

    /// `v` rotated by this pose's rotation (no translation).
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let [qx, qy, qz, qw] = self.orientation;
        // v' = v + 2w(q × v) + 2 q × (q × v)
        let t = [
            2.0 * (qy * v[2] - qz * v[1]),
            2.0 * (qz * v[0] - qx * v[2]),
            2.0 * (qx * v[1] - qy * v[0]),
        ];
        [
            v[0] + qw * t[0] + (qy * t[2] - qz * t[1]),
            v[1] + qw * t[1] + (qz * t[0] - qx * t[2]),
            v[2] + qw * t[2] + (qx * t[1] - qy * t[0]),
        ]
    }

    /// The point `p`, given in this pose's frame, in the outer frame.
    pub fn transform_point(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotate(p);
        [
            r[0] + self.position[0],
            r[1] + self.position[1],
            r[2] + self.position[2],
        ]
    }

    /// `self ∘ other`: `other` expressed in the frame this pose maps from.
    pub fn then(&self, other: &Pose) -> Pose {
        let [ax, ay, az, aw] = self.orientation;
        let [bx, by, bz, bw] = other.orientation;
        let q = [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ];
        Pose::new(self.transform_point(other.position), q)
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Pose {
        let [x, y, z, w] = self.orientation;
        let conj = Pose {
            position: [0.0; 3],
            orientation: [-x, -y, -z, w],
        };
        let p = conj.rotate(self.position);
        Pose {
            position: [-p[0], -p[1], -p[2]],
            orientation: conj.orientation,
        }
    }

    /// `[x, y, z, qx, qy, qz, qw]`, the wire layout.
    pub fn to_array(&self) -> [f64; 7] {
        let [x, y, z] = self.position;
        let [qx, qy, qz, qw] = self.orientation;
        [x, y, z, qx, qy, qz, qw]
    }

    /// From the wire layout; the quaternion is normalised.
    pub fn from_array(a: &[f64; 7]) -> Pose {
        Pose::new([a[0], a[1], a[2]], [a[3], a[4], a[5], a[6]])
    }
}

/// Whether a grasp approaches from above or from the side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GraspKind {
    /// The gripper closes around the object from above.
    Top,
    /// The gripper approaches horizontally.
    Side,
}

/// A grasp: where the gripper's tool frame sits relative to the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    /// The tool-centre-point pose in the object's frame.
    pub object_from_tcp: Pose,
    /// Distance in metres to back off along the approach axis before closing.
    pub approach_distance: f64,
    /// Finger opening needed to close on the object, in metres.
    pub width: f64,
    /// Top or side.
    pub kind: GraspKind,
}

/// A joint-space trajectory: one configuration per time stamp.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Configurations, all of the same length.
    pub waypoints: Vec<Vec<f64>>,
    /// Seconds from the start, one per waypoint, starting at 0 and strictly increasing.
    pub times: Vec<f64>,
}

/// A camera viewpoint and the arm configuration realising it (empty when not solved).
#[derive(Debug, Clone, PartialEq)]
pub struct Viewpoint {
    /// Camera centre in the world.
    pub eye: [f64; 3],
    /// The point the optical axis passes through.
    pub look_at: [f64; 3],
    /// Optical frame to world (`+z` forward, `+x` right, `+y` down).
    pub pose: Pose,
    /// Arm configuration placing the camera there.
    pub conf: Vec<f64>,
}

/// The value of one PDDL object, as a plugin sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A named thing of the problem (an object, a region, the robot).
    Symbol(String),
    /// A rigid pose in the world frame.
    Pose(Pose),
    /// A grasp.
    Grasp(Grasp),
    /// A robot configuration.
    Conf(Vec<f64>),
    /// A joint trajectory.
    Trajectory(Trajectory),
    /// A sensing pose.
    Viewpoint(Viewpoint),
    /// A number.
    Number(f64),
    /// A value of the plugin's own kind (`kind` ≥ 1024) with flat data.
    Custom {
        /// The plugin's tag, at least [`abi::VALUE_CUSTOM_MIN`].
        kind: u32,
        /// The payload.
        data: Vec<f64>,
    },
}

/// Why an [`ImtValue`] could not be read as a [`Value`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeError(pub String);

impl std::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DecodeError {}

impl Value {
    /// A short name of the value's kind, for messages.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Value::Symbol(_) => "symbol",
            Value::Pose(_) => "pose",
            Value::Grasp(_) => "grasp",
            Value::Conf(_) => "configuration",
            Value::Trajectory(_) => "trajectory",
            Value::Viewpoint(_) => "viewpoint",
            Value::Number(_) => "number",
            Value::Custom { .. } => "custom",
        }
    }

    /// The symbol's name, if this is one.
    pub fn as_symbol(&self) -> Option<&str> {
        match self {
            Value::Symbol(s) => Some(s),
            _ => None,
        }
    }

    /// The pose, if this is one.
    pub fn as_pose(&self) -> Option<&Pose> {
        match self {
            Value::Pose(p) => Some(p),
            _ => None,
        }
    }

    /// The grasp, if this is one.
    pub fn as_grasp(&self) -> Option<&Grasp> {
        match self {
            Value::Grasp(g) => Some(g),
            _ => None,
        }
    }

    /// The configuration, if this is one (a viewpoint's non-empty configuration counts).
    pub fn as_conf(&self) -> Option<&[f64]> {
        match self {
            Value::Conf(q) => Some(q),
            Value::Viewpoint(v) if !v.conf.is_empty() => Some(&v.conf),
            _ => None,
        }
    }

    /// The number, if this is one.
    pub fn as_number(&self) -> Option<f64> {
        match self {
            Value::Number(x) => Some(*x),
            _ => None,
        }
    }

    /// The trajectory, if this is one.
    pub fn as_trajectory(&self) -> Option<&Trajectory> {
        match self {
            Value::Trajectory(t) => Some(t),
            _ => None,
        }
    }

    /// The viewpoint, if this is one.
    pub fn as_viewpoint(&self) -> Option<&Viewpoint> {
        match self {
            Value::Viewpoint(v) => Some(v),
            _ => None,
        }
    }

    /// Calls `f` with this value's wire form. The view borrows `self` (and, for poses and
    /// numbers, a stack copy), so it is only valid inside `f`.
    pub fn with_encoded<R>(&self, f: impl FnOnce(&ImtValue) -> R) -> R {
        let view = ImtValue::view;
        match self {
            Value::Symbol(s) => f(&view(abi::VALUE_SYMBOL, &[], ImtStr::new(s))),
            Value::Pose(p) => f(&view(abi::VALUE_POSE, &p.to_array(), ImtStr::EMPTY)),
            Value::Grasp(g) => {
                let data = encode_grasp(g);
                f(&view(abi::VALUE_GRASP, &data, ImtStr::EMPTY))
            }
            Value::Conf(q) => f(&view(abi::VALUE_CONF, q, ImtStr::EMPTY)),
            Value::Number(x) => f(&view(abi::VALUE_NUMBER, &[*x], ImtStr::EMPTY)),
            Value::Custom { kind, data } => f(&view(*kind, data, ImtStr::EMPTY)),
            Value::Trajectory(t) => {
                let data = encode_trajectory(t);
                f(&view(abi::VALUE_TRAJECTORY, &data, ImtStr::EMPTY))
            }
            Value::Viewpoint(v) => {
                let mut data = Vec::with_capacity(abi::VIEWPOINT_FIXED_LEN + v.conf.len());
                data.extend_from_slice(&v.eye);
                data.extend_from_slice(&v.look_at);
                data.extend_from_slice(&v.pose.to_array());
                data.extend_from_slice(&v.conf);
                f(&view(abi::VALUE_VIEWPOINT, &data, ImtStr::EMPTY))
            }
        }
    }

    /// Calls `f` with the wire forms of all of `values` at once, as one output crosses the
    /// ABI. The views borrow `values` (and stack copies), so they are only valid inside `f`.
    pub fn with_all_encoded<R>(values: &[Value], f: impl FnOnce(&[ImtValue]) -> R) -> R {
        /// Most views kept on the stack; longer outputs put theirs in a vector.
        const STACK: usize = 8;
        // One value, the usual output, needs no array to gather views in.
        match values {
            [] => return f(&[]),
            [value] => return value.with_encoded(|raw| f(std::slice::from_ref(raw))),
            _ => {}
        }
        let blank = ImtValue::view(0, &[], ImtStr::EMPTY);
        if values.len() <= STACK {
            let mut views = [blank; STACK];
            encode_from(values, &mut views[..values.len()], f)
        } else {
            let mut views = vec![blank; values.len()];
            encode_from(values, &mut views, f)
        }
    }

    /// Reads a wire value. Numbers are not checked for finiteness here (the host does that
    /// for inputs and outputs alike); shapes and lengths are.
    ///
    /// # Safety
    /// `raw.data` must point to `raw.len` readable numbers and `raw.name` to its bytes.
    pub unsafe fn decode(raw: &ImtValue) -> Result<Value, DecodeError> {
        // The most common input, a number, without the general dispatch.
        if raw.kind == abi::VALUE_NUMBER && raw.len == 1 && !raw.data.is_null() {
            // SAFETY: forwarded from the caller: `data` points to one readable number.
            return Ok(Value::Number(unsafe { *raw.data }));
        }
        // SAFETY: forwarded from the caller.
        let data = unsafe { f64_slice(raw.data, raw.len) };
        // SAFETY: forwarded from the caller.
        let name = unsafe { raw.name.as_bytes() };
        decode_parts(raw.kind, data, name)
    }
}

/// Reads a value from its kind, numbers and name bytes.
pub fn decode_parts(kind: u32, data: &[f64], name: &[u8]) -> Result<Value, DecodeError> {
    let exact = |n: usize, what: &str| {
        if data.len() == n {
            Ok(())
        } else {
            Err(DecodeError(format!(
                "a {what} has {n} numbers, this one has {}",
                data.len()
            )))
        }
    };
    match kind {
        abi::VALUE_SYMBOL => std::str::from_utf8(name)
            .map(|s| Value::Symbol(s.to_string()))
            .map_err(|e| DecodeError(format!("symbol name is not UTF-8: {e}"))),
        abi::VALUE_POSE => {
            exact(abi::POSE_LEN, "pose")?;
            Ok(Value::Pose(pose_at(data, 0)))
        }
        abi::VALUE_GRASP => {
            exact(abi::GRASP_LEN, "grasp")?;
            let kind = match data[abi::POSE_LEN + 2] {
                k if k == abi::GRASP_TOP => GraspKind::Top,
                k if k == abi::GRASP_SIDE => GraspKind::Side,
                k => {
                    return Err(DecodeError(format!(
                        "grasp kind code {k} is neither 0 nor 1"
                    )));
                }
            };
            Ok(Value::Grasp(Grasp {
                object_from_tcp: pose_at(data, 0),
                approach_distance: data[abi::POSE_LEN],
                width: data[abi::POSE_LEN + 1],
                kind,
            }))
        }
        abi::VALUE_CONF => Ok(Value::Conf(data.to_vec())),
        abi::VALUE_NUMBER => {
            exact(1, "number")?;
            Ok(Value::Number(data[0]))
        }
        abi::VALUE_TRAJECTORY => {
            let (times, rows, joints) = trajectory_layout(data)?;
            Ok(Value::Trajectory(Trajectory {
                times: times.to_vec(),
                waypoints: rows.chunks(joints.max(1)).map(<[f64]>::to_vec).collect(),
            }))
        }
        abi::VALUE_VIEWPOINT => {
            if data.len() < abi::VIEWPOINT_FIXED_LEN {
                return Err(DecodeError(format!(
                    "a viewpoint has at least {} numbers, this one has {}",
                    abi::VIEWPOINT_FIXED_LEN,
                    data.len()
                )));
            }
            Ok(Value::Viewpoint(Viewpoint {
                eye: [data[0], data[1], data[2]],
                look_at: [data[3], data[4], data[5]],
                pose: pose_at(data, 6),
                conf: data[abi::VIEWPOINT_FIXED_LEN..].to_vec(),
            }))
        }
        k if k >= abi::VALUE_CUSTOM_MIN => Ok(Value::Custom {
            kind: k,
            data: data.to_vec(),
        }),
        k => Err(DecodeError(format!("unknown value kind {k}"))),
    }
}

/// Splits a trajectory's wire data into its times, its row-major waypoints and the number of
/// joints, checking the header against the length.
pub fn trajectory_layout(data: &[f64]) -> Result<(&[f64], &[f64], usize), DecodeError> {
    let bad = |why: String| Err(DecodeError(format!("malformed trajectory: {why}")));
    if data.len() < abi::TRAJECTORY_HEADER_LEN {
        return bad(format!("{} numbers, too short for its header", data.len()));
    }
    let count = |x: f64| (x >= 0.0 && x.fract() == 0.0 && x < 1e9).then_some(x as usize);
    let (Some(n), Some(joints)) = (count(data[0]), count(data[1])) else {
        return bad(format!(
            "header [{}, {}] is not two counts",
            data[0], data[1]
        ));
    };
    let expected = n
        .checked_mul(joints)
        .and_then(|cells| cells.checked_add(n))
        .and_then(|body| body.checked_add(abi::TRAJECTORY_HEADER_LEN));
    if expected != Some(data.len()) {
        return bad(format!(
            "{n} waypoints of {joints} joints need {} numbers, got {}",
            expected.map_or_else(|| "too many".to_string(), |e| e.to_string()),
            data.len()
        ));
    }
    let body = &data[abi::TRAJECTORY_HEADER_LEN..];
    let (times, rows) = body.split_at(n);
    Ok((times, rows, joints))
}

/// A trajectory's wire data.
pub fn encode_trajectory(t: &Trajectory) -> Vec<f64> {
    let joints = t.waypoints.first().map_or(0, Vec::len);
    let mut data = Vec::with_capacity(abi::TRAJECTORY_HEADER_LEN + t.times.len() * (joints + 1));
    data.push(t.waypoints.len() as f64);
    data.push(joints as f64);
    data.extend_from_slice(&t.times);
    for w in &t.waypoints {
        data.extend_from_slice(w);
    }
    data
}

/// Fills `views` with the wire forms of `values` (as long), each one's temporary kept alive
/// by nesting the next inside its [`Value::with_encoded`], then calls `f` on all of them.
fn encode_from<R>(values: &[Value], views: &mut [ImtValue], f: impl FnOnce(&[ImtValue]) -> R) -> R {
    fn fill<R>(
        values: &[Value],
        views: &mut [ImtValue],
        at: usize,
        f: impl FnOnce(&[ImtValue]) -> R,
    ) -> R {
        match values.get(at) {
            None => f(views),
            Some(value) => value.with_encoded(|raw| {
                if let Some(slot) = views.get_mut(at) {
                    *slot = *raw;
                }
                fill(values, views, at + 1, f)
            }),
        }
    }
    fill(values, views, 0, f)
}

/// A grasp's wire data.
pub fn encode_grasp(g: &Grasp) -> [f64; abi::GRASP_LEN] {
    let p = g.object_from_tcp.to_array();
    let kind = match g.kind {
        GraspKind::Top => abi::GRASP_TOP,
        GraspKind::Side => abi::GRASP_SIDE,
    };
    [
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        p[6],
        g.approach_distance,
        g.width,
        kind,
    ]
}

fn pose_at(data: &[f64], at: usize) -> Pose {
    let mut a = [0.0; 7];
    a.copy_from_slice(&data[at..at + abi::POSE_LEN]);
    Pose::from_array(&a)
}

/// A slice over `len` numbers at `ptr` (empty when `len` is 0, even if `ptr` is null).
///
/// # Safety
/// `ptr` must point to `len` readable numbers that outlive `'a`.
pub(crate) unsafe fn f64_slice<'a>(ptr: *const f64, len: usize) -> &'a [f64] {
    if len == 0 || ptr.is_null() {
        &[]
    } else {
        // SAFETY: forwarded from the caller.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(v: &Value) -> Value {
        // SAFETY: the view is decoded while `v` is alive.
        v.with_encoded(|raw| unsafe { Value::decode(raw) })
            .unwrap_or_else(|e| panic!("{v:?} did not decode: {e}"))
    }

    #[test]
    fn a_whole_output_encodes_at_once_on_the_stack_or_not() {
        for n in [0, 1, 3, 8, 9, 20] {
            let values: Vec<Value> = (0..n)
                .map(|i| match i % 3 {
                    0 => Value::Number(i as f64),
                    1 => Value::Pose(Pose::from_translation([i as f64, 0.0, 0.0])),
                    _ => Value::Symbol(format!("s{i}")),
                })
                .collect();
            // SAFETY: the views are decoded inside the closure, while they are valid.
            let back: Vec<Value> = Value::with_all_encoded(&values, |raw| {
                raw.iter()
                    .map(|r| unsafe { Value::decode(r) }.unwrap())
                    .collect()
            });
            assert_eq!(back, values, "{n} values");
        }
    }

    #[test]
    fn every_variant_round_trips() {
        let pose = Pose::new([0.1, -0.2, 0.3], [0.0, 0.0, 0.5f64.sin(), 0.5f64.cos()]);
        let values = [
            Value::Symbol("box-3".into()),
            Value::Pose(pose),
            Value::Grasp(Grasp {
                object_from_tcp: pose,
                approach_distance: 0.1,
                width: 0.04,
                kind: GraspKind::Side,
            }),
            Value::Conf(vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
            Value::Trajectory(Trajectory {
                waypoints: vec![vec![0.0, 1.0], vec![0.5, 1.5], vec![1.0, 2.0]],
                times: vec![0.0, 0.5, 1.0],
            }),
            Value::Viewpoint(Viewpoint {
                eye: [1.0, 0.0, 1.0],
                look_at: [0.0, 0.0, 0.5],
                pose,
                conf: vec![0.1, 0.2],
            }),
            Value::Number(2.5),
            Value::Custom {
                kind: 4242,
                data: vec![1.0, 2.0, 3.0],
            },
        ];
        for v in &values {
            assert_eq!(&round_trip(v), v);
        }
    }

    #[test]
    fn malformed_wire_values_are_refused() {
        assert!(decode_parts(abi::VALUE_POSE, &[0.0; 6], b"").is_err());
        assert!(decode_parts(abi::VALUE_NUMBER, &[], b"").is_err());
        assert!(decode_parts(abi::VALUE_SYMBOL, &[], &[0xff, 0xfe]).is_err());
        assert!(decode_parts(99, &[], b"").is_err());
        let mut grasp = [0.0; abi::GRASP_LEN];
        grasp[6] = 1.0;
        grasp[abi::GRASP_LEN - 1] = 2.0;
        assert!(decode_parts(abi::VALUE_GRASP, &grasp, b"").is_err());
        // Two waypoints of two joints need 2 + 2 + 4 numbers.
        assert!(decode_parts(abi::VALUE_TRAJECTORY, &[2.0, 2.0, 0.0, 1.0, 0.0], b"").is_err());
        assert!(decode_parts(abi::VALUE_TRAJECTORY, &[-1.0, 2.0], b"").is_err());
    }

    #[test]
    fn pose_algebra_is_consistent() {
        let a = Pose::from_axis_angle([1.0, 2.0, 3.0], [0.0, 0.0, 1.0], 0.7);
        let b = Pose::from_axis_angle([-0.5, 0.0, 0.2], [1.0, 0.0, 0.0], -1.1);
        let p = [0.3, -0.4, 0.5];
        let lhs = a.then(&b).transform_point(p);
        let rhs = a.transform_point(b.transform_point(p));
        let back = a.inverse().transform_point(a.transform_point(p));
        for i in 0..3 {
            assert!((lhs[i] - rhs[i]).abs() < 1e-12);
            assert!((back[i] - p[i]).abs() < 1e-12);
        }
        let r = Pose::from_axes([0.0; 3], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let turned = r.rotate([1.0, 0.0, 0.0]);
        assert!((turned[0]).abs() < 1e-12 && (turned[1] - 1.0).abs() < 1e-12);
        for axes in [
            ([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
            ([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]),
            ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]),
        ] {
            let r = Pose::from_axes([0.0; 3], axes.0, axes.1, axes.2);
            for (local, expected) in [([1.0, 0.0, 0.0], axes.0), ([0.0, 0.0, 1.0], axes.2)] {
                let got = r.rotate(local);
                for i in 0..3 {
                    assert!((got[i] - expected[i]).abs() < 1e-12, "{axes:?}");
                }
            }
        }
    }
}
