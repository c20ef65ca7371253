//! Rendering: EGL offscreen cameras (RGB, depth, segmentation) over a compiled world, render
//! jobs, and frame encodings.

#[cfg(feature = "mujoco")]
pub mod camera;
pub mod frames;
#[cfg(feature = "mujoco")]
pub mod job;
