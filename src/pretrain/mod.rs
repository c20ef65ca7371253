//! Pretraining the EmbCLIP-like visual trunk on the simulator's own labels (`promptnav
//! pretrain`), then freezing it for the policy.
//!
//! CLIP weights cannot be downloaded here, so the semantic features EmbCLIP gets from CLIP RN50
//! come instead from supervision the simulator gives for free ([`crate::dataset`]): the trunk —
//! the same kind of stride-2 CNN as the policy's from-scratch trunk, wider — is trained with
//! three heads on its `C × g × g` feature map:
//!
//! * **presence**: global mean ⊕ max pool → Linear → two multi-label logits per category,
//!   *visible within 1 m* (what ObjectNav's success test asks) and *in view at any distance*
//!   (binary cross-entropy);
//! * **cells**: a 1×1 convolution → the class covering most of each of the g × g cells
//!   (categories, then floor/wall/door/ceiling/nothing; cross-entropy);
//! * **depth**: a 1×1 convolution → each cell's mean depth in metres (smooth L1 over cells
//!   whose pixels are mostly valid).
//!
//! Frames are mirrored left–right with probability ½ per frame (labels mirrored with them), as
//! the policy's mirroring augmentation will show them, and optionally colour-jittered and
//! shifted by a few pixels ([`augment`]; training frames only). Held-out evaluation runs on
//! frames from validation houses (unseen asset variants): average precision per category for
//! both presence labels, their means (mAP, also over the 16 ObjectNav targets alone), cell
//! accuracy and depth error.
//!
//! **Early stopping**: given a third frames set from other houses (`--early-stop`, e.g. other
//! validation houses; never the report's own, which would leak into the report), its loss is
//! taken after every epoch, the parameters of the epoch with the lowest one are kept (and
//! restored at the end, `chosen_epoch` in `encoder.json`), and with a `patience` the run stops
//! once that many epochs have passed without a new lowest.
//!
//! The result is a folder ([`save`]):
//!
//! ```text
//! <out>/trunk.pt       TorchScript: normalised [B, 3, S, S] float → [B, C, g, g] (ReLU'd conv
//!                      stack, weights as constants) — what `TrunkConfig::Pretrained` loads
//! <out>/encoder.json   EncoderMeta: sizes, normalisation, layers, label set, the trunk file's
//!                      FNV-1a hash, the pretraining config, data sources, per-epoch losses and
//!                      the held-out report
//! <out>/report.md      the held-out report as a table (AP per category)
//! ```
//!
//! [`use_trunk`] points a [`NetConfig`] at such a folder; the policy then runs the trunk once
//! per environment step without gradients and the PPO update never back-propagates through it.

pub mod augment;
mod fit;
mod frames;
mod metrics;
mod net;
#[cfg(test)]
mod tests;

pub use crate::stats::average_precision;
pub use augment::{Augment, Jitter};
pub use frames::FrameTensors;
pub use metrics::{CategoryAp, EvalReport};
pub use net::EncoderNet;

use fit::{fit, Fitted, HeldOut};

use crate::dataset::{Dataset, DatasetError, LabelSet};
use crate::io::{write_atomic, IoError};
use crate::policy::{ConvLayer, NetConfig, Normalisation, TrunkConfig};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The encoder folder's metadata file.
pub const ENCODER_FILE: &str = "encoder.json";
/// The encoder folder's TorchScript trunk.
pub const TRUNK_FILE: &str = "trunk.pt";
/// The encoder folder's TorchScript heads (the goal detector, see
/// [`crate::policy::DetectorConfig`]).
pub const HEADS_FILE: &str = "heads.pt";
/// Version of [`EncoderMeta`]'s layout.
pub const ENCODER_SCHEMA_VERSION: u32 = 1;

/// Why pretraining, saving or loading an encoder failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PretrainError {
    /// The frames dataset cannot be read, or two datasets do not match.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A setting is unusable.
    #[error("pretrain: {field} = {value}: {why}")]
    Config {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        why: String,
    },
    /// The dataset and the trunk do not fit together (frame size, grid).
    #[error("{path}: {why}")]
    Shape {
        /// The dataset or encoder folder.
        path: PathBuf,
        /// What differs.
        why: String,
    },
    /// An encoder folder is missing, damaged or from another version.
    #[error("{path}: not a promptnav encoder: {why}")]
    NotEncoder {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// Writing the result failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// libtorch failed.
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
}

/// Weights of the three heads' losses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossWeights {
    /// Presence within 1 m (BCE).
    pub near: f64,
    /// Presence at any distance (BCE).
    pub in_view: f64,
    /// Per-cell class (cross-entropy).
    pub cells: f64,
    /// Per-cell depth (smooth L1, metres).
    pub depth: f64,
}

/// Everything that shapes a pretraining run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PretrainConfig {
    /// Seed of the initial parameters, the batch order and the mirroring.
    pub seed: u64,
    /// Passes over the training frames.
    pub epochs: usize,
    /// Frames per gradient step.
    pub batch_size: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// The trunk's convolutions (ReLU after each), input first.
    pub layers: Vec<ConvLayer>,
    /// Mirror each training frame (and its labels) left–right with probability ½.
    pub flip: bool,
    /// Colour jitter and shifts of training frames (absent in files made before it existed:
    /// none).
    #[serde(default)]
    pub augment: Augment,
    /// With early-stop frames, stop after this many epochs without a new lowest early-stop
    /// loss (0: run every epoch; absent in older files: 0).
    #[serde(default)]
    pub patience: usize,
    /// libtorch threads (0: all cores).
    pub threads: usize,
    /// The heads' loss weights.
    pub loss_weights: LossWeights,
}

impl Default for PretrainConfig {
    /// The recipe of the trunk shipped in `models/encoder-cpu`: four stride-2 convolutions
    /// (32 k5, 64 k3, 128 k3, 128 k3), a 64×64 frame → 128 × 4 × 4, the map the `cpu` policy
    /// preset's compressor expects; mirroring only, no early stopping.
    fn default() -> Self {
        let layer = |out_channels, kernel| ConvLayer {
            out_channels,
            kernel,
            stride: 2,
        };
        PretrainConfig {
            seed: 1,
            epochs: 8,
            batch_size: 64,
            learning_rate: 1e-3,
            layers: vec![layer(32, 5), layer(64, 3), layer(128, 3), layer(128, 3)],
            flip: true,
            augment: Augment::default(),
            patience: 0,
            threads: 0,
            loss_weights: LossWeights {
                near: 1.0,
                in_view: 1.0,
                cells: 1.0,
                depth: 1.0,
            },
        }
    }
}

impl PretrainConfig {
    /// Checks every value.
    ///
    /// # Errors
    /// [`PretrainError::Config`] naming the first bad one.
    pub fn validate(&self) -> Result<(), PretrainError> {
        let bad = |field, value: String, why: &str| {
            Err(PretrainError::Config {
                field,
                value,
                why: why.to_string(),
            })
        };
        if self.epochs == 0 {
            return bad("epochs", "0".into(), "must be at least 1");
        }
        if self.batch_size < 2 {
            return bad(
                "batch_size",
                self.batch_size.to_string(),
                "must be at least 2",
            );
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(
                "learning_rate",
                self.learning_rate.to_string(),
                "must be positive",
            );
        }
        if self.layers.is_empty()
            || self
                .layers
                .iter()
                .any(|l| l.out_channels <= 0 || l.kernel <= 0 || l.stride <= 0)
        {
            return bad(
                "layers",
                format!("{:?}", self.layers),
                "needs at least one layer, every size positive",
            );
        }
        let w = self.loss_weights;
        if [w.near, w.in_view, w.cells, w.depth]
            .iter()
            .any(|x| !(x.is_finite() && *x >= 0.0))
        {
            return bad("loss_weights", format!("{w:?}"), "must be finite and ≥ 0");
        }
        self.augment.validate()
    }

    /// Output `(channels, grid)` of the trunk on a square `side × side` frame.
    pub fn feature_map(&self, side: i64) -> (i64, i64) {
        self.layers.iter().fold((3, side), |(_, s), l| {
            (
                l.out_channels,
                (s + 2 * (l.kernel / 2) - l.kernel) / l.stride + 1,
            )
        })
    }
}

/// Parses `--layers` text: comma-separated `CHANNELSkKERNELsSTRIDE`, e.g. `32k5s2,64k3s2`.
///
/// # Errors
/// [`PretrainError::Config`] naming the item that does not parse.
pub fn parse_layers(text: &str) -> Result<Vec<ConvLayer>, PretrainError> {
    text.split(',')
        .map(|item| {
            let item = item.trim();
            let parsed = item.split_once('k').and_then(|(c, rest)| {
                let (k, s) = rest.split_once('s')?;
                Some(ConvLayer {
                    out_channels: c.parse().ok()?,
                    kernel: k.parse().ok()?,
                    stride: s.parse().ok()?,
                })
            });
            parsed.ok_or_else(|| PretrainError::Config {
                field: "layers",
                value: item.to_string(),
                why: "expected CHANNELSkKERNELsSTRIDE, e.g. 64k3s2".into(),
            })
        })
        .collect()
}

/// One epoch's mean training losses and the held-out loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochRow {
    /// Epoch, from 1.
    pub epoch: usize,
    /// Mean weighted training loss.
    pub train_loss: f64,
    /// Mean training loss of each head: near, in_view, cells, depth.
    pub train_parts: [f64; 4],
    /// Held-out weighted loss (when there are held-out frames).
    pub val_loss: Option<f64>,
    /// Weighted loss on the early-stop frames (when there are some).
    #[serde(default)]
    pub early_stop_loss: Option<f64>,
    /// Frames per second of the epoch's training steps.
    pub frames_per_s: f64,
}

/// Where a dataset came from (recorded in `encoder.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FramesSource {
    /// The folder, as given.
    pub dir: PathBuf,
    /// Frames used.
    pub frames: usize,
    /// The dataset's seed.
    pub seed: u64,
    /// Its houses.
    pub houses: usize,
}

impl FramesSource {
    fn of(ds: &Dataset, frames: usize) -> FramesSource {
        FramesSource {
            dir: ds.dir.clone(),
            frames,
            seed: ds.meta.config.seed,
            houses: ds.meta.houses.len(),
        }
    }
}

/// `encoder.json`: what a pretrained trunk is and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderMeta {
    /// [`ENCODER_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Square input side S (the frames' size).
    pub image_size: i64,
    /// Output channels C.
    pub channels: i64,
    /// Output grid g.
    pub grid: i64,
    /// Input normalisation (on `[0, 1]` RGB), applied before `trunk.pt`.
    pub normalisation: Normalisation,
    /// The label set of the heads.
    pub labels: LabelSet,
    /// FNV-1a hash (hex) of `trunk.pt`.
    pub trunk_fnv1a: String,
    /// FNV-1a hash (hex) of `heads.pt`, for encoders saved with their heads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heads_fnv1a: Option<String>,
    /// The run's settings (layers included).
    pub config: PretrainConfig,
    /// Training frames.
    pub train_frames: FramesSource,
    /// Held-out frames.
    pub val_frames: Option<FramesSource>,
    /// Early-stop frames (absent: none).
    #[serde(default)]
    pub early_stop_frames: Option<FramesSource>,
    /// Per-epoch losses.
    pub history: Vec<EpochRow>,
    /// The epoch whose parameters were kept: the lowest early-stop loss (absent: no early
    /// stopping, the last epoch's).
    #[serde(default)]
    pub chosen_epoch: Option<usize>,
    /// The held-out report of the kept parameters.
    pub report: Option<EvalReport>,
    /// Wall time of the run (s).
    pub wall_s: f64,
}

impl EncoderMeta {
    /// Reads `dir/encoder.json`.
    ///
    /// # Errors
    /// [`PretrainError::NotEncoder`] when it is missing, malformed or from another version.
    pub fn read(dir: &Path) -> Result<EncoderMeta, PretrainError> {
        let path = dir.join(ENCODER_FILE);
        let not = |why: String| PretrainError::NotEncoder {
            path: path.clone(),
            why,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| not(e.to_string()))?;
        let meta: EncoderMeta = serde_json::from_str(&text).map_err(|e| not(e.to_string()))?;
        if meta.schema_version != ENCODER_SCHEMA_VERSION {
            return Err(not(format!(
                "schema_version {} (this build reads {ENCODER_SCHEMA_VERSION})",
                meta.schema_version
            )));
        }
        Ok(meta)
    }
}

/// Saves `module` as `out/name` (through a temporary file) and returns its FNV-1a hash.
fn save_module(module: &tch::CModule, out: &Path, name: &str) -> Result<String, PretrainError> {
    let path = out.join(name);
    let tmp = out.join(format!(".{name}.{}.tmp", std::process::id()));
    module.save(&tmp)?;
    let bytes = std::fs::read(&tmp).map_err(|error| IoError {
        path: tmp.clone(),
        error,
    })?;
    std::fs::rename(&tmp, &path).map_err(|error| IoError {
        path: path.clone(),
        error,
    })?;
    Ok(crate::hash::fnv1a_hex(&bytes))
}

/// The shipped encoder folder (`models/encoder-cpu`), found as [`crate::io::locate`] finds
/// shipped files.
///
/// # Errors
/// It is in none of the places looked.
pub fn shipped_encoder() -> Result<PathBuf, IoError> {
    crate::io::locate(Path::new(SHIPPED_ENCODER))
}

/// The shipped encoder folder, relative to the repository root (as checkpoints record it).
pub const SHIPPED_ENCODER: &str = "models/encoder-cpu";

/// The `cpu` preset network for `task` and `encoder`, with the pretrained trunk in `trunk`
/// when given (else the CNN trained from scratch).
///
/// # Errors
/// `trunk` holds no readable encoder.
pub fn cpu_net(
    task: crate::task::TaskKind,
    encoder: crate::policy::EncoderKind,
    trunk: Option<&Path>,
) -> Result<NetConfig, PretrainError> {
    let mut net = NetConfig::preset(crate::policy::Preset::Cpu, task, encoder);
    if let Some(dir) = trunk {
        use_trunk(&mut net, dir)?;
    }
    Ok(net)
}

/// Points `net` at the pretrained trunk in `dir` (a relative path is found as
/// [`crate::io::locate`] finds shipped files): its input size, output map and
/// normalisation, loaded frozen when the network is built (which checks the file's hash and
/// output shape).
///
/// # Errors
/// `dir` holds no readable encoder.
pub fn use_trunk(net: &mut NetConfig, dir: &Path) -> Result<(), PretrainError> {
    let found = crate::io::locate(dir).map_err(|e| PretrainError::NotEncoder {
        path: dir.to_path_buf(),
        why: e.error.to_string(),
    })?;
    let meta = EncoderMeta::read(&found)?;
    net.image_size = meta.image_size;
    net.trunk = TrunkConfig::Pretrained {
        path: dir.join(TRUNK_FILE),
        channels: meta.channels,
        grid: meta.grid,
        normalisation: meta.normalisation,
        file_fnv1a: Some(meta.trunk_fnv1a),
        detector: meta.heads_fnv1a.map(|hash| crate::policy::DetectorConfig {
            path: dir.join(HEADS_FILE),
            categories: meta.labels.categories.clone(),
            classes: (meta.labels.categories.len() + meta.labels.structure.len()) as i64,
            file_fnv1a: Some(hash),
        }),
    };
    Ok(())
}

/// Checks that `ds` has square frames and a grid the trunk of `cfg` produces; returns the side.
fn check_fit(ds: &Dataset, cfg: &PretrainConfig) -> Result<i64, PretrainError> {
    let c = &ds.meta.config;
    if c.width != c.height {
        return Err(PretrainError::Shape {
            path: ds.dir.clone(),
            why: format!(
                "frames are {}x{}; the trunk needs square frames",
                c.width, c.height
            ),
        });
    }
    let side = i64::from(c.width);
    let (_, g) = cfg.feature_map(side);
    if g != i64::from(c.grid) {
        return Err(PretrainError::Shape {
            path: ds.dir.clone(),
            why: format!(
                "the label grid is {0}x{0} but the trunk maps a {side}x{side} frame to {g}x{g} \
                 (make the frames with --grid {g}, or change --layers)",
                c.grid
            ),
        });
    }
    Ok(side)
}

/// What a finished run hands back before it is saved.
#[derive(Debug)]
pub struct Pretrained {
    /// The trained encoder.
    pub net: EncoderNet,
    /// Its metadata (hash filled in by [`save`]).
    pub meta: EncoderMeta,
}

/// Refuses early-stop frames that share a house with the held-out report's frames (the
/// choice of epoch would then see the report's houses).
fn check_disjoint(val: &Dataset, early_stop: &Dataset) -> Result<(), PretrainError> {
    let report: std::collections::HashSet<&str> =
        val.meta.houses.iter().map(|h| h.hash.as_str()).collect();
    match early_stop
        .meta
        .houses
        .iter()
        .find(|h| report.contains(h.hash.as_str()))
    {
        Some(h) => Err(PretrainError::Config {
            field: "early_stop",
            value: early_stop.dir.display().to_string(),
            why: format!(
                "house {} is also in the held-out report's frames ({}); early-stop frames must \
                 come from other houses",
                h.id,
                val.dir.display()
            ),
        }),
        None => Ok(()),
    }
}

/// Trains an encoder on `train`, evaluating it on `val` (the report's frames) and on
/// `early_stop` (the frames that choose the epoch) after every epoch; `progress` is called with
/// (batches done, batches in all, running loss).
///
/// # Errors
/// A bad config; datasets that do not fit the trunk or each other (size, grid, label set);
/// early-stop frames sharing a house with `val`.
pub fn pretrain(
    cfg: &PretrainConfig,
    train: &Dataset,
    val: Option<&Dataset>,
    early_stop: Option<&Dataset>,
    progress: &mut dyn FnMut(usize, usize, f64),
) -> Result<Pretrained, PretrainError> {
    cfg.validate()?;
    let started = std::time::Instant::now();
    let side = check_fit(train, cfg)?;
    let labels = train.meta.labels.clone();
    for v in val.iter().chain(&early_stop) {
        let c = &train.meta.config;
        v.check_shape(c.width, c.height, c.grid, &labels)?;
    }
    if let (Some(v), Some(e)) = (val, early_stop) {
        check_disjoint(v, e)?;
    }
    let threads = match cfg.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    tch::set_num_threads(threads as i32);
    let data = FrameTensors::load(train)?;
    let held_out = val.map(FrameTensors::load).transpose()?;
    let stop_frames = early_stop.map(FrameTensors::load).transpose()?;
    let net = EncoderNet::new(cfg, labels.num_categories(), labels.num_classes());
    let sets = HeldOut {
        report: held_out.as_ref(),
        early_stop: stop_frames.as_ref(),
    };
    let Fitted {
        history,
        chosen_epoch,
    } = fit(&net, cfg, &data, sets, progress)?;
    let n = data.len();
    let report = held_out
        .as_ref()
        .map(|v| metrics::evaluate(&net, v, &labels));
    let (channels, grid) = cfg.feature_map(side);
    let meta = EncoderMeta {
        schema_version: ENCODER_SCHEMA_VERSION,
        image_size: side,
        channels,
        grid,
        normalisation: net.norm,
        labels,
        trunk_fnv1a: String::new(),
        heads_fnv1a: None,
        config: cfg.clone(),
        train_frames: FramesSource::of(train, n),
        val_frames: val
            .zip(held_out.as_ref())
            .map(|(d, t)| FramesSource::of(d, t.len())),
        early_stop_frames: early_stop
            .zip(stop_frames.as_ref())
            .map(|(d, t)| FramesSource::of(d, t.len())),
        history,
        chosen_epoch,
        report,
        wall_s: started.elapsed().as_secs_f64(),
    };
    Ok(Pretrained { net, meta })
}

/// Writes `trunk.pt`, `encoder.json` and `report.md` into `out` (created if needed); each
/// file goes to a temporary name first. Refuses a folder that already holds an encoder.
///
/// # Errors
/// `out` already holds `encoder.json`; tracing or writing fails.
pub fn save(p: &mut Pretrained, out: &Path) -> Result<(), PretrainError> {
    let existing = out.join(ENCODER_FILE);
    if existing.exists() {
        return Err(PretrainError::Shape {
            path: existing,
            why: "already exists; choose another --out (nothing was overwritten)".into(),
        });
    }
    std::fs::create_dir_all(out).map_err(|error| IoError {
        path: out.to_path_buf(),
        error,
    })?;
    let trunk = p.net.trace_trunk(p.meta.image_size)?;
    p.meta.trunk_fnv1a = save_module(&trunk, out, TRUNK_FILE)?;
    let heads = p.net.trace_heads(p.meta.grid)?;
    p.meta.heads_fnv1a = Some(save_module(&heads, out, HEADS_FILE)?);
    let json = serde_json::to_vec_pretty(&p.meta).expect("encoder metadata serialises");
    write_atomic(
        &out.join("report.md"),
        metrics::report_markdown(&p.meta).as_bytes(),
    )?;
    write_atomic(&existing, &json)?;
    Ok(())
}
