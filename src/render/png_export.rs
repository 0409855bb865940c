//! Images for people: segmentation in distinct colours, Lambert-shaded views, PNG files.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use nalgebra::Vector3;

use super::camera::Camera;
use super::error::RenderError;
use super::segmentation::Segmentation;
use super::tracer::PreparedScene;
use crate::geometry::ObjectId;

/// An 8-bit RGB image, row-major from the top-left pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl RgbImage {
    /// An image filled with one colour.
    pub fn filled(width: u32, height: u32, rgb: [u8; 3]) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            data: rgb.iter().copied().cycle().take(3 * n).collect(),
        }
    }

    /// Wraps raw RGB bytes; fails when their length does not match the size.
    pub fn from_raw(width: u32, height: u32, data: Vec<u8>) -> Result<Self, RenderError> {
        let expected = 3 * width as usize * height as usize;
        if data.len() != expected {
            return Err(RenderError::ImageBufferSize {
                width,
                height,
                expected,
                actual: data.len(),
            });
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The colour of pixel `(u, v)`; `None` outside the image.
    pub fn pixel(&self, u: u32, v: u32) -> Option<[u8; 3]> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let i = 3 * (v as usize * self.width as usize + u as usize);
        match self.data.get(i..i + 3) {
            Some(&[r, g, b]) => Some([r, g, b]),
            _ => None,
        }
    }

    /// The raw bytes, `3 × width × height`.
    pub fn as_bytes(&self) -> &[u8] {
        &self.data
    }

    fn set(&mut self, index: usize, rgb: [u8; 3]) {
        if let Some(px) = self.data.get_mut(3 * index..3 * index + 3) {
            px.copy_from_slice(&rgb);
        }
    }

    /// Writes the image as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        let file = File::create(path).map_err(|source| RenderError::CreateImage {
            path: path.to_path_buf(),
            source,
        })?;
        let wrap = |source| RenderError::WriteImage {
            path: path.to_path_buf(),
            source,
        };
        let mut encoder = png::Encoder::new(BufWriter::new(file), self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(wrap)?;
        writer.write_image_data(&self.data).map_err(wrap)?;
        writer.finish().map_err(wrap)
    }
}

/// Background colour of segmentation images.
pub const SEGMENTATION_BACKGROUND: [u8; 3] = [0, 0, 0];
/// Background colour of shaded images (a light grey, so dark objects stand out).
pub const SHADED_BACKGROUND: [u8; 3] = [236, 238, 242];

/// A saturated colour for an object id, far in hue from the ids next to it (golden-angle hue
/// steps), never black so it cannot be confused with the background.
pub fn label_colour(id: ObjectId) -> [u8; 3] {
    const GOLDEN: f64 = 0.618_033_988_749_895;
    let index = id.index() as f64;
    let hue = (0.13 + index * GOLDEN).fract();
    // Alternate value and saturation too, so that ids whose hues come close stay apart.
    let value = [0.95, 0.75, 0.55][id.index() % 3];
    let saturation = [0.85, 0.6][(id.index() / 3) % 2];
    hsv_to_rgb(hue, saturation, value)
}

fn hsv_to_rgb(hue: f64, saturation: f64, value: f64) -> [u8; 3] {
    let h = hue * 6.0;
    let sector = h.floor();
    let f = h - sector;
    let p = value * (1.0 - saturation);
    let q = value * (1.0 - saturation * f);
    let t = value * (1.0 - saturation * (1.0 - f));
    let (r, g, b) = match sector as i64 % 6 {
        0 => (value, t, p),
        1 => (q, value, p),
        2 => (p, value, t),
        3 => (p, q, value),
        4 => (t, p, value),
        _ => (value, p, q),
    };
    let q8 = |c: f64| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
    [q8(r), q8(g), q8(b)]
}

/// The segmentation with each object in its [`label_colour`] and background black.
pub fn segmentation_image(segmentation: &Segmentation) -> RgbImage {
    let mut image = RgbImage::filled(
        segmentation.width(),
        segmentation.height(),
        SEGMENTATION_BACKGROUND,
    );
    for (i, label) in segmentation.labels().enumerate() {
        if let Some(id) = label {
            image.set(i, label_colour(id));
        }
    }
    image
}

/// A Lambert-shaded view: each object's colour lit by a light just above and left of the
/// camera, plus ambient light, from the surface normals of the segmentation's hits.
///
/// `segmentation` must be `scene.segment(camera)`.
pub fn shaded_image(
    scene: &PreparedScene,
    camera: &Camera,
    segmentation: &Segmentation,
) -> RgbImage {
    const AMBIENT: f64 = 0.35;
    const DIFFUSE: f64 = 0.65;
    let mut image = RgbImage::filled(
        segmentation.width(),
        segmentation.height(),
        SHADED_BACKGROUND,
    );
    // Light direction (towards the light) in the optical frame: back towards the camera,
    // up (-y) and to the left (-x).
    let light = camera.pose().rotation * Vector3::new(-0.35, -0.6, -1.0).normalize();
    let width = segmentation.width();
    for (i, label) in segmentation.labels().enumerate() {
        let (u, v) = ((i % width as usize) as u32, (i / width as usize) as u32);
        let (Some(id), Some(depth)) = (label, segmentation.depth(u, v)) else {
            continue;
        };
        let (eye, direction) = camera.pixel_ray(u, v);
        let point = eye + direction * f64::from(depth);
        let Some(mut normal) = scene.surface_normal(id, &point) else {
            continue;
        };
        // Seen from inside (camera within a solid): light the face turned towards us.
        if normal.dot(&direction) > 0.0 {
            normal = -normal;
        }
        let intensity = AMBIENT + DIFFUSE * normal.dot(&light).max(0.0);
        let colour = scene.colour(id).unwrap_or([0.6, 0.6, 0.6]);
        let q8 = |c: f32| ((f64::from(c) * intensity).clamp(0.0, 1.0) * 255.0).round() as u8;
        image.set(i, [q8(colour[0]), q8(colour[1]), q8(colour[2])]);
    }
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_colours_are_distinct_and_never_background() {
        let colours: Vec<[u8; 3]> = (0..32).map(|i| label_colour(ObjectId(i))).collect();
        for (i, a) in colours.iter().enumerate() {
            assert_ne!(*a, SEGMENTATION_BACKGROUND);
            for b in &colours[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }

    #[test]
    fn raw_buffer_size_is_checked() {
        assert!(RgbImage::from_raw(2, 2, vec![0; 11]).is_err());
        let image = RgbImage::from_raw(2, 1, vec![1, 2, 3, 4, 5, 6]).unwrap();
        assert_eq!(image.pixel(1, 0), Some([4, 5, 6]));
        assert_eq!(image.pixel(2, 0), None);
    }
}
