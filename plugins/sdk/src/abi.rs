//! The C ABI between imagine-tamp and a plugin library, version [`ABI_VERSION`].
//!
//! Everything here is `#[repr(C)]` and mirrored one to one by `include/imagine_tamp_plugin.h`
//! (a test compiles the header and compares every size and offset). The rules:
//!
//! - The library exports one function, [`ENTRY_SYMBOL`] (`imagine_tamp_plugin_v2`), taking no
//!   arguments and returning a pointer to an [`ImtPluginDescriptor`] that stays valid until the
//!   host calls its `destroy_plugin`. The major version is part of the symbol's name, so a host
//!   never calls into a library built for another major version; `abi_version` and
//!   `struct_size` in the descriptor are checked before any other field is read.
//! - Memory crosses the boundary as `(pointer, length)` pairs that are only borrowed for the
//!   duration of the call: inputs and the context belong to the host and must be copied by the
//!   plugin if kept; outputs are handed to the host through the callbacks of an
//!   [`ImtOutputSink`], which copy them into host-owned memory before returning. Nothing the
//!   plugin allocates is ever freed by the host, and vice versa: instances are released with
//!   `destroy_instance`, the plugin with `destroy_plugin`.
//! - Every function returns a [`Status`]; on a status other than [`STATUS_OK`] and
//!   [`STATUS_EXHAUSTED`] the host asks `last_error` for the message, on the same thread and
//!   before making any other call.
//! - No function may unwind into the host: a Rust plugin catches every panic (the SDK's
//!   entry points do) and reports it as [`STATUS_INTERNAL`].
//! - Strings are UTF-8 and not NUL-terminated ([`ImtStr`]).
//!
//! Version 2 changed only [`ImtOutputSink`]: version 1 wrote an output through three
//! callbacks (`push_value` per value, `set_cost`, `end_output`), so every output of a batch
//! crossed the boundary three or more times; now [`ImtOutputSink::push_output`] hands over a
//! whole output in one call. A version-1 library is refused at load time with a message
//! asking for a rebuild against the current SDK or header.

use std::ffi::c_void;

/// The major version of this ABI. Any incompatible change increments it and renames
/// [`ENTRY_SYMBOL`].
pub const ABI_VERSION: u32 = 2;

/// Name of the function every plugin library exports.
pub const ENTRY_SYMBOL: &str = "imagine_tamp_plugin_v2";

/// Prefix of the entry symbol; the major version follows it.
pub const ENTRY_SYMBOL_PREFIX: &str = "imagine_tamp_plugin_v";

/// The signature of [`ENTRY_SYMBOL`].
pub type EntryFn = unsafe extern "C" fn() -> *const ImtPluginDescriptor;

/// Outcome of a call across the ABI.
pub type Status = i32;
/// Success: the call produced what was asked (an instance, an output tuple, a batch).
pub const STATUS_OK: Status = 0;
/// The instance has no more outputs (a sampler ran dry, a function already answered, a test
/// does not hold).
pub const STATUS_EXHAUSTED: Status = 1;
/// The stream ran and found nothing, an ordinary outcome (no IK solution, no free placement).
pub const STATUS_FAILED: Status = 2;
/// The inputs are of the wrong kind or shape for this stream.
pub const STATUS_BAD_INPUT: Status = 3;
/// The plugin misbehaved: a panic, a broken invariant, an unknown stream or instance.
pub const STATUS_INTERNAL: Status = 4;

/// Stream kind: many output tuples, drawn lazily.
pub const KIND_SAMPLER: u32 = 0;
/// Stream kind: exactly one output tuple, or failure.
pub const KIND_FUNCTION: u32 = 1;
/// Stream kind: no outputs; holds or not.
pub const KIND_TEST: u32 = 2;
/// Stream kind: a cost (a non-negative number) for a `(:function ...)` term.
pub const KIND_COST: u32 = 3;

/// [`ImtStreamInfo::flags`]: the stream answers `evaluate_batch`.
pub const STREAM_HAS_BATCH: u32 = 1;

/// Value kind: a named thing of the problem; the name is in [`ImtValue::name`], no data.
pub const VALUE_SYMBOL: u32 = 1;
/// Value kind: a rigid pose, data `[x, y, z, qx, qy, qz, qw]` ([`POSE_LEN`] numbers).
pub const VALUE_POSE: u32 = 2;
/// Value kind: a grasp, data = tool pose in the object's frame (7), approach distance,
/// finger width, and [`GRASP_TOP`] or [`GRASP_SIDE`] ([`GRASP_LEN`] numbers).
pub const VALUE_GRASP: u32 = 3;
/// Value kind: a robot configuration, data = joint values.
pub const VALUE_CONF: u32 = 4;
/// Value kind: a joint trajectory, data = `[n_waypoints, n_joints, times (n_waypoints),
/// waypoints (n_waypoints × n_joints, row-major)]`.
pub const VALUE_TRAJECTORY: u32 = 5;
/// Value kind: a camera viewpoint, data = eye (3), look-at point (3), optical-frame pose
/// (7), then the arm configuration realising it (possibly empty).
pub const VALUE_VIEWPOINT: u32 = 6;
/// Value kind: a number, data = `[x]`.
pub const VALUE_NUMBER: u32 = 7;
/// Value kinds from this one up are the plugin's own; data is whatever the plugin says.
pub const VALUE_CUSTOM_MIN: u32 = 1024;

/// Numbers in a pose.
pub const POSE_LEN: usize = 7;
/// Numbers in a grasp.
pub const GRASP_LEN: usize = POSE_LEN + 3;
/// Numbers of a viewpoint before its configuration.
pub const VIEWPOINT_FIXED_LEN: usize = 3 + 3 + POSE_LEN;
/// Numbers of a trajectory before its times.
pub const TRAJECTORY_HEADER_LEN: usize = 2;
/// Grasp kind code: from above.
pub const GRASP_TOP: f64 = 0.0;
/// Grasp kind code: from the side.
pub const GRASP_SIDE: f64 = 1.0;

/// Scene object shape: a box; dimensions are its half extents along local x, y, z.
pub const SHAPE_BOX: u32 = 0;
/// Scene object shape: a cylinder along local z; dimensions `[radius, half_height, 0]`.
pub const SHAPE_CYLINDER: u32 = 1;
/// Scene object shape: a ball; dimensions `[radius, 0, 0]`.
pub const SHAPE_SPHERE: u32 = 2;
/// Scene object shape: a capsule along local z; dimensions `[radius, half_height, 0]`.
pub const SHAPE_CAPSULE: u32 = 3;
/// Scene object shape: a convex mesh; dimensions are the half extents of its local bounds.
pub const SHAPE_MESH: u32 = 4;

/// [`ImtContext::flags`]: the context has a scene (objects, regions, target).
pub const CONTEXT_HAS_SCENE: u32 = 1;
/// [`ImtContext::flags`]: the context has a robot (configuration, base pose).
pub const CONTEXT_HAS_ROBOT: u32 = 2;

/// A borrowed UTF-8 string: `len` bytes at `ptr`, not NUL-terminated. `ptr` may be null when
/// `len` is 0.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ImtStr {
    /// First byte.
    pub ptr: *const u8,
    /// Length in bytes.
    pub len: usize,
}

impl ImtStr {
    /// The empty string.
    pub const EMPTY: ImtStr = ImtStr {
        ptr: std::ptr::null(),
        len: 0,
    };

    /// A view of `text`; valid as long as `text` is.
    pub fn new(text: &str) -> ImtStr {
        ImtStr {
            ptr: text.as_ptr(),
            len: text.len(),
        }
    }

    /// The bytes.
    ///
    /// # Safety
    /// `ptr` must point to `len` readable bytes that outlive `'a` (or `len` must be 0).
    pub unsafe fn as_bytes<'a>(self) -> &'a [u8] {
        if self.len == 0 || self.ptr.is_null() {
            &[]
        } else {
            // SAFETY: the caller promises `len` readable bytes at `ptr` for `'a`.
            unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
        }
    }
}

/// One value: a kind tag, numbers, and a name (symbols only).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ImtValue {
    /// One of the `VALUE_*` kinds, or a custom kind ≥ [`VALUE_CUSTOM_MIN`].
    pub kind: u32,
    /// Zero; reserved for flags.
    pub reserved: u32,
    /// The numbers (may be null when `len` is 0).
    pub data: *const f64,
    /// How many numbers.
    pub len: usize,
    /// The symbol's name ([`VALUE_SYMBOL`]); empty otherwise.
    pub name: ImtStr,
}

impl ImtValue {
    /// A view of `data` (and `name`) tagged `kind`; valid as long as they are.
    pub fn view(kind: u32, data: &[f64], name: ImtStr) -> ImtValue {
        ImtValue {
            kind,
            reserved: 0,
            data: data.as_ptr(),
            len: data.len(),
            name,
        }
    }
}

/// One object of the scene hypothesis.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ImtSceneObject {
    /// The object's name, as PDDL objects are named.
    pub name: ImtStr,
    /// One of the `SHAPE_*` codes.
    pub shape: u32,
    /// 1 when the robot may move it, 0 for fixture parts.
    pub movable: u32,
    /// Shape dimensions, see the `SHAPE_*` codes.
    pub dimensions: [f64; 3],
    /// World pose `[x, y, z, qx, qy, qz, qw]`.
    pub pose: [f64; 7],
}

/// A placement region: an oriented rectangle on a support surface.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ImtRegion {
    /// The region's name.
    pub name: ImtStr,
    /// The support surface it lies on.
    pub surface: ImtStr,
    /// Centre of the rectangle at the surface height; local z is the surface normal.
    pub pose: [f64; 7],
    /// Half sizes along local x and y.
    pub half_extents: [f64; 2],
    /// Allowed heights above the surface, `[min, max]`.
    pub height_range: [f64; 2],
}

/// A fluent fact: a predicate and its arguments' values.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ImtFluent {
    /// The predicate (lower case).
    pub predicate: ImtStr,
    /// Its arguments.
    pub args: *const ImtValue,
    /// How many arguments.
    pub args_len: usize,
}

/// What a stream instance may look at when it is created: a compact view of the host's
/// stream context. Borrowed for the duration of `instantiate` or `evaluate_batch` only.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ImtContext {
    /// `sizeof(ImtContext)` as the host knows it.
    pub struct_size: u32,
    /// [`CONTEXT_HAS_SCENE`] and/or [`CONTEXT_HAS_ROBOT`].
    pub flags: u32,
    /// The seed every random choice of this call must derive from.
    pub seed: u64,
    /// The robot's current configuration.
    pub robot_conf: *const f64,
    /// Its length.
    pub robot_conf_len: usize,
    /// World pose of the robot's base `[x, y, z, qx, qy, qz, qw]`.
    pub robot_base: [f64; 7],
    /// The scene's objects.
    pub objects: *const ImtSceneObject,
    /// How many.
    pub objects_len: usize,
    /// The scene's placement regions.
    pub regions: *const ImtRegion,
    /// How many.
    pub regions_len: usize,
    /// Name of the (hypothesised) target object; empty when there is none.
    pub target: ImtStr,
    /// Fluent facts, for streams that declare `:fluents`.
    pub fluents: *const ImtFluent,
    /// How many.
    pub fluents_len: usize,
}

/// Where a plugin writes its outputs: host callbacks that copy what they are given.
///
/// For `next`: `push_output` at most once (a test that holds may push an empty output or
/// nothing), then return [`STATUS_OK`]. For `evaluate_batch`: for each input tuple in order,
/// `push_output` once per output, then `end_tuple` with the tuple's status and message. A
/// callback returning something other than [`STATUS_OK`] means the host refused what it was
/// given; the plugin should stop and return that status. Callbacks may only be called on the
/// thread that made the call, before it returns.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ImtOutputSink {
    /// The host's state, passed back to every callback.
    pub host: *mut c_void,
    /// Appends one whole output to the current input tuple: `values_len` values in
    /// `:outputs` order and, when `cost` is not null, its cost (all copied before returning).
    pub push_output: unsafe extern "C" fn(
        host: *mut c_void,
        values: *const ImtValue,
        values_len: usize,
        cost: *const f64,
    ) -> Status,
    /// Closes the current input tuple with its status and, unless OK, a message (batch only).
    pub end_tuple:
        unsafe extern "C" fn(host: *mut c_void, status: Status, message: ImtStr) -> Status,
}

/// What the plugin says about one of its streams.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ImtStreamInfo {
    /// The name a run config binds (`stream = "…"`).
    pub name: ImtStr,
    /// One line on what it does.
    pub description: ImtStr,
    /// One of the `KIND_*` codes.
    pub kind: u32,
    /// Number of inputs.
    pub inputs: u32,
    /// Number of outputs per tuple (0 for tests and costs).
    pub outputs: u32,
    /// [`STREAM_HAS_BATCH`] or 0.
    pub flags: u32,
}

/// `instantiate(plugin, stream, inputs, inputs_len, ctx, instance_out)`: creates an instance
/// of stream number `stream` for `inputs` and stores its handle in `*instance_out`.
pub type InstantiateFn = unsafe extern "C" fn(
    plugin: *mut c_void,
    stream: u32,
    inputs: *const ImtValue,
    inputs_len: usize,
    ctx: *const ImtContext,
    instance_out: *mut *mut c_void,
) -> Status;

/// `next(plugin, instance, sink)`: writes the instance's next output tuple to `sink`
/// ([`STATUS_OK`]) or says there is none ([`STATUS_EXHAUSTED`]).
pub type NextFn = unsafe extern "C" fn(
    plugin: *mut c_void,
    instance: *mut c_void,
    sink: *const ImtOutputSink,
) -> Status;

/// `destroy_instance(plugin, instance)`: releases an instance; called exactly once per
/// instance, never while another call on it runs.
pub type DestroyInstanceFn = unsafe extern "C" fn(plugin: *mut c_void, instance: *mut c_void);

/// `evaluate_batch(plugin, stream, inputs, tuples, ctx, max_outputs, sink)`: evaluates
/// `tuples` input tuples laid out one after another in `inputs` (each the stream's input
/// count long), at most `max_outputs` outputs each, writing them to `sink`.
pub type EvaluateBatchFn = unsafe extern "C" fn(
    plugin: *mut c_void,
    stream: u32,
    inputs: *const ImtValue,
    tuples: usize,
    ctx: *const ImtContext,
    max_outputs: usize,
    sink: *const ImtOutputSink,
) -> Status;

/// `last_error(plugin, buffer, capacity)`: copies at most `capacity` bytes of the message of
/// the last failed call on this thread into `buffer` and returns the message's full length.
pub type LastErrorFn =
    unsafe extern "C" fn(plugin: *mut c_void, buffer: *mut u8, capacity: usize) -> usize;

/// `destroy_plugin(plugin)`: releases the plugin and its descriptor; called once, after every
/// instance is destroyed.
pub type DestroyPluginFn = unsafe extern "C" fn(plugin: *mut c_void);

/// What the entry symbol returns: the plugin's identity, its streams and its functions.
#[repr(C)]
#[derive(Debug)]
pub struct ImtPluginDescriptor {
    /// [`ABI_VERSION`] of the SDK or header the plugin was built with.
    pub abi_version: u32,
    /// `sizeof(ImtPluginDescriptor)` as the plugin knows it.
    pub struct_size: u32,
    /// The plugin's name.
    pub plugin_name: ImtStr,
    /// The plugin's version.
    pub plugin_version: ImtStr,
    /// Its streams.
    pub streams: *const ImtStreamInfo,
    /// How many.
    pub stream_count: usize,
    /// The plugin's state, passed to every function below.
    pub plugin: *mut c_void,
    /// Required.
    pub instantiate: Option<InstantiateFn>,
    /// Required.
    pub next: Option<NextFn>,
    /// Required.
    pub destroy_instance: Option<DestroyInstanceFn>,
    /// Optional (null when no stream has [`STREAM_HAS_BATCH`]).
    pub evaluate_batch: Option<EvaluateBatchFn>,
    /// Required.
    pub last_error: Option<LastErrorFn>,
    /// Optional (null when the descriptor is static and there is nothing to free).
    pub destroy_plugin: Option<DestroyPluginFn>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_symbol_carries_the_major_version() {
        assert_eq!(ENTRY_SYMBOL, format!("{ENTRY_SYMBOL_PREFIX}{ABI_VERSION}"));
    }

    #[test]
    fn reserved_value_kinds_stay_below_the_custom_range() {
        for kind in [
            VALUE_SYMBOL,
            VALUE_POSE,
            VALUE_GRASP,
            VALUE_CONF,
            VALUE_TRAJECTORY,
            VALUE_VIEWPOINT,
            VALUE_NUMBER,
        ] {
            assert!(kind < VALUE_CUSTOM_MIN);
        }
    }
}
