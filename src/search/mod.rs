//! Top-K skeleton search over a [`crate::task::GroundTask`].
