//! Host values to and from their wire form ([`ImtValue`]).
//!
//! Inputs are encoded into a [`WireValues`] that owns every number and name the plugin will
//! read, so it can travel to a worker thread with the call; outputs are decoded from the
//! plugin's borrowed buffers into owned [`Value`]s before the sink callback returns.

use imagine_tamp_plugin_sdk::abi::{self, ImtStr, ImtValue};
use imagine_tamp_plugin_sdk::value::trajectory_layout;
use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion};

use crate::geometry::Pose;
use crate::render::viewpoints::Viewpoint;
use crate::robot::JointTrajectory;

use super::super::value::{Grasp, GraspKind, Value, ViewpointValue};

/// The wire form of a run of values: their numbers and names in two arenas, and one
/// [`ImtValue`] per value pointing into them.
#[derive(Debug)]
pub struct WireValues {
    numbers: Vec<f64>,
    text: String,
    raw: Vec<ImtValue>,
}

// SAFETY: the raw views only point into `numbers` and `text`, which this value owns; moving
// it to another thread moves their heap storage untouched.
unsafe impl Send for WireValues {}

/// Buffers of dropped [`WireValues`], kept per thread for the next call to reuse: a stream
/// call then allocates nothing for its inputs' wire form.
struct BufferPool(Vec<(Vec<f64>, String, Vec<ImtValue>)>);

/// At most this many spare buffer sets per thread.
const POOL_SIZE: usize = 8;
/// Buffers grown past this many bytes are freed rather than kept.
const POOL_MAX_BYTES: usize = 256 << 10;

thread_local! {
    static POOL: std::cell::RefCell<BufferPool> = const {
        std::cell::RefCell::new(BufferPool(Vec::new()))
    };
}

impl Drop for WireValues {
    fn drop(&mut self) {
        let bytes = self.numbers.capacity() * 8
            + self.text.capacity()
            + self.raw.capacity() * std::mem::size_of::<ImtValue>();
        if bytes > POOL_MAX_BYTES {
            return;
        }
        let mut numbers = std::mem::take(&mut self.numbers);
        let mut text = std::mem::take(&mut self.text);
        let mut raw = std::mem::take(&mut self.raw);
        numbers.clear();
        text.clear();
        raw.clear();
        let _ = POOL.try_with(|pool| {
            if let Ok(mut pool) = pool.try_borrow_mut() {
                if pool.0.len() < POOL_SIZE {
                    pool.0.push((numbers, text, raw));
                }
            }
        });
    }
}

fn pooled_buffers() -> (Vec<f64>, String, Vec<ImtValue>) {
    POOL.try_with(|pool| pool.try_borrow_mut().ok().and_then(|mut p| p.0.pop()))
        .ok()
        .flatten()
        .unwrap_or_default()
}

/// `[x, y, z, qx, qy, qz, qw]` of a pose.
pub fn pose_array(p: &Pose) -> [f64; 7] {
    let t = p.translation.vector;
    let q = p.rotation.coords;
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w]
}

impl WireValues {
    /// The wire form of `values`, in order.
    pub fn encode<'v>(values: impl IntoIterator<Item = &'v Value>) -> WireValues {
        let (numbers, text, raw) = pooled_buffers();
        let mut wire = WireValues { numbers, text, raw };
        // Lay out the data first and point at it afterwards, as the arenas may still grow:
        // meanwhile each view holds its offsets in place of its pointers.
        for value in values {
            let start = wire.numbers.len();
            let text_start = wire.text.len();
            let kind = lay_out(value, &mut wire.numbers, &mut wire.text);
            wire.raw.push(ImtValue {
                kind,
                reserved: 0,
                data: std::ptr::without_provenance(start),
                len: wire.numbers.len() - start,
                name: ImtStr {
                    ptr: std::ptr::without_provenance(text_start),
                    len: wire.text.len() - text_start,
                },
            });
        }
        let numbers = wire.numbers.as_ptr();
        let text = wire.text.as_ptr();
        for raw in &mut wire.raw {
            // The offsets lie inside the arenas just built.
            raw.data = numbers.wrapping_add(raw.data.addr());
            raw.name.ptr = text.wrapping_add(raw.name.ptr.addr());
        }
        wire
    }

    /// The values' wire views, valid while `self` is.
    pub fn as_slice(&self) -> &[ImtValue] {
        &self.raw
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.raw.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }
}

/// Appends `value`'s wire numbers to `n` (and a symbol's name to `text`); returns its kind.
fn lay_out(value: &Value, n: &mut Vec<f64>, text: &mut String) -> u32 {
    match value {
        Value::Symbol(s) => {
            text.push_str(s);
            abi::VALUE_SYMBOL
        }
        Value::Pose(p) => {
            n.extend_from_slice(&pose_array(p));
            abi::VALUE_POSE
        }
        Value::Grasp(g) => {
            n.extend_from_slice(&pose_array(&g.object_from_tcp));
            n.push(g.approach_distance);
            n.push(g.width);
            n.push(match g.kind {
                GraspKind::Top => abi::GRASP_TOP,
                GraspKind::Side => abi::GRASP_SIDE,
            });
            abi::VALUE_GRASP
        }
        Value::Conf(q) => {
            n.extend_from_slice(q);
            abi::VALUE_CONF
        }
        Value::Trajectory(t) => {
            let joints = t.waypoints.first().map_or(0, Vec::len);
            n.push(t.waypoints.len() as f64);
            n.push(joints as f64);
            n.extend_from_slice(&t.times);
            for w in &t.waypoints {
                n.extend_from_slice(w);
            }
            abi::VALUE_TRAJECTORY
        }
        Value::Viewpoint(v) => {
            let vp = &v.viewpoint;
            n.extend_from_slice(&[vp.eye.x, vp.eye.y, vp.eye.z]);
            n.extend_from_slice(&[vp.look_at.x, vp.look_at.y, vp.look_at.z]);
            n.extend_from_slice(&pose_array(&vp.pose));
            n.extend_from_slice(&v.conf);
            abi::VALUE_VIEWPOINT
        }
        Value::Number(x) => {
            n.push(*x);
            abi::VALUE_NUMBER
        }
        Value::Custom { kind, data } => {
            n.extend_from_slice(data);
            *kind
        }
    }
}

/// Scratch space for [`with_views`], kept per thread so a call allocates nothing for its
/// inputs once it has grown to fit.
#[derive(Default)]
struct Scratch {
    numbers: Vec<f64>,
    raw: Vec<ImtValue>,
}

thread_local! {
    static SCRATCH: std::cell::Cell<Scratch> = std::cell::Cell::new(Scratch::default());
}

/// Marks a view whose data pointer is still an offset into the scratch arena.
const LAID_OUT: u32 = 1;

/// Most views [`with_views`] builds on the stack.
const STACK_VIEWS: usize = 8;

/// The view of `value` that borrows it, when its memory is in the wire layout already
/// (names, configurations, numbers, custom data).
fn borrowed_view(value: &Value) -> Option<ImtValue> {
    let view = ImtValue::view;
    Some(match value {
        Value::Symbol(s) => view(abi::VALUE_SYMBOL, &[], ImtStr::new(s)),
        Value::Conf(q) => view(abi::VALUE_CONF, q, ImtStr::EMPTY),
        Value::Number(x) => view(abi::VALUE_NUMBER, std::slice::from_ref(x), ImtStr::EMPTY),
        Value::Custom { kind, data } => view(*kind, data, ImtStr::EMPTY),
        Value::Pose(_) | Value::Grasp(_) | Value::Trajectory(_) | Value::Viewpoint(_) => {
            return None;
        }
    })
}

/// Runs `f` with the wire views of `values`, which borrow them: names, configurations,
/// numbers and custom data are pointed at where they lie, and only the values whose memory is
/// not in the wire layout (poses, grasps, trajectories, viewpoints) are copied, into this
/// thread's scratch arena. For calls made on the caller's thread only: a call that may be
/// abandoned needs the owned [`WireValues`].
pub fn with_views<'v, R>(
    values: impl Iterator<Item = &'v Value> + Clone,
    f: impl FnOnce(&[ImtValue]) -> R,
) -> R {
    // A few inputs that all borrow, the usual case, need no arena: their views fit here.
    let mut stack = [const { std::mem::MaybeUninit::<ImtValue>::uninit() }; STACK_VIEWS];
    let mut n = 0;
    for value in values.clone() {
        match (stack.get_mut(n), borrowed_view(value)) {
            (Some(slot), Some(view)) => {
                slot.write(view);
                n += 1;
            }
            _ => return with_scratch_views(values, f),
        }
    }
    // SAFETY: the first `n` slots were written above, and `ImtValue` is `Copy`.
    f(unsafe { std::slice::from_raw_parts(stack.as_ptr().cast::<ImtValue>(), n) })
}

/// [`with_views`] for many values or values that must be laid out.
fn with_scratch_views<'v, R>(
    values: impl Iterator<Item = &'v Value>,
    f: impl FnOnce(&[ImtValue]) -> R,
) -> R {
    // Taking the scratch out (instead of borrowing it) leaves a nested call an empty one.
    let mut scratch = SCRATCH.try_with(std::cell::Cell::take).unwrap_or_default();
    let Scratch { numbers, raw } = &mut scratch;
    for value in values {
        raw.push(borrowed_view(value).unwrap_or_else(|| {
            let start = numbers.len();
            let kind = lay_out(value, numbers, &mut String::new());
            ImtValue {
                kind,
                reserved: LAID_OUT,
                data: std::ptr::without_provenance(start),
                len: numbers.len() - start,
                name: ImtStr::EMPTY,
            }
        }));
    }
    let base = numbers.as_ptr();
    for view in raw.iter_mut().filter(|v| v.reserved == LAID_OUT) {
        // The offset lies inside the arena just built, which no longer grows.
        view.data = base.wrapping_add(view.data.addr());
        view.reserved = 0;
    }
    let result = f(raw);
    numbers.clear();
    raw.clear();
    if numbers.capacity() * 8 + raw.capacity() * std::mem::size_of::<ImtValue>() <= POOL_MAX_BYTES {
        let _ = SCRATCH.try_with(|cell| cell.set(scratch));
    }
    result
}

/// Reads one value a plugin handed over, refusing malformed and non-finite ones.
///
/// # Safety
/// `raw.data` must point to `raw.len` readable numbers and `raw.name` to its bytes.
pub unsafe fn decode(raw: &ImtValue) -> Result<Value, String> {
    // The most common output, a number, without the general checks (a non-finite one takes
    // the general path, for its message).
    if raw.kind == abi::VALUE_NUMBER && raw.len == 1 && !raw.data.is_null() {
        // SAFETY: per the contract, `data` points to one readable number.
        let x = unsafe { *raw.data };
        if x.is_finite() {
            return Ok(Value::Number(x));
        }
    }
    let data = if raw.len == 0 || raw.data.is_null() {
        &[][..]
    } else {
        // SAFETY: per the contract.
        unsafe { std::slice::from_raw_parts(raw.data, raw.len) }
    };
    check_finite(raw.kind, data)?;
    // SAFETY: per the contract.
    let name = unsafe { raw.name.as_bytes() };
    decode_parts(raw.kind, data, name)
}

/// Refuses a value of `kind` whose numbers `data` are not all finite.
pub fn check_finite(kind: u32, data: &[f64]) -> Result<(), String> {
    match data.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(format!(
            "entry {i} of a {} value is {}, not a finite number",
            kind_name(kind),
            data[i]
        )),
    }
}

/// The name of a wire kind, for messages.
pub fn kind_name(kind: u32) -> String {
    match kind {
        abi::VALUE_SYMBOL => "symbol".into(),
        abi::VALUE_POSE => "pose".into(),
        abi::VALUE_GRASP => "grasp".into(),
        abi::VALUE_CONF => "configuration".into(),
        abi::VALUE_TRAJECTORY => "trajectory".into(),
        abi::VALUE_VIEWPOINT => "viewpoint".into(),
        abi::VALUE_NUMBER => "number".into(),
        k if k >= abi::VALUE_CUSTOM_MIN => format!("custom {k}"),
        k => format!("unknown {k}"),
    }
}

fn pose_from(data: &[f64]) -> Result<Pose, String> {
    let [x, y, z, qx, qy, qz, qw] = <[f64; 7]>::try_from(data)
        .map_err(|_| format!("a pose needs 7 numbers, got {}", data.len()))?;
    let q = Quaternion::new(qw, qx, qy, qz);
    let norm = q.norm();
    if norm < crate::geometry::pose::MIN_QUATERNION_NORM {
        return Err(format!(
            "the quaternion [{qx}, {qy}, {qz}, {qw}] has norm {norm}, too small to be a rotation"
        ));
    }
    Ok(Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// A value from its wire parts (numbers already checked finite), or why it is malformed.
pub fn decode_parts(kind: u32, data: &[f64], name: &[u8]) -> Result<Value, String> {
    let exact = |n: usize, what: &str| {
        if data.len() == n {
            Ok(())
        } else {
            Err(format!("a {what} needs {n} numbers, got {}", data.len()))
        }
    };
    match kind {
        abi::VALUE_SYMBOL => std::str::from_utf8(name)
            .map(|s| Value::Symbol(s.to_string()))
            .map_err(|e| format!("a symbol's name is not UTF-8: {e}")),
        abi::VALUE_POSE => pose_from(data).map(Value::Pose),
        abi::VALUE_GRASP => {
            exact(abi::GRASP_LEN, "grasp")?;
            let (pose, rest) = data.split_at(abi::POSE_LEN);
            let kind = match rest[2] {
                k if k == abi::GRASP_TOP => GraspKind::Top,
                k if k == abi::GRASP_SIDE => GraspKind::Side,
                k => {
                    return Err(format!(
                        "grasp kind code {k} is neither 0 (top) nor 1 (side)"
                    ));
                }
            };
            Ok(Value::Grasp(Grasp {
                object_from_tcp: pose_from(pose)?,
                approach_distance: rest[0],
                width: rest[1],
                kind,
            }))
        }
        abi::VALUE_CONF => Ok(Value::Conf(data.to_vec())),
        abi::VALUE_NUMBER => {
            exact(1, "number")?;
            Ok(Value::Number(data[0]))
        }
        abi::VALUE_TRAJECTORY => {
            let (times, rows, joints) = trajectory_layout(data).map_err(|e| e.0)?;
            let waypoints = if joints == 0 {
                vec![Vec::new(); times.len()]
            } else {
                rows.chunks(joints).map(<[f64]>::to_vec).collect()
            };
            JointTrajectory::new(waypoints, times.to_vec())
                .map(Value::Trajectory)
                .map_err(|e| e.to_string())
        }
        abi::VALUE_VIEWPOINT => {
            if data.len() < abi::VIEWPOINT_FIXED_LEN {
                return Err(format!(
                    "a viewpoint needs at least {} numbers, got {}",
                    abi::VIEWPOINT_FIXED_LEN,
                    data.len()
                ));
            }
            let (fixed, conf) = data.split_at(abi::VIEWPOINT_FIXED_LEN);
            Ok(Value::Viewpoint(ViewpointValue {
                viewpoint: Viewpoint {
                    eye: Point3::new(fixed[0], fixed[1], fixed[2]),
                    look_at: Point3::new(fixed[3], fixed[4], fixed[5]),
                    pose: pose_from(&fixed[6..])?,
                },
                conf: conf.to_vec(),
            }))
        }
        k if k >= abi::VALUE_CUSTOM_MIN => Ok(Value::Custom {
            kind: k,
            data: data.to_vec(),
        }),
        k => Err(format!(
            "unknown value kind {k} (kinds 1–7 are the host's, 1024 and up the plugin's)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_position_quaternion;

    fn round_trip(v: &Value) -> Value {
        let wire = WireValues::encode([v]);
        // SAFETY: `wire` owns what the view points to.
        unsafe { decode(&wire.as_slice()[0]) }.unwrap_or_else(|e| panic!("{v:?}: {e}"))
    }

    #[test]
    fn every_host_value_round_trips() {
        let pose = pose_from_position_quaternion([0.1, 0.2, 0.3], [0.0, 0.0, 0.6, 0.8]).unwrap();
        let values = vec![
            Value::Symbol("shelf-top".into()),
            Value::Pose(pose),
            Value::Grasp(Grasp {
                object_from_tcp: pose,
                approach_distance: 0.1,
                width: 0.05,
                kind: GraspKind::Top,
            }),
            Value::Conf(vec![0.0, -0.5, 0.25]),
            Value::Trajectory(
                JointTrajectory::new(vec![vec![0.0, 0.0], vec![1.0, 0.5]], vec![0.0, 2.0]).unwrap(),
            ),
            Value::Viewpoint(ViewpointValue {
                viewpoint: Viewpoint {
                    eye: Point3::new(1.0, 0.0, 1.0),
                    look_at: Point3::new(0.0, 0.0, 0.5),
                    pose,
                },
                conf: vec![0.3; 7],
            }),
            Value::Number(-3.5),
            Value::Custom {
                kind: 5000,
                data: vec![1.0, 2.0],
            },
        ];
        for v in &values {
            let back = round_trip(v);
            match (v, &back) {
                (Value::Pose(a), Value::Pose(b)) => {
                    assert!((a.to_homogeneous() - b.to_homogeneous()).norm() < 1e-12)
                }
                _ => assert_eq!(&back, v),
            }
        }
        // A run of values keeps each one's own span.
        let wire = WireValues::encode(&values);
        assert_eq!(wire.len(), values.len());
        // SAFETY: `wire` owns the data.
        let symbol = unsafe { decode(&wire.as_slice()[0]) }.unwrap();
        assert_eq!(symbol, values[0]);
        // SAFETY: as above.
        let number = unsafe { decode(&wire.as_slice()[6]) }.unwrap();
        assert_eq!(number, values[6]);
    }

    #[test]
    fn malformed_and_non_finite_outputs_are_refused() {
        let view = |kind: u32, data: &[f64]| ImtValue::view(kind, data, ImtStr::EMPTY);
        let nan = [f64::NAN];
        // SAFETY: every view points at a live local array.
        unsafe {
            assert_eq!(
                decode(&view(abi::VALUE_NUMBER, &nan)).unwrap_err(),
                "entry 0 of a number value is NaN, not a finite number"
            );
            assert_eq!(
                decode(&view(abi::VALUE_POSE, &[0.0; 7])).unwrap_err(),
                "the quaternion [0, 0, 0, 0] has norm 0, too small to be a rotation"
            );
            assert_eq!(
                decode(&view(abi::VALUE_POSE, &[0.0; 3])).unwrap_err(),
                "a pose needs 7 numbers, got 3"
            );
            assert!(
                decode(&view(12, &[]))
                    .unwrap_err()
                    .starts_with("unknown value kind 12")
            );
            // Times must increase.
            let traj = [2.0, 1.0, 0.0, 0.0, 0.1, 0.2];
            assert!(decode(&view(abi::VALUE_TRAJECTORY, &traj)).is_err());
        }
    }
}
