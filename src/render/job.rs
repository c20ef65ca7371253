//! Render jobs: one frame of a house from a robot pose, and batches of them from a JSONL file
//! (one job per line), run in parallel with one EGL context per worker thread.
//!
//! A jobs line: `{"house": "houses/house-00001.json", "pose": [x, y, yaw_deg, pitch_deg],
//! "size": "224x224", "kind": "rgb", "out": "f0.png"}`; `pose` (default: the house's start
//! pose; pitch optional), `size` (default 224x224), `kind` (rgb | depth | seg, default rgb)
//! and `out` (default `frame-<line>.png`) are optional. House paths are relative to the jobs
//! file's folder.

use super::camera::{RenderError, Renderer, View};
use super::frames::{depth_to_mm, name_colour};
use crate::house::io::{load_spec, SpecError};
use crate::house::{HouseSpec, Pose};
use crate::mjcf::robot::Robot;
use crate::mjcf::EmitOptions;
use crate::sim::{GeomOwner, SimError, World};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Frame kind for files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Colour PNG.
    #[default]
    Rgb,
    /// 16-bit PNG, millimetres.
    Depth,
    /// Colour per owner (objects, walls, doors); a JSON legend is written beside it.
    Seg,
}

impl Kind {
    /// Parses `rgb`, `depth` or `seg`.
    pub fn parse(s: &str) -> Option<Kind> {
        match s {
            "rgb" => Some(Kind::Rgb),
            "depth" => Some(Kind::Depth),
            "seg" | "segmentation" => Some(Kind::Seg),
            _ => None,
        }
    }
}

/// Why a render job failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum JobError {
    /// A house file is bad.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The house could not be compiled.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A pose is outside every room of the house.
    #[error("{house}: pose ({x}, {y}) lies outside the house (no room contains it)")]
    PoseOutside {
        /// House id.
        house: String,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// The pitch is outside the camera tilt range.
    #[error("pitch {pitch} deg is outside the camera tilt range [{min}, {max}]")]
    Pitch {
        /// Requested pitch.
        pitch: f64,
        /// Lowest pitch.
        min: f64,
        /// Highest pitch.
        max: f64,
    },
    /// A jobs-file line is bad.
    #[error("{file}:{line}: {why}")]
    JobLine {
        /// Jobs file.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// Writing an output failed.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

/// One frame to render.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// House spec file.
    pub house: PathBuf,
    /// Robot pose (`None` = the house's start pose).
    pub pose: Option<Pose>,
    /// Width × height in pixels.
    pub size: (u32, u32),
    /// Frame kind.
    pub kind: Kind,
    /// Output PNG.
    pub out: PathBuf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JobLine {
    house: PathBuf,
    pose: Option<Vec<f64>>,
    size: Option<String>,
    #[serde(default)]
    kind: Kind,
    out: Option<PathBuf>,
}

/// Parses a pose given as `[x, y, yaw_deg]` or `[x, y, yaw_deg, pitch_deg]`.
pub fn pose_from(v: &[f64]) -> Result<Pose, String> {
    if !(3..=4).contains(&v.len()) {
        return Err(format!(
            "pose needs 3 or 4 numbers (x, y, yaw_deg[, pitch_deg]), got {}",
            v.len()
        ));
    }
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(format!("pose value {bad} is not a finite number"));
    }
    Ok(Pose {
        x: v[0],
        y: v[1],
        yaw_deg: v[2],
        pitch_deg: v.get(3).copied().unwrap_or(0.0),
    })
}

/// Reads a jobs file; outputs go under `out_dir`. Every line is checked before anything is
/// rendered.
///
/// # Errors
/// A line that is not valid JSON, has unknown fields, a bad pose or size.
pub fn read_jobs(path: &Path, out_dir: &Path) -> Result<Vec<Job>, JobError> {
    let text = std::fs::read_to_string(path).map_err(|error| crate::io::IoError {
        path: path.to_path_buf(),
        error,
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut jobs = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let err = |why: String| JobError::JobLine {
            file: path.display().to_string(),
            line: i + 1,
            why,
        };
        let j: JobLine = serde_json::from_str(line).map_err(|e| err(e.to_string()))?;
        let pose = j.pose.as_deref().map(pose_from).transpose().map_err(err)?;
        let size = match j.size.as_deref() {
            None => (224, 224),
            Some(s) => super::frames::parse_size(s).map_err(err)?,
        };
        let out = out_dir.join(
            j.out
                .unwrap_or_else(|| PathBuf::from(format!("frame-{:06}.png", i + 1))),
        );
        jobs.push(Job {
            house: base.join(j.house),
            pose,
            size,
            kind: j.kind,
            out,
        });
    }
    if jobs.is_empty() {
        return Err(JobError::JobLine {
            file: path.display().to_string(),
            line: 0,
            why: "no jobs in the file".into(),
        });
    }
    Ok(jobs)
}

/// A house compiled for rendering, with a renderer per size.
pub struct Scene {
    world: World,
    renderers: Vec<Renderer>,
}

impl Scene {
    /// Loads and compiles a house.
    ///
    /// # Errors
    /// Bad house file or MJCF that does not compile.
    pub fn load(house: &Path, robot: &Robot) -> Result<Scene, JobError> {
        let spec = load_spec(house)?;
        Scene::from_spec(spec, robot)
    }

    /// Compiles a house already in memory.
    ///
    /// # Errors
    /// MJCF that does not compile.
    pub fn from_spec(spec: HouseSpec, robot: &Robot) -> Result<Scene, JobError> {
        let world = World::build(spec, robot, &EmitOptions::default())?;
        Ok(Scene {
            world,
            renderers: Vec::new(),
        })
    }

    /// The compiled world.
    pub fn world(&self) -> &World {
        &self.world
    }

    fn check_pose(&self, pose: Pose) -> Result<(), JobError> {
        let h = &self.world.house;
        if h.room_containing(pose.x, pose.y).is_none() {
            return Err(JobError::PoseOutside {
                house: h.id.clone(),
                x: pose.x,
                y: pose.y,
            });
        }
        let (min, max) = (
            self.world.robot.pitch_min_deg,
            self.world.robot.pitch_max_deg,
        );
        if pose.pitch_deg < min - 1e-6 || pose.pitch_deg > max + 1e-6 {
            return Err(JobError::Pitch {
                pitch: pose.pitch_deg,
                min,
                max,
            });
        }
        Ok(())
    }

    /// Renders one frame from `pose` (or the start pose), unencoded.
    ///
    /// # Errors
    /// A pose outside the house or out of the tilt range, or a rendering failure.
    pub fn frame(
        &mut self,
        pose: Option<Pose>,
        size: (u32, u32),
        kind: Kind,
    ) -> Result<Frame, JobError> {
        let pose = pose.unwrap_or(self.world.house.start_pose);
        self.check_pose(pose)?;
        let mut data = self.world.make_data();
        self.world.set_pose(&mut data, pose);
        let idx = match self
            .renderers
            .iter()
            .position(|r| (r.width() as u32, r.height() as u32) == size)
        {
            Some(i) => i,
            None => {
                self.renderers
                    .push(Renderer::new(&self.world.model, size.0, size.1)?);
                self.renderers.len() - 1
            }
        };
        let r = &mut self.renderers[idx];
        Ok(match kind {
            Kind::Rgb => Frame::Rgb(r.rgb(&mut data, View::Robot)?.to_vec()),
            Kind::Depth => Frame::Depth(r.depth(&mut data, View::Robot)?.to_vec()),
            Kind::Seg => {
                let mut ids = Vec::new();
                r.segmentation(&mut data, View::Robot, &mut ids)?;
                let mut index: std::collections::BTreeMap<String, usize> = Default::default();
                let mut legend: Vec<LegendEntry> = Vec::new();
                let labels = ids
                    .iter()
                    .map(|&g| {
                        let owner = usize::try_from(g)
                            .ok()
                            .and_then(|g| self.world.geom_owner.get(g));
                        let (name, category) = match owner {
                            None => return -1,
                            Some(GeomOwner::Object(i)) => {
                                let o = &self.world.house.objects[*i];
                                (o.id.clone(), o.category.clone())
                            }
                            Some(GeomOwner::Wall(id)) => (id.clone(), "Wall".to_string()),
                            Some(GeomOwner::Door(id)) => (id.clone(), "Door".to_string()),
                            Some(GeomOwner::Floor) => ("floor".to_string(), "Floor".to_string()),
                            Some(GeomOwner::Ceiling) => {
                                ("ceiling".to_string(), "Ceiling".to_string())
                            }
                            Some(GeomOwner::Robot) => ("robot".to_string(), "Robot".to_string()),
                        };
                        let k = *index.entry(name.clone()).or_insert_with(|| {
                            legend.push(LegendEntry {
                                rgb: name_colour(&name),
                                id: name,
                                category,
                                pixels: 0,
                            });
                            legend.len() - 1
                        });
                        legend[k].pixels += 1;
                        k as i32
                    })
                    .collect();
                Frame::Seg { labels, legend }
            }
        })
    }

    /// Renders one frame from `pose` (or the start pose) and encodes it as PNG bytes plus, for
    /// segmentation, a JSON legend.
    ///
    /// # Errors
    /// A pose outside the house or out of the tilt range, or a rendering failure.
    pub fn frame_png(
        &mut self,
        pose: Option<Pose>,
        size: (u32, u32),
        kind: Kind,
    ) -> Result<(Vec<u8>, Option<String>), JobError> {
        let (w, h) = size;
        let encode = |img: image::DynamicImage| {
            let mut out = std::io::Cursor::new(Vec::new());
            img.write_to(&mut out, image::ImageFormat::Png)
                .map(|_| out.into_inner())
                .map_err(|e| RenderError::ReadPixels(e.to_string()))
        };
        Ok(match self.frame(pose, size, kind)? {
            Frame::Rgb(px) => {
                let img = image::RgbImage::from_raw(w, h, px).expect("buffer matches size");
                (encode(img.into())?, None)
            }
            Frame::Depth(d) => {
                let img =
                    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(w, h, depth_to_mm(&d))
                        .expect("buffer matches size");
                (encode(img.into())?, None)
            }
            Frame::Seg { labels, mut legend } => {
                let px: Vec<u8> = labels
                    .iter()
                    .flat_map(|&k| usize::try_from(k).map_or([0, 0, 0], |k| legend[k].rgb))
                    .collect();
                legend.sort_by(|a, b| a.id.cmp(&b.id));
                let legend: Vec<serde_json::Value> = legend
                    .into_iter()
                    .map(|e| {
                        serde_json::json!({"id": e.id, "category": e.category, "rgb": e.rgb, "pixels": e.pixels})
                    })
                    .collect();
                let img = image::RgbImage::from_raw(w, h, px).expect("buffer matches size");
                let text = serde_json::to_string_pretty(&legend).expect("json") + "\n";
                (encode(img.into())?, Some(text))
            }
        })
    }
}

/// One rendered frame, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub enum Frame {
    /// `height × width × 3` RGB bytes.
    Rgb(Vec<u8>),
    /// `height × width` depth in metres along the view axis.
    Depth(Vec<f32>),
    /// Segmentation: per pixel the index into `legend` of what it shows, −1 for nothing.
    Seg {
        /// Legend indices, `height × width`.
        labels: Vec<i32>,
        /// What each index stands for, in order of first appearance (row-major).
        legend: Vec<LegendEntry>,
    },
}

/// One owner shown in a segmentation frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LegendEntry {
    /// The owner's id (object id, wall or door id, `floor`, `ceiling`, `robot`).
    pub id: String,
    /// Its category (object category, `Wall`, `Door`, `Floor`, `Ceiling`, `Robot`).
    pub category: String,
    /// Its colour in the PNG encoding ([`name_colour`]).
    pub rgb: [u8; 3],
    /// Pixels it covers.
    pub pixels: usize,
}

/// Renders one job and writes its file(s).
///
/// # Errors
/// As [`Scene::frame_png`], or the output cannot be written.
pub fn render_to_file(scene: &mut Scene, job: &Job) -> Result<(), JobError> {
    let (png, legend) = scene.frame_png(job.pose, job.size, job.kind)?;
    crate::io::write_atomic(&job.out, &png)?;
    if let Some(text) = legend {
        crate::io::write_atomic(&job.out.with_extension("json"), text.as_bytes())?;
    }
    Ok(())
}

/// Runs a batch on `threads` workers, grouping jobs by house so each worker compiles a house
/// once; `tick` is called after each frame. Returns the number of frames written.
///
/// # Errors
/// The first failing job's error (others already written stay written).
pub fn run_batch(
    jobs: &[Job],
    threads: usize,
    robot: &Robot,
    tick: &(dyn Fn() + Sync),
) -> Result<usize, JobError> {
    let mut groups: std::collections::BTreeMap<&Path, Vec<&Job>> = Default::default();
    for j in jobs {
        groups.entry(j.house.as_path()).or_default().push(j);
    }
    let groups: Vec<(&Path, Vec<&Job>)> = groups.into_iter().collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<usize, JobError>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads.max(1))
            .map(|_| {
                s.spawn(|| -> Result<usize, JobError> {
                    let mut done = 0;
                    loop {
                        let g = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some((house, group)) = groups.get(g) else {
                            return Ok(done);
                        };
                        let mut scene = Scene::load(house, robot)?;
                        for job in group {
                            render_to_file(&mut scene, job)?;
                            done += 1;
                            tick();
                        }
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("render worker panicked"))
            .collect()
    });
    let mut total = 0;
    for r in results {
        total += r?;
    }
    Ok(total)
}
