//! Cameras and ray-cast segmentation/depth rendering.
