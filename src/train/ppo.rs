//! <https://docs.cleanrl.dev/rl-algorithms/ppo/> — PPO with a recurrent, weight-conditioned
//! policy over any [`VectorEnv`], following cleanrl's `ppo_atari_lstm.py` step by step and the
//! official Promptable Behaviors / AllenAct settings (`reference/promptable-behaviors.md` §5).
//!
//! * One reward-weight vector per episode: Dirichlet(1) (integer levels 0–9 for the lookup
//!   encoder), drawn from a stream seeded by (run seed, env, episode index), fed to the policy at
//!   every step and stored in the rollout buffer; or [`PpoConfig::fixed_weights`].
//! * Mirroring (p = 0.5 per episode): the policy sees left–right flipped frames and its
//!   RotateLeft/RotateRight are swapped before they reach the env.
//! * No autoreset: when an episode ends the trainer picks the env's next episode from an
//!   [`EpisodeSource`] and resets it. Truncated episodes are bootstrapped (`r += γ·V(final
//!   obs)`), terminated ones are not.
//! * Losses: clipped surrogate, clipped value loss (coef 0.5), entropy bonus (0.01); Adam
//!   3e-4; global grad-norm clip 0.5; advantage normalisation; 4 epochs × 1 minibatch;
//!   staged rollout lengths 32 / 64 / 128 switching at 10 M and 20 M env steps.
//! * Checkpoints ([`super::checkpoint`]) hold everything needed to continue bit-identically:
//!   parameters, Adam's state, RNG states, counters, the GRU state and each env's current
//!   episode with its actions so far. Resuming re-runs those actions on freshly reset envs
//!   (they must be deterministic given episode, seed and actions) and checks every frame
//!   against its recorded hash.

use super::adam::{Adam, AdamConfig};
use super::checkpoint::CheckpointDir;
use super::config::ConfigError;
use super::metrics::{columns, MetricsLog, Row};
use super::plot::training_curves;
use super::state::{begin_episode, Plan, Run, Slot};
use crate::env::{Action, EnvError, Obs, VectorEnv};
use crate::io::IoError;
use crate::policy::checkpoint::write_json;
use crate::policy::{ActorCritic, NetConfig, PolicyError, PolicyInput, NUM_ACTIONS};
use crate::seeding;
use crate::task::Weights;
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;
use tch::{Kind, Tensor};

// ---------------------------------------------------------------------------------------------
// Hyper-parameters
// ---------------------------------------------------------------------------------------------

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
    /// Start from the parameters of this checkpoint folder instead of a random
    /// initialisation (fine-tuning: the network configs must match; Adam's state, the
    /// episodes, the streams and the step count start afresh). The shipped Prioritized
    /// EmbCLIP ×10 policies are fine-tuned from the uniform one this way.
    pub init_from: Option<std::path::PathBuf>,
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
            init_from: None,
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

// ---------------------------------------------------------------------------------------------
// Interfaces: episodes, options, reports, errors
// ---------------------------------------------------------------------------------------------

/// Where the trainer gets each env's next episode.
///
/// `episode(env, index, seed)` gives episode number `index` (0, 1, …) of env `env`; `seed`
/// derives from (run seed, env, index). A source with internal state (e.g. least-used target
/// sampling) saves it in [`EpisodeSource::state`] so a resumed run continues it. Closures
/// `FnMut(usize, u64, u64) -> E` are stateless sources.
pub trait EpisodeSource<E> {
    /// The next episode for env `env`.
    ///
    /// # Errors
    /// The source cannot produce one (an unreadable dataset …).
    fn episode(&mut self, env: usize, index: u64, seed: u64) -> Result<E, String>;

    /// State to put into checkpoints (`null` for stateless sources).
    fn state(&self) -> serde_json::Value {
        serde_json::Value::Null
    }

    /// Restores [`EpisodeSource::state`] output.
    ///
    /// # Errors
    /// The state is not one this source wrote.
    fn restore(&mut self, _state: &serde_json::Value) -> Result<(), String> {
        Ok(())
    }
}

impl<E, F: FnMut(usize, u64, u64) -> E> EpisodeSource<E> for F {
    fn episode(&mut self, env: usize, index: u64, seed: u64) -> Result<E, String> {
        Ok(self(env, index, seed))
    }
}

/// How to run [`train`].
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Run directory: `config.toml`, `network.json`, `metrics.csv`, `metrics.jsonl`,
    /// `curves.png`, `checkpoints/`.
    pub out_dir: PathBuf,
    /// Continue from the newest checkpoint in `out_dir` (else `out_dir` must have none).
    pub resume: bool,
    /// With `resume`: start every env's current episode again from its beginning (same
    /// episode, weights and seed, fresh GRU state) instead of replaying its recorded actions.
    /// For a simulator that changed since the checkpoint was written, where the replay cannot
    /// reproduce the recorded frames; the run then continues, but is no longer identical to an
    /// uninterrupted one.
    pub restart_episodes: bool,
}

/// What the per-update hook asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep training.
    Continue,
    /// Write a checkpoint and the plot now and return (e.g. on Ctrl-C).
    Stop,
}

/// Passed to the hook after every update.
#[derive(Debug)]
pub struct UpdateReport<'a> {
    /// The update just finished (1-based).
    pub update: u64,
    /// Updates planned in all.
    pub num_updates: u64,
    /// Env steps so far.
    pub global_step: u64,
    /// This update's metrics ([`super::metrics`]).
    pub metrics: &'a Row,
}

/// What a finished (or stopped) run left.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainSummary {
    /// Updates done (this run and any resumed one).
    pub updates: u64,
    /// Env steps done.
    pub global_step: u64,
    /// The last checkpoint.
    pub checkpoint: PathBuf,
    /// The training-curve PNG.
    pub plot: PathBuf,
    /// The hook stopped the run before `total_steps`.
    pub stopped: bool,
}

/// Why training failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// A bad config.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The network failed (building, observing, saving, loading).
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// An env failed.
    #[error("env: {0}")]
    Env(#[from] EnvError),
    /// The episode source failed.
    #[error("episode {index} of env {env}: {why}")]
    Episode {
        /// The env.
        env: usize,
        /// The episode index.
        index: u64,
        /// The source's message.
        why: String,
    },
    /// The envs, config and network do not fit together.
    #[error("setup: {0}")]
    Setup(String),
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A run directory that already holds checkpoints, without `resume`.
    #[error("{0} already holds checkpoints: resume, or use another directory")]
    ExistingRun(PathBuf),
    /// Resuming failed.
    #[error("cannot resume from {dir}: {why}")]
    Resume {
        /// The checkpoint (or run directory).
        dir: PathBuf,
        /// What went wrong.
        why: String,
    },
}

// ---------------------------------------------------------------------------------------------
// Algorithm pieces
// ---------------------------------------------------------------------------------------------

/// Samples an index from unnormalised probabilities.
pub(crate) fn sample(probs: &[f32], rng: &mut ChaCha8Rng) -> usize {
    let r = rng.random::<f32>() * probs.iter().sum::<f32>();
    let mut acc = 0.0;
    for (i, &p) in probs.iter().enumerate() {
        acc += p;
        if r < acc {
            return i;
        }
    }
    probs.iter().rposition(|&p| p > 0.0).unwrap_or(0)
}

/// Generalised advantage estimation over `[T, N]` rollouts; `ended[t]` = the episode ended
/// after step `t` (rewards of truncated steps already include the bootstrap).
/// Returns `(advantages, returns)`.
pub(crate) fn gae(
    rewards: &Tensor,
    values: &Tensor,
    ended: &Tensor,
    next_value: &Tensor,
    gamma: f64,
    lambda: f64,
) -> (Tensor, Tensor) {
    let t = rewards.size()[0];
    let advantages = rewards.zeros_like();
    let mut last = next_value.zeros_like();
    for s in (0..t).rev() {
        let next_values = if s == t - 1 {
            next_value.shallow_clone()
        } else {
            values.get(s + 1)
        };
        let nonterminal = 1.0 - ended.get(s);
        let delta = rewards.get(s) + gamma * next_values * &nonterminal - values.get(s);
        last = delta + gamma * lambda * nonterminal * last;
        advantages.get(s).copy_(&last);
    }
    let returns = &advantages + values;
    (advantages, returns)
}

/// `1 − Var(y − ŷ) / Var(y)` (NaN when `Var(y)` is 0), population variances.
fn explained_variance(pred: &Tensor, target: &Tensor) -> f64 {
    let var_y = target.var(false).double_value(&[]);
    if var_y == 0.0 {
        f64::NAN
    } else {
        1.0 - (target - pred).var(false).double_value(&[]) / var_y
    }
}

/// The rollout buffer: `[T, N, …]` tensors, preallocated per update.
struct Storage {
    visual: Tensor,
    goal: Option<Tensor>,
    weights: Tensor,
    prev_action: Tensor,
    start: Tensor,
    actions: Tensor,
    logprobs: Tensor,
    rewards: Tensor,
    ended: Tensor,
    values: Tensor,
    /// GRU state before the first step.
    hidden0: Tensor,
}

impl Storage {
    fn new(t: usize, n: usize, net: &ActorCritic, visual_kind: Kind, hidden: &Tensor) -> Storage {
        let d = net.device();
        let (t, n) = (t as i64, n as i64);
        let mut vshape = vec![t, n];
        vshape.extend(net.stored_visual_shape());
        let f = |k| Tensor::zeros(&[t, n], (k, d));
        Storage {
            visual: Tensor::zeros(&vshape, (visual_kind, d)),
            goal: net.config().has_goal().then(|| f(Kind::Int64)),
            weights: Tensor::zeros(&[t, n, net.config().k() as i64], (Kind::Float, d)),
            prev_action: f(Kind::Int64),
            start: f(Kind::Float),
            actions: f(Kind::Int64),
            logprobs: f(Kind::Float),
            rewards: f(Kind::Float),
            ended: f(Kind::Float),
            values: f(Kind::Float),
            hidden0: hidden.copy(),
        }
    }
}

/// One step's network input for a set of envs: the observed visual input and goals, the
/// weight-encoder input, the previous action and the episode-start flag.
struct StepInput {
    visual: Tensor,
    goal: Option<Tensor>,
    weights: Tensor,
    prev_action: Tensor,
    start: Tensor,
}

impl StepInput {
    fn of<E>(
        net: &ActorCritic,
        slots: &[&Slot<E>],
        obs: &[&Obs],
        first: &[bool],
        prev: &[i64],
    ) -> Result<StepInput, TrainError> {
        let d = net.device();
        let mirror: Vec<bool> = slots.iter().map(|s| s.draw.mirror).collect();
        let o = net.observe(obs, &mirror)?;
        let rows: Vec<&[f32]> = slots.iter().map(|s| s.draw.input.as_slice()).collect();
        let start: Vec<f32> = first.iter().map(|&f| f32::from(u8::from(f))).collect();
        Ok(StepInput {
            visual: o.visual,
            goal: o.goal,
            weights: net.weights_tensor(&rows)?,
            prev_action: Tensor::of_slice(prev).to_device(d),
            start: Tensor::of_slice(&start).to_device(d),
        })
    }

    /// The slots' current observations.
    fn current<E>(net: &ActorCritic, slots: &[Slot<E>]) -> Result<StepInput, TrainError> {
        let refs: Vec<&Slot<E>> = slots.iter().collect();
        let obs: Vec<&Obs> = slots.iter().map(|s| &s.obs).collect();
        let first: Vec<bool> = slots.iter().map(|s| s.actions.is_empty()).collect();
        let prev: Vec<i64> = slots.iter().map(Slot::prev_action).collect();
        StepInput::of(net, &refs, &obs, &first, &prev)
    }

    /// Runs the network one step (no gradients).
    fn run(&self, net: &ActorCritic, hidden: &Tensor) -> crate::policy::PolicyOutput {
        let u = |x: &Tensor| x.unsqueeze(0);
        let goal = self.goal.as_ref().map(u);
        tch::no_grad(|| {
            net.forward(
                &PolicyInput {
                    visual: &u(&self.visual),
                    goal: goal.as_ref(),
                    weights: &u(&self.weights),
                    prev_action: &u(&self.prev_action),
                    start: &u(&self.start),
                },
                hidden,
            )
        })
    }
}

/// Losses of one minibatch.
#[derive(Debug, Default, Clone, Copy)]
struct LossStats {
    value: f64,
    policy: f64,
    entropy: f64,
    approx_kl: f64,
    grad_norm: f64,
}

/// An episode that ended during the update.
struct Finished {
    ret: f64,
    len: u64,
    success: bool,
    /// SPL when the env reports one (`Info::terms["spl"]` on the last step).
    spl: Option<f64>,
    sub: Vec<f64>,
}

// ---------------------------------------------------------------------------------------------
// The trainer
// ---------------------------------------------------------------------------------------------

/// Trains a `net`-shaped policy with PPO on `venv`, episodes from `source`, writing into
/// `opts.out_dir`. `hook` sees every update's metrics and may stop the run.
///
/// # Errors
/// A bad config; envs that do not fit it (count, task); env, episode-source, network or file
/// failures; on resume, a checkpoint from another config or a replay that does not reproduce
/// the recorded frames.
pub fn train<V, S>(
    cfg: &PpoConfig,
    net_cfg: &NetConfig,
    venv: &mut V,
    source: &mut S,
    opts: &TrainOptions,
    hook: &mut dyn FnMut(&UpdateReport) -> Flow,
) -> Result<TrainSummary, TrainError>
where
    V: VectorEnv,
    V::Episode: Serialize + DeserializeOwned,
    S: EpisodeSource<V::Episode>,
{
    // ---- seeding ------------------------------------------------------------------------
    cfg.validate()?;
    tch::set_num_threads(cfg.thread_count() as i32);
    let device = cfg.device()?;
    let n = cfg.num_envs;
    let mut net = ActorCritic::new(net_cfg, device, seeding::derive(cfg.seed, "init", 0))?;
    let mut opt = Adam::new(
        net.var_store(),
        AdamConfig {
            lr: cfg.learning_rate,
            beta1: cfg.adam_beta1,
            beta2: cfg.adam_beta2,
            eps: cfg.adam_eps,
        },
    );
    let fixed = match &cfg.fixed_weights {
        Some(w) => Some(
            Weights::new(net_cfg.task, w).map_err(|e| ConfigError::OutOfRange {
                field: "fixed_weights",
                value: format!("{w:?}"),
                why: e.to_string(),
            })?,
        ),
        None => None,
    };
    // the config as built (a pretrained trunk's file hash filled in); loading keeps it
    let built = net.config().clone();
    let plan = Plan {
        cfg,
        net: &built,
        fixed: fixed.as_ref(),
    };

    // ---- env setup ----------------------------------------------------------------------
    if venv.num_envs() != n {
        return Err(TrainError::Setup(format!(
            "the vector env has {} envs, num_envs is {n}",
            venv.num_envs()
        )));
    }
    if venv.task() != net_cfg.task {
        return Err(TrainError::Setup(format!(
            "the envs run {}, the network is for {}",
            venv.task().name(),
            net_cfg.task.name()
        )));
    }
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(|error| IoError {
        path: out.clone(),
        error,
    })?;
    let ckpts = CheckpointDir::new(out.join("checkpoints"));
    let latest = ckpts.latest()?;
    let mut run = match (opts.resume, latest) {
        (false, Some(_)) => return Err(TrainError::ExistingRun(out.clone())),
        (true, None) => {
            return Err(TrainError::Resume {
                dir: out.clone(),
                why: "no checkpoint".into(),
            })
        }
        (true, Some((_, path))) => Run::resume(
            &path,
            venv,
            source,
            &plan,
            (&mut net, &mut opt),
            opts.restart_episodes,
        )?,
        (false, None) => {
            if let Some(from) = &cfg.init_from {
                net.load_parameters(from)?;
            }
            Run::start(venv, source, &plan, &net)?
        }
    };
    let toml_text =
        toml::to_string(cfg).map_err(|e| TrainError::Setup(format!("config to TOML: {e}")))?;
    crate::io::write_atomic(&out.join("config.toml"), toml_text.as_bytes())?;
    write_json(&out.join("network.json"), net.config())?;
    let mut log = MetricsLog::open(out, columns(net_cfg.task), run.update)?;
    let num_updates = cfg.num_updates();
    let (start_time, start_step) = (Instant::now(), run.global_step);
    let mut last_checkpoint = None;
    let mut stopped = false;
    let objectives = net_cfg.task.objectives();

    // the network input of the envs' current observations (carried across updates)
    let mut input = StepInput::current(&net, &run.slots)?;
    while run.global_step < cfg.total_steps {
        // ---- storage --------------------------------------------------------------------
        let sizes = cfg.sizes_at(run.global_step);
        let kind = input.visual.kind();
        let storage = Storage::new(sizes.num_steps, n, &net, kind, &run.hidden);
        let mut finished: Vec<Finished> = Vec::new();

        // ---- rollout --------------------------------------------------------------------
        let rollout_start = Instant::now();
        for step in 0..sizes.num_steps as i64 {
            let x = &input;
            storage.visual.get(step).copy_(&x.visual);
            if let (Some(g), Some(xg)) = (&storage.goal, &x.goal) {
                g.get(step).copy_(xg);
            }
            storage.weights.get(step).copy_(&x.weights);
            storage.prev_action.get(step).copy_(&x.prev_action);
            storage.start.get(step).copy_(&x.start);
            let out = x.run(&net, &run.hidden);
            let logp = out.logits.get(0).log_softmax(-1, Kind::Float);
            let probs: Vec<f32> = Vec::from(&logp.exp());
            let picked: Vec<i64> = probs
                .chunks(NUM_ACTIONS as usize)
                .map(|p| sample(p, &mut run.action_rng) as i64)
                .collect();
            let a = Tensor::of_slice(&picked).to_device(device);
            storage.actions.get(step).copy_(&a);
            storage
                .logprobs
                .get(step)
                .copy_(&logp.gather(1, &a.unsqueeze(1), false).squeeze_dim(1));
            storage.values.get(step).copy_(&out.values.get(0));
            let env_actions: Vec<Action> = picked
                .iter()
                .zip(&run.slots)
                .map(|(&p, s)| {
                    let a = Action::ALL[p as usize];
                    if s.draw.mirror {
                        a.mirrored()
                    } else {
                        a
                    }
                })
                .collect();
            let steps = venv.step(&env_actions)?;
            run.global_step += n as u64;
            let mut rewards: Vec<f32> = steps.iter().map(|s| s.reward as f32).collect();
            let ended: Vec<f32> = steps
                .iter()
                .map(|s| f32::from(u8::from(s.terminated || s.truncated)))
                .collect();
            // bootstrap truncated episodes with the value of their final observation
            let cut: Vec<usize> = (0..n)
                .filter(|&i| steps[i].truncated && !steps[i].terminated)
                .collect();
            if !cut.is_empty() {
                let slots: Vec<&Slot<V::Episode>> = cut.iter().map(|&i| &run.slots[i]).collect();
                let obs: Vec<&Obs> = cut.iter().map(|&i| &steps[i].obs).collect();
                let prev: Vec<i64> = cut.iter().map(|&i| picked[i]).collect();
                let finals = StepInput::of(&net, &slots, &obs, &vec![false; cut.len()], &prev)?;
                let rows = Tensor::of_slice(&cut.iter().map(|&i| i as i64).collect::<Vec<_>>())
                    .to_device(device);
                let v: Vec<f32> =
                    Vec::from(&finals.run(&net, &out.hidden.index_select(0, &rows)).values);
                for (j, &i) in cut.iter().enumerate() {
                    rewards[i] += (cfg.gamma as f32) * v[j];
                }
            }
            storage.rewards.get(step).copy_(&Tensor::of_slice(&rewards));
            storage.ended.get(step).copy_(&Tensor::of_slice(&ended));
            run.hidden = out.hidden;
            for (i, s) in steps.into_iter().enumerate() {
                let slot = &mut run.slots[i];
                slot.stats.add(&s);
                slot.actions.push(env_actions[i]);
                if s.terminated || s.truncated {
                    finished.push(Finished {
                        ret: slot.stats.ret,
                        len: slot.stats.len,
                        success: s.info.success,
                        spl: s.info.terms.get("spl").copied(),
                        sub: slot.stats.sub.0.clone(),
                    });
                    let next = slot.index + 1;
                    run.slots[i] = begin_episode(venv, source, &plan, i, next)?;
                } else {
                    slot.obs = s.obs;
                    slot.info = s.info;
                }
            }
            input = StepInput::current(&net, &run.slots)?;
        }

        let rollout_s = rollout_start.elapsed().as_secs_f64();
        let update_start = Instant::now();
        // ---- GAE ------------------------------------------------------------------------
        let next_value = input.run(&net, &run.hidden).values.get(0);
        let (advantages, returns) = gae(
            &storage.rewards,
            &storage.values,
            &storage.ended,
            &next_value,
            cfg.gamma,
            cfg.gae_lambda,
        );

        // ---- update epochs --------------------------------------------------------------
        let mut last = LossStats::default();
        let mut clipfracs = Vec::new();
        let mut order: Vec<i64> = (0..n as i64).collect();
        'epochs: for _epoch in 0..cfg.update_epochs {
            if cfg.num_minibatches > 1 {
                order.shuffle(&mut run.minibatch_rng);
            }
            for envs in order.chunks(sizes.minibatch_envs) {
                // with one minibatch, use the buffers as they are (no copy)
                let idx =
                    (cfg.num_minibatches > 1).then(|| Tensor::of_slice(envs).to_device(device));
                let pick = |x: &Tensor, dim: i64| match &idx {
                    Some(i) => x.index_select(dim, i),
                    None => x.shallow_clone(),
                };
                let goal = storage.goal.as_ref().map(|g| pick(g, 1));
                let out = net.forward(
                    &PolicyInput {
                        visual: &pick(&storage.visual, 1),
                        goal: goal.as_ref(),
                        weights: &pick(&storage.weights, 1),
                        prev_action: &pick(&storage.prev_action, 1),
                        start: &pick(&storage.start, 1),
                    },
                    &pick(&storage.hidden0, 0),
                );
                let logp_all = out.logits.log_softmax(-1, Kind::Float);
                let newlogprob = logp_all
                    .gather(2, &pick(&storage.actions, 1).unsqueeze(-1), false)
                    .squeeze_dim(-1);
                let entropy =
                    -(logp_all.exp() * &logp_all).sum_dim_intlist(&[-1i64][..], false, Kind::Float);
                let logratio = newlogprob - pick(&storage.logprobs, 1);
                let ratio = logratio.exp();
                tch::no_grad(|| {
                    last.approx_kl = ((&ratio - 1.0) - &logratio)
                        .mean(Kind::Float)
                        .double_value(&[]);
                    clipfracs.push(
                        (&ratio - 1.0)
                            .abs()
                            .gt(cfg.clip_coef)
                            .to_kind(Kind::Float)
                            .mean(Kind::Float)
                            .double_value(&[]),
                    );
                });
                let mut mb_adv = pick(&advantages, 1);
                if cfg.norm_adv {
                    mb_adv = (&mb_adv - mb_adv.mean(Kind::Float)) / (mb_adv.std(true) + 1e-8);
                }
                // policy loss
                let pg_loss1 = -&mb_adv * &ratio;
                let pg_loss2 = -&mb_adv * ratio.clamp(1.0 - cfg.clip_coef, 1.0 + cfg.clip_coef);
                let pg_loss = pg_loss1.maximum(&pg_loss2).mean(Kind::Float);
                // value loss
                let newvalue = out.values;
                let mb_returns = pick(&returns, 1);
                let v_loss_unclipped = (&newvalue - &mb_returns).square();
                let v_loss: Tensor = if cfg.clip_vloss {
                    let mb_values = pick(&storage.values, 1);
                    let v_clipped =
                        &mb_values + (&newvalue - &mb_values).clamp(-cfg.clip_coef, cfg.clip_coef);
                    let v_loss_clipped = (v_clipped - &mb_returns).square();
                    0.5 * v_loss_unclipped.maximum(&v_loss_clipped).mean(Kind::Float)
                } else {
                    0.5 * v_loss_unclipped.mean(Kind::Float)
                };
                let entropy_loss = entropy.mean(Kind::Float);
                let loss: Tensor = &pg_loss - &entropy_loss * cfg.ent_coef + &v_loss * cfg.vf_coef;
                opt.zero_grad();
                loss.backward();
                last.grad_norm = opt.clip_grad_norm(cfg.max_grad_norm);
                opt.step();
                last.value = v_loss.double_value(&[]);
                last.policy = pg_loss.double_value(&[]);
                last.entropy = entropy_loss.double_value(&[]);
            }
            if cfg.target_kl.is_some_and(|kl| last.approx_kl > kl) {
                break 'epochs;
            }
        }
        run.update += 1;
        let update_s = update_start.elapsed().as_secs_f64();

        // ---- logging --------------------------------------------------------------------
        let mut row = Row::new();
        let mut put = |k: &str, v: f64| {
            row.insert(k.to_string(), v);
        };
        put("update", run.update as f64);
        put("global_step", run.global_step as f64);
        put("charts/episodes", finished.len() as f64);
        if !finished.is_empty() {
            let m = finished.len() as f64;
            put(
                "charts/episodic_return",
                finished.iter().map(|f| f.ret).sum::<f64>() / m,
            );
            put(
                "charts/episodic_length",
                finished.iter().map(|f| f.len as f64).sum::<f64>() / m,
            );
            put(
                "charts/success",
                finished.iter().filter(|f| f.success).count() as f64 / m,
            );
            let spl: Vec<f64> = finished.iter().filter_map(|f| f.spl).collect();
            if !spl.is_empty() {
                put("charts/spl", spl.iter().sum::<f64>() / spl.len() as f64);
            }
            for (k, o) in objectives.iter().enumerate() {
                let total: f64 = finished
                    .iter()
                    .map(|f| f.sub.get(k).copied().unwrap_or(0.0))
                    .sum();
                put(&format!("charts/sub_reward/{}", o.name()), total / m);
            }
        }
        put("charts/rollout_steps", sizes.num_steps as f64);
        put("charts/learning_rate", cfg.learning_rate);
        let elapsed = start_time.elapsed().as_secs_f64().max(1e-9);
        put(
            "charts/SPS",
            ((run.global_step - start_step) as f64 / elapsed).floor(),
        );
        put("timing/rollout_s", rollout_s);
        put("timing/update_s", update_s);
        put("losses/value_loss", last.value);
        put("losses/policy_loss", last.policy);
        put("losses/entropy", last.entropy);
        put("losses/approx_kl", last.approx_kl);
        put(
            "losses/clipfrac",
            clipfracs.iter().sum::<f64>() / clipfracs.len().max(1) as f64,
        );
        put(
            "losses/explained_variance",
            explained_variance(&storage.values.flatten(0, -1), &returns.flatten(0, -1)),
        );
        put("losses/grad_norm", last.grad_norm);
        let flow = hook(&UpdateReport {
            update: run.update,
            num_updates,
            global_step: run.global_step,
            metrics: &row,
        });
        log.append(row)?;
        stopped = flow == Flow::Stop;
        let done = run.global_step >= cfg.total_steps;
        if run.update % cfg.checkpoint_interval == 0 || done || stopped {
            last_checkpoint = Some(run.save_checkpoint(&ckpts, cfg, &net, &opt, source.state())?);
        }
        if stopped {
            break;
        }
    }
    let checkpoint = match last_checkpoint {
        Some(p) => p,
        // resumed at or past total_steps: the newest checkpoint is current
        None => ckpts
            .latest()?
            .map(|(_, p)| p)
            .ok_or_else(|| TrainError::Setup("no checkpoint was written".into()))?,
    };
    let plot = out.join("curves.png");
    training_curves(log.rows(), &plot)?;
    Ok(TrainSummary {
        updates: run.update,
        global_step: run.global_step,
        checkpoint,
        plot,
        stopped,
    })
}
