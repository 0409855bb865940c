//! What a plugin stream may look at when it is instantiated: seed, robot, scene, fluents.
//!
//! [`Context`] is a zero-copy view of the host's [`ImtContext`]; it lives only as long as the
//! `instantiate` (or `evaluate_batch`) call, so an instance copies what it needs.
//! [`OwnedContext`] builds one by hand, for a plugin's own unit tests.

use crate::abi::{self, ImtContext, ImtFluent, ImtRegion, ImtSceneObject, ImtStr, ImtValue};
use crate::value::{DecodeError, Pose, Value, f64_slice};

/// The shape of a scene object, in its local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box with these half side lengths.
    Box {
        /// Half extents along local x, y, z.
        half_extents: [f64; 3],
    },
    /// A solid cylinder along local z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half its length.
        half_height: f64,
    },
    /// A ball.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A capsule along local z.
    Capsule {
        /// Radius.
        radius: f64,
        /// Half the length of its core segment.
        half_height: f64,
    },
    /// A convex mesh, known to plugins only by its local bounds.
    Mesh {
        /// Half extents of the local bounding box.
        half_extents: [f64; 3],
    },
}

impl Shape {
    fn from_raw(code: u32, d: [f64; 3]) -> Option<Shape> {
        Some(match code {
            abi::SHAPE_BOX => Shape::Box { half_extents: d },
            abi::SHAPE_CYLINDER => Shape::Cylinder {
                radius: d[0],
                half_height: d[1],
            },
            abi::SHAPE_SPHERE => Shape::Sphere { radius: d[0] },
            abi::SHAPE_CAPSULE => Shape::Capsule {
                radius: d[0],
                half_height: d[1],
            },
            abi::SHAPE_MESH => Shape::Mesh { half_extents: d },
            _ => return None,
        })
    }

    /// The wire code and dimensions.
    pub fn to_raw(&self) -> (u32, [f64; 3]) {
        match *self {
            Shape::Box { half_extents } => (abi::SHAPE_BOX, half_extents),
            Shape::Cylinder {
                radius,
                half_height,
            } => (abi::SHAPE_CYLINDER, [radius, half_height, 0.0]),
            Shape::Sphere { radius } => (abi::SHAPE_SPHERE, [radius, 0.0, 0.0]),
            Shape::Capsule {
                radius,
                half_height,
            } => (abi::SHAPE_CAPSULE, [radius, half_height, 0.0]),
            Shape::Mesh { half_extents } => (abi::SHAPE_MESH, half_extents),
        }
    }

    /// Half extents of the shape's local bounding box.
    pub fn half_extents(&self) -> [f64; 3] {
        match *self {
            Shape::Box { half_extents } | Shape::Mesh { half_extents } => half_extents,
            Shape::Cylinder {
                radius,
                half_height,
            } => [radius, radius, half_height],
            Shape::Sphere { radius } => [radius; 3],
            Shape::Capsule {
                radius,
                half_height,
            } => [radius, radius, half_height + radius],
        }
    }
}

/// One object of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneObject<'a> {
    /// Its name.
    pub name: &'a str,
    /// Its shape; `None` for a shape code this SDK does not know (a newer host).
    pub shape: Option<Shape>,
    /// Its world pose.
    pub pose: Pose,
    /// Whether the robot may move it.
    pub movable: bool,
}

/// One placement region of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region<'a> {
    /// Its name.
    pub name: &'a str,
    /// The support surface it lies on.
    pub surface: &'a str,
    /// Centre of the rectangle; local z is the surface normal.
    pub pose: Pose,
    /// Half sizes along local x and y.
    pub half_extents: [f64; 2],
    /// Allowed heights above the surface.
    pub height_range: [f64; 2],
}

impl Region<'_> {
    /// Whether the world point `p` lies above the rectangle within the height range.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let local = self.pose.inverse().transform_point(p);
        local[0].abs() <= self.half_extents[0]
            && local[1].abs() <= self.half_extents[1]
            && local[2] >= self.height_range[0]
            && local[2] <= self.height_range[1]
    }
}

/// A fluent fact handed to the stream.
#[derive(Debug, Clone, Copy)]
pub struct Fluent<'a> {
    /// The predicate.
    pub predicate: &'a str,
    args: &'a [ImtValue],
}

impl Fluent<'_> {
    /// The arguments' values.
    pub fn args(&self) -> Result<Vec<Value>, DecodeError> {
        self.args
            .iter()
            // SAFETY: the host keeps the context (and what it points to) alive for the call.
            .map(|raw| unsafe { Value::decode(raw) })
            .collect()
    }
}

/// A view of the host's context for one call.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    raw: &'a ImtContext,
}

fn text<'a>(s: ImtStr) -> &'a str {
    // SAFETY: only called on strings of the context a `Context<'a>` views, which the host
    // keeps alive for `'a`.
    std::str::from_utf8(unsafe { s.as_bytes() }).unwrap_or("")
}

fn slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if len == 0 || ptr.is_null() {
        &[]
    } else {
        // SAFETY: the host promises `len` elements at `ptr` for the duration of the call,
        // which is what `'a` stands for.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

impl<'a> Context<'a> {
    /// A view of `raw`.
    ///
    /// # Safety
    /// Every pointer in `raw` must be valid for its length for `'a`, and `raw.struct_size`
    /// must be at least `size_of::<ImtContext>()` (the SDK's entry points check the latter).
    pub unsafe fn from_raw(raw: &'a ImtContext) -> Context<'a> {
        Context { raw }
    }

    /// The seed every random choice of this call must derive from.
    pub fn seed(&self) -> u64 {
        self.raw.seed
    }

    /// Whether the host gave a scene.
    pub fn has_scene(&self) -> bool {
        self.raw.flags & abi::CONTEXT_HAS_SCENE != 0
    }

    /// The robot's current configuration, when the host gave a robot.
    pub fn robot_conf(&self) -> Option<&'a [f64]> {
        (self.raw.flags & abi::CONTEXT_HAS_ROBOT != 0)
            // SAFETY: see `from_raw`.
            .then(|| unsafe { f64_slice(self.raw.robot_conf, self.raw.robot_conf_len) })
    }

    /// World pose of the robot's base (identity when unknown).
    pub fn robot_base(&self) -> Pose {
        Pose::from_array(&self.raw.robot_base)
    }

    /// The scene's objects.
    pub fn objects(&self) -> impl ExactSizeIterator<Item = SceneObject<'a>> + 'a {
        slice::<'a>(self.raw.objects, self.raw.objects_len)
            .iter()
            .map(|o| SceneObject {
                name: text(o.name),
                shape: Shape::from_raw(o.shape, o.dimensions),
                pose: Pose::from_array(&o.pose),
                movable: o.movable != 0,
            })
    }

    /// The object called `name`.
    pub fn object(&self, name: &str) -> Option<SceneObject<'a>> {
        self.objects().find(|o| o.name.eq_ignore_ascii_case(name))
    }

    /// The scene's placement regions.
    pub fn regions(&self) -> impl ExactSizeIterator<Item = Region<'a>> + 'a {
        slice::<'a>(self.raw.regions, self.raw.regions_len)
            .iter()
            .map(|r| Region {
                name: text(r.name),
                surface: text(r.surface),
                pose: Pose::from_array(&r.pose),
                half_extents: r.half_extents,
                height_range: r.height_range,
            })
    }

    /// The region called `name`.
    pub fn region(&self, name: &str) -> Option<Region<'a>> {
        self.regions().find(|r| r.name.eq_ignore_ascii_case(name))
    }

    /// The name of the (hypothesised) target object.
    pub fn target(&self) -> Option<&'a str> {
        let t = text(self.raw.target);
        (!t.is_empty()).then_some(t)
    }

    /// The fluent facts.
    pub fn fluents(&self) -> impl ExactSizeIterator<Item = Fluent<'a>> + 'a {
        slice::<'a>(self.raw.fluents, self.raw.fluents_len)
            .iter()
            .map(|f| Fluent {
                predicate: text(f.predicate),
                args: slice(f.args, f.args_len),
            })
    }
}

/// A hand-made object: name, shape, world pose, movable.
type ObjectEntry = (String, Shape, Pose, bool);
/// A hand-made region: name, surface, pose, half extents, height range.
type RegionEntry = (String, String, Pose, [f64; 2], [f64; 2]);

/// A context assembled by hand, for testing a stream without a host.
///
/// ```
/// use imagine_tamp_plugin_sdk::{OwnedContext, Pose, Shape};
/// let owned = OwnedContext::new(7).with_object(
///     "box",
///     Shape::Box { half_extents: [0.02, 0.03, 0.05] },
///     Pose::from_translation([0.5, 0.0, 0.55]),
///     true,
/// );
/// let ctx = owned.context();
/// assert_eq!(ctx.seed(), 7);
/// assert_eq!(ctx.object("box").map(|o| o.movable), Some(true));
/// ```
#[derive(Debug)]
pub struct OwnedContext {
    seed: u64,
    robot: Option<(Vec<f64>, Pose)>,
    objects: Vec<ObjectEntry>,
    regions: Vec<RegionEntry>,
    target: Option<String>,
    fluents: Vec<(String, Vec<Value>)>,
    has_scene: bool,
    // The wire form, rebuilt after every change; it points into the fields above and into
    // the encoded buffers below, whose heap storage does not move when `self` does.
    encoded_args: Vec<(u32, Vec<f64>, String)>,
    raw_args: Vec<Vec<ImtValue>>,
    raw_fluents: Vec<ImtFluent>,
    raw_objects: Vec<ImtSceneObject>,
    raw_regions: Vec<ImtRegion>,
    raw: Box<ImtContext>,
}

impl OwnedContext {
    /// An empty context with `seed`: no scene, no robot, no fluents.
    pub fn new(seed: u64) -> OwnedContext {
        let mut owned = OwnedContext {
            seed,
            robot: None,
            objects: Vec::new(),
            regions: Vec::new(),
            target: None,
            fluents: Vec::new(),
            has_scene: false,
            encoded_args: Vec::new(),
            raw_args: Vec::new(),
            raw_fluents: Vec::new(),
            raw_objects: Vec::new(),
            raw_regions: Vec::new(),
            raw: Box::new(empty_context()),
        };
        owned.rebuild();
        owned
    }

    /// With a robot at configuration `conf` and base pose `base`.
    pub fn with_robot(mut self, conf: Vec<f64>, base: Pose) -> OwnedContext {
        self.robot = Some((conf, base));
        self.rebuilt()
    }

    /// With one more scene object.
    pub fn with_object(
        mut self,
        name: impl Into<String>,
        shape: Shape,
        pose: Pose,
        movable: bool,
    ) -> OwnedContext {
        self.has_scene = true;
        self.objects.push((name.into(), shape, pose, movable));
        self.rebuilt()
    }

    /// With one more placement region.
    pub fn with_region(
        mut self,
        name: impl Into<String>,
        surface: impl Into<String>,
        pose: Pose,
        half_extents: [f64; 2],
        height_range: [f64; 2],
    ) -> OwnedContext {
        self.has_scene = true;
        self.regions.push((
            name.into(),
            surface.into(),
            pose,
            half_extents,
            height_range,
        ));
        self.rebuilt()
    }

    /// With a target object.
    pub fn with_target(mut self, name: impl Into<String>) -> OwnedContext {
        self.has_scene = true;
        self.target = Some(name.into());
        self.rebuilt()
    }

    /// With one more fluent fact.
    pub fn with_fluent(mut self, predicate: impl Into<String>, args: Vec<Value>) -> OwnedContext {
        self.fluents.push((predicate.into(), args));
        self.rebuilt()
    }

    /// The wire form, as a host would pass it.
    pub fn raw(&self) -> &ImtContext {
        &self.raw
    }

    /// A view of this context.
    pub fn context(&self) -> Context<'_> {
        // SAFETY: the raw form points into `self`, alive and unchanged while borrowed.
        unsafe { Context::from_raw(self.raw()) }
    }

    fn rebuilt(mut self) -> OwnedContext {
        self.rebuild();
        self
    }

    fn rebuild(&mut self) {
        self.encoded_args = self
            .fluents
            .iter()
            .flat_map(|(_, args)| args.iter())
            .map(|v| {
                v.with_encoded(|raw| {
                    // SAFETY: `raw` views `v`, alive for this closure.
                    let data = unsafe { f64_slice(raw.data, raw.len) }.to_vec();
                    let name = v.as_symbol().unwrap_or_default().to_string();
                    (raw.kind, data, name)
                })
            })
            .collect();
        let mut encoded = self.encoded_args.iter();
        self.raw_args = self
            .fluents
            .iter()
            .map(|(_, args)| {
                args.iter()
                    .zip(encoded.by_ref())
                    .map(|(_, (kind, data, name))| ImtValue {
                        kind: *kind,
                        reserved: 0,
                        data: data.as_ptr(),
                        len: data.len(),
                        name: ImtStr::new(name),
                    })
                    .collect()
            })
            .collect();
        self.raw_fluents = self
            .fluents
            .iter()
            .zip(&self.raw_args)
            .map(|((predicate, _), args)| ImtFluent {
                predicate: ImtStr::new(predicate),
                args: args.as_ptr(),
                args_len: args.len(),
            })
            .collect();
        self.raw_objects = self
            .objects
            .iter()
            .map(|(name, shape, pose, movable)| {
                let (code, dimensions) = shape.to_raw();
                ImtSceneObject {
                    name: ImtStr::new(name),
                    shape: code,
                    movable: u32::from(*movable),
                    dimensions,
                    pose: pose.to_array(),
                }
            })
            .collect();
        self.raw_regions = self
            .regions
            .iter()
            .map(
                |(name, surface, pose, half_extents, height_range)| ImtRegion {
                    name: ImtStr::new(name),
                    surface: ImtStr::new(surface),
                    pose: pose.to_array(),
                    half_extents: *half_extents,
                    height_range: *height_range,
                },
            )
            .collect();
        let mut flags = 0;
        if self.has_scene {
            flags |= abi::CONTEXT_HAS_SCENE;
        }
        let (conf, base) = match &self.robot {
            Some((conf, base)) => {
                flags |= abi::CONTEXT_HAS_ROBOT;
                (conf.as_slice(), *base)
            }
            None => (&[][..], Pose::IDENTITY),
        };
        *self.raw = ImtContext {
            struct_size: std::mem::size_of::<ImtContext>() as u32,
            flags,
            seed: self.seed,
            robot_conf: conf.as_ptr(),
            robot_conf_len: conf.len(),
            robot_base: base.to_array(),
            objects: self.raw_objects.as_ptr(),
            objects_len: self.raw_objects.len(),
            regions: self.raw_regions.as_ptr(),
            regions_len: self.raw_regions.len(),
            target: self.target.as_deref().map_or(ImtStr::EMPTY, ImtStr::new),
            fluents: self.raw_fluents.as_ptr(),
            fluents_len: self.raw_fluents.len(),
        };
    }
}

/// A context with nothing in it (seed 0).
pub(crate) fn empty_context() -> ImtContext {
    ImtContext {
        struct_size: std::mem::size_of::<ImtContext>() as u32,
        flags: 0,
        seed: 0,
        robot_conf: std::ptr::null(),
        robot_conf_len: 0,
        robot_base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        objects: std::ptr::null(),
        objects_len: 0,
        regions: std::ptr::null(),
        regions_len: 0,
        target: ImtStr::EMPTY,
        fluents: std::ptr::null(),
        fluents_len: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_view_reads_back_what_was_built() {
        let base = Pose::from_translation([0.0, 0.0, 0.1]);
        let owned = OwnedContext::new(42)
            .with_robot(vec![0.1, 0.2], base)
            .with_object(
                "can",
                Shape::Cylinder {
                    radius: 0.03,
                    half_height: 0.06,
                },
                Pose::from_translation([0.5, 0.1, 0.56]),
                true,
            )
            .with_region(
                "shelf-top",
                "shelf.tier1",
                Pose::from_translation([0.6, 0.0, 0.5]),
                [0.2, 0.3],
                [0.0, 0.3],
            )
            .with_target("can");
        let ctx = owned.context();
        assert_eq!(ctx.seed(), 42);
        assert!(ctx.has_scene());
        assert_eq!(ctx.robot_conf(), Some(&[0.1, 0.2][..]));
        assert_eq!(ctx.robot_base(), base);
        let can = ctx.object("CAN").unwrap();
        assert_eq!(
            can.shape,
            Some(Shape::Cylinder {
                radius: 0.03,
                half_height: 0.06
            })
        );
        assert_eq!(ctx.target(), Some("can"));
        let region = ctx.region("shelf-top").unwrap();
        assert!(region.contains([0.7, 0.1, 0.6]));
        assert!(!region.contains([0.9, 0.1, 0.6]));
        assert!(!region.contains([0.7, 0.1, 0.9]));
        assert_eq!(ctx.fluents().len(), 0);
    }

    #[test]
    fn fluents_carry_their_arguments() {
        let owned = OwnedContext::new(3)
            .with_fluent(
                "at-pose",
                vec![Value::Symbol("box".into()), Value::Number(1.5)],
            )
            .with_fluent("handempty", vec![]);
        let ctx = owned.context();
        let fluents: Vec<_> = ctx.fluents().collect();
        assert_eq!(fluents.len(), 2);
        assert_eq!(fluents[0].predicate, "at-pose");
        assert_eq!(
            fluents[0].args().unwrap(),
            vec![Value::Symbol("box".into()), Value::Number(1.5)]
        );
        assert!(fluents[1].args().unwrap().is_empty());
    }

    #[test]
    fn an_empty_context_has_no_scene_and_no_robot() {
        let owned = OwnedContext::new(1);
        let ctx = owned.context();
        assert!(!ctx.has_scene());
        assert_eq!(ctx.robot_conf(), None);
        assert_eq!(ctx.objects().len(), 0);
        assert_eq!(ctx.target(), None);
    }
}
