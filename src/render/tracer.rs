//! The scene tracer: a compact per-scene primitive list and its per-camera set-up.
//!
//! A [`PreparedScene`] is built once per scene hypothesis and reused for every viewpoint. For
//! each camera it is turned into a list of [`ObjectView`]s: every object's ray origin and
//! pixel-linear ray directions expressed in the object's own frame (so a pixel ray costs six
//! multiply-adds per object), its conservative screen rectangle and depth range. Objects are
//! culled against the image by their projected local bounding boxes and sorted front to back,
//! which lets the segmentation skip pixels already covered by something closer.
//!
//! Nearest-hit rule (shared by segmentation and target-pixel counting so they agree exactly):
//! a pixel shows the object with the smallest hit depth; on an exact tie the object that comes
//! first in the prepared order (scene order) wins.

use nalgebra::{Isometry3, Point3, Vector3};

use super::camera::Camera;
use super::error::RenderError;
use super::ray_primitive::{
    Plane, RayInterval, Vec3f, box_normal, capsule_normal, convex_normal, cylinder_normal, ray_box,
    ray_capsule, ray_convex, ray_cylinder, ray_sphere, sphere_normal,
};
use crate::geometry::{ObjectId, Pose, Scene, SceneObject, Shape};

/// Screen-space slack, in pixels, added around projected bounds: far larger than any `f32`
/// rounding of the kernels, so culling never removes a pixel the kernel would hit.
const RECT_MARGIN_PIXELS: f64 = 1.0;
/// Relative slack on depth bounds, for the same reason.
const DEPTH_MARGIN_RELATIVE: f64 = 1e-4;
/// Absolute slack on depth bounds in metres.
const DEPTH_MARGIN_ABSOLUTE: f64 = 1e-5;

/// A renderable primitive in its local frame, in single precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Primitive {
    /// Box `[-half, half]`.
    Box { half: Vec3f },
    /// Sphere at the origin.
    Sphere { radius: f32 },
    /// Cylinder along `z`.
    Cylinder { radius: f32, half_height: f32 },
    /// Capsule along `z`.
    Capsule { radius: f32, half_height: f32 },
    /// Convex polytope: `count` planes starting at `first` in the scene's plane pool.
    Convex { first: u32, count: u32 },
}

/// One object of a [`PreparedScene`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PreparedObject {
    pub(crate) id: ObjectId,
    /// Local frame to world, kept in `f64` so the per-camera set-up loses no precision.
    pub(crate) pose: Isometry3<f64>,
    /// Local bounding box, centre and half extents.
    pub(crate) bounds_center: Vector3<f64>,
    pub(crate) bounds_half: Vector3<f64>,
    pub(crate) primitive: Primitive,
    pub(crate) colour: [f32; 3],
}

/// Which objects of a scene a render includes.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RenderFilter {
    hide_target: bool,
    excluded: Vec<ObjectId>,
}

impl RenderFilter {
    /// Every object is rendered.
    pub fn all() -> Self {
        Self::default()
    }

    /// Leaves the scene's target out (e.g. the image shown to a VLM must not reveal it).
    pub fn hide_target(mut self, hide: bool) -> Self {
        self.hide_target = hide;
        self
    }

    /// Leaves one more object out.
    pub fn exclude(mut self, id: ObjectId) -> Self {
        if !self.excluded.contains(&id) {
            self.excluded.push(id);
        }
        self
    }

    /// Whether the target is left out.
    pub fn hides_target(&self) -> bool {
        self.hide_target
    }

    /// Objects left out explicitly.
    pub fn excluded(&self) -> &[ObjectId] {
        &self.excluded
    }

    fn keeps(&self, id: ObjectId, target: Option<ObjectId>) -> bool {
        !(self.excluded.contains(&id) || (self.hide_target && Some(id) == target))
    }
}

/// A scene flattened into the renderer's compact form; build once, render many viewpoints.
///
/// Holds about 150 bytes per object plus 16 bytes per convex-mesh face.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PreparedScene {
    pub(crate) objects: Vec<PreparedObject>,
    pub(crate) planes: Vec<Plane>,
    pub(crate) target: Option<ObjectId>,
}

impl PreparedScene {
    /// Every object of `scene`.
    pub fn new(scene: &Scene) -> Result<Self, RenderError> {
        Self::with_filter(scene, &RenderFilter::all())
    }

    /// The objects of `scene` that `filter` keeps. The scene's target is remembered even when
    /// it is hidden, so target-pixel counts of a target-less render are simply zero.
    pub fn with_filter(scene: &Scene, filter: &RenderFilter) -> Result<Self, RenderError> {
        let target = scene.target().map(SceneObject::id);
        let mut prepared = Self {
            objects: Vec::with_capacity(scene.objects().len()),
            planes: Vec::new(),
            target,
        };
        for object in scene.objects() {
            if filter.keeps(object.id(), target) {
                prepared.push(
                    object.id(),
                    object.name(),
                    object.pose(),
                    object.shape(),
                    object.colour().to_array(),
                )?;
            }
        }
        Ok(prepared)
    }

    /// An empty scene with a designated target id (objects are added with [`Self::push`]).
    pub fn empty(target: Option<ObjectId>) -> Self {
        Self {
            objects: Vec::new(),
            planes: Vec::new(),
            target,
        }
    }

    /// Appends one object; later objects lose exact depth ties against earlier ones.
    pub fn push(
        &mut self,
        id: ObjectId,
        name: &str,
        pose: &Pose,
        shape: &Shape,
        colour: [f32; 3],
    ) -> Result<(), RenderError> {
        let invalid = |reason: String| RenderError::InvalidShape {
            object: name.to_owned(),
            reason,
        };
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v as f32)
            } else {
                Err(invalid(format!(
                    "{what} must be positive and finite, got {v}"
                )))
            }
        };
        let non_negative = |what: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(v as f32)
            } else {
                Err(invalid(format!(
                    "{what} must be non-negative and finite, got {v}"
                )))
            }
        };
        let pose_finite = pose.translation.vector.iter().all(|c| c.is_finite())
            && pose.rotation.coords.iter().all(|c| c.is_finite());
        if !pose_finite {
            return Err(invalid("pose is not finite".into()));
        }
        let primitive = match shape {
            Shape::Box { half_extents } => Primitive::Box {
                half: Vec3f::new(
                    positive("half extent x", half_extents.x)?,
                    positive("half extent y", half_extents.y)?,
                    positive("half extent z", half_extents.z)?,
                ),
            },
            Shape::Sphere { radius } => Primitive::Sphere {
                radius: positive("radius", *radius)?,
            },
            Shape::Cylinder {
                radius,
                half_height,
            } => Primitive::Cylinder {
                radius: positive("radius", *radius)?,
                half_height: positive("half height", *half_height)?,
            },
            Shape::Capsule {
                radius,
                half_height,
            } => Primitive::Capsule {
                radius: positive("radius", *radius)?,
                half_height: non_negative("half height", *half_height)?,
            },
            Shape::ConvexMesh(mesh) => {
                let first = self.planes.len();
                let planes = super::ray_primitive::ConvexPlanes::new(mesh.planes().iter().map(
                    |(normal, offset)| Plane {
                        normal: normal.cast::<f32>(),
                        offset: *offset as f32,
                    },
                ));
                if planes.planes().len() < 4 {
                    return Err(invalid("convex mesh has fewer than 4 faces".into()));
                }
                self.planes.extend_from_slice(planes.planes());
                Primitive::Convex {
                    first: first as u32,
                    count: planes.planes().len() as u32,
                }
            }
        };
        let local = shape.local_aabb();
        self.objects.push(PreparedObject {
            id,
            pose: *pose,
            bounds_center: local.center().coords,
            bounds_half: local.half_extents(),
            primitive,
            colour,
        });
        Ok(())
    }

    /// Number of objects that are rendered.
    pub fn len(&self) -> usize {
        self.objects.len()
    }

    /// Whether nothing is rendered.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// The target's id (also when the target itself is not rendered).
    pub fn target(&self) -> Option<ObjectId> {
        self.target
    }

    /// Whether the object is rendered.
    pub fn contains(&self, id: ObjectId) -> bool {
        self.slot_of(id).is_some()
    }

    /// The same scene without one object (e.g. the imagined scene without the target).
    pub fn without(&self, id: ObjectId) -> Self {
        let mut copy = self.clone();
        copy.objects.retain(|o| o.id != id);
        copy
    }

    /// The display colour of a rendered object.
    pub fn colour(&self, id: ObjectId) -> Option<[f32; 3]> {
        self.slot_of(id)
            .and_then(|slot| self.objects.get(slot))
            .map(|o| o.colour)
    }

    /// Outward unit world normal of object `id`'s surface at the world point `point`
    /// (the point is assumed to lie on the surface, e.g. a segmentation hit).
    pub fn surface_normal(&self, id: ObjectId, point: &Point3<f64>) -> Option<Vector3<f64>> {
        let object = self.objects.get(self.slot_of(id)?)?;
        let p = object
            .pose
            .inverse_transform_point(point)
            .coords
            .cast::<f32>();
        let local = match object.primitive {
            Primitive::Box { half } => box_normal(&p, &half),
            Primitive::Sphere { .. } => sphere_normal(&p),
            Primitive::Cylinder {
                radius,
                half_height,
            } => cylinder_normal(&p, radius, half_height),
            Primitive::Capsule { half_height, .. } => capsule_normal(&p, half_height),
            Primitive::Convex { first, count } => convex_normal(&p, self.planes_of(first, count)),
        };
        Some(object.pose.rotation * local.cast::<f64>())
    }

    pub(crate) fn slot_of(&self, id: ObjectId) -> Option<usize> {
        self.objects.iter().position(|o| o.id == id)
    }

    #[inline]
    pub(crate) fn planes_of(&self, first: u32, count: u32) -> &[Plane] {
        let start = first as usize;
        self.planes
            .get(start..start + count as usize)
            .unwrap_or(&[])
    }

    /// Per-camera set-up of every object that can appear in the image, front to back.
    pub(crate) fn view(&self, camera: &Camera) -> CameraView<'_> {
        let objects: Vec<ObjectView> = self
            .objects
            .iter()
            .enumerate()
            .filter_map(|(slot, object)| ObjectView::new(slot as u32, object, camera))
            .collect();
        self.front_to_back(camera, objects)
    }

    /// The view of `objects` (set up for `camera`), sorted front to back.
    fn front_to_back<'s>(
        &'s self,
        camera: &Camera,
        mut objects: Vec<ObjectView>,
    ) -> CameraView<'s> {
        objects.sort_by(|a, b| a.z_min.total_cmp(&b.z_min).then(a.slot.cmp(&b.slot)));
        CameraView {
            scene: self,
            width: camera.width(),
            near: camera.near() as f32,
            far: camera.far() as f32,
            objects,
        }
    }
}

impl PreparedScene {
    /// The view of object `slot` and of the objects that may hide part of it from `camera`
    /// (none when `slot` is not seen): what [`PreparedScene::view`] would hold for them, in
    /// the same order, without setting up the objects that provably cannot.
    ///
    /// An object is set aside when its bounding ball lies wholly in front of the near plane
    /// and either beyond the target's depth range or outside the pyramid through the target's
    /// pixel rectangle (grown by a pixel beyond the rectangle rounding, so a rectangle the
    /// full set-up would give it could not overlap the target's). Counting one object's
    /// pixels then costs a ball test for most of the scene instead of eight projected
    /// corners each.
    pub(crate) fn view_around(&self, camera: &Camera, slot: usize) -> Option<CameraView<'_>> {
        let target = self
            .objects
            .get(slot)
            .and_then(|o| ObjectView::new(slot as u32, o, camera))?;
        let camera_from_world = camera.pose().inverse();
        let f = camera.focal_length_pixels();
        let (cx, cy) = camera.principal_point();
        let grow = 0.5 + RECT_MARGIN_PIXELS + 1.0;
        // Each edge as the plane through the optical centre, `x = k·z` (or `y = k·z`).
        let slope = |edge: f64, centre: f64| (edge - centre) / f;
        let left = slope(f64::from(target.rect.u0) - grow, cx);
        let right = slope(f64::from(target.rect.u1) + grow, cx);
        let top = slope(f64::from(target.rect.v0) - grow, cy);
        let bottom = slope(f64::from(target.rect.v1) + grow, cy);
        let outside = |lateral: f64, z: f64, k: f64| (lateral - k * z) / (1.0 + k * k).sqrt();
        let near = camera.near();
        let far_beyond = f64::from(target.z_max) + 1e-3;
        let mut objects = vec![target];
        for (i, object) in self.objects.iter().enumerate() {
            if i == slot {
                continue;
            }
            let c = camera_from_world * (object.pose * Point3::from(object.bounds_center));
            let r = object.bounds_half.norm();
            let z_front = c.z - r;
            if z_front > near {
                let behind =
                    z_front * (1.0 - DEPTH_MARGIN_RELATIVE) - DEPTH_MARGIN_ABSOLUTE > far_beyond;
                let aside = outside(c.x, c.z, left) < -r
                    || outside(c.x, c.z, right) > r
                    || outside(c.y, c.z, top) < -r
                    || outside(c.y, c.z, bottom) > r;
                if behind || aside {
                    continue;
                }
            }
            if let Some(view) = ObjectView::new(i as u32, object, camera) {
                objects.push(view);
            }
        }
        Some(self.front_to_back(camera, objects))
    }
}

/// Half-open pixel rectangle `[u0, u1) × [v0, v1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PixelRect {
    pub(crate) u0: u32,
    pub(crate) u1: u32,
    pub(crate) v0: u32,
    pub(crate) v1: u32,
}

impl PixelRect {
    #[inline]
    pub(crate) fn contains(&self, u: u32, v: u32) -> bool {
        u >= self.u0 && u < self.u1 && v >= self.v0 && v < self.v1
    }

    pub(crate) fn overlaps(&self, other: &PixelRect) -> bool {
        self.u0 < other.u1 && other.u0 < self.u1 && self.v0 < other.v1 && other.v0 < self.v1
    }
}

/// One object as seen by one camera.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ObjectView {
    /// Index in the prepared scene (the tie-break order).
    pub(crate) slot: u32,
    pub(crate) primitive: Primitive,
    /// Camera centre in the object's frame.
    pub(crate) origin: Vec3f,
    /// Ray direction of pixel (0, 0) and its change per column and per row, object frame.
    pub(crate) d00: Vec3f,
    pub(crate) du: Vec3f,
    pub(crate) dv: Vec3f,
    /// Pixels whose centre ray may hit the object.
    pub(crate) rect: PixelRect,
    /// Conservative z-depth range of the object.
    pub(crate) z_min: f32,
    pub(crate) z_max: f32,
}

impl ObjectView {
    fn new(slot: u32, object: &PreparedObject, camera: &Camera) -> Option<Self> {
        let (width, height) = (camera.width(), camera.height());
        let camera_from_local = camera.pose().inverse() * object.pose;
        let near = camera.near();
        let mut z_min = f64::INFINITY;
        let mut z_max = f64::NEG_INFINITY;
        let mut x_range = (f64::INFINITY, f64::NEG_INFINITY);
        let mut y_range = (f64::INFINITY, f64::NEG_INFINITY);
        let mut crosses_near = false;
        let f = camera.focal_length_pixels();
        let (cx, cy) = camera.principal_point();
        // The corners as the centre plus signed, rotated half extents: one rotation matrix
        // instead of a quaternion rotation per corner.
        let rotation = camera_from_local.rotation.to_rotation_matrix().into_inner();
        let centre = camera_from_local * Point3::from(object.bounds_center);
        let axes = [
            rotation.column(0) * object.bounds_half.x,
            rotation.column(1) * object.bounds_half.y,
            rotation.column(2) * object.bounds_half.z,
        ];
        for corner in 0..8u8 {
            let sign = |bit: u8| if corner & bit == 0 { -1.0 } else { 1.0 };
            let p = centre + axes[0] * sign(1) + axes[1] * sign(2) + axes[2] * sign(4);
            z_min = z_min.min(p.z);
            z_max = z_max.max(p.z);
            if p.z <= near.max(f64::MIN_POSITIVE) {
                crosses_near = true;
                continue;
            }
            let (x, y) = (f * p.x / p.z + cx, f * p.y / p.z + cy);
            x_range = (x_range.0.min(x), x_range.1.max(x));
            y_range = (y_range.0.min(y), y_range.1.max(y));
        }
        // Entirely behind the near plane or beyond the far plane: invisible.
        if z_max < near || z_min > camera.far() {
            return None;
        }
        let rect = if crosses_near {
            PixelRect {
                u0: 0,
                u1: width,
                v0: 0,
                v1: height,
            }
        } else {
            // Pixel u's ray goes through x = u + 0.5, so it can hit when u ∈ [x_min − 0.5,
            // x_max − 0.5]; widened by the margin and clamped to the image.
            let clamp = |value: f64, limit: u32| value.clamp(0.0, f64::from(limit)) as u32;
            let rect = PixelRect {
                u0: clamp((x_range.0 - 0.5 - RECT_MARGIN_PIXELS).floor(), width),
                u1: clamp((x_range.1 - 0.5 + RECT_MARGIN_PIXELS).floor() + 1.0, width),
                v0: clamp((y_range.0 - 0.5 - RECT_MARGIN_PIXELS).floor(), height),
                v1: clamp((y_range.1 - 0.5 + RECT_MARGIN_PIXELS).floor() + 1.0, height),
            };
            if rect.u0 >= rect.u1 || rect.v0 >= rect.v1 {
                return None;
            }
            rect
        };
        let local_from_camera = camera_from_local.rotation.inverse();
        let origin = object
            .pose
            .inverse_transform_point(&camera.eye())
            .coords
            .cast::<f32>();
        let d00 = local_from_camera * camera.optical_ray_direction(0.0, 0.0);
        let du = local_from_camera * Vector3::new(1.0 / f, 0.0, 0.0);
        let dv = local_from_camera * Vector3::new(0.0, 1.0 / f, 0.0);
        let widen = |z: f64| z.abs() * DEPTH_MARGIN_RELATIVE + DEPTH_MARGIN_ABSOLUTE;
        Some(Self {
            slot,
            primitive: object.primitive,
            origin,
            d00: d00.cast::<f32>(),
            du: du.cast::<f32>(),
            dv: dv.cast::<f32>(),
            rect,
            z_min: (z_min.max(near) - widen(z_min)) as f32,
            z_max: (z_max + widen(z_max)) as f32,
        })
    }

    /// Object-frame direction of pixel `(u, v)`'s ray. Segmentation and target counting must
    /// both use this one expression so their `f32` results are bit-identical.
    #[inline(always)]
    pub(crate) fn direction(&self, u: u32, v: u32) -> Vec3f {
        self.d00 + self.du * u as f32 + self.dv * v as f32
    }
}

/// A prepared scene set up for one camera.
#[derive(Debug, Clone)]
pub(crate) struct CameraView<'s> {
    pub(crate) scene: &'s PreparedScene,
    pub(crate) width: u32,
    pub(crate) near: f32,
    pub(crate) far: f32,
    /// Visible candidates sorted by `z_min`.
    pub(crate) objects: Vec<ObjectView>,
}

impl CameraView<'_> {
    /// The visible hit depth of `view` along pixel `(u, v)` (infinite on a miss or when
    /// clipped by the far plane).
    #[inline(always)]
    pub(crate) fn hit_depth(&self, view: &ObjectView, u: u32, v: u32) -> f32 {
        let d = view.direction(u, v);
        let interval = intersect(&view.primitive, self.scene, &view.origin, &d);
        self.clip(interval)
    }

    /// Applies the near and far planes to an interval.
    #[inline(always)]
    pub(crate) fn clip(&self, interval: RayInterval) -> f32 {
        let t = interval.first_hit(self.near);
        if t <= self.far { t } else { f32::INFINITY }
    }
}

/// Dispatches to the primitive's kernel.
#[inline(always)]
pub(crate) fn intersect(
    primitive: &Primitive,
    scene: &PreparedScene,
    o: &Vec3f,
    d: &Vec3f,
) -> RayInterval {
    match *primitive {
        Primitive::Box { half } => ray_box(o, d, &half),
        Primitive::Sphere { radius } => ray_sphere(o, d, radius),
        Primitive::Cylinder {
            radius,
            half_height,
        } => ray_cylinder(o, d, radius, half_height),
        Primitive::Capsule {
            radius,
            half_height,
        } => ray_capsule(o, d, radius, half_height),
        Primitive::Convex { first, count } => ray_convex(o, d, scene.planes_of(first, count)),
    }
}

/// Whether hit `(t, slot)` beats the current `(best_t, best_slot)` under the nearest-hit rule.
#[inline(always)]
pub(crate) fn closer(t: f32, slot: u32, best_t: f32, best_slot: u32) -> bool {
    t < best_t || (t == best_t && t.is_finite() && slot < best_slot)
}
