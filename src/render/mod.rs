//! Rendering: top-down maps of houses (pure Rust, always built), the bitmap font they use, and
//! the atomic PNG writer every image goes through. Egocentric cameras (EGL, behind the `mujoco`
//! feature) will live here too.

pub mod font;
pub mod png_out;
mod raster;
pub mod topdown;

pub use png_out::{save_png_atomic, RenderIoError};
pub use topdown::{render_topdown, MapFrame, TopDownColours, TopDownStyle, Trajectory};
