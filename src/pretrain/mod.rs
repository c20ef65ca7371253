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
mod metrics;
#[cfg(test)]
mod tests;

pub use crate::stats::average_precision;
pub use augment::{Augment, Jitter};
pub use metrics::{CategoryAp, EvalReport};

use crate::dataset::{Dataset, DatasetError, LabelSet, Shard};
use crate::io::{write_atomic, IoError};
use crate::policy::trunk::{build_convs, conv_stack, normalise};
use crate::policy::{ConvLayer, NetConfig, Normalisation, TrunkConfig, CLIP_NORMALISATION};
use rand::seq::SliceRandom;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use tch::nn::{self, Module, OptimizerConfig};
use tch::{Device, Kind, Reduction, Tensor};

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

/// A whole frames dataset as tensors (`N` frames, `C` categories, `G × G` cells).
#[derive(Debug)]
pub struct FrameTensors {
    /// `[N, 3, H, W] u8`.
    pub images: Tensor,
    /// Visible within 1 m, `[N, C] f32` multi-hot.
    pub near: Tensor,
    /// In view at any distance, `[N, C] f32` multi-hot.
    pub in_view: Tensor,
    /// Cell classes, `[N, G, G] i64`.
    pub cells: Tensor,
    /// Mean cell depth (m), `[N, G, G] f32`.
    pub depth: Tensor,
    /// 1 where at least half of a cell's pixels have a valid depth, `[N, G, G] f32`.
    pub depth_mask: Tensor,
}

impl FrameTensors {
    /// Every complete shard of `ds`, in shard order.
    ///
    /// # Errors
    /// A damaged shard, or a dataset without a complete shard.
    pub fn load(ds: &Dataset) -> Result<FrameTensors, PretrainError> {
        let shards = ds.complete_shards()?;
        if shards.is_empty() {
            return Err(PretrainError::Shape {
                path: ds.dir.clone(),
                why: "no complete shard (run `promptnav dataset frames` first)".into(),
            });
        }
        let parts = shards
            .iter()
            .map(|&k| ds.read_shard(k).map(|s| Self::from_shard(&s, ds)))
            .collect::<Result<Vec<_>, _>>()?;
        let cat = |f: fn(&FrameTensors) -> &Tensor| {
            Tensor::cat(&parts.iter().map(f).collect::<Vec<_>>(), 0)
        };
        Ok(FrameTensors {
            images: cat(|p| &p.images),
            near: cat(|p| &p.near),
            in_view: cat(|p| &p.in_view),
            cells: cat(|p| &p.cells),
            depth: cat(|p| &p.depth),
            depth_mask: cat(|p| &p.depth_mask),
        })
    }

    fn from_shard(s: &Shard, ds: &Dataset) -> FrameTensors {
        let n = s.len() as i64;
        let c = ds.meta.labels.num_categories() as i64;
        let g = i64::from(ds.meta.config.grid);
        let grid = |v: &[f32]| Tensor::of_slice(v).view([n, g, g]);
        let cells: Vec<i64> = s.cells.iter().map(|&x| i64::from(x)).collect();
        let valid = grid(&s.depth_valid);
        FrameTensors {
            images: Tensor::of_slice(&s.rgb)
                .view([n, s.height as i64, s.width as i64, 3])
                .permute(&[0, 3, 1, 2])
                .contiguous(),
            near: Tensor::of_slice(&s.near).view([n, c]).to_kind(Kind::Float),
            in_view: Tensor::of_slice(&s.in_view)
                .view([n, c])
                .to_kind(Kind::Float),
            cells: Tensor::of_slice(&cells).view([n, g, g]),
            depth: grid(&s.depth_m),
            depth_mask: valid.ge(0.5).to_kind(Kind::Float),
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.images.size()[0] as usize
    }

    /// Whether there is no frame.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The frames at `index` (a `[B] i64` tensor), mirrored where `flip` (`[B] bool`) is set.
    fn batch(&self, index: &Tensor, flip: Option<&Tensor>) -> FrameTensors {
        let pick = |t: &Tensor| t.index_select(0, index);
        let b = FrameTensors {
            images: pick(&self.images),
            near: pick(&self.near),
            in_view: pick(&self.in_view),
            cells: pick(&self.cells),
            depth: pick(&self.depth),
            depth_mask: pick(&self.depth_mask),
        };
        let Some(flip) = flip else { return b };
        let mirror = |t: &Tensor| {
            let shape: Vec<i64> = std::iter::once(-1)
                .chain(std::iter::repeat_n(1, t.dim() - 1))
                .collect();
            let last = t.dim() as i64 - 1;
            t.flip(&[last]).where_self(&flip.view(&shape[..]), t)
        };
        FrameTensors {
            images: mirror(&b.images),
            cells: mirror(&b.cells),
            depth: mirror(&b.depth),
            depth_mask: mirror(&b.depth_mask),
            ..b
        }
    }
}

/// The trunk and its three heads.
#[derive(Debug)]
pub struct EncoderNet {
    vs: nn::VarStore,
    convs: Vec<nn::Conv2D>,
    presence: nn::Linear,
    cells: nn::Conv2D,
    depth: nn::Conv2D,
    norm: Normalisation,
    layers: Vec<ConvLayer>,
    categories: i64,
}

/// The heads' outputs for a batch.
struct Heads {
    near: Tensor,
    in_view: Tensor,
    cells: Tensor,
    depth: Tensor,
}

/// One batch's losses (scalars), weighted total first.
struct Losses {
    total: Tensor,
    parts: [Tensor; 4],
}

impl EncoderNet {
    /// A freshly initialised encoder for `categories` categories and `classes` cell classes,
    /// parameters drawn from `seed`.
    pub fn new(cfg: &PretrainConfig, categories: usize, classes: usize) -> EncoderNet {
        crate::policy::seeded(cfg.seed, || {
            let vs = nn::VarStore::new(Device::Cpu);
            let root = vs.root();
            let convs = build_convs(&(&root / "trunk"), &cfg.layers);
            let c = cfg.layers.last().map_or(3, |l| l.out_channels);
            let categories = categories as i64;
            let head =
                |name: &str, out| nn::conv2d(&root / name, c, out, 1, nn::ConvConfig::default());
            let presence = nn::linear(
                &root / "presence",
                2 * c,
                2 * categories,
                Default::default(),
            );
            let cells = head("cells", classes as i64);
            let depth = head("depth", 1);
            EncoderNet {
                vs,
                convs,
                presence,
                cells,
                depth,
                norm: CLIP_NORMALISATION,
                layers: cfg.layers.clone(),
                categories,
            }
        })
    }

    /// `[B, 3, S, S] u8` → the trunk's `[B, C, g, g]` features.
    pub fn features(&self, images: &Tensor) -> Tensor {
        conv_stack(&self.convs, normalise(images, &self.norm))
    }

    fn heads(&self, f: &Tensor) -> Heads {
        let pooled = Tensor::cat(
            &[
                f.mean_dim(&[2, 3][..], false, Kind::Float),
                f.amax(&[2, 3], false),
            ],
            1,
        );
        let p = self.presence.forward(&pooled);
        let c = self.categories;
        Heads {
            near: p.narrow(1, 0, c),
            in_view: p.narrow(1, c, c),
            cells: self.cells.forward(f),
            depth: self.depth.forward(f).squeeze_dim(1),
        }
    }

    fn losses(&self, b: &FrameTensors, w: &LossWeights) -> Losses {
        let h = self.heads(&self.features(&b.images));
        let bce = |logits: &Tensor, target: &Tensor| {
            logits.binary_cross_entropy_with_logits::<Tensor>(target, None, None, Reduction::Mean)
        };
        let near = bce(&h.near, &b.near);
        let in_view = bce(&h.in_view, &b.in_view);
        let cells =
            h.cells
                .cross_entropy_loss::<Tensor>(&b.cells, None, Reduction::Mean, -100, 0.0);
        let depth = (h.depth.smooth_l1_loss(&b.depth, Reduction::None, 1.0) * &b.depth_mask)
            .sum(Kind::Float)
            / b.depth_mask.sum(Kind::Float).clamp_min(1.0);
        let total = &near * w.near + &in_view * w.in_view + &cells * w.cells + &depth * w.depth;
        Losses {
            total,
            parts: [near, in_view, cells, depth],
        }
    }

    /// The trunk as TorchScript: normalised `[B, 3, S, S]` float → `[B, C, g, g]`, its weights
    /// baked in as constants (so nothing in it can be trained).
    ///
    /// # Errors
    /// libtorch fails to trace.
    pub fn trace_trunk(&self, side: i64) -> Result<tch::CModule, PretrainError> {
        let weights: Vec<(Tensor, Option<Tensor>)> = self
            .convs
            .iter()
            .map(|c| {
                (
                    c.ws.detach().copy(),
                    c.bs.as_ref().map(|b| b.detach().copy()),
                )
            })
            .collect();
        let layers = self.layers.clone();
        let example = Tensor::zeros(&[1, 3, side, side], (Kind::Float, Device::Cpu));
        let module = tch::no_grad(|| {
            tch::CModule::create_by_tracing("Trunk", "forward", &[example], &mut |x| {
                let y = weights
                    .iter()
                    .zip(&layers)
                    .fold(x[0].shallow_clone(), |y, ((w, b), l)| {
                        y.conv2d(
                            w,
                            b.as_ref(),
                            &[l.stride, l.stride],
                            &[l.kernel / 2, l.kernel / 2],
                            &[1, 1],
                            1,
                        )
                        .relu()
                    });
                vec![y]
            })
        })?;
        Ok(module)
    }
}

impl EncoderNet {
    /// The presence and cell heads as TorchScript (the goal detector): the trunk's
    /// `[B, C, g, g]` features → `[B, 2·N + M·g·g]` (N "within 1 m" logits, N "in view"
    /// logits, then the M cell-class logit maps flattened class by class), weights baked in.
    ///
    /// # Errors
    /// libtorch fails to trace.
    pub fn trace_heads(&self, grid: i64) -> Result<tch::CModule, PretrainError> {
        let c = self.layers.last().map_or(3, |l| l.out_channels);
        let copy = |t: &Tensor| t.detach().copy();
        let (pw, pb) = (copy(&self.presence.ws), self.presence.bs.as_ref().map(copy));
        let (cw, cb) = (copy(&self.cells.ws), self.cells.bs.as_ref().map(copy));
        let example = Tensor::zeros(&[1, c, grid, grid], (Kind::Float, Device::Cpu));
        let module = tch::no_grad(|| {
            tch::CModule::create_by_tracing("Heads", "forward", &[example], &mut |x| {
                let f = &x[0];
                let pooled = Tensor::cat(
                    &[
                        f.mean_dim(&[2, 3][..], false, Kind::Float),
                        f.amax(&[2, 3], false),
                    ],
                    1,
                );
                let presence = pooled.linear(&pw, pb.as_ref());
                let cells = f.conv2d(&cw, cb.as_ref(), &[1, 1], &[0, 0], &[1, 1], 1);
                vec![Tensor::cat(&[presence, cells.flatten(1, -1)], 1)]
            })
        })?;
        Ok(module)
    }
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
    Ok(format!("{:016x}", crate::hash::fnv1a(&bytes)))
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

/// The frames evaluated after every epoch (neither is ever augmented).
#[derive(Debug, Clone, Copy, Default)]
struct HeldOut<'a> {
    /// The report's frames: their loss is recorded, never used to choose.
    report: Option<&'a FrameTensors>,
    /// The frames whose loss chooses the epoch kept.
    early_stop: Option<&'a FrameTensors>,
}

/// What [`fit`] hands back.
#[derive(Debug)]
struct Fitted {
    history: Vec<EpochRow>,
    /// The epoch whose parameters `net` holds at the end (with early-stop frames).
    chosen_epoch: Option<usize>,
}

/// The epoch with the lowest early-stop loss so far, with a detached copy of its parameters.
struct Best {
    loss: f64,
    epoch: usize,
    params: Vec<(String, Tensor)>,
}

impl Best {
    fn of(vs: &nn::VarStore, loss: f64, epoch: usize) -> Best {
        let params = vs
            .variables()
            .into_iter()
            .map(|(k, v)| (k, v.detach().copy()))
            .collect();
        Best {
            loss,
            epoch,
            params,
        }
    }

    /// Puts the saved parameters back into `vs`; returns the epoch.
    fn restore(self, vs: &nn::VarStore) -> usize {
        let now = vs.variables();
        tch::no_grad(|| {
            for (name, value) in &self.params {
                now[name].shallow_clone().copy_(value);
            }
        });
        self.epoch
    }
}

/// Trains `net` on `data` for up to `cfg.epochs` epochs (Adam, shuffled batches, per-frame
/// mirroring and [`augment`]ation), taking the held-out losses after each; with early-stop
/// frames, keeps the parameters of the epoch with the lowest early-stop loss (the earlier one
/// on a tie) and stops after `cfg.patience` epochs without a new lowest.
///
/// # Errors
/// libtorch cannot build the optimiser.
fn fit(
    net: &EncoderNet,
    cfg: &PretrainConfig,
    data: &FrameTensors,
    held_out: HeldOut<'_>,
    progress: &mut dyn FnMut(usize, usize, f64),
) -> Result<Fitted, PretrainError> {
    let mut opt = nn::Adam::default().build(&net.vs, cfg.learning_rate)?;
    let mut rng = crate::seeding::rng(cfg.seed, "pretrain", 0);
    let n = data.len();
    let side = data.images.size()[3];
    let per_epoch = n.div_ceil(cfg.batch_size);
    let mut history = Vec::with_capacity(cfg.epochs);
    let mut best: Option<Best> = None;
    for epoch in 1..=cfg.epochs {
        let t0 = std::time::Instant::now();
        let mut order: Vec<i64> = (0..n as i64).collect();
        order.shuffle(&mut rng);
        let (mut sum, mut parts) = (0.0, [0.0; 4]);
        for (b, chunk) in order.chunks(cfg.batch_size).enumerate() {
            let batch = train_batch(data, chunk, cfg, side, &mut rng);
            let l = net.losses(&batch, &cfg.loss_weights);
            opt.backward_step(&l.total);
            sum += l.total.double_value(&[]);
            for (acc, p) in parts.iter_mut().zip(&l.parts) {
                *acc += p.double_value(&[]);
            }
            progress(
                (epoch - 1) * per_epoch + b + 1,
                cfg.epochs * per_epoch,
                sum / (b + 1) as f64,
            );
        }
        let secs = t0.elapsed().as_secs_f64();
        let loss = |v: &FrameTensors| metrics::mean_loss(net, v, &cfg.loss_weights);
        let val_loss = held_out.report.map(loss);
        let early_stop_loss = held_out.early_stop.map(loss);
        history.push(EpochRow {
            epoch,
            train_loss: sum / per_epoch as f64,
            train_parts: parts.map(|p| p / per_epoch as f64),
            val_loss,
            early_stop_loss,
            frames_per_s: n as f64 / secs.max(1e-9),
        });
        let Some(l) = early_stop_loss else { continue };
        if best.as_ref().is_none_or(|b| l < b.loss) {
            best = Some(Best::of(&net.vs, l, epoch));
        }
        let since = epoch - best.as_ref().map_or(epoch, |b| b.epoch);
        if cfg.patience > 0 && since >= cfg.patience {
            break;
        }
    }
    let chosen_epoch = best.map(|b| b.restore(&net.vs));
    Ok(Fitted {
        history,
        chosen_epoch,
    })
}

/// The training batch of the frames `chunk`: mirrored with probability ½ each (when
/// `cfg.flip`), then augmented (when `cfg.augment` is on); the draws come from `rng` in that
/// order, nothing drawn for what is off.
fn train_batch<R: Rng>(
    data: &FrameTensors,
    chunk: &[i64],
    cfg: &PretrainConfig,
    side: i64,
    rng: &mut R,
) -> FrameTensors {
    let flips: Vec<bool> = chunk
        .iter()
        .map(|_| cfg.flip && rng.random_bool(0.5))
        .collect();
    let flip = Tensor::of_slice(&flips);
    let batch = data.batch(&Tensor::of_slice(chunk), Some(&flip));
    if cfg.augment.is_off() {
        return batch;
    }
    let jitters: Vec<Jitter> = chunk.iter().map(|_| cfg.augment.draw(side, rng)).collect();
    FrameTensors {
        images: augment::apply(&batch.images, &jitters),
        ..batch
    }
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
