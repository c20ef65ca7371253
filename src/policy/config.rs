//! The serde description of a network ([`NetConfig`]) and its two presets, `paper` and `cpu`.
//!
//! Everything that changes a parameter's shape or the input pipeline is a field here, so a
//! checkpoint's `network.json` rebuilds exactly the network that wrote it.
//!
//! # The `cpu` preset, measured
//!
//! `examples/policy_speed.rs` on the shared 2-vCPU development VM (libtorch 1.13 from Debian
//! with OpenBLAS, ObjectNav, codebook encoder, one libtorch thread, other users' builds
//! running: load average 2.5–3). *train* = one PPO pass (forward from stored `u8` images to
//! logits and values, backward) over a 32 × 8 rollout, in frames/s; *act* = one no-gradient
//! rollout step for 8 envs, in frames/s. "4L" = four stride-2 convolutions
//! (16 k5, 32 k3, 64 k3, 64 k3), "3L" = the first three.
//!
//! | candidate | input | grid | flat | GRU | parameters | train | act |
//! |---|---|---|---|---|---|---|---|
//! | `paper` (32…512, five k3) | 224 | 7 | 1568 | 512 | 4.95 M | 18 | 74 |
//! | 128 / 4L / 256 | 128 | 8 | 2048 | 256 | 1.91 M | 202 | 712 |
//! | 96 / 4L / 256 | 96 | 6 | 1152 | 256 | 1.22 M | 362 | 1187 |
//! | 64 / 3L / 256 | 64 | 8 | 2048 | 256 | 1.87 M | 705 | 1686 |
//! | 64 / 4L / 256 | 64 | 4 | 512 | 256 | 0.73 M | 934 | 2248 |
//! | **64 / 4L / 128** | **64** | **4** | **512** | **128** | **0.36 M** | **1015** | **2551** |
//! | 48 / 3L / 128 | 48 | 6 | 1152 | 128 | 0.57 M | 1388 | 3218 |
//!
//! With two threads the same run gave erratic numbers (the other users' jobs took the second
//! core; e.g. 544 train / 962 act for the chosen row), so one learner thread per core is the
//! setting to plan with. The `cpu` preset is the bold row: 64×64 input, four stride-2
//! convolutions to a 4×4×64 map, the EmbCLIP compressor and combiner widths unchanged
//! (128 → 32), GRU 128. With 4 PPO epochs an env step costs the learner about
//! 1/2551 + 4/1015 s ≈ 4.3 ms, i.e. ≈ 230 env steps/s on one core — the same order as the
//! renderer on the other core (`docs/houses-and-rendering.md#render-quality`: ≈ 290 frames/s
//! with the fast quality settings), so neither waits long for the other. The `paper` preset
//! (from-scratch CNN at 224×224) is ≈ 55× slower to train here: it is for GPUs, or use a frozen
//! pretrained trunk.

use crate::task::TaskKind;
use serde::{Deserialize, Serialize};

use super::PolicyError;

/// Number of ObjectNav target categories (the goal embedding's rows).
pub const NUM_TARGETS: i64 = 16;

/// Number of discrete actions (the actor's outputs).
pub const NUM_ACTIONS: i64 = crate::task::Action::ALL.len() as i64;

/// CLIP's per-channel RGB statistics (on `[0, 1]` values), the paper's input normalisation.
pub const CLIP_NORMALISATION: Normalisation = Normalisation {
    mean: [0.481_454_66, 0.457_827_5, 0.408_210_73],
    std: [0.268_629_54, 0.261_302_58, 0.275_777_11],
};

/// The two presets (a label recorded in checkpoints; the sizes are the other fields).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The paper's sizes: 224×224 input, 7×7 feature map, GRU 512.
    Paper,
    /// Small enough to train usefully on a 2-core CPU (see the module doc).
    Cpu,
    /// Anything else (tests, experiments).
    Custom,
}

/// How the reward-weight vector enters the GRU (`docs/policy-and-training.md#weight-encoders`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EncoderKind {
    /// Linear(K→20), ReLU, Linear(20→30), softmax → convex combination of 30 learnable codes
    /// of width 12K (the paper's method).
    Codebook,
    /// Integer weights 0–9, each through one shared Embedding(30, 12) → 12K.
    Lookup,
    /// The K weights themselves.
    Raw,
    /// No weight input (the Prioritized EmbCLIP baseline, trained with fixed weights).
    None,
}

impl EncoderKind {
    /// Lower-case name, as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            EncoderKind::Codebook => "codebook",
            EncoderKind::Lookup => "lookup",
            EncoderKind::Raw => "raw",
            EncoderKind::None => "none",
        }
    }
}

/// What the critic estimates (`docs/policy-and-training.md#vector-critic`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum CriticKind {
    /// One value: the return of the episode's weight-scalarised reward (the paper's).
    #[default]
    Scalar,
    /// One value per sub-reward plus one for the shared success reward (K + 1 outputs); the
    /// value an advantage uses is their weight-scalarisation (`env::scalarize`), and each
    /// output learns its own component's return.
    Vector,
}

impl CriticKind {
    /// Lower-case name, as in JSON and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            CriticKind::Scalar => "scalar",
            CriticKind::Vector => "vector",
        }
    }

    /// Whether this is the scalar critic (which `network.json` leaves out, so files from before
    /// the vector critic read as they were written).
    pub fn is_scalar(&self) -> bool {
        *self == CriticKind::Scalar
    }
}

/// Per-channel normalisation applied to `[0, 1]` RGB: `(x − mean) / std`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    /// Mean per channel (R, G, B).
    pub mean: [f64; 3],
    /// Standard deviation per channel (R, G, B), positive.
    pub std: [f64; 3],
}

/// One convolution of the from-scratch CNN trunk (padding `kernel / 2`, then ReLU).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvLayer {
    /// Output channels.
    pub out_channels: i64,
    /// Square kernel size.
    pub kernel: i64,
    /// Stride.
    pub stride: i64,
}

/// The visual trunk: what turns an RGB frame into a `C × g × g` feature map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrunkConfig {
    /// A CNN trained from scratch with the rest of the network.
    Cnn {
        /// The convolutions, input first.
        layers: Vec<ConvLayer>,
        /// Input normalisation.
        normalisation: Normalisation,
    },
    /// A frozen pretrained trunk: a TorchScript module (e.g. CLIP RN50 without its attention
    /// pool) mapping a normalised `[B, 3, S, S]` float batch to `[B, channels, grid, grid]`.
    /// Run in eval mode without gradients; its features are what the rollout buffer stores.
    Pretrained {
        /// The TorchScript file.
        path: std::path::PathBuf,
        /// Output channels (2048 for CLIP RN50).
        channels: i64,
        /// Output spatial size (7 for CLIP RN50 at 224×224).
        grid: i64,
        /// The normalisation the module expects.
        normalisation: Normalisation,
        /// FNV-1a hash (hex) of the file's bytes, filled in when the network is built, so a
        /// checkpoint refuses a different file at the same path.
        #[serde(default)]
        file_fnv1a: Option<String>,
        /// The pretrained heads on the trunk's features (a goal detector), when the encoder
        /// folder has them.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        detector: Option<DetectorConfig>,
    },
}

/// The frozen heads a pretrained encoder was trained with, as a TorchScript module mapping
/// the trunk's `[B, C, g, g]` features to `[B, 2·N + M·g·g]`: per category the logits of
/// "visible within 1 m" (N), of "in view" (N), then the cell-class logit maps (M classes, the
/// categories first, each g × g).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectorConfig {
    /// The TorchScript file.
    pub path: std::path::PathBuf,
    /// Category names in the heads' order (N of them).
    pub categories: Vec<String>,
    /// Cell classes M (the categories, then floor, wall, …).
    pub classes: i64,
    /// FNV-1a hash (hex) of the file's bytes (filled in when the network is built).
    #[serde(default)]
    pub file_fnv1a: Option<String>,
}

impl TrunkConfig {
    /// The input normalisation.
    pub fn normalisation(&self) -> &Normalisation {
        match self {
            TrunkConfig::Cnn { normalisation, .. }
            | TrunkConfig::Pretrained { normalisation, .. } => normalisation,
        }
    }
}

/// Sizes of the codebook encoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CodebookConfig {
    /// Number of codes (30).
    pub codes: i64,
    /// Hidden width of the MLP (20).
    pub hidden: i64,
    /// Code width per objective (12, so codes are 12K wide).
    pub width_per_objective: i64,
}

/// Sizes of the lookup-table encoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LookupConfig {
    /// Integer levels a weight may take (10: 0–9).
    pub levels: i64,
    /// Rows of the shared table (30; only the first `levels` are used, as in the code).
    pub rows: i64,
    /// Embedding width per objective (12).
    pub width: i64,
}

/// Everything needed to build a network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetConfig {
    /// The task: fixes K and whether there is a goal branch (ObjectNav) or not (FleeNav).
    pub task: TaskKind,
    /// The reward-weight encoder.
    pub encoder: EncoderKind,
    /// The preset these sizes came from.
    pub preset: Preset,
    /// Side of the square policy image (pixels); frames are resized to it (bilinear).
    pub image_size: i64,
    /// The visual trunk.
    pub trunk: TrunkConfig,
    /// Compressor hidden channels (1×1 conv C→this, 128).
    pub compressor_hidden: i64,
    /// Compressor output channels (32).
    pub compressor_out: i64,
    /// Goal embedding width (32), ObjectNav only.
    pub goal_embedding: i64,
    /// Goal–vision combiner hidden channels (128), ObjectNav only.
    pub combiner_hidden: i64,
    /// Combiner output channels (32), ObjectNav only.
    pub combiner_out: i64,
    /// GRU hidden size (512 in the paper).
    pub gru_hidden: i64,
    /// Codebook encoder sizes (used when `encoder` is `codebook`).
    pub codebook: CodebookConfig,
    /// Lookup encoder sizes (used when `encoder` is `lookup`).
    pub lookup: LookupConfig,
    /// Feed an Embedding(7, 6) of the previous action (row 6 = none, at episode starts) to the
    /// GRU. The released training scripts turn it off
    /// (`docs/decisions.md#previous-action-embedding`).
    pub prev_action_embedding: bool,
    /// Goal-perception heads on the GRU output ([`AUX_LABELS`] logits: a goal instance is in
    /// view; End here would succeed), trained from the simulator's labels as auxiliary tasks.
    /// They never feed the actor: at evaluation the policy sees only its observations.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub aux_heads: bool,
    /// Feed the frozen detector's outputs for the episode's target to the GRU (ObjectNav, a
    /// pretrained trunk with a `detector`): its "within 1 m" and "in view" logits and its g × g
    /// cell-logit map, 2 + g² numbers computed from the frame alone (explicit goal detection,
    /// `docs/policy-and-training.md#goal-heads`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub goal_detector: bool,
    /// The stop head: End is played exactly where the "End would succeed" head gives at
    /// least this probability, and never elsewhere, in training rollouts and whenever the
    /// checkpoint is played (`agents::StopRule::Head`). The actor then only moves the robot.
    /// Adds no parameters, so a fine-tune may set it on a network trained without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_head: Option<f32>,
    /// The stop head with two ways to End (`agents::StopRule::Override`): End is played
    /// where the head gives at least this probability, and elsewhere the actor may still
    /// sample End itself. At most one of `end_head` and `end_override` is set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_override: Option<f32>,
    /// ADVISOR's auxiliary actor (Weihs et al., NeurIPS 2021): a second action head on the
    /// GRU output, trained only to imitate the expert. How well it can imitate a state weighs
    /// imitation against PPO's loss there (`train::BcConfig::advisor_alpha`). It never acts.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub advisor_head: bool,
    /// The critic: one scalar value or one per reward component ([`CriticKind`]).
    #[serde(default, skip_serializing_if = "CriticKind::is_scalar")]
    pub critic: CriticKind,
}

/// The goal-perception labels the auxiliary heads predict, in output order.
pub const AUX_LABELS: [&str; 2] = ["goal_in_view", "end_succeeds"];

/// The index of "End would succeed" in [`AUX_LABELS`].
pub const AUX_END_SUCCEEDS: i64 = 1;

impl NetConfig {
    /// The `paper` or `cpu` preset for a task and encoder (`Custom` gives the `cpu` sizes,
    /// labelled custom, as a starting point).
    pub fn preset(preset: Preset, task: TaskKind, encoder: EncoderKind) -> NetConfig {
        let conv = |out_channels, kernel| ConvLayer {
            out_channels,
            kernel,
            stride: 2,
        };
        let (image_size, layers, gru_hidden) = match preset {
            Preset::Paper => (
                224,
                vec![
                    conv(32, 3),
                    conv(64, 3),
                    conv(128, 3),
                    conv(256, 3),
                    conv(512, 3),
                ],
                512,
            ),
            Preset::Cpu | Preset::Custom => (
                64,
                vec![conv(16, 5), conv(32, 3), conv(64, 3), conv(64, 3)],
                128,
            ),
        };
        NetConfig {
            task,
            encoder,
            preset,
            image_size,
            trunk: TrunkConfig::Cnn {
                layers,
                normalisation: CLIP_NORMALISATION,
            },
            compressor_hidden: 128,
            compressor_out: 32,
            goal_embedding: 32,
            combiner_hidden: 128,
            combiner_out: 32,
            gru_hidden,
            codebook: CodebookConfig {
                codes: 30,
                hidden: 20,
                width_per_objective: 12,
            },
            lookup: LookupConfig {
                levels: 10,
                rows: 30,
                width: 12,
            },
            prev_action_embedding: false,
            aux_heads: false,
            goal_detector: false,
            end_head: None,
            end_override: None,
            advisor_head: false,
            critic: CriticKind::Scalar,
        }
    }

    /// The stop rule the checkpoint plays with (`end_head` or `end_override`), if any.
    pub fn stop_rule(&self) -> Option<super::StopRule> {
        self.end_head
            .map(super::StopRule::Head)
            .or(self.end_override.map(super::StopRule::Override))
    }

    /// The critic's outputs: 1 (scalar) or K + 1 (vector: the K sub-rewards, then the
    /// success reward).
    pub fn value_width(&self) -> i64 {
        match self.critic {
            CriticKind::Scalar => 1,
            CriticKind::Vector => self.k() as i64 + 1,
        }
    }

    /// Number of objectives K.
    pub fn k(&self) -> usize {
        self.task.k()
    }

    /// Whether the network has the goal branch (ObjectNav).
    pub fn has_goal(&self) -> bool {
        self.task == TaskKind::ObjectNav
    }

    /// Channels and side of the trunk's feature map.
    pub fn feature_map(&self) -> (i64, i64) {
        match &self.trunk {
            TrunkConfig::Cnn { layers, .. } => {
                layers.iter().fold((3, self.image_size), |(_, side), l| {
                    (
                        l.out_channels,
                        (side + 2 * (l.kernel / 2) - l.kernel) / l.stride + 1,
                    )
                })
            }
            TrunkConfig::Pretrained { channels, grid, .. } => (*channels, *grid),
        }
    }

    /// Width of the flattened visual (and goal) embedding.
    pub fn visual_width(&self) -> i64 {
        let (_, g) = self.feature_map();
        let c = if self.has_goal() {
            self.combiner_out
        } else {
            self.compressor_out
        };
        c * g * g
    }

    /// Width of the weight embedding: 12K (codebook, lookup), K (raw), 0 (none).
    pub fn weight_width(&self) -> i64 {
        let k = self.k() as i64;
        match self.encoder {
            EncoderKind::Codebook => self.codebook.width_per_objective * k,
            EncoderKind::Lookup => self.lookup.width * k,
            EncoderKind::Raw => k,
            EncoderKind::None => 0,
        }
    }

    /// Width of the previous-action embedding (6 or 0).
    pub fn prev_action_width(&self) -> i64 {
        if self.prev_action_embedding {
            NUM_ACTIONS
        } else {
            0
        }
    }

    /// Width of the goal detector's input: 2 + g² with `goal_detector`, else 0.
    pub fn detector_width(&self) -> i64 {
        let (_, g) = self.feature_map();
        if self.goal_detector {
            2 + g * g
        } else {
            0
        }
    }

    /// GRU input width: visual + weight embedding + previous action + goal detector.
    pub fn gru_input(&self) -> i64 {
        self.visual_width() + self.weight_width() + self.prev_action_width() + self.detector_width()
    }

    /// Checks every size.
    ///
    /// # Errors
    /// [`PolicyError::BadConfig`] naming the first unusable field.
    pub fn validate(&self) -> Result<(), PolicyError> {
        let bad = |field: &str, value: String, why: &str| {
            Err(PolicyError::BadConfig {
                field: field.to_string(),
                value,
                why: why.to_string(),
            })
        };
        let positive = [
            ("image_size", self.image_size),
            ("compressor_hidden", self.compressor_hidden),
            ("compressor_out", self.compressor_out),
            ("goal_embedding", self.goal_embedding),
            ("combiner_hidden", self.combiner_hidden),
            ("combiner_out", self.combiner_out),
            ("gru_hidden", self.gru_hidden),
            ("codebook.codes", self.codebook.codes),
            ("codebook.hidden", self.codebook.hidden),
            (
                "codebook.width_per_objective",
                self.codebook.width_per_objective,
            ),
            ("lookup.levels", self.lookup.levels),
            ("lookup.width", self.lookup.width),
        ];
        for (field, v) in positive {
            if v <= 0 {
                return bad(field, v.to_string(), "must be positive");
            }
        }
        if self.lookup.rows < self.lookup.levels {
            return bad(
                "lookup.rows",
                self.lookup.rows.to_string(),
                "must be at least lookup.levels",
            );
        }
        let norm = self.trunk.normalisation();
        if norm.std.iter().any(|s| !(s.is_finite() && *s > 0.0))
            || norm.mean.iter().any(|m| !m.is_finite())
        {
            return bad(
                "trunk.normalisation",
                format!("{norm:?}"),
                "means must be finite and stds positive",
            );
        }
        match &self.trunk {
            TrunkConfig::Cnn { layers, .. } => {
                if layers.is_empty() {
                    return bad("trunk.layers", "[]".into(), "needs at least one layer");
                }
                for (i, l) in layers.iter().enumerate() {
                    if l.out_channels <= 0 || l.kernel <= 0 || l.stride <= 0 {
                        return bad(
                            &format!("trunk.layers[{i}]"),
                            format!("{l:?}"),
                            "channels, kernel and stride must be positive",
                        );
                    }
                }
            }
            TrunkConfig::Pretrained { channels, grid, .. } => {
                if *channels <= 0 || *grid <= 0 {
                    return bad(
                        "trunk",
                        format!("channels {channels}, grid {grid}"),
                        "channels and grid must be positive",
                    );
                }
            }
        }
        for (field, rule) in [
            ("end_head", self.end_head),
            ("end_override", self.end_override),
        ] {
            if let Some(p) = rule {
                if !(p > 0.0 && p < 1.0 && self.aux_heads) {
                    return bad(
                        field,
                        p.to_string(),
                        "needs the goal heads (aux_heads) and a threshold inside (0, 1)",
                    );
                }
            }
        }
        if let (Some(_), Some(p)) = (self.end_head, self.end_override) {
            return bad(
                "end_override",
                p.to_string(),
                "end_head is set too: a checkpoint plays one stop rule",
            );
        }
        let (_, g) = self.feature_map();
        if g < 1 {
            return bad(
                "image_size",
                self.image_size.to_string(),
                "too small for the trunk (feature map would be empty)",
            );
        }
        if self.goal_detector {
            let has = matches!(
                &self.trunk,
                TrunkConfig::Pretrained {
                    detector: Some(_),
                    ..
                }
            );
            if !has || !self.has_goal() {
                return bad(
                    "goal_detector",
                    "true".into(),
                    "needs an ObjectNav network whose pretrained trunk has a detector (an encoder folder with heads.pt)",
                );
            }
        }
        Ok(())
    }

    /// The fields where `self` (a checkpoint's config) and `other` (a network's) differ, one
    /// line each: `field: checkpoint X, network Y`. Empty when they are equal.
    pub fn differences(&self, other: &NetConfig) -> Vec<String> {
        let a = serde_json::to_value(self).unwrap_or_default();
        let b = serde_json::to_value(other).unwrap_or_default();
        json_differences(&a, &b, ["checkpoint", "network"])
    }
}

/// The leaves where two JSON values differ, one line each: `field: <labels[0]> A,
/// <labels[1]> B` (fields as dotted paths, array items as `[i]`), in field order.
pub(crate) fn json_differences(
    a: &serde_json::Value,
    b: &serde_json::Value,
    labels: [&str; 2],
) -> Vec<String> {
    let mut out = Vec::new();
    diff_values("", a, b, labels, &mut out);
    out
}

fn diff_values(
    path: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
    labels: [&str; 2],
    out: &mut Vec<String>,
) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let sub = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                diff_values(
                    &sub,
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                    labels,
                    out,
                );
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                diff_values(&format!("{path}[{i}]"), p, q, labels, out);
            }
        }
        _ if a != b => out.push(format!("{path}: {} {a}, {} {b}", labels[0], labels[1])),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_sizes_follow_the_paper() {
        let p = NetConfig::preset(Preset::Paper, TaskKind::ObjectNav, EncoderKind::Codebook);
        p.validate().unwrap();
        assert_eq!(p.feature_map(), (512, 7));
        assert_eq!(p.visual_width(), 1568);
        assert_eq!(p.weight_width(), 60);
        assert_eq!(p.gru_input(), 1628);
        let f = NetConfig::preset(Preset::Paper, TaskKind::FleeNav, EncoderKind::Codebook);
        assert_eq!(f.gru_input(), 1568 + 48);
        let mut r = NetConfig::preset(Preset::Paper, TaskKind::FleeNav, EncoderKind::Raw);
        r.prev_action_embedding = true;
        assert_eq!(r.gru_input(), 1568 + 4 + 6);
        let c = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::None);
        c.validate().unwrap();
        assert_eq!(c.feature_map(), (64, 4));
        assert_eq!(c.gru_input(), 32 * 16);
    }

    #[test]
    fn json_round_trip_and_unknown_fields() {
        let p = NetConfig::preset(Preset::Cpu, TaskKind::FleeNav, EncoderKind::Lookup);
        let s = serde_json::to_string(&p).unwrap();
        assert_eq!(serde_json::from_str::<NetConfig>(&s).unwrap(), p);
        let bad = s.replacen("\"gru_hidden\"", "\"gru_hiden\"", 1);
        let e = serde_json::from_str::<NetConfig>(&bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gru_hiden"), "{e}");
    }

    #[test]
    fn validation_names_the_field() {
        let mut p = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        p.gru_hidden = 0;
        assert!(p.validate().unwrap_err().to_string().contains("gru_hidden"));
        let mut p = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        p.image_size = 0;
        assert!(p.validate().unwrap_err().to_string().contains("image_size"));
        // a stop rule needs the goal heads, and a checkpoint plays one rule
        let mut p = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        p.end_override = Some(0.5);
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("end_override"));
        p.aux_heads = true;
        assert!(p.validate().is_ok());
        assert_eq!(p.stop_rule(), Some(crate::policy::StopRule::Override(0.5)));
        p.end_head = Some(0.5);
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("end_override") && e.contains("end_head"), "{e}");
    }

    #[test]
    fn differences_name_each_field() {
        let a = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        let mut b = NetConfig::preset(Preset::Cpu, TaskKind::FleeNav, EncoderKind::Lookup);
        b.gru_hidden = 7;
        let d = a.differences(&b);
        assert_eq!(
            d,
            vec![
                "encoder: checkpoint \"codebook\", network \"lookup\"".to_string(),
                "gru_hidden: checkpoint 128, network 7".to_string(),
                "task: checkpoint \"objectnav\", network \"fleenav\"".to_string(),
            ]
        );
        assert!(a.differences(&a).is_empty());
    }
}
