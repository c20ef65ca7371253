//! Reward-weight encoders (`docs/policy-and-training.md#weight-encoders`): how a weight
//! vector becomes part of the GRU input.
//!
//! * codebook — `p = softmax(Linear(20→30)(ReLU(Linear(K→20)(w))))`, embedding `pᵀ C` with
//!   learnable codes `C ∈ R^{30 × 12K}` initialised N(0, 1): a convex combination of the codes;
//! * lookup — integer weights `0..levels` through one shared `Embedding(30, 12)`, concatenated;
//! * raw — the K weights as they are;
//! * none — nothing (the fixed-weight baseline).
//!
//! [`weight_input`] turns a [`Weights`] into the K numbers the encoder reads.

use super::config::{EncoderKind, NetConfig};
use crate::task::Weights;
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

/// The K numbers the network's encoder reads for `weights`: the normalised weights
/// (codebook, raw, none), or integer levels for the lookup table,
/// `round((levels − 1) · w_k / max_j w_j)` (so `[4, 1, 1, 1, 1]` and `[8, 2, 2, 2, 2]` both
/// become `[9, 2, 2, 2, 2]` with 10 levels).
pub fn weight_input(cfg: &NetConfig, weights: &Weights) -> Vec<f32> {
    let w = weights.as_slice();
    match cfg.encoder {
        EncoderKind::Lookup => {
            let max = w.iter().copied().fold(0.0, f64::max);
            let top = (cfg.lookup.levels - 1) as f64;
            w.iter().map(|v| (top * v / max).round() as f32).collect()
        }
        EncoderKind::Codebook | EncoderKind::Raw | EncoderKind::None => {
            w.iter().map(|&v| v as f32).collect()
        }
    }
}

/// A weight encoder: `[B, K]` float input → `[B, weight_width]`.
#[derive(Debug)]
pub(crate) enum WeightEncoder {
    /// MLP → softmax over codes → convex combination of codes.
    Codebook {
        /// Linear(K → hidden).
        fc1: nn::Linear,
        /// Linear(hidden → codes).
        fc2: nn::Linear,
        /// Codes `[codes, 12K]`.
        codes: Tensor,
    },
    /// Shared embedding table over integer levels.
    Lookup {
        /// `Embedding(rows, width)`.
        table: nn::Embedding,
        /// Highest valid level.
        max_level: i64,
    },
    /// The weights themselves.
    Raw,
    /// No weight input.
    None,
}

impl WeightEncoder {
    /// Creates the encoder's variables under `p` (`weights.fc1`, `weights.fc2`,
    /// `weights.codes`, or `weights.table`).
    pub(crate) fn new(p: &nn::Path, cfg: &NetConfig) -> WeightEncoder {
        let k = cfg.k() as i64;
        match cfg.encoder {
            EncoderKind::Codebook => {
                let c = cfg.codebook;
                WeightEncoder::Codebook {
                    fc1: nn::linear(p / "fc1", k, c.hidden, Default::default()),
                    fc2: nn::linear(p / "fc2", c.hidden, c.codes, Default::default()),
                    codes: p.var(
                        "codes",
                        &[c.codes, c.width_per_objective * k],
                        nn::Init::Randn {
                            mean: 0.0,
                            stdev: 1.0,
                        },
                    ),
                }
            }
            EncoderKind::Lookup => WeightEncoder::Lookup {
                table: nn::embedding(
                    p / "table",
                    cfg.lookup.rows,
                    cfg.lookup.width,
                    Default::default(),
                ),
                max_level: cfg.lookup.levels - 1,
            },
            EncoderKind::Raw => WeightEncoder::Raw,
            EncoderKind::None => WeightEncoder::None,
        }
    }

    /// The codebook's mixing probabilities `[B, codes]` (`None` for other encoders).
    pub(crate) fn code_probabilities(&self, w: &Tensor) -> Option<Tensor> {
        match self {
            WeightEncoder::Codebook { fc1, fc2, .. } => {
                Some(fc2.forward(&fc1.forward(w).relu()).softmax(-1, Kind::Float))
            }
            _ => None,
        }
    }

    /// Encodes `[B, K]` weights into `[B, width]` (`None` for the `none` encoder).
    pub(crate) fn forward(&self, w: &Tensor) -> Option<Tensor> {
        match self {
            WeightEncoder::Codebook { codes, .. } => {
                self.code_probabilities(w).map(|p| p.matmul(codes))
            }
            WeightEncoder::Lookup { table, max_level } => {
                let levels = w.round().clamp(0, *max_level).to_kind(Kind::Int64);
                let b = levels.size()[0];
                Some(table.forward(&levels).reshape(&[b, -1]))
            }
            WeightEncoder::Raw => Some(w.shallow_clone()),
            WeightEncoder::None => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::config::Preset;
    use crate::task::TaskKind;
    use tch::Device;

    fn encoder(kind: EncoderKind, task: TaskKind) -> (nn::VarStore, WeightEncoder, NetConfig) {
        tch::set_num_threads(1);
        let cfg = NetConfig::preset(Preset::Cpu, task, kind);
        let vs = nn::VarStore::new(Device::Cpu);
        let e = crate::policy::seeded(0, || WeightEncoder::new(&(vs.root() / "weights"), &cfg));
        (vs, e, cfg)
    }

    fn batch(cfg: &NetConfig, ws: &[Weights]) -> Tensor {
        let flat: Vec<f32> = ws.iter().flat_map(|w| weight_input(cfg, w)).collect();
        Tensor::of_slice(&flat).view([ws.len() as i64, cfg.k() as i64])
    }

    #[test]
    fn each_encoder_has_its_width() {
        for task in [TaskKind::ObjectNav, TaskKind::FleeNav] {
            for kind in [EncoderKind::Codebook, EncoderKind::Lookup, EncoderKind::Raw] {
                let (_vs, e, cfg) = encoder(kind, task);
                let w = batch(&cfg, &[Weights::uniform(task), Weights::uniform(task)]);
                let out = e.forward(&w).unwrap();
                assert_eq!(out.size(), vec![2, cfg.weight_width()], "{kind:?} {task:?}");
            }
            let (_vs, e, cfg) = encoder(EncoderKind::None, task);
            assert!(e.forward(&batch(&cfg, &[Weights::uniform(task)])).is_none());
            assert_eq!(cfg.weight_width(), 0);
        }
    }

    #[test]
    fn codebook_output_is_a_convex_combination_of_the_codes() {
        let (vs, e, cfg) = encoder(EncoderKind::Codebook, TaskKind::ObjectNav);
        let a = Weights::new(TaskKind::ObjectNav, &[0.9, 0.025, 0.025, 0.025, 0.025]).unwrap();
        let b = Weights::new(TaskKind::ObjectNav, &[0.025, 0.025, 0.025, 0.025, 0.9]).unwrap();
        let w = batch(&cfg, &[a, b]);
        let p = e.code_probabilities(&w).unwrap();
        assert_eq!(p.size(), vec![2, 30]);
        let p_rows: Vec<Vec<f32>> = Vec::from(&p);
        for row in &p_rows {
            assert!(row.iter().all(|&x| x >= 0.0));
            assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        }
        let out: Vec<Vec<f32>> = Vec::from(&e.forward(&w).unwrap());
        let codes: Vec<Vec<f32>> = Vec::from(&vs.variables()["weights.codes"]);
        assert_eq!(codes.len(), 30);
        assert_eq!(codes[0].len(), 60);
        for (row, probs) in out.iter().zip(&p_rows) {
            for (j, &v) in row.iter().enumerate() {
                let expect: f32 = probs.iter().zip(&codes).map(|(pi, c)| pi * c[j]).sum();
                assert!((v - expect).abs() < 1e-4, "{v} vs {expect}");
            }
        }
        let diff: f32 = out[0].iter().zip(&out[1]).map(|(x, y)| (x - y).abs()).sum();
        assert!(diff > 1e-3, "different weights gave the same embedding");
    }

    #[test]
    fn lookup_levels_are_scale_free_and_bounded() {
        let cfg = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Lookup);
        let a = Weights::new(TaskKind::ObjectNav, &[4.0, 1.0, 1.0, 1.0, 1.0]).unwrap();
        let b = Weights::new(TaskKind::ObjectNav, &[8.0, 2.0, 2.0, 2.0, 2.0]).unwrap();
        assert_eq!(weight_input(&cfg, &a), vec![9.0, 2.0, 2.0, 2.0, 2.0]);
        assert_eq!(weight_input(&cfg, &a), weight_input(&cfg, &b));
        let raw = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Raw);
        assert_eq!(
            weight_input(&raw, &a),
            vec![0.5, 0.125, 0.125, 0.125, 0.125]
        );
        // levels out of range are clamped, and equal levels give equal rows
        let (_vs, e, cfg) = encoder(EncoderKind::Lookup, TaskKind::FleeNav);
        let w = Tensor::of_slice(&[3.0f32, 3.0, 12.0, 9.0]).view([1, 4]);
        let out: Vec<f32> = Vec::from(&e.forward(&w).unwrap());
        assert_eq!(out.len() as i64, cfg.weight_width());
        assert_eq!(out[0..12], out[12..24]);
        assert_eq!(out[24..36], out[36..48]);
    }
}
