//! Collision checking of a sphere-model robot against a scene.
//!
//! - [`CollisionWorld`]: the scene's bodies, built once (`Send + Sync`), with boolean
//!   checks, contact lists and batched signed distances with gradients.
//! - [`SelfCollisionPairs`]: sphere-vs-sphere self-collision with a link-pair ignore list.
//! - [`AttachedObject`]: a held shape moving with a link.
//! - [`RobotCollisionChecker`]: all of the above for one configuration of a `RobotModel`.
//!
//! Sphere-vs-body distances are closed form in `f64` (box, cylinder, sphere, capsule; convex
//! meshes by face planes inside and parry's projection outside); shape-vs-shape tests for held
//! objects go through parry.

pub mod attached;
pub mod box_core;
pub mod point_distance;
pub mod robot_checker;
pub mod self_collision;
pub mod sphere;
pub mod world;

pub use attached::AttachedObject;
pub use point_distance::signed_distance_local;
pub use robot_checker::{CollisionReport, RobotCollisionChecker};
pub use self_collision::{SelfCollisionPairs, SelfContact};
pub use sphere::{WorldSphere, robot_spheres_at, spheres_in_world};
pub use world::{BroadPhase, CollisionWorld, SphereContact, SphereDistance, SphereGroup};
