//! Rendering: EGL offscreen cameras (RGB, depth, segmentation) over a compiled world.

#[cfg(feature = "mujoco")]
pub mod camera;
