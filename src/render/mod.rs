//! Rendering: EGL offscreen cameras (RGB, depth, segmentation) over a compiled world and render
//! jobs (behind the `mujoco` feature); top-down maps of houses with the bitmap font they use,
//! and frame encodings (pure Rust, always built).

#[cfg(feature = "mujoco")]
pub mod camera;
#[cfg(feature = "mujoco")]
pub mod cull;
#[cfg(feature = "mujoco")]
pub mod film;
pub mod font;
pub mod frames;
#[cfg(feature = "mujoco")]
pub mod job;
pub(crate) mod raster;
pub mod topdown;

pub use topdown::{render_topdown, MapFrame, TopDownColours, TopDownStyle, Trajectory};
