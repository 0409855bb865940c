//! Segmentation rendering: the object id and z-depth of every pixel.

use super::camera::Camera;
use super::ray_primitive::{
    RayInterval, ray_box, ray_capsule, ray_convex, ray_cylinder, ray_sphere,
};
use super::tracer::{CameraView, ObjectView, PreparedScene, Primitive, closer};
use crate::geometry::ObjectId;

/// Raw label of background pixels.
const BACKGROUND: u32 = u32::MAX;

/// Per-pixel object ids and z-depths of one rendered view, row-major from the top-left pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    width: u32,
    height: u32,
    /// Object ids as raw indices, `BACKGROUND` where no object is hit.
    labels: Vec<u32>,
    /// Z-depth in metres (`f32::INFINITY` for background).
    depth: Vec<f32>,
}

impl Segmentation {
    /// An all-background image.
    pub fn background(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            labels: vec![BACKGROUND; n],
            depth: vec![f32::INFINITY; n],
        }
    }

    /// Wraps per-pixel labels and z-depths (`f32::INFINITY` where nothing was seen), e.g. a
    /// robot's segmentation; `None` unless both have `width × height` entries.
    pub fn from_parts(
        width: u32,
        height: u32,
        labels: &[Option<ObjectId>],
        depth: Vec<f32>,
    ) -> Option<Self> {
        let n = width as usize * height as usize;
        (labels.len() == n && depth.len() == n).then(|| Self {
            width,
            height,
            labels: labels
                .iter()
                .map(|l| l.map_or(BACKGROUND, encode))
                .collect(),
            depth,
        })
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The object seen through pixel `(u, v)` (column, row); `None` for background or a
    /// pixel outside the image.
    pub fn label(&self, u: u32, v: u32) -> Option<ObjectId> {
        self.index(u, v)
            .and_then(|i| self.labels.get(i))
            .and_then(|&raw| decode(raw))
    }

    /// The z-depth (metres along the optical axis) at pixel `(u, v)`; `None` for background
    /// or a pixel outside the image.
    pub fn depth(&self, u: u32, v: u32) -> Option<f32> {
        self.index(u, v)
            .and_then(|i| self.depth.get(i))
            .copied()
            .filter(|d| d.is_finite())
    }

    /// Every pixel's object, row-major.
    pub fn labels(&self) -> impl ExactSizeIterator<Item = Option<ObjectId>> + '_ {
        self.labels.iter().map(|&raw| decode(raw))
    }

    /// Every pixel's z-depth, row-major (`f32::INFINITY` for background).
    pub fn depths(&self) -> &[f32] {
        &self.depth
    }

    /// Number of pixels showing `id`.
    pub fn count(&self, id: ObjectId) -> usize {
        let raw = encode(id);
        self.labels.iter().filter(|&&l| l == raw).count()
    }

    /// Number of pixels showing any object.
    pub fn foreground_count(&self) -> usize {
        self.labels.iter().filter(|&&l| l != BACKGROUND).count()
    }

    /// Distinct objects visible in the image, in id order.
    pub fn visible_objects(&self) -> Vec<ObjectId> {
        let mut raw: Vec<u32> = self
            .labels
            .iter()
            .copied()
            .filter(|&l| l != BACKGROUND)
            .collect();
        raw.sort_unstable();
        raw.dedup();
        raw.into_iter().filter_map(decode).collect()
    }

    fn index(&self, u: u32, v: u32) -> Option<usize> {
        (u < self.width && v < self.height).then(|| v as usize * self.width as usize + u as usize)
    }
}

fn encode(id: ObjectId) -> u32 {
    id.index() as u32
}

fn decode(raw: u32) -> Option<ObjectId> {
    (raw != BACKGROUND).then_some(ObjectId(raw))
}

impl PreparedScene {
    /// Renders the segmentation and depth image seen by `camera`.
    pub fn segment(&self, camera: &Camera) -> Segmentation {
        let mut image = Segmentation::background(camera.width(), camera.height());
        self.segment_into(camera, &mut image);
        image
    }

    /// Renders into an existing image, reusing its buffers (resized to the camera).
    pub fn segment_into(&self, camera: &Camera, image: &mut Segmentation) {
        let n = camera.pixel_count();
        image.width = camera.width();
        image.height = camera.height();
        image.labels.clear();
        image.labels.resize(n, BACKGROUND);
        image.depth.clear();
        image.depth.resize(n, f32::INFINITY);
        // Slots are written while rendering and translated to ids once at the end.
        let view = self.view(camera);
        for object in &view.objects {
            let o = object.origin;
            match object.primitive {
                Primitive::Box { half } => {
                    fill(&view, object, image, |d| ray_box(&o, d, &half));
                }
                Primitive::Sphere { radius } => {
                    fill(&view, object, image, |d| ray_sphere(&o, d, radius));
                }
                Primitive::Cylinder {
                    radius,
                    half_height,
                } => fill(&view, object, image, |d| {
                    ray_cylinder(&o, d, radius, half_height)
                }),
                Primitive::Capsule {
                    radius,
                    half_height,
                } => fill(&view, object, image, |d| {
                    ray_capsule(&o, d, radius, half_height)
                }),
                Primitive::Convex { first, count } => {
                    let planes = self.planes_of(first, count);
                    fill(&view, object, image, |d| ray_convex(&o, d, planes));
                }
            }
        }
        for label in &mut image.labels {
            if let Some(object) = self.objects.get(*label as usize) {
                *label = encode(object.id);
            }
        }
    }
}

/// Z-buffers one object over its screen rectangle. `kernel` maps an object-frame ray
/// direction to the interval inside the object; it is a closure so each primitive gets its
/// own monomorphised, branch-light loop.
#[inline(always)]
fn fill<K: Fn(&super::ray_primitive::Vec3f) -> RayInterval>(
    view: &CameraView<'_>,
    object: &ObjectView,
    image: &mut Segmentation,
    kernel: K,
) {
    let width = view.width as usize;
    let rect = object.rect;
    for v in rect.v0..rect.v1 {
        let row = v as usize * width;
        let (Some(depths), Some(labels)) = (
            image
                .depth
                .get_mut(row + rect.u0 as usize..row + rect.u1 as usize),
            image
                .labels
                .get_mut(row + rect.u0 as usize..row + rect.u1 as usize),
        ) else {
            continue;
        };
        for ((u, depth), label) in (rect.u0..rect.u1).zip(depths).zip(labels) {
            // Everything the object could show lies at or beyond z_min.
            if *depth < object.z_min {
                continue;
            }
            let t = view.clip(kernel(&object.direction(u, v)));
            if closer(t, object.slot, *depth, *label) {
                *depth = t;
                *label = object.slot;
            }
        }
    }
}
