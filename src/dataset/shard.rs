//! Shards on disk and the reader API: a shard is a folder of PNG frames plus `labels.jsonl`
//! (one [`FrameRecord`] per line), written under a temporary name and renamed into place when
//! complete. [`Dataset::open`] and [`read_shard`] give the pretraining code frames as
//! `(n × h × w × 3) u8` and labels as fixed-size arrays.

use super::labels::{FrameLabels, LabelSet};
use super::meta::{DatasetMeta, FramesConfig, DATASET_FILE};
use super::poses::PoseSource;
use super::DatasetError;
use crate::house::Split;
use crate::io::{write_atomic, write_png, IoError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Labels file inside a shard folder.
pub const LABELS_FILE: &str = "labels.jsonl";

/// Statistics file of a finished dataset.
pub const STATS_FILE: &str = "stats.json";

/// Folder name of shard `k`.
pub fn shard_name(k: usize) -> String {
    format!("shard-{k:05}")
}

/// File name of frame `index` inside its shard folder.
pub fn frame_name(index: u64) -> String {
    format!("frame-{index:08}.png")
}

/// One line of `labels.jsonl`: where the frame was taken and its labels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameRecord {
    /// Global frame index (the PNG is `frame-<index>.png`).
    pub index: u64,
    /// House id.
    pub house: String,
    /// The house's split.
    pub split: Split,
    /// Where the pose came from.
    pub source: PoseSource,
    /// Oracle frames: the ObjectNav target of the trajectory.
    pub target: Option<String>,
    /// Robot pose: x (m), y (m), yaw (degrees), camera pitch (degrees, positive down).
    pub pose: [f64; 4],
    /// The labels.
    pub labels: FrameLabels,
}

/// Writes shard `k` of `dir` from its frames (records in frame order, RGB `(h × w × 3)`):
/// everything goes into a hidden temporary folder that is renamed to `shard-<k>` at the end.
///
/// # Errors
/// A file that cannot be written (the temporary folder is removed).
pub fn write_shard(
    dir: &Path,
    k: usize,
    frames: &[(FrameRecord, Vec<u8>)],
    width: u32,
    height: u32,
) -> Result<(), DatasetError> {
    let tmp = dir.join(format!(".{}.tmp-{}", shard_name(k), std::process::id()));
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| IoError { path, error }
    };
    let result = (|| -> Result<(), DatasetError> {
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
        }
        std::fs::create_dir(&tmp).map_err(io(&tmp))?;
        let mut lines = String::new();
        for (record, rgb) in frames {
            write_png(&tmp.join(frame_name(record.index)), rgb, width, height)?;
            lines += &serde_json::to_string(record).expect("records serialize");
            lines.push('\n');
        }
        write_atomic(&tmp.join(LABELS_FILE), lines.as_bytes())?;
        let dest = dir.join(shard_name(k));
        std::fs::rename(&tmp, &dest).map_err(io(&dest))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    result
}

/// Whether a name is a temporary shard folder left by an interrupted run.
pub fn is_temporary(name: &str) -> bool {
    name.starts_with(".shard-") && name.contains(".tmp-")
}

fn damaged(path: &Path, why: impl Into<String>) -> DatasetError {
    DatasetError::Damaged {
        path: path.display().to_string(),
        why: why.into(),
    }
}

/// Reads and checks the records of shard `k` of the dataset in `dir` (labels only, no pixels).
///
/// # Errors
/// [`DatasetError::Damaged`] for a missing or malformed labels file, a wrong number of frames,
/// indices out of order, or label arrays of the wrong size or range.
pub fn read_records(
    dir: &Path,
    meta: &DatasetMeta,
    k: usize,
) -> Result<Vec<FrameRecord>, DatasetError> {
    let path = dir.join(shard_name(k)).join(LABELS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| damaged(&path, e.to_string()))?;
    let expected = meta.config.shard_frames(k);
    let (c, classes) = (meta.labels.num_categories(), meta.labels.num_classes());
    let cells = (meta.config.grid * meta.config.grid) as usize;
    let mut records = Vec::with_capacity(expected.clone().count());
    for (n, line) in text.lines().enumerate() {
        let at = |why: String| damaged(&path, format!("line {}: {why}", n + 1));
        let r: FrameRecord = serde_json::from_str(line).map_err(|e| at(e.to_string()))?;
        let want = expected.start + n as u64;
        if r.index != want {
            return Err(at(format!("frame index {} where {want} belongs", r.index)));
        }
        let l = &r.labels;
        for (field, len) in [
            ("cells", l.cells.len()),
            ("depth_m", l.depth_m.len()),
            ("depth_valid", l.depth_valid.len()),
        ] {
            if len != cells {
                return Err(at(format!(
                    "{field} has {len} cells, the {g}x{g} grid has {cells}",
                    g = meta.config.grid
                )));
            }
        }
        let too_big = |v: &[u16], n: usize| v.iter().copied().find(|&x| x as usize >= n);
        for (field, v, n) in [
            ("near", &l.near, c),
            ("in_view", &l.in_view, c),
            ("cells", &l.cells, classes),
        ] {
            if let Some(x) = too_big(v, n) {
                return Err(at(format!(
                    "{field} holds class {x}, the label set has {n}"
                )));
            }
        }
        records.push(r);
    }
    let want = expected.end - expected.start;
    if records.len() as u64 != want {
        return Err(damaged(
            &path,
            format!("{} frames, shard {k} holds {want}", records.len()),
        ));
    }
    Ok(records)
}

/// Whether shard `k` is complete: its folder exists with every frame and labels line.
///
/// # Errors
/// [`DatasetError::Damaged`] for a shard folder that exists but is incomplete (it is never
/// written that way, so something else changed it).
pub fn shard_complete(dir: &Path, meta: &DatasetMeta, k: usize) -> Result<bool, DatasetError> {
    let folder = dir.join(shard_name(k));
    if !folder.exists() {
        return Ok(false);
    }
    let hint = |e: DatasetError| {
        damaged(
            &folder,
            format!("incomplete shard ({e}); delete the folder to render it again"),
        )
    };
    let records = read_records(dir, meta, k).map_err(hint)?;
    if let Some(r) = records
        .iter()
        .find(|r| !folder.join(frame_name(r.index)).is_file())
    {
        return Err(hint(damaged(&folder.join(frame_name(r.index)), "missing")));
    }
    Ok(true)
}

/// One shard in memory, ready for tensors (`n` frames; C categories; G × G grid).
#[derive(Debug, Clone, PartialEq)]
pub struct Shard {
    /// Shard index.
    pub index: usize,
    /// Frame width.
    pub width: usize,
    /// Frame height.
    pub height: usize,
    /// Where each frame was taken, with its labels as written.
    pub records: Vec<FrameRecord>,
    /// Frames `(n × h × w × 3) u8`, top row first.
    pub rgb: Vec<u8>,
    /// Visible within 1 m, multi-hot `(n × C) u8`.
    pub near: Vec<u8>,
    /// In view at any distance, multi-hot `(n × C) u8`.
    pub in_view: Vec<u8>,
    /// Cell classes `(n × G × G) u16` (categories, then structure classes).
    pub cells: Vec<u16>,
    /// Mean cell depth in metres `(n × G × G) f32` (0 where no pixel is valid).
    pub depth_m: Vec<f32>,
    /// Valid-pixel fraction per cell `(n × G × G) f32`.
    pub depth_valid: Vec<f32>,
}

impl Shard {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Whether it holds no frame.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// Frame `i` as `(h × w × 3) u8`.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn frame(&self, i: usize) -> &[u8] {
        let n = self.width * self.height * 3;
        &self.rgb[i * n..(i + 1) * n]
    }
}

/// Reads shard `k` of the dataset in `dir` whose metadata is `meta`.
///
/// # Errors
/// As [`read_records`], or a frame that is missing, not a PNG, or of another size than
/// `dataset.json` says ([`DatasetError::Damaged`]).
pub fn read_shard(dir: &Path, meta: &DatasetMeta, k: usize) -> Result<Shard, DatasetError> {
    let records = read_records(dir, meta, k)?;
    let (w, h) = (meta.config.width, meta.config.height);
    let c = meta.labels.num_categories();
    let n = records.len();
    let mut shard = Shard {
        index: k,
        width: w as usize,
        height: h as usize,
        records: Vec::new(),
        rgb: Vec::with_capacity(n * (w * h * 3) as usize),
        near: vec![0; n * c],
        in_view: vec![0; n * c],
        cells: Vec::new(),
        depth_m: Vec::new(),
        depth_valid: Vec::new(),
    };
    for (i, r) in records.iter().enumerate() {
        let path = dir.join(shard_name(k)).join(frame_name(r.index));
        let img = image::open(&path).map_err(|e| damaged(&path, e.to_string()))?;
        if (img.width(), img.height()) != (w, h) {
            return Err(damaged(
                &path,
                format!(
                    "frame is {}x{}, {} says {w}x{h}",
                    img.width(),
                    img.height(),
                    DATASET_FILE
                ),
            ));
        }
        shard.rgb.extend_from_slice(img.to_rgb8().as_raw());
        for &x in &r.labels.near {
            shard.near[i * c + x as usize] = 1;
        }
        for &x in &r.labels.in_view {
            shard.in_view[i * c + x as usize] = 1;
        }
        shard.cells.extend_from_slice(&r.labels.cells);
        shard.depth_m.extend_from_slice(&r.labels.depth_m);
        shard.depth_valid.extend_from_slice(&r.labels.depth_valid);
    }
    shard.records = records;
    Ok(shard)
}

/// A frames dataset opened for reading.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Its folder.
    pub dir: PathBuf,
    /// Its `dataset.json`.
    pub meta: DatasetMeta,
}

impl Dataset {
    /// Opens the dataset in `dir`.
    ///
    /// # Errors
    /// [`DatasetError::NotDataset`] when `dir/dataset.json` is missing or unreadable.
    pub fn open(dir: &Path) -> Result<Dataset, DatasetError> {
        Ok(Dataset {
            dir: dir.to_path_buf(),
            meta: DatasetMeta::read(dir)?,
        })
    }

    /// Number of shards (complete or not).
    pub fn num_shards(&self) -> usize {
        self.meta.config.num_shards()
    }

    /// The shards that are complete (an unfinished run leaves some out).
    ///
    /// # Errors
    /// A shard folder that exists but is damaged.
    pub fn complete_shards(&self) -> Result<Vec<usize>, DatasetError> {
        let mut out = Vec::new();
        for k in 0..self.num_shards() {
            if shard_complete(&self.dir, &self.meta, k)? {
                out.push(k);
            }
        }
        Ok(out)
    }

    /// Checks that the dataset has the frame size, grid and label set a consumer expects (the
    /// pretraining code, before it builds an encoder of that shape).
    ///
    /// # Errors
    /// [`DatasetError::Mismatch`] naming the first field that differs.
    pub fn check_shape(
        &self,
        width: u32,
        height: u32,
        grid: u32,
        labels: &LabelSet,
    ) -> Result<(), DatasetError> {
        let want = DatasetMeta {
            config: FramesConfig {
                width,
                height,
                grid,
                ..self.meta.config
            },
            labels: labels.clone(),
            ..self.meta.clone()
        };
        self.meta.require(&self.dir, &want)
    }

    /// Reads shard `k` (see [`read_shard`]).
    ///
    /// # Errors
    /// As [`read_shard`].
    pub fn read_shard(&self, k: usize) -> Result<Shard, DatasetError> {
        read_shard(&self.dir, &self.meta, k)
    }
}

/// Label statistics of a dataset (`stats.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Frames.
    pub frames: u64,
    /// Frames per pose source (`random`, `oracle`).
    pub sources: BTreeMap<String, u64>,
    /// Frames per house split.
    pub splits: BTreeMap<String, u64>,
    /// Per category, in label order.
    pub categories: Vec<CategoryCount>,
    /// Per structure class: cells won.
    pub structure: Vec<ClassCells>,
}

/// Counts of one category.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CategoryCount {
    /// Category name.
    pub name: String,
    /// Frames with it in view.
    pub in_view: u64,
    /// Frames with it visible within 1 m.
    pub near: u64,
    /// Grid cells it wins.
    pub cells: u64,
}

/// Cells won by one structure class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassCells {
    /// Class name.
    pub name: String,
    /// Grid cells it wins.
    pub cells: u64,
}

impl Stats {
    /// Counts over every shard of a complete dataset.
    ///
    /// # Errors
    /// A missing or damaged shard.
    pub fn collect(dir: &Path, meta: &DatasetMeta) -> Result<Stats, DatasetError> {
        let labels = &meta.labels;
        let c = labels.num_categories();
        let mut cells = vec![0u64; labels.num_classes()];
        let mut stats = Stats {
            frames: 0,
            sources: BTreeMap::new(),
            splits: BTreeMap::new(),
            categories: labels
                .categories
                .iter()
                .map(|name| CategoryCount {
                    name: name.clone(),
                    in_view: 0,
                    near: 0,
                    cells: 0,
                })
                .collect(),
            structure: Vec::new(),
        };
        for k in 0..meta.config.num_shards() {
            for r in read_records(dir, meta, k)? {
                stats.frames += 1;
                let source = match r.source {
                    PoseSource::Random => "random",
                    PoseSource::Oracle => "oracle",
                };
                *stats.sources.entry(source.into()).or_default() += 1;
                *stats.splits.entry(r.split.name().into()).or_default() += 1;
                for &x in &r.labels.in_view {
                    stats.categories[x as usize].in_view += 1;
                }
                for &x in &r.labels.near {
                    stats.categories[x as usize].near += 1;
                }
                for &x in &r.labels.cells {
                    cells[x as usize] += 1;
                }
            }
        }
        for (cat, n) in stats.categories.iter_mut().zip(&cells) {
            cat.cells = *n;
        }
        stats.structure = labels
            .structure
            .iter()
            .zip(&cells[c..])
            .map(|(name, &n)| ClassCells {
                name: name.clone(),
                cells: n,
            })
            .collect();
        Ok(stats)
    }

    /// Writes `stats.json` into `dir`.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), DatasetError> {
        let text = serde_json::to_string_pretty(self).expect("stats serialize") + "\n";
        Ok(write_atomic(&dir.join(STATS_FILE), text.as_bytes())?)
    }
}
