//! Scenes, shapes, poses and collision.
//!
//! A [`Scene`] is read from a TOML scene file (`docs/scene-format.md`): static fixtures
//! (shelf, table) expanded into boxes, movable objects (primitives or convex meshes),
//! placement regions, the hidden target, camera defaults and the robot's base pose. Every
//! pose is a [`Pose`] (`nalgebra::Isometry3<f64>`); parry's glam types appear only in
//! [`convert`].

pub mod aabb;
pub mod camera;
pub mod collision;
pub mod colour;
pub mod convert;
pub mod error;
pub mod fixture;
pub mod keep_out;
pub mod mesh;
pub mod object;
pub mod object_set;
pub mod pose;
pub mod region;
pub mod scene;
pub mod scene_file;
pub mod shape;

pub use aabb::Aabb;
pub use camera::CameraSettings;
pub use colour::Colour;
pub use error::{MeshError, SceneError};
pub use fixture::{Fixture, FixtureKind, FixturePart, Shelf, SupportSurface, Table};
pub use keep_out::KeepOutBox;
pub use mesh::ConvexMesh;
pub use object::{ObjectId, SceneObject};
pub use object_set::{ObjectIter, ObjectSet};
pub use pose::Pose;
pub use region::PlacementRegion;
pub use scene::Scene;
pub use shape::Shape;
