//! Scenes, shapes, poses and collision.
