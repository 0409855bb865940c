//! What an executor found in collision when it refused a motion.

use std::fmt;

use crate::geometry::ObjectId;

/// One collision at a configuration the executor was asked to pass through.
#[derive(Clone, Debug, PartialEq)]
pub enum Contact {
    /// A robot link's collision sphere penetrates a scene body.
    ArmScene {
        /// The link carrying the sphere.
        link: String,
        /// The scene body.
        object: ObjectId,
        /// Its name (fixture parts: `shelf/board0`).
        object_name: String,
        /// Penetration depth in metres (positive).
        depth: f64,
    },
    /// Two robot links overlap.
    SelfCollision {
        /// One link.
        link_a: String,
        /// The other link.
        link_b: String,
        /// Penetration depth in metres (positive).
        depth: f64,
    },
    /// The held object penetrates a scene body.
    HeldScene {
        /// The held object.
        held: ObjectId,
        /// The scene body it hits.
        object: ObjectId,
        /// The body's name.
        object_name: String,
        /// Penetration depth in metres (positive).
        depth: f64,
    },
    /// The held object overlaps the arm (a link other than the hand and fingers).
    HeldArm {
        /// The held object.
        held: ObjectId,
        /// The link it overlaps.
        link: String,
    },
}

impl fmt::Display for Contact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Contact::ArmScene {
                link,
                object_name,
                depth,
                ..
            } => write!(
                f,
                "link `{link}` hits `{object_name}` ({:.1} mm deep)",
                depth * 1e3
            ),
            Contact::SelfCollision {
                link_a,
                link_b,
                depth,
            } => write!(
                f,
                "link `{link_a}` hits link `{link_b}` ({:.1} mm deep)",
                depth * 1e3
            ),
            Contact::HeldScene {
                held,
                object_name,
                depth,
                ..
            } => write!(
                f,
                "held object {held} hits `{object_name}` ({:.1} mm deep)",
                depth * 1e3
            ),
            Contact::HeldArm { held, link } => {
                write!(f, "held object {held} hits link `{link}`")
            }
        }
    }
}

/// The contacts as one human-readable list (`a; b; …`), for error messages.
pub fn describe_contacts(contacts: &[Contact]) -> String {
    contacts
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}
