//! Every setting of a training run, [`PpoConfig`] (cleanrl's `Args`: one field per
//! hyper-parameter with its doc line, the derived sizes computed in one place), and its loading
//! and checking: a TOML file (unknown fields are errors) plus `key=value` overrides in TOML
//! syntax, then a range check of every field; errors name the file and the field.

pub use super::config_error::ConfigError;
use super::curriculum::Curriculum;
use super::imitation::{BcConfig, CriticWarmup, ImitationConfig};
use super::prompts::PromptMix;
use crate::io::IoError;
use crate::task::{TaskKind, Weights};
use serde::{Deserialize, Serialize};
use std::path::Path;
use tch::Device;

/// The default FleeNav "End would succeed" threshold ([`PpoConfig::end_label_flee_fraction`]):
/// ending at 0.8 of the furthest distance or beyond, near the paper's 0.85–0.90 success.
pub const FLEE_END_LABEL: f64 = 0.8;

/// Every PPO setting, with the official values as defaults (TOML; unknown fields are errors).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Run seed: initial parameters, episodes, weights, mirroring and actions derive from it.
    pub seed: u64,
    /// Env steps to train for, all envs together (the paper's ablations: 50 M).
    pub total_steps: u64,
    /// Parallel environments (the released scripts: 45).
    pub num_envs: usize,
    /// Rollout length (steps per env per update) of each stage.
    pub rollout_lengths: Vec<usize>,
    /// Env steps at which each later stage starts (one fewer than `rollout_lengths`).
    pub stage_boundaries: Vec<u64>,
    /// Adam learning rate (constant).
    pub learning_rate: f64,
    /// Adam β1.
    pub adam_beta1: f64,
    /// Adam β2.
    pub adam_beta2: f64,
    /// Adam ε (PyTorch's default).
    pub adam_eps: f64,
    /// Discount γ.
    pub gamma: f64,
    /// GAE λ.
    pub gae_lambda: f64,
    /// Surrogate clipping ε, also the value-clipping range.
    pub clip_coef: f64,
    /// Clip the value loss around the rollout's values.
    pub clip_vloss: bool,
    /// Epochs over each rollout.
    pub update_epochs: usize,
    /// Minibatches per epoch; envs are split (whole sequences stay together), so it must
    /// divide `num_envs`.
    pub num_minibatches: usize,
    /// Normalise advantages in each minibatch.
    pub norm_adv: bool,
    /// Entropy bonus coefficient.
    pub ent_coef: f64,
    /// Value loss coefficient.
    pub vf_coef: f64,
    /// Global gradient-norm clip.
    pub max_grad_norm: f64,
    /// Stop an update's epochs early once `approx_kl` exceeds this (off when absent).
    pub target_kl: Option<f64>,
    /// Train with this weight vector in every episode (the Prioritized EmbCLIP baseline)
    /// instead of one sampled per episode; renormalised to sum 1.
    pub fixed_weights: Option<Vec<f64>>,
    /// The distribution of training prompts ([`PromptMix`]); absent: Dirichlet(1) for every
    /// episode, as the paper. Not with `fixed_weights` or the lookup encoder.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prompts: Option<PromptMix>,
    /// A curriculum over house size ([`Curriculum`]): which training episodes each stage
    /// draws, by the room count of their house; absent: every episode of the pool throughout.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub curriculum: Option<Curriculum>,
    /// Start from the parameters of this checkpoint folder instead of a random
    /// initialisation (fine-tuning: the network configs must match; Adam's state, the
    /// episodes, the streams and the step count start afresh). The shipped Prioritized
    /// EmbCLIP ×10 policies are fine-tuned from the uniform one this way.
    pub init_from: Option<std::path::PathBuf>,
    /// With `init_from`: take every parameter but the critic's from that checkpoint, and
    /// start the critic afresh (a fine-tune that changes the critic's kind, `--critic`);
    /// pair it with a critic warm-up.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub reinit_critic: bool,
    /// Train by imitation of the env's expert (DAgger) instead of PPO ([`ImitationConfig`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<ImitationConfig>,
    /// PPO: keep the expert's labels as an auxiliary cross-entropy loss ([`BcConfig`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bc: Option<BcConfig>,
    /// PPO: train the critic alone first, then hand over to the actor gradually (PIRLNav;
    /// for fine-tuning an imitation checkpoint, see [`CriticWarmup`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub critic_warmup: Option<CriticWarmup>,
    /// Weight of the goal-perception losses of a network with `aux_heads` (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aux_coef: Option<f64>,
    /// The radius of the "End would succeed" head's label: a goal instance with a pixel
    /// within this x–y distance (metres, in (0, 1]; default 1, the success radius). A smaller
    /// radius teaches the head a margin inside the success condition, so that a stop head
    /// (`NetConfig::end_head`) fires nearer the goal; success itself is unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_label_radius_m: Option<f64>,
    /// FleeNav: the "End would succeed" head's label holds where End would score at least
    /// this normalised flee distance (in (0, 1]; default 0.8). FleeNav has no
    /// binary success, so this threshold makes one for the head and a stop rule played from
    /// it (`NetConfig::end_override`); the goal-in-view label is always false there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_label_flee_fraction: Option<f64>,
    /// How the envs carry out actions: `kinematic` (AI2-THOR semantics, what the paper
    /// trained on) or `dynamic` (MuJoCo controllers); absent means dynamic.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub action_mode: Option<crate::task::action::Mode>,
    /// The physics profile the houses are compiled with (`crate::mjcf::Physics`): `fast` or
    /// `reference`; absent means reference, so runs from before the profiles resume as they
    /// were.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics: Option<crate::mjcf::Physics>,
    /// Mirroring augmentation: flip frames and swap RotateLeft/RotateRight per episode.
    pub mirror: bool,
    /// Probability that an episode is mirrored.
    pub mirror_prob: f64,
    /// libtorch threads (0: all cores).
    pub threads: usize,
    /// Device: `cpu`, `cuda` or `cuda:<n>`.
    pub device: String,
    /// Write a checkpoint every this many updates (and at the end).
    pub checkpoint_interval: u64,
    /// How many of the newest checkpoints to keep.
    pub checkpoint_keep: usize,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            seed: 1,
            total_steps: 50_000_000,
            num_envs: 45,
            rollout_lengths: vec![32, 64, 128],
            stage_boundaries: vec![10_000_000, 20_000_000],
            learning_rate: 3e-4,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip_coef: 0.1,
            clip_vloss: true,
            update_epochs: 4,
            num_minibatches: 1,
            norm_adv: true,
            ent_coef: 0.01,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            target_kl: None,
            fixed_weights: None,
            prompts: None,
            curriculum: None,
            init_from: None,
            reinit_critic: false,
            imitation: None,
            bc: None,
            critic_warmup: None,
            aux_coef: None,
            end_label_radius_m: None,
            end_label_flee_fraction: None,
            action_mode: None,
            physics: None,
            mirror: true,
            mirror_prob: 0.5,
            threads: 0,
            device: "cpu".into(),
            checkpoint_interval: 100,
            checkpoint_keep: 3,
        }
    }
}

/// Sizes that follow from the config at a point of training (cleanrl's "computed in runtime"
/// fields), computed only by [`PpoConfig::sizes_at`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    /// Steps per env in this update's rollout.
    pub num_steps: usize,
    /// Env steps per update (`num_steps × num_envs`).
    pub batch_size: usize,
    /// Envs per minibatch.
    pub minibatch_envs: usize,
    /// Steps per minibatch.
    pub minibatch_size: usize,
}

/// The names of the expert's checked fields under the config table `$table`.
macro_rules! expert_fields {
    ($table:literal) => {
        [
            concat!($table, ".expert.sight_m"),
            concat!($table, ".expert.near_m"),
            concat!($table, ".expert.patience"),
            concat!($table, ".expert.sweeps"),
            concat!($table, ".expert.flee_scan_turns"),
        ]
    };
}

impl PpoConfig {
    /// The sizes of the update that starts at `global_step`.
    pub fn sizes_at(&self, global_step: u64) -> Sizes {
        let stage = self
            .stage_boundaries
            .iter()
            .take_while(|&&b| global_step >= b)
            .count();
        let num_steps = self.rollout_lengths[stage.min(self.rollout_lengths.len() - 1)];
        let minibatch_envs = self.num_envs / self.num_minibatches;
        Sizes {
            num_steps,
            batch_size: num_steps * self.num_envs,
            minibatch_envs,
            minibatch_size: num_steps * minibatch_envs,
        }
    }

    /// The weight of the goal-perception losses ([`PpoConfig::aux_coef`], default 1).
    pub fn aux_weight(&self) -> f64 {
        self.aux_coef.unwrap_or(1.0)
    }

    /// The "End would succeed" label's radius ([`PpoConfig::end_label_radius_m`], default
    /// the success radius).
    pub fn end_label_radius(&self) -> f64 {
        self.end_label_radius_m
            .unwrap_or(crate::house::visibility::VISIBILITY_DISTANCE_M)
    }

    /// The FleeNav "End would succeed" label's threshold
    /// ([`PpoConfig::end_label_flee_fraction`], default 0.8).
    pub fn end_label_flee(&self) -> f64 {
        self.end_label_flee_fraction.unwrap_or(FLEE_END_LABEL)
    }

    /// [`PpoConfig::fixed_weights`] as weights of `task`.
    ///
    /// # Errors
    /// Weights that do not fit the task.
    pub fn fixed_weights(&self, task: TaskKind) -> Result<Option<Weights>, ConfigError> {
        self.fixed_weights
            .as_ref()
            .map(|w| {
                Weights::new(task, w).map_err(|e| ConfigError::OutOfRange {
                    field: "fixed_weights",
                    value: format!("{w:?}"),
                    why: e.to_string(),
                })
            })
            .transpose()
    }

    /// Number of updates until `total_steps` is reached.
    pub fn num_updates(&self) -> u64 {
        let (mut step, mut updates) = (0u64, 0u64);
        while step < self.total_steps {
            step += self.sizes_at(step).batch_size as u64;
            updates += 1;
        }
        updates
    }
}

impl PpoConfig {
    /// Parses TOML `text` (named `source_name` in errors), applies `key=value` overrides
    /// (values in TOML syntax; bare words are strings) and validates the result.
    ///
    /// # Errors
    /// Malformed TOML, an unknown field, a malformed override, an out-of-range value.
    pub fn from_toml(
        text: &str,
        source_name: &str,
        overrides: &[&str],
    ) -> Result<PpoConfig, ConfigError> {
        let parse = |source_name: &str, e: toml::de::Error| ConfigError::Parse {
            source_name: source_name.to_string(),
            message: e.message().to_string(),
        };
        let mut table: toml::Table = text.parse().map_err(|e| parse(source_name, e))?;
        for o in overrides {
            let (key, value) = o
                .split_once('=')
                .ok_or_else(|| ConfigError::BadOverride(o.to_string()))?;
            let (key, value) = (key.trim(), value.trim());
            if key.is_empty() {
                return Err(ConfigError::BadOverride(o.to_string()));
            }
            let parsed = format!("v = {value}")
                .parse::<toml::Table>()
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(value.to_string()));
            // a dotted key sets a field of a table (`imitation.epochs=2`), made if missing
            let mut parts: Vec<&str> = key.split('.').map(str::trim).collect();
            let last = parts.pop().unwrap_or(key);
            let mut at = &mut table;
            for part in parts {
                let entry = at
                    .entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                at = match entry {
                    toml::Value::Table(t) => t,
                    _ => return Err(ConfigError::BadOverride(o.to_string())),
                };
            }
            at.insert(last.to_string(), parsed);
        }
        let name = if overrides.is_empty() {
            source_name.to_string()
        } else {
            format!("{source_name} + overrides")
        };
        let cfg: PpoConfig = toml::Value::Table(table)
            .try_into()
            .map_err(|e| parse(&name, e))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Reads a TOML file (or starts from the defaults when `path` is `None`), then as
    /// [`PpoConfig::from_toml`].
    ///
    /// # Errors
    /// As [`PpoConfig::from_toml`], and an unreadable file.
    pub fn load(path: Option<&Path>, overrides: &[&str]) -> Result<PpoConfig, ConfigError> {
        match path {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|error| IoError {
                    path: p.to_path_buf(),
                    error,
                })?;
                PpoConfig::from_toml(&text, &p.display().to_string(), overrides)
            }
            None => PpoConfig::from_toml("", "defaults", overrides),
        }
    }

    /// Checks every range.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let check = |ok: bool, field: &'static str, value: String, why: &str| {
            if ok {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value,
                    why: why.to_string(),
                })
            }
        };
        let at_least_1 = |field, v: u64| check(v >= 1, field, v.to_string(), "must be at least 1");
        let positive = |field, v: f64| {
            check(
                v.is_finite() && v > 0.0,
                field,
                v.to_string(),
                "must be positive",
            )
        };
        let non_negative = |field, v: f64| {
            check(
                v.is_finite() && v >= 0.0,
                field,
                v.to_string(),
                "must be ≥ 0",
            )
        };
        let unit = |field, v: f64| {
            check(
                (0.0..=1.0).contains(&v),
                field,
                v.to_string(),
                "must be in [0, 1]",
            )
        };
        let below_1 = |field, v: f64| {
            check(
                (0.0..1.0).contains(&v),
                field,
                v.to_string(),
                "must be in [0, 1)",
            )
        };
        at_least_1("total_steps", self.total_steps)?;
        at_least_1("num_envs", self.num_envs as u64)?;
        let lengths = format!("{:?}", self.rollout_lengths);
        let ok = !self.rollout_lengths.is_empty() && self.rollout_lengths.iter().all(|&l| l > 0);
        check(
            ok,
            "rollout_lengths",
            lengths,
            "needs a stage, every length at least 1",
        )?;
        let bounds = format!("{:?}", self.stage_boundaries);
        let ok = self.stage_boundaries.len() + 1 == self.rollout_lengths.len();
        check(
            ok,
            "stage_boundaries",
            bounds.clone(),
            "needs one entry fewer than rollout_lengths",
        )?;
        let ok = self.stage_boundaries.first().is_none_or(|&b| b > 0)
            && self.stage_boundaries.windows(2).all(|w| w[0] < w[1]);
        check(
            ok,
            "stage_boundaries",
            bounds,
            "must be positive and increasing",
        )?;
        positive("learning_rate", self.learning_rate)?;
        below_1("adam_beta1", self.adam_beta1)?;
        below_1("adam_beta2", self.adam_beta2)?;
        positive("adam_eps", self.adam_eps)?;
        unit("gamma", self.gamma)?;
        unit("gae_lambda", self.gae_lambda)?;
        positive("clip_coef", self.clip_coef)?;
        at_least_1("update_epochs", self.update_epochs as u64)?;
        let mb = self.num_minibatches.to_string();
        let divides = self.num_minibatches > 0 && self.num_envs % self.num_minibatches == 0;
        check(
            divides,
            "num_minibatches",
            mb.clone(),
            "must be at least 1 and divide num_envs",
        )?;
        let shortest = self.rollout_lengths.iter().min().copied().unwrap_or(0);
        let ok = !self.norm_adv || shortest * self.num_envs / self.num_minibatches >= 2;
        check(
            ok,
            "num_minibatches",
            mb,
            "advantage normalisation needs ≥ 2 steps a minibatch",
        )?;
        non_negative("ent_coef", self.ent_coef)?;
        non_negative("vf_coef", self.vf_coef)?;
        positive("max_grad_norm", self.max_grad_norm)?;
        if let Some(kl) = self.target_kl {
            positive("target_kl", kl)?;
        }
        if let Some(w) = &self.fixed_weights {
            let ok = w.iter().all(|v| v.is_finite() && *v >= 0.0) && w.iter().sum::<f64>() > 0.0;
            check(
                ok,
                "fixed_weights",
                format!("{w:?}"),
                "must be non-negative, not all zero",
            )?;
        }
        if let Some(p) = &self.prompts {
            p.validate()?;
            check(
                self.fixed_weights.is_none(),
                "prompts",
                format!("{p:?}"),
                "the Prioritized baseline trains on its fixed_weights; a prompt mixture is \
                 for a weight-conditioned policy",
            )?;
        }
        if let Some(c) = &self.curriculum {
            c.validate()?;
        }
        check(
            !self.reinit_critic || self.init_from.is_some(),
            "reinit_critic",
            "true".into(),
            "starts a fine-tune's critic afresh, and needs init_from",
        )?;
        unit("mirror_prob", self.mirror_prob)?;
        self.device()?;
        at_least_1("checkpoint_interval", self.checkpoint_interval)?;
        at_least_1("checkpoint_keep", self.checkpoint_keep as u64)?;
        if let Some(a) = self.aux_coef {
            non_negative("aux_coef", a)?;
        }
        if let Some(r) = self.end_label_radius_m {
            check(
                r > 0.0 && r <= crate::house::visibility::VISIBILITY_DISTANCE_M,
                "end_label_radius_m",
                r.to_string(),
                "must be in (0, 1] m: inside the success radius",
            )?;
        }
        if let Some(f) = self.end_label_flee_fraction {
            check(
                f > 0.0 && f <= 1.0,
                "end_label_flee_fraction",
                f.to_string(),
                "must be in (0, 1]: a share of the furthest distance",
            )?;
        }
        // the expert's fields, named under the table that holds them
        let expert = |names: [&'static str; 5], x: &crate::task::expert::ExplorerConfig| {
            positive(names[0], x.sight_m)?;
            non_negative(names[1], x.near_m)?;
            at_least_1(names[2], u64::from(x.patience))?;
            at_least_1(names[3], u64::from(x.sweeps))?;
            check(
                x.flee_scan_turns <= 24,
                names[4],
                x.flee_scan_turns.to_string(),
                "must be at most 24 (two full turns)",
            )
        };
        if let Some(bc) = &self.bc {
            non_negative("bc.coef", bc.coef)?;
            expert(expert_fields!("bc"), &bc.expert)?;
            if let Some(alpha) = bc.advisor_alpha {
                positive("bc.advisor_alpha", alpha)?;
            }
            check(
                self.imitation.is_none(),
                "bc",
                format!("{bc:?}"),
                "belongs to PPO; the imitation phase learns from the expert alone",
            )?;
        }
        if let Some(il) = &self.imitation {
            at_least_1("imitation.epochs", il.epochs as u64)?;
            at_least_1("imitation.aggregate", il.aggregate as u64)?;
            non_negative("imitation.value_coef", il.value_coef)?;
            expert(expert_fields!("imitation"), &il.expert)?;
            check(
                self.critic_warmup.is_none(),
                "critic_warmup",
                format!("{:?}", self.critic_warmup),
                "belongs to PPO, not to the imitation phase",
            )?;
        }
        Ok(())
    }

    /// libtorch threads to use (`threads`, or every core for 0).
    pub fn thread_count(&self) -> usize {
        match self.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
    }

    /// The device named by `device`.
    ///
    /// # Errors
    /// A name other than `cpu`, `cuda`, `cuda:<n>`.
    pub fn device(&self) -> Result<Device, ConfigError> {
        let bad = || ConfigError::OutOfRange {
            field: "device",
            value: self.device.clone(),
            why: "must be cpu, cuda or cuda:<n>".into(),
        };
        match self.device.as_str() {
            "cpu" => Ok(Device::Cpu),
            "cuda" => Ok(Device::Cuda(0)),
            d => d
                .strip_prefix("cuda:")
                .and_then(|n| n.parse().ok())
                .map(Device::Cuda)
                .ok_or_else(bad),
        }
    }
}
