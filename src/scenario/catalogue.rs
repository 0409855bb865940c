//! Grocery occluders for shelf and tabletop scenes, and the soup-can target.
//!
//! Each item has a plausible size range inside the protocol's bounds (4–8 cm wide, 8–15 cm
//! tall) and its own colour, so an image shows which object is which and a VLM prompt can
//! name them. Cylinders and the narrow side of boxes stay within the Panda hand's graspable
//! width ([`MAX_GRASP_WIDTH`]); only a box's wide side reaches 8 cm.

use rand::Rng;

use super::quantize::quantize_size;
use crate::geometry::{Colour, Shape};

/// Narrowest occluder side, metres (protocol).
pub const MIN_WIDTH: f64 = 0.04;
/// Widest occluder side, metres (protocol).
pub const MAX_WIDTH: f64 = 0.08;
/// Widest object the Panda hand closes on: 8 cm opening less 4 mm clearance per finger.
pub const MAX_GRASP_WIDTH: f64 = 0.072;
/// Lowest occluder, metres (protocol).
pub const MIN_HEIGHT: f64 = 0.08;
/// Tallest occluder, metres (protocol).
pub const MAX_HEIGHT: f64 = 0.15;

/// The target's name in shelf and tabletop scenes.
pub const SOUP_CAN_NAME: &str = "soup_can";
/// The target's label.
pub const SOUP_CAN_LABEL: &str = "soup can";
/// The soup can's diameter (6.6 cm, protocol).
pub const SOUP_CAN_DIAMETER: f64 = 0.066;
/// The soup can's height (10 cm, protocol).
pub const SOUP_CAN_HEIGHT: f64 = 0.10;
/// The soup can's colour (red, like no occluder).
pub const SOUP_CAN_COLOUR: [f32; 3] = [0.85, 0.15, 0.15];

/// Primitive an item is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ItemShape {
    /// An upright box: `width` along its local y, `depth` along local x.
    Box,
    /// An upright cylinder of diameter `width` (`depth` is unused).
    Cylinder,
}

/// One kind of grocery with its size ranges (metres, inclusive) and colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroceryItem {
    /// Object name in the scene.
    pub name: &'static str,
    /// Semantic label.
    pub label: &'static str,
    /// Primitive.
    pub shape: ItemShape,
    /// Box: wide side; cylinder: diameter.
    pub width: (f64, f64),
    /// Box: narrow side (unused for cylinders).
    pub depth: (f64, f64),
    /// Height.
    pub height: (f64, f64),
    /// Linear RGB colour.
    pub colour: [f32; 3],
}

impl GroceryItem {
    /// Draws a size within the item's ranges, rounded to millimetres.
    pub fn sample_shape(&self, rng: &mut impl Rng) -> Shape {
        let draw = |rng: &mut dyn rand::RngCore, (lo, hi): (f64, f64)| {
            quantize_size(if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            })
        };
        let width = draw(rng, self.width);
        let height = draw(rng, self.height);
        match self.shape {
            ItemShape::Box => {
                let depth = draw(rng, self.depth);
                Shape::cuboid(depth, width, height)
            }
            ItemShape::Cylinder => Shape::cylinder(width, height),
        }
    }

    /// The colour as a [`Colour`].
    pub fn colour(&self) -> Colour {
        let [r, g, b] = self.colour;
        Colour::new(r, g, b)
    }
}

const fn item(
    name: &'static str,
    label: &'static str,
    shape: ItemShape,
    width: (f64, f64),
    depth: (f64, f64),
    height: (f64, f64),
    colour: [f32; 3],
) -> GroceryItem {
    GroceryItem {
        name,
        label,
        shape,
        width,
        depth,
        height,
        colour,
    }
}

use ItemShape::{Box as B, Cylinder as C};

/// Every grocery the generator draws from (more than the 15 occluders a scene may hold, so
/// each scene picks distinct items).
pub const GROCERIES: [GroceryItem; 18] = [
    item(
        "cereal_box",
        "cereal box",
        B,
        (0.07, 0.08),
        (0.04, 0.055),
        (0.13, 0.15),
        [0.95, 0.75, 0.15],
    ),
    item(
        "cracker_box",
        "cracker box",
        B,
        (0.06, 0.08),
        (0.04, 0.05),
        (0.11, 0.14),
        [0.9, 0.45, 0.1],
    ),
    item(
        "tea_box",
        "tea box",
        B,
        (0.05, 0.07),
        (0.05, 0.07),
        (0.08, 0.11),
        [0.3, 0.6, 0.3],
    ),
    item(
        "pasta_box",
        "pasta box",
        B,
        (0.06, 0.08),
        (0.04, 0.06),
        (0.11, 0.14),
        [0.2, 0.35, 0.8],
    ),
    item(
        "juice_carton",
        "juice carton",
        B,
        (0.05, 0.07),
        (0.05, 0.07),
        (0.12, 0.15),
        [1.0, 0.65, 0.35],
    ),
    item(
        "milk_carton",
        "milk carton",
        B,
        (0.06, 0.07),
        (0.06, 0.07),
        (0.12, 0.15),
        [0.95, 0.95, 0.92],
    ),
    item(
        "rice_box",
        "rice box",
        B,
        (0.06, 0.08),
        (0.04, 0.05),
        (0.1, 0.13),
        [0.8, 0.75, 0.55],
    ),
    item(
        "sugar_box",
        "sugar box",
        B,
        (0.05, 0.07),
        (0.04, 0.05),
        (0.09, 0.12),
        [0.95, 0.65, 0.8],
    ),
    item(
        "biscuit_box",
        "biscuit box",
        B,
        (0.07, 0.08),
        (0.04, 0.06),
        (0.08, 0.1),
        [0.5, 0.3, 0.6],
    ),
    item(
        "tomato_can",
        "tomato can",
        C,
        (0.06, 0.07),
        (0.0, 0.0),
        (0.1, 0.12),
        [0.55, 0.8, 0.3],
    ),
    item(
        "water_bottle",
        "water bottle",
        C,
        (0.06, 0.07),
        (0.0, 0.0),
        (0.13, 0.15),
        [0.55, 0.75, 0.95],
    ),
    item(
        "spice_jar",
        "spice jar",
        C,
        (0.04, 0.05),
        (0.0, 0.0),
        (0.08, 0.1),
        [0.6, 0.35, 0.15],
    ),
    item(
        "coffee_can",
        "coffee can",
        C,
        (0.065, 0.072),
        (0.0, 0.0),
        (0.1, 0.13),
        [0.2, 0.15, 0.12],
    ),
    item(
        "mustard_bottle",
        "mustard bottle",
        C,
        (0.05, 0.06),
        (0.0, 0.0),
        (0.13, 0.15),
        [0.9, 0.95, 0.3],
    ),
    item(
        "peanut_butter_jar",
        "peanut butter jar",
        C,
        (0.065, 0.072),
        (0.0, 0.0),
        (0.09, 0.11),
        [0.7, 0.5, 0.35],
    ),
    item(
        "soda_can",
        "soda can",
        C,
        (0.065, 0.067),
        (0.0, 0.0),
        (0.115, 0.123),
        [0.7, 0.72, 0.78],
    ),
    item(
        "olive_oil_bottle",
        "olive oil bottle",
        C,
        (0.055, 0.065),
        (0.0, 0.0),
        (0.13, 0.15),
        [0.45, 0.5, 0.1],
    ),
    item(
        "chips_can",
        "chips can",
        C,
        (0.07, 0.072),
        (0.0, 0.0),
        (0.13, 0.15),
        [0.1, 0.55, 0.6],
    ),
];

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn distance(a: [f32; 3], b: [f32; 3]) -> f32 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f32>()
            .sqrt()
    }

    #[test]
    fn items_follow_the_protocol_and_are_graspable() {
        for item in GROCERIES {
            let (w0, w1) = item.width;
            assert!(
                MIN_WIDTH <= w0 && w0 <= w1 && w1 <= MAX_WIDTH,
                "{}",
                item.name
            );
            let (h0, h1) = item.height;
            assert!(
                MIN_HEIGHT <= h0 && h0 <= h1 && h1 <= MAX_HEIGHT,
                "{}",
                item.name
            );
            match item.shape {
                ItemShape::Cylinder => assert!(w1 <= MAX_GRASP_WIDTH, "{}", item.name),
                ItemShape::Box => {
                    let (d0, d1) = item.depth;
                    assert!(
                        MIN_WIDTH <= d0 && d0 <= d1 && d1 <= MAX_GRASP_WIDTH,
                        "{}",
                        item.name
                    );
                }
            }
        }
    }

    #[test]
    fn names_and_colours_are_distinct_and_none_looks_like_the_target() {
        for (i, a) in GROCERIES.iter().enumerate() {
            assert!(
                distance(a.colour, SOUP_CAN_COLOUR) > 0.3,
                "{} looks red",
                a.name
            );
            for b in &GROCERIES[i + 1..] {
                assert_ne!(a.name, b.name);
                assert!(
                    distance(a.colour, b.colour) > 0.12,
                    "{} vs {}",
                    a.name,
                    b.name
                );
            }
        }
    }

    #[test]
    fn sampled_sizes_lie_in_range() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for item in GROCERIES {
            for _ in 0..20 {
                let aabb = item.sample_shape(&mut rng).local_aabb();
                let size = aabb.half_extents() * 2.0;
                assert!(size.z >= item.height.0 - 1e-9 && size.z <= item.height.1 + 1e-9);
                let wide = size.x.max(size.y);
                assert!(wide >= item.width.0 - 1e-9 && wide <= item.width.1 + 1e-9);
            }
        }
    }
}
