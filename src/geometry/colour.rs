//! Object colours.

use serde::{Deserialize, Serialize};

/// A linear RGB colour, each channel in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Colour {
    /// Red channel.
    pub r: f32,
    /// Green channel.
    pub g: f32,
    /// Blue channel.
    pub b: f32,
}

impl Colour {
    /// A colour from channels in `[0, 1]` (clamped, so user data cannot produce out-of-range values).
    pub fn new(r: f32, g: f32, b: f32) -> Self {
        let c = |v: f32| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
        Self {
            r: c(r),
            g: c(g),
            b: c(b),
        }
    }

    /// Neutral grey used when a scene file gives no colour.
    pub const GREY: Colour = Colour {
        r: 0.6,
        g: 0.6,
        b: 0.6,
    };

    /// Wood-like brown used for fixtures by default.
    pub const WOOD: Colour = Colour {
        r: 0.55,
        g: 0.4,
        b: 0.25,
    };

    /// The channels as 8-bit values.
    pub fn to_rgb8(&self) -> [u8; 3] {
        let q = |v: f32| (v * 255.0).round() as u8;
        [q(self.r), q(self.g), q(self.b)]
    }

    /// The channels as an array.
    pub fn to_array(&self) -> [f32; 3] {
        [self.r, self.g, self.b]
    }
}

impl Default for Colour {
    fn default() -> Self {
        Self::GREY
    }
}
