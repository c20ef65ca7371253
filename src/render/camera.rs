//! Headless EGL rendering of a compiled MuJoCo world: RGB, depth and per-geom segmentation from
//! the robot's camera or a free camera, at any resolution.
//!
//! One [`Renderer`] owns one EGL context (a pbuffer surface on the first EGL device that opens
//! one: Mesa's llvmpipe on a CPU machine, the NVIDIA driver on a GPU) plus MuJoCo's `mjvScene`
//! (abstract scene, `mjv_`) and `mjrContext` (OpenGL resources, `mjr_`). A context belongs to
//! the thread that made it; a vectorised env makes one per worker thread.
//!
//! Frames are flat row-major buffers, top row first: RGB `(h × w × 3) u8`, depth `(h × w) f32`
//! in metres along the optical axis, segmentation `(h × w) i32` geom ids (−1 = background).

use super::cull::{cull, RoomCulling};
use glutin::api::egl::{
    context::PossiblyCurrentContext, device::Device, display::Display, surface::Surface,
};
use glutin::config::{ConfigSurfaceTypes, ConfigTemplateBuilder};
use glutin::context::{ContextApi, ContextAttributesBuilder, GlProfile, Version};
use glutin::prelude::{GlDisplay, NotCurrentGlContext, PossiblyCurrentGlContext};
use glutin::surface::{PbufferSurface, SurfaceAttributesBuilder};
use mujoco_rs::mujoco_c::{mjtCatBit, mjtRndFlag, mjtVisFlag};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use std::num::NonZero;

/// Debian packages that provide EGL on a CPU machine.
pub const EGL_PACKAGES: &str = "libegl1 libegl-mesa0 libgl1-mesa-dri";

/// The environment variable that tells Mesa's llvmpipe (the CPU OpenGL driver) how many
/// rasteriser threads to start.
pub const RASTERISER_THREADS_VAR: &str = "LP_NUM_THREADS";

/// What [`RASTERISER_THREADS_VAR`] is to be set to, given its value now: `0` where it is unset,
/// nothing where someone set it.
fn rasteriser_threads_default(now: Option<&std::ffi::OsStr>) -> Option<&'static str> {
    now.is_none().then_some("0")
}

/// Makes llvmpipe rasterise each frame on the thread that renders it, unless
/// [`RASTERISER_THREADS_VAR`] is already set.
///
/// By default llvmpipe starts one rasteriser thread per core, shared by every context of the
/// process: each frame is handed to those threads and waited for. At the benchmark's frame
/// sizes the hand-off costs more than the rasterising. With the variable at `0`, 64 × 64 RGB
/// frames rendered about twice as fast, and 16-env training 1.1× faster, with the same pixels
/// (`results/throughput-vs-a2a13d4.md#rasterising-on-the-rendering-thread`). NVIDIA's EGL
/// driver ignores the variable.
///
/// It sets a variable of the process environment, which Mesa reads when the first context
/// opens, so call it before any other thread starts: the binary does, first thing.
pub fn rasterise_on_rendering_thread() {
    if let Some(v) = rasteriser_threads_default(std::env::var_os(RASTERISER_THREADS_VAR).as_deref())
    {
        std::env::set_var(RASTERISER_THREADS_VAR, v);
    }
}

/// Why rendering failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No EGL device could open an offscreen OpenGL context.
    #[error(
        "no EGL device could open an offscreen OpenGL context ({0}); on Debian install \
         {EGL_PACKAGES} (Mesa, CPU) or the NVIDIA driver's EGL library (GPU)"
    )]
    NoEgl(String),
    /// Width or height is zero or too large.
    #[error("invalid render size {width}x{height} (each side must be 1..=8192)")]
    Size {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// The model has no camera of that name.
    #[error("the model has no camera named '{0}'")]
    NoCamera(String),
    /// MuJoCo could not read the pixels.
    #[error("reading pixels failed: {0}")]
    ReadPixels(String),
}

/// What a frame shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    /// Colour.
    Rgb,
    /// Depth in metres.
    Depth,
    /// Per-pixel geom id.
    Segmentation,
}

/// Where the picture is taken from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// The robot's egocentric camera (`robot_camera`); robot geoms are hidden.
    Robot,
    /// A free orbit camera looking at `lookat` from `distance` m, azimuth/elevation in degrees.
    Free {
        /// Point looked at.
        lookat: [f64; 3],
        /// Distance from the point (m).
        distance: f64,
        /// Azimuth (degrees).
        azimuth: f64,
        /// Elevation (degrees, negative looks down).
        elevation: f64,
    },
}

thread_local! {
    /// Id of the `GlState` whose context is current on this thread (0 = none known).
    static CURRENT: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

struct GlState {
    id: u64,
    context: PossiblyCurrentContext,
    surface: Surface<PbufferSurface>,
}

impl GlState {
    fn new(width: u32, height: u32) -> Result<GlState, RenderError> {
        let size = |v: u32| NonZero::new(v).ok_or(RenderError::Size { width, height });
        let (w, h) = (size(width)?, size(height)?);
        let devices = Device::query_devices().map_err(|e| RenderError::NoEgl(e.to_string()))?;
        let mut last = String::from("no EGL device found");
        for device in devices {
            match Self::on_device(&device, w, h) {
                Ok(s) => return Ok(s),
                Err(e) => last = e.to_string(),
            }
        }
        Err(RenderError::NoEgl(last))
    }

    fn on_device(
        device: &Device,
        w: NonZero<u32>,
        h: NonZero<u32>,
    ) -> glutin::error::Result<GlState> {
        // SAFETY: `device` comes from `query_devices` and outlives the display.
        let display = unsafe { Display::with_device(device, None)? };
        let template = ConfigTemplateBuilder::new()
            .with_surface_type(ConfigSurfaceTypes::PBUFFER)
            .with_alpha_size(0)
            .with_depth_size(24)
            .with_stencil_size(8)
            .build();
        // SAFETY: a valid display and template.
        let config = unsafe { display.find_configs(template)? }
            .next()
            .ok_or(glutin::error::ErrorKind::NotSupported("no pbuffer config"))?;
        let attrs = ContextAttributesBuilder::new()
            .with_profile(GlProfile::Compatibility)
            .with_context_api(ContextApi::OpenGl(Some(Version::new(2, 0))))
            .build(None);
        // SAFETY: display and config are valid.
        let context = unsafe { display.create_context(&config, &attrs)? };
        let surface_attrs = SurfaceAttributesBuilder::<PbufferSurface>::new().build(w, h);
        // SAFETY: display and config are valid, the size is non-zero.
        let surface = unsafe { display.create_pbuffer_surface(&config, &surface_attrs)? };
        let context = context.make_current(&surface)?;
        let id = NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        CURRENT.with(|c| c.set(id));
        Ok(GlState {
            id,
            context,
            surface,
        })
    }

    fn make_current(&self) -> Result<(), RenderError> {
        // eglMakeCurrent flushes; skip it when this context is already current on this thread
        let me = self.id;
        if CURRENT.with(|c| c.get()) == me {
            return Ok(());
        }
        self.context
            .make_current(&self.surface)
            .map_err(|e| RenderError::NoEgl(e.to_string()))?;
        CURRENT.with(|c| c.set(me));
        Ok(())
    }
}

impl Drop for GlState {
    fn drop(&mut self) {
        CURRENT.with(|c| {
            if c.get() == self.id {
                c.set(0);
                // released before it is destroyed, so that no thread is left with a destroyed
                // context current: a child forked later inherits the thread's EGL state, and
                // Mesa freed that context again in the child when it next made one current
                let _ = self.context.make_not_current_in_place();
            }
        });
    }
}

/// A model's share of a renderer: MuJoCo's GL resources and scene for it.
struct ModelGl {
    context: MjrContext,
    scene: MjvScene,
    camera_id: usize,
    near: f32,
    far: f32,
}

impl ModelGl {
    /// Uploads `model` for `width × height` frames.
    ///
    /// # Safety
    /// An OpenGL context must be current on this thread; the resources belong to it.
    unsafe fn new(model: &MjModel, width: u32, height: u32) -> Result<ModelGl, RenderError> {
        let camera_id = model
            .name_to_id(MjtObjBase::mjOBJ_CAMERA, "robot_camera")
            .ok_or_else(|| RenderError::NoCamera("robot_camera".into()))?;
        let global = &model.ffi().vis.global;
        let fits = global.offwidth as u32 >= width && global.offheight as u32 >= height;
        // SAFETY: the caller made an OpenGL context current on this thread.
        let mut context = if fits {
            unsafe { MjrContext::new(model) }
        } else {
            // the offscreen buffer is sized from the model: enlarge it on a private copy
            let mut bigger = model.clone();
            // SAFETY: only the visual offscreen size changes; nothing else reads it.
            unsafe {
                let g = &mut bigger.ffi_mut().vis.global;
                g.offwidth = g.offwidth.max(width as i32);
                g.offheight = g.offheight.max(height as i32);
            }
            unsafe { MjrContext::new(&bigger) }
        };
        context.offscreen();
        let scene = MjvScene::new(model, model.ffi().ngeom as usize + 50);
        let extent = model.ffi().stat.extent as f32;
        let map = &model.ffi().vis.map;
        Ok(ModelGl {
            context,
            scene,
            camera_id,
            near: map.znear * extent,
            far: map.zfar * extent,
        })
    }
}

/// An offscreen renderer for one model at a time (see the module doc).
pub struct Renderer {
    // field order = drop order: MuJoCo's GL resources go before the context
    m: ModelGl,
    gl: GlState,
    opt: MjvOption,
    width: usize,
    height: usize,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    /// Drop the geoms outside the view frustum before drawing ([`cull`]).
    cull: bool,
    /// The model's rooms and openings, for culling robot views by room ([`RoomCulling`]).
    rooms: Option<RoomCulling>,
    /// Geoms the last frame's culling dropped: outside the frustum, and in rooms out of sight.
    culled: (usize, usize),
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // mjr_freeContext (run when `context` drops) frees GL objects in whatever context is
        // current: make it ours, or another renderer's resources would be freed instead
        CURRENT.with(|c| c.set(0));
        let _ = self.gl.make_current();
    }
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Renderer({}x{})", self.width, self.height)
    }
}

impl Renderer {
    /// Creates a renderer of `width × height` pixels for `model`.
    ///
    /// # Errors
    /// No EGL device ([`RenderError::NoEgl`]), a bad size, or a model without `robot_camera`.
    pub fn new(model: &MjModel, width: u32, height: u32) -> Result<Renderer, RenderError> {
        if width == 0 || height == 0 || width > 8192 || height > 8192 {
            return Err(RenderError::Size { width, height });
        }
        if model
            .name_to_id(MjtObjBase::mjOBJ_CAMERA, "robot_camera")
            .is_none()
        {
            return Err(RenderError::NoCamera("robot_camera".into()));
        }
        let gl = GlState::new(width, height)?;
        // SAFETY: `gl` made its OpenGL context current on this thread just above.
        let m = unsafe { ModelGl::new(model, width, height)? };
        let n = (width * height) as usize;
        Ok(Renderer {
            m,
            gl,
            opt: MjvOption::default(),
            width: width as usize,
            height: height as usize,
            rgb: vec![0; n * 3],
            depth: vec![0.0; n],
            cull: true,
            rooms: None,
            culled: (0, 0),
        })
    }

    /// Turns frustum culling on (the default) or off: the frames are the same either way
    /// (tested pixel for pixel); off draws every geom, as MuJoCo's own renderer does.
    pub fn set_frustum_culling(&mut self, on: bool) {
        self.cull = on;
    }

    /// How many geoms culling dropped from the last frame drawn (both tests).
    pub fn culled(&self) -> usize {
        self.culled.0 + self.culled.1
    }

    /// How many of those the room test dropped (geoms inside the frustum, in rooms the
    /// camera cannot see into).
    pub fn culled_by_room(&self) -> usize {
        self.culled.1
    }

    /// How many geoms the last frame drew (the scene's geoms that culling kept).
    pub fn drawn(&self) -> usize {
        self.m.scene.ffi().ngeom.max(0) as usize
    }

    /// Culls robot views by room as well ([`RoomCulling`], built for the current model), or
    /// not (`None`, the default). Frames are the same either way (tested pixel for pixel), as
    /// with [`Renderer::set_frustum_culling`], which must be on for this to act.
    pub fn set_room_culling(&mut self, rooms: Option<RoomCulling>) {
        self.rooms = rooms;
    }

    /// Switches to another model (another house) at the same size, keeping the OpenGL
    /// context. Cheaper than a new renderer: on llvmpipe a fresh context compiles its shaders
    /// again, which costs more than all the frames of a short episode.
    ///
    /// # Errors
    /// The context could not be made current, or the model has no `robot_camera` (the
    /// renderer then still draws the previous model).
    pub fn set_model(&mut self, model: &MjModel) -> Result<(), RenderError> {
        self.gl.make_current()?;
        // SAFETY: this renderer's context is current (just above); the old model's resources
        // are freed, when `self.m` is replaced, in that same context.
        self.m = unsafe { ModelGl::new(model, self.width as u32, self.height as u32)? };
        // the room culling belonged to the previous model's geoms
        self.rooms = None;
        Ok(())
    }

    /// Frame width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Frame height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    fn update<M: ModelType>(&mut self, data: &mut MjData<M>, view: View, segment: bool) {
        let mut cam = MjvCamera::default();
        self.opt = MjvOption::default();
        match view {
            View::Robot => {
                cam.fix(self.m.camera_id);
                self.opt.geomgroup = [1, 1, 0, 0, 0, 0];
            }
            View::Free {
                lookat,
                distance,
                azimuth,
                elevation,
            } => {
                cam.free();
                cam.lookat = lookat;
                cam.distance = distance;
                cam.azimuth = azimuth;
                cam.elevation = elevation;
                self.opt.geomgroup = [1, 0, 1, 0, 0, 0];
            }
        }
        self.opt.flags[mjtVisFlag::mjVIS_LIGHT as usize] = 0;
        self.opt.flags[mjtVisFlag::mjVIS_STATIC as usize] = 1;
        self.m.scene.update_with_catmask(
            data,
            &self.opt,
            &MjvPerturb::default(),
            &mut cam,
            mjtCatBit::mjCAT_ALL as i32,
        );
        let aspect = self.width as f32 / self.height as f32;
        // SAFETY: the render flags are plain bytes read by mjr_render; no invariant depends on
        // them. Culling only reorders and shortens the scene's own geom array (see its doc).
        unsafe {
            // rooms only in robot views: a free camera sees over the walls, ceilings hidden
            let rooms = self.rooms.as_ref().filter(|_| view == View::Robot);
            self.culled = if self.cull {
                cull(self.m.scene.ffi_mut(), aspect, rooms)
            } else {
                (0, 0)
            };
            let flags = &mut self.m.scene.ffi_mut().flags;
            flags[mjtRndFlag::mjRND_SEGMENT as usize] = segment as u8;
            flags[mjtRndFlag::mjRND_IDCOLOR as usize] = segment as u8;
            flags[mjtRndFlag::mjRND_SKYBOX as usize] = 0;
            flags[mjtRndFlag::mjRND_SHADOW as usize] = 0;
            flags[mjtRndFlag::mjRND_REFLECTION as usize] = 0;
            flags[mjtRndFlag::mjRND_FOG as usize] = 0;
            flags[mjtRndFlag::mjRND_HAZE as usize] = 0;
        }
    }

    fn draw(&mut self, rgb: bool, depth: bool) -> Result<(), RenderError> {
        self.gl.make_current()?;
        let vp = MjrRectangle::new(0, 0, self.width as i32, self.height as i32);
        self.m.scene.render(&vp, &self.m.context);
        let rgb_buf = rgb.then_some(self.rgb.as_mut_slice());
        let depth_buf = depth.then_some(self.depth.as_mut_slice());
        self.m
            .context
            .read_pixels(rgb_buf, depth_buf, &vp)
            .map_err(|e| RenderError::ReadPixels(e.to_string()))?;
        if rgb {
            flip_rows(&mut self.rgb, self.height, self.width * 3);
        }
        if depth {
            flip_rows(&mut self.depth, self.height, self.width);
        }
        Ok(())
    }

    /// Renders colour; `data` must hold current kinematics (`mj_kinematics` + `mj_camlight`).
    ///
    /// # Errors
    /// The context could not be made current or pixels not read.
    pub fn rgb<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        view: View,
    ) -> Result<&[u8], RenderError> {
        self.update(data, view, false);
        self.draw(true, false)?;
        Ok(&self.rgb)
    }

    /// Renders depth in metres (distance along the optical axis).
    ///
    /// # Errors
    /// As [`Renderer::rgb`].
    pub fn depth<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        view: View,
    ) -> Result<&[f32], RenderError> {
        self.update(data, view, false);
        self.draw(false, true)?;
        self.depth_to_metres();
        Ok(&self.depth)
    }

    /// Renders colour and depth (metres) of the same view in one draw: the pixels of
    /// [`Renderer::rgb`] and [`Renderer::depth`] at the cost of one render.
    ///
    /// # Errors
    /// As [`Renderer::rgb`].
    pub fn rgb_depth<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        view: View,
    ) -> Result<(&[u8], &[f32]), RenderError> {
        self.update(data, view, false);
        self.draw(true, true)?;
        self.depth_to_metres();
        Ok((&self.rgb, &self.depth))
    }

    fn depth_to_metres(&mut self) {
        let (near, far) = (self.m.near, self.m.far);
        for d in &mut self.depth {
            // OpenGL's non-linear depth → metres
            *d = near / (1.0 - *d * (1.0 - near / far));
        }
    }

    /// Renders per-pixel geom ids (−1 where no geom is seen), appended to `out` after clearing it.
    ///
    /// # Errors
    /// As [`Renderer::rgb`].
    pub fn segmentation<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        view: View,
        out: &mut Vec<i32>,
    ) -> Result<(), RenderError> {
        self.update(data, view, true);
        self.draw(true, false)?;
        let geoms = self.m.scene.geoms();
        out.clear();
        out.extend(self.rgb.chunks_exact(3).map(|p| {
            let code = p[0] as usize | (p[1] as usize) << 8 | (p[2] as usize) << 16;
            match code.checked_sub(1).and_then(|i| geoms.get(i)) {
                Some(g) if g.objtype == MjtObj::mjOBJ_GEOM as i32 => g.objid,
                _ => -1,
            }
        }));
        Ok(())
    }
}

fn flip_rows<T: Copy>(buf: &mut [T], rows: usize, row_len: usize) {
    for r in 0..rows / 2 {
        let (top, bottom) = buf.split_at_mut((rows - 1 - r) * row_len);
        top[r * row_len..(r + 1) * row_len].swap_with_slice(&mut bottom[..row_len]);
    }
}

#[cfg(test)]
mod tests {
    use super::{flip_rows, rasteriser_threads_default};

    #[test]
    fn rasteriser_threads_default_to_0_and_keep_a_value_someone_set() {
        assert_eq!(rasteriser_threads_default(None), Some("0"));
        for set in ["2", "0", ""] {
            assert_eq!(
                rasteriser_threads_default(Some(set.as_ref())),
                None,
                "{set:?}"
            );
        }
    }

    #[test]
    fn flip_rows_reverses_row_order() {
        let mut v = vec![1, 2, 3, 4, 5, 6];
        flip_rows(&mut v, 3, 2);
        assert_eq!(v, vec![5, 6, 3, 4, 1, 2]);
    }
}
