//! Robot models (URDF), forward and inverse kinematics.
