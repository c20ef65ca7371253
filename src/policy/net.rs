//! The actor-critic network: trunk → compressor (→ goal combiner) → ⊕ weight embedding
//! (⊕ previous action) → GRU → actor and critic heads (and the goal-perception heads).
//!
//! Variable paths in the `VarStore`: `trunk.conv<i>`, `compressor.c1|c2`, `goal.embedding`,
//! `combiner.c1|c2`, `weights.fc1|fc2|codes|table`, `prev_action.embedding`,
//! `gru.{weight,bias}_{ih,hh}_l0`, `actor`, `critic`, `aux`, `advisor`.
//!
//! Sequences are `[T, B, …]`. The GRU hidden state is multiplied by `1 − start[t]` before step
//! `t`, so it restarts from zero at every episode start, inside a rollout or across rollouts.
//! Contiguous stretches without any start run as one GRU sequence call.

use super::config::{NetConfig, AUX_LABELS, NUM_ACTIONS, NUM_TARGETS};
use super::encoders::WeightEncoder;
use super::trunk::{prepare_images, Trunk};
use super::PolicyError;
use crate::env::Obs;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::sync::Mutex;
use tch::nn::{self, Module, RNN};
use tch::{Device, Kind, Tensor};

/// Previous-action index meaning "none" (the first step of an episode).
pub const NO_PREV_ACTION: i64 = NUM_ACTIONS;

/// Serialises every use of libtorch's global random generator in the crate (it is global, and
/// building a network seeds it), so networks built at once (tests, threads) stay reproducible.
static INIT_LOCK: Mutex<()> = Mutex::new(());

/// Runs `build` with libtorch's generator seeded with `seed`, holding the crate's lock on it.
/// Whatever draws random initial values must run inside (see [`ActorCritic::new`]).
pub(crate) fn seeded<T>(seed: u64, build: impl FnOnce() -> T) -> T {
    let _guard = INIT_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    tch::manual_seed(seed as i64);
    build()
}

/// What [`ActorCritic::observe`] makes of a batch of frames: the per-step input the rollout
/// buffer stores.
#[derive(Debug)]
pub struct Observed {
    /// `[B, 3, S, S] u8` images (CNN trunk) or `[B, C, g, g] f32` frozen features.
    pub visual: Tensor,
    /// `[B] i64` target categories (ObjectNav), `None` for FleeNav.
    pub goal: Option<Tensor>,
}

/// One network input: sequences of `T` steps for `B` envs.
#[derive(Debug)]
pub struct PolicyInput<'a> {
    /// `[T, B, …]` stored visual input (see [`Observed::visual`]).
    pub visual: &'a Tensor,
    /// `[T, B] i64` goals (ObjectNav), `None` for FleeNav.
    pub goal: Option<&'a Tensor>,
    /// `[T, B, K] f32` encoder input (see [`super::weight_input`]).
    pub weights: &'a Tensor,
    /// `[T, B] i64` previous action in the policy's frame, [`NO_PREV_ACTION`] at starts
    /// (ignored unless the config enables the embedding).
    pub prev_action: &'a Tensor,
    /// `[T, B] f32`, 1 where the step is the first of an episode.
    pub start: &'a Tensor,
}

/// The network's outputs for a sequence.
#[derive(Debug)]
pub struct PolicyOutput {
    /// `[T, B, 6]` action logits.
    pub logits: Tensor,
    /// `[T, B, C]` the critic's outputs, `C = NetConfig::value_width()`: the state value
    /// (scalar critic), or each reward component's value (vector critic), which a caller
    /// scalarises with the episode's weights (`env::scalarize`).
    pub values: Tensor,
    /// `[B, H]` GRU state after the last step.
    pub hidden: Tensor,
    /// `[T, B, 2]` goal-perception logits ([`AUX_LABELS`] order), with `aux_heads`.
    pub aux: Option<Tensor>,
    /// `[T, B, 6]` logits of ADVISOR's auxiliary actor, with `advisor_head`.
    pub advisor: Option<Tensor>,
}

/// The actor-critic and the `VarStore` holding its trainable variables.
#[derive(Debug)]
pub struct ActorCritic {
    vs: nn::VarStore,
    cfg: NetConfig,
    trunk: Trunk,
    compressor: [nn::Conv2D; 2],
    goal: Option<(nn::Embedding, [nn::Conv2D; 2])>,
    weights: WeightEncoder,
    prev_action: Option<nn::Embedding>,
    gru: nn::GRU,
    actor: nn::Linear,
    critic: nn::Linear,
    aux: Option<nn::Linear>,
    advisor: Option<nn::Linear>,
}

/// A 1×1 convolution.
fn conv1x1(p: nn::Path, c_in: i64, c_out: i64) -> nn::Conv2D {
    nn::conv2d(p, c_in, c_out, 1, Default::default())
}

/// A linear head with orthogonal weights of `gain` and zero bias (cleanrl's `layer_init`).
fn head(p: nn::Path, c_in: i64, c_out: i64, gain: f64) -> nn::Linear {
    nn::linear(
        p,
        c_in,
        c_out,
        nn::LinearConfig {
            ws_init: nn::Init::Orthogonal { gain },
            bs_init: Some(nn::Init::Const(0.0)),
            bias: true,
        },
    )
}

impl ActorCritic {
    /// Builds the network described by `cfg` on `device`, its initial parameters drawn from
    /// libtorch's generator seeded with `seed`.
    ///
    /// # Errors
    /// An invalid config; a pretrained trunk that cannot be loaded or does not match.
    pub fn new(cfg: &NetConfig, device: Device, seed: u64) -> Result<ActorCritic, PolicyError> {
        cfg.validate()?;
        seeded(seed, || ActorCritic::build(cfg.clone(), device))
    }

    /// Creates the variables (drawing initial values from libtorch's generator).
    fn build(mut cfg: NetConfig, device: Device) -> Result<ActorCritic, PolicyError> {
        let vs = nn::VarStore::new(device);
        let root = vs.root();
        let trunk = Trunk::new(&(&root / "trunk"), &mut cfg)?;
        let (c, _) = cfg.feature_map();
        let compressor = [
            conv1x1(&root / "compressor" / "c1", c, cfg.compressor_hidden),
            conv1x1(
                &root / "compressor" / "c2",
                cfg.compressor_hidden,
                cfg.compressor_out,
            ),
        ];
        let goal = cfg.has_goal().then(|| {
            (
                nn::embedding(
                    &root / "goal" / "embedding",
                    NUM_TARGETS,
                    cfg.goal_embedding,
                    Default::default(),
                ),
                [
                    conv1x1(
                        &root / "combiner" / "c1",
                        cfg.compressor_out + cfg.goal_embedding,
                        cfg.combiner_hidden,
                    ),
                    conv1x1(
                        &root / "combiner" / "c2",
                        cfg.combiner_hidden,
                        cfg.combiner_out,
                    ),
                ],
            )
        });
        let weights = WeightEncoder::new(&(&root / "weights"), &cfg);
        let prev_action = cfg.prev_action_embedding.then(|| {
            nn::embedding(
                &root / "prev_action" / "embedding",
                NUM_ACTIONS + 1,
                NUM_ACTIONS,
                Default::default(),
            )
        });
        // AllenAct / habitat-baselines RNNStateEncoder: orthogonal weights, zero biases.
        let gru = nn::gru(
            &root / "gru",
            cfg.gru_input(),
            cfg.gru_hidden,
            nn::RNNConfig {
                w_ih_init: nn::Init::Orthogonal { gain: 1.0 },
                w_hh_init: nn::Init::Orthogonal { gain: 1.0 },
                b_ih_init: Some(nn::Init::Const(0.0)),
                b_hh_init: Some(nn::Init::Const(0.0)),
                ..Default::default()
            },
        );
        let actor = head(&root / "actor", cfg.gru_hidden, NUM_ACTIONS, 0.01);
        let critic = head(&root / "critic", cfg.gru_hidden, cfg.value_width(), 1.0);
        let aux = cfg
            .aux_heads
            .then(|| head(&root / "aux", cfg.gru_hidden, AUX_LABELS.len() as i64, 1.0));
        // last, so that the other parameters draw the same initial values with or without it
        let advisor = cfg
            .advisor_head
            .then(|| head(&root / "advisor", cfg.gru_hidden, NUM_ACTIONS, 0.01));
        Ok(ActorCritic {
            vs,
            cfg,
            trunk,
            compressor,
            goal,
            weights,
            prev_action,
            gru,
            actor,
            critic,
            aux,
            advisor,
        })
    }

    /// The config (for a pretrained trunk, with the file hash filled in).
    pub fn config(&self) -> &NetConfig {
        &self.cfg
    }

    /// The trainable variables.
    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }

    /// Mutable access to the variables (loading).
    pub fn var_store_mut(&mut self) -> &mut nn::VarStore {
        &mut self.vs
    }

    /// The device the network lives on.
    pub fn device(&self) -> Device {
        self.vs.device()
    }

    /// Number of trainable scalars.
    pub fn num_parameters(&self) -> i64 {
        self.vs
            .trainable_variables()
            .iter()
            .map(|t| t.numel() as i64)
            .sum()
    }

    /// A zero GRU state for `b` envs, `[B, H]`.
    pub fn initial_hidden(&self, b: usize) -> Tensor {
        Tensor::zeros(
            &[b as i64, self.cfg.gru_hidden],
            (Kind::Float, self.device()),
        )
    }

    /// Shape of one step's stored visual input (`[3, S, S]` or `[C, g, g]`).
    pub fn stored_visual_shape(&self) -> Vec<i64> {
        Trunk::stored_shape(&self.cfg)
    }

    /// Turns frames into the per-step input: resized (and, where `mirror[i]`, flipped)
    /// images — or, for a pretrained trunk, their frozen features — plus goal indices.
    ///
    /// # Errors
    /// A frame whose buffer does not match its size; an ObjectNav frame without a target or
    /// with one outside 0..16.
    pub fn observe(&self, obs: &[&Obs], mirror: &[bool]) -> Result<Observed, PolicyError> {
        let images = prepare_images(obs, mirror, self.cfg.image_size, self.device())?;
        let visual = match self.trunk.frozen_features(&images)? {
            Some(features) => features,
            None => images,
        };
        let goal = if self.cfg.has_goal() {
            let mut ids = Vec::with_capacity(obs.len());
            for (index, o) in obs.iter().enumerate() {
                match o.target {
                    Some(t) if (t as i64) < NUM_TARGETS => ids.push(t as i64),
                    other => {
                        return Err(PolicyError::BadObs {
                            index,
                            why: format!(
                                "ObjectNav needs a target in 0..{NUM_TARGETS}, got {other:?}"
                            ),
                        })
                    }
                }
            }
            Some(Tensor::of_slice(&ids).to_device(self.device()))
        } else {
            None
        };
        Ok(Observed { visual, goal })
    }

    /// Runs `input` (`T` steps, `B` envs) from GRU state `hidden` (`[B, H]`).
    ///
    /// # Panics
    /// If the tensors' shapes do not fit the config, or an ObjectNav input has no goals (a
    /// programming error: build inputs with [`ActorCritic::observe`] and
    /// [`ActorCritic::weights_tensor`]).
    pub fn forward(&self, input: &PolicyInput, hidden: &Tensor) -> PolicyOutput {
        let x = self.step_features(input);
        let (t, b) = (x.size()[0], x.size()[1]);
        let any_start: Vec<bool> = Vec::<f32>::from(&input.start.amax(&[1], false))
            .into_iter()
            .map(|s| s > 0.0)
            .collect();
        let mut h = hidden.unsqueeze(0);
        let mut outputs = Vec::new();
        let mut begin = 0;
        while begin < t {
            // the next step (after `begin`) where some env starts an episode
            let mut end = begin + 1;
            while end < t && !any_start[end as usize] {
                end += 1;
            }
            // not in place: `h` may share storage with the caller's `hidden`
            h = h.multiply(&(1.0 - input.start.get(begin).view([1, b, 1])));
            let seq = x.narrow(0, begin, end - begin).transpose(0, 1);
            let (out, state) = self.gru.seq_init(&seq, &nn::GRUState(h));
            outputs.push(out.transpose(0, 1));
            h = state.0;
            begin = end;
        }
        let out = Tensor::cat(&outputs, 0);
        PolicyOutput {
            logits: self.actor.forward(&out),
            values: self.critic.forward(&out),
            hidden: h.squeeze_dim(0),
            aux: self.aux.as_ref().map(|a| a.forward(&out)),
            advisor: self.advisor.as_ref().map(|a| a.forward(&out)),
        }
    }

    /// `[T, B, gru_input]`: visual(-goal) embedding ⊕ weight embedding ⊕ previous action ⊕
    /// the goal detector's reading.
    fn step_features(&self, input: &PolicyInput) -> Tensor {
        let vs = input.visual.size();
        let (t, b) = (vs[0], vs[1]);
        let flat = |x: &Tensor| x.flatten(0, 1);
        let map = self.trunk.forward(&flat(input.visual));
        let [c1, c2] = &self.compressor;
        let mut x = c2.forward(&c1.forward(&map).relu()).relu();
        // the frozen detector's reading of the target, from the trunk's features alone
        let detected = match (self.cfg.goal_detector, self.trunk.detector(), input.goal) {
            (true, Some(d), Some(goal)) => Some(d.read(&map, &flat(goal))),
            _ => None,
        };
        if let Some((embedding, [m1, m2])) = &self.goal {
            let goal = input.goal.expect("ObjectNav input needs goals");
            let (g, side) = (self.cfg.goal_embedding, x.size()[2]);
            let tiled = embedding
                .forward(&flat(goal))
                .view([t * b, g, 1, 1])
                .expand(&[t * b, g, side, side], false);
            x = m2.forward(&m1.forward(&Tensor::cat(&[x, tiled], 1)).relu());
        }
        let mut parts = vec![x.flatten(1, -1)];
        parts.extend(self.weights.forward(&flat(input.weights)));
        if let Some(embedding) = &self.prev_action {
            parts.push(embedding.forward(&flat(input.prev_action)));
        }
        parts.extend(detected);
        Tensor::cat(&parts, 1).view([t, b, -1])
    }

    /// Builds the weight-encoder input `[B, K]` from per-env K-vectors.
    ///
    /// # Errors
    /// A vector whose length is not K.
    pub fn weights_tensor(&self, rows: &[&[f32]]) -> Result<Tensor, PolicyError> {
        let k = self.cfg.k();
        let mut flat = Vec::with_capacity(rows.len() * k);
        for r in rows {
            if r.len() != k {
                return Err(PolicyError::WeightsLength {
                    task: self.cfg.task.name(),
                    expected: k,
                    got: r.len(),
                });
            }
            flat.extend_from_slice(r);
        }
        Ok(Tensor::of_slice(&flat)
            .view([rows.len() as i64, k as i64])
            .to_device(self.device()))
    }
}

/// Samples an action index from the actor's unnormalised probabilities (one uniform draw of
/// `rng`), as the trainer and a trained agent both do.
pub fn sample_action(probs: &[f32], rng: &mut ChaCha8Rng) -> usize {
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

#[cfg(test)]
impl ActorCritic {
    /// Tests: one step of fresh episodes for the frames in `o` (no previous action, zero
    /// hidden state, on the CPU), one weight-input row per frame, `starts` the episode-start
    /// flags.
    pub(crate) fn first_step(
        &self,
        o: &Observed,
        weights: &[&[f32]],
        starts: &[f32],
    ) -> PolicyOutput {
        let b = starts.len() as i64;
        let weights = self.weights_tensor(weights).unwrap().unsqueeze(0);
        let prev = Tensor::full(&[1, b], NO_PREV_ACTION, (Kind::Int64, Device::Cpu));
        let start = Tensor::of_slice(starts).view([1, b]);
        let goal = o.goal.as_ref().map(|g| g.unsqueeze(0));
        self.forward(
            &PolicyInput {
                visual: &o.visual.unsqueeze(0),
                goal: goal.as_ref(),
                weights: &weights,
                prev_action: &prev,
                start: &start,
            },
            &self.initial_hidden(starts.len()),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::config::{CriticKind, EncoderKind, Preset, TrunkConfig, CLIP_NORMALISATION};
    use crate::policy::weight_input;
    use crate::task::{TaskKind, Weights};

    fn obs(size: usize, target: Option<usize>, shade: u8) -> Obs {
        let mut rgb = vec![shade; size * size * 3];
        for (i, v) in rgb.iter_mut().enumerate() {
            *v = v.wrapping_add((i % 31) as u8);
        }
        Obs {
            depth: Vec::new(),
            rgb,
            width: size,
            height: size,
            target,
        }
    }

    fn var(net: &ActorCritic, name: &str) -> Tensor {
        net.vs.variables()[name].shallow_clone()
    }

    /// A `T = 1` input for `obs` with uniform weights and no previous action.
    fn run_once(net: &ActorCritic, frames: &[Obs], starts: &[f32]) -> PolicyOutput {
        let refs: Vec<&Obs> = frames.iter().collect();
        let o = net.observe(&refs, &vec![false; frames.len()]).unwrap();
        let w = weight_input(net.config(), &Weights::uniform(net.config().task));
        let rows: Vec<&[f32]> = frames.iter().map(|_| w.as_slice()).collect();
        net.first_step(&o, &rows, starts)
    }

    #[test]
    fn every_module_has_its_shape_for_both_presets_and_tasks() {
        tch::set_num_threads(1);
        let all = [
            EncoderKind::Codebook,
            EncoderKind::Lookup,
            EncoderKind::Raw,
            EncoderKind::None,
        ];
        // the paper preset is slow to initialise (orthogonal 1536×1628 GRU weights): one
        // encoder per task there, every encoder with the cpu preset
        for (preset, encoders) in [(Preset::Paper, &all[..1]), (Preset::Cpu, &all[..])] {
            for task in [TaskKind::ObjectNav, TaskKind::FleeNav] {
                for &encoder in encoders {
                    let mut cfg = NetConfig::preset(preset, task, encoder);
                    cfg.prev_action_embedding = encoder == EncoderKind::Raw;
                    if encoder == EncoderKind::Lookup {
                        cfg.critic = CriticKind::Vector;
                    }
                    let net = ActorCritic::new(&cfg, Device::Cpu, 0).unwrap();
                    let target = (task == TaskKind::ObjectNav).then_some(5);
                    let frames = [obs(20, target, 0), obs(20, target, 90)];
                    let out = run_once(&net, &frames, &[1.0, 1.0]);
                    assert_eq!(out.logits.size(), vec![1, 2, 6]);
                    // one value, or one per sub-reward and the success reward
                    let width = match cfg.critic {
                        CriticKind::Scalar => 1,
                        CriticKind::Vector => cfg.k() as i64 + 1,
                    };
                    assert_eq!(out.values.size(), vec![1, 2, width]);
                    let critic = var(&net, "critic.weight");
                    assert_eq!(critic.size(), vec![width, cfg.gru_hidden]);
                    assert_eq!(out.hidden.size(), vec![2, cfg.gru_hidden]);
                    // every stage, on the same two frames
                    let refs: Vec<&Obs> = frames.iter().collect();
                    let o = net.observe(&refs, &[false, false]).unwrap();
                    let s = cfg.image_size;
                    assert_eq!(o.visual.size(), vec![2, 3, s, s]);
                    assert_eq!(o.goal.is_some(), task == TaskKind::ObjectNav);
                    let (c, g) = cfg.feature_map();
                    let map = net.trunk.forward(&o.visual);
                    assert_eq!(map.size(), vec![2, c, g, g]);
                    let [c1, c2] = &net.compressor;
                    let comp = c2.forward(&c1.forward(&map).relu()).relu();
                    assert_eq!(comp.size(), vec![2, cfg.compressor_out, g, g]);
                    if let Some((emb, _)) = &net.goal {
                        assert_eq!(emb.forward(o.goal.as_ref().unwrap()).size(), vec![2, 32]);
                    }
                    let w = Tensor::ones(&[1, 2, cfg.k() as i64], (Kind::Float, Device::Cpu));
                    let prev = Tensor::zeros(&[1, 2], (Kind::Int64, Device::Cpu));
                    let start = Tensor::ones(&[1, 2], (Kind::Float, Device::Cpu));
                    let goal = o.goal.as_ref().map(|g| g.unsqueeze(0));
                    let feats = net.step_features(&PolicyInput {
                        visual: &o.visual.unsqueeze(0),
                        goal: goal.as_ref(),
                        weights: &w,
                        prev_action: &prev,
                        start: &start,
                    });
                    assert_eq!(feats.size(), vec![1, 2, cfg.gru_input()]);
                    let actor = var(&net, "actor.weight");
                    assert_eq!(actor.size(), vec![6, cfg.gru_hidden]);
                    assert_eq!(
                        var(&net, "gru.weight_ih_l0").size(),
                        vec![3 * cfg.gru_hidden, cfg.gru_input()]
                    );
                }
            }
        }
    }

    #[test]
    fn heads_are_initialised_as_cleanrl() {
        tch::set_num_threads(1);
        let cfg = NetConfig::preset(Preset::Cpu, TaskKind::FleeNav, EncoderKind::Codebook);
        let net = ActorCritic::new(&cfg, Device::Cpu, 3).unwrap();
        let actor = var(&net, "actor.weight");
        // orthogonal rows scaled by the gain: W Wᵀ = gain² I
        let gram = actor.matmul(&actor.tr()) / (0.01f64 * 0.01);
        let eye = Tensor::eye(6, (Kind::Float, Device::Cpu));
        assert!(gram.allclose(&eye, 1e-4, 1e-4, false));
        let critic = var(&net, "critic.weight");
        assert!((f64::from(critic.norm()) - 1.0).abs() < 1e-5);
        for b in ["actor.bias", "critic.bias", "gru.bias_ih_l0"] {
            assert_eq!(f64::from(var(&net, b).abs().sum(Kind::Float)), 0.0);
        }
        // the same seed gives the same network
        let again = ActorCritic::new(&cfg, Device::Cpu, 3).unwrap();
        assert!(actor.equal(&var(&again, "actor.weight")));
    }

    #[test]
    fn the_hidden_state_restarts_at_episode_starts() {
        tch::set_num_threads(1);
        let cfg = NetConfig::preset(Preset::Cpu, TaskKind::FleeNav, EncoderKind::Raw);
        let net = ActorCritic::new(&cfg, Device::Cpu, 1).unwrap();
        let frames = [obs(64, None, 10)];
        let refs: Vec<&Obs> = frames.iter().collect();
        let o = net.observe(&refs, &[false]).unwrap();
        let t = 4;
        let visual = o.visual.unsqueeze(0).expand(&[t, 1, 3, 64, 64], false);
        let w = Tensor::full(&[t, 1, 4], 0.25, (Kind::Float, Device::Cpu));
        let prev = Tensor::zeros(&[t, 1], (Kind::Int64, Device::Cpu));
        let start = Tensor::of_slice(&[1.0f32, 0.0, 1.0, 0.0]).view([t, 1]);
        let input = PolicyInput {
            visual: &visual,
            goal: None,
            weights: &w,
            prev_action: &prev,
            start: &start,
        };
        let noise = Tensor::ones(&[1, cfg.gru_hidden], (Kind::Float, Device::Cpu));
        let out = net.forward(&input, &noise);
        // steps 0 and 2 both start from zero with the same input: same outputs
        assert!(out
            .logits
            .get(0)
            .allclose(&out.logits.get(2), 1e-6, 1e-6, false));
        assert!(!out
            .logits
            .get(0)
            .allclose(&out.logits.get(1), 1e-9, 1e-9, false));
        // and one-step calls chained by hand agree with the sequence call
        let mut h = noise;
        for s in 0..t {
            let one = PolicyInput {
                visual: &visual.narrow(0, s, 1),
                goal: None,
                weights: &w.narrow(0, s, 1),
                prev_action: &prev.narrow(0, s, 1),
                start: &start.narrow(0, s, 1),
            };
            let o1 = net.forward(&one, &h);
            assert!(o1
                .values
                .get(0)
                .allclose(&out.values.get(s), 1e-5, 1e-5, false));
            h = o1.hidden;
        }
        assert!(h.allclose(&out.hidden, 1e-5, 1e-5, false));
    }

    #[test]
    fn objectnav_needs_a_target_and_fleenav_has_no_goal_branch() {
        tch::set_num_threads(1);
        let cfg = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        let net = ActorCritic::new(&cfg, Device::Cpu, 0).unwrap();
        for target in [None, Some(16)] {
            let f = obs(8, target, 0);
            let e = net.observe(&[&f], &[false]).unwrap_err().to_string();
            assert!(e.contains("target"), "{e}");
        }
        let flee = NetConfig::preset(Preset::Cpu, TaskKind::FleeNav, EncoderKind::Codebook);
        let net = ActorCritic::new(&flee, Device::Cpu, 0).unwrap();
        let names = net.vs.variables();
        assert!(names
            .keys()
            .all(|n| !n.starts_with("goal") && !n.starts_with("combiner")));
        assert!(net.weights_tensor(&[&[0.2; 5]]).is_err());
    }

    #[test]
    fn a_pretrained_trunk_is_frozen_and_checked() {
        tch::set_num_threads(1);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trunk.pt");
        // a stand-in for CLIP: a fixed 4×4 average pool and a fixed channel mix, traced
        let mix = Tensor::of_slice(&[0.5f32, -1.0, 2.0, 1.0, 1.0, 1.0]).view([2, 3, 1, 1]);
        let example = Tensor::zeros(&[1, 3, 16, 16], (Kind::Float, Device::Cpu));
        let module = tch::CModule::create_by_tracing("Trunk", "forward", &[example], &mut |x| {
            vec![x[0]
                .avg_pool2d(&[4, 4], &[4, 4], &[0, 0], false, true, None)
                .conv2d(&mix, None::<Tensor>, &[1, 1], &[0, 0], &[1, 1], 1)]
        })
        .unwrap();
        module.save(&path).unwrap();
        let mut cfg = NetConfig::preset(Preset::Custom, TaskKind::ObjectNav, EncoderKind::Codebook);
        cfg.image_size = 16;
        cfg.trunk = TrunkConfig::Pretrained {
            path: path.clone(),
            channels: 2,
            grid: 4,
            normalisation: CLIP_NORMALISATION,
            file_fnv1a: None,
            detector: None,
        };
        let net = ActorCritic::new(&cfg, Device::Cpu, 0).unwrap();
        assert!(net.vs.variables().keys().all(|n| !n.starts_with("trunk")));
        let recorded = net.config().clone();
        assert!(matches!(
            &recorded.trunk,
            TrunkConfig::Pretrained {
                file_fnv1a: Some(_),
                ..
            }
        ));
        let f = obs(16, Some(1), 40);
        let o = net.observe(&[&f], &[false]).unwrap();
        assert_eq!(o.visual.size(), vec![1, 2, 4, 4]);
        assert!(!o.visual.requires_grad());
        let out = run_once(&net, &[f], &[1.0]);
        assert_eq!(out.logits.size(), vec![1, 1, 6]);
        // a wrong shape, then a different file, are refused
        let mut wrong = cfg.clone();
        if let TrunkConfig::Pretrained { grid, .. } = &mut wrong.trunk {
            *grid = 7;
        }
        let e = ActorCritic::new(&wrong, Device::Cpu, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("grid 7"), "{e}");
        std::fs::write(&path, b"not a module").unwrap();
        let e = ActorCritic::new(&recorded, Device::Cpu, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("file_fnv1a"), "{e}");
    }

    #[test]
    fn the_goal_detector_reads_the_targets_logits_and_cell_map() {
        use crate::house::TARGET_CATEGORIES;
        use crate::policy::DetectorConfig;
        tch::set_num_threads(1);
        let dir = tempfile::tempdir().unwrap();
        // the trunk: 16×16 RGB → 2 × 4 × 4 (average pool and a channel mix)
        let mix = Tensor::of_slice(&[0.5f32, -1.0, 2.0, 1.0, 1.0, 1.0]).view([2, 3, 1, 1]);
        let example = Tensor::zeros(&[1, 3, 16, 16], (Kind::Float, Device::Cpu));
        let trunk = tch::CModule::create_by_tracing("Trunk", "forward", &[example], &mut |x| {
            vec![x[0]
                .avg_pool2d(&[4, 4], &[4, 4], &[0, 0], false, true, None)
                .conv2d(&mix, None::<Tensor>, &[1, 1], &[0, 0], &[1, 1], 1)]
        })
        .unwrap();
        trunk.save(dir.path().join("trunk.pt")).unwrap();
        // the heads: output j is j + 1000 · mean(features), so every entry says where it is;
        // the categories are the 16 targets in reverse, then one more; 18 cell classes
        let categories: Vec<String> = TARGET_CATEGORIES
            .iter()
            .rev()
            .map(|c| c.to_string())
            .chain(["Sink".to_string()])
            .collect();
        let (n, m) = (17i64, 18i64);
        let width = 2 * n + m * 16;
        let feats = Tensor::zeros(&[1, 2, 4, 4], (Kind::Float, Device::Cpu));
        let heads = tch::CModule::create_by_tracing("Heads", "forward", &[feats], &mut |x| {
            let mean = x[0]
                .mean_dim(&[1, 2, 3][..], true, Kind::Float)
                .view([-1, 1]);
            let j = Tensor::arange(width, (Kind::Float, Device::Cpu)).view([1, -1]);
            vec![j + mean * 1000.0]
        })
        .unwrap();
        heads.save(dir.path().join("heads.pt")).unwrap();
        let mut cfg = NetConfig::preset(Preset::Custom, TaskKind::ObjectNav, EncoderKind::Codebook);
        cfg.image_size = 16;
        cfg.goal_detector = true;
        let pretrained = |detector| TrunkConfig::Pretrained {
            path: dir.path().join("trunk.pt"),
            channels: 2,
            grid: 4,
            normalisation: CLIP_NORMALISATION,
            file_fnv1a: None,
            detector,
        };
        // no detector: refused, naming the field
        cfg.trunk = pretrained(None);
        let e = ActorCritic::new(&cfg, Device::Cpu, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("goal_detector"), "{e}");
        cfg.trunk = pretrained(Some(DetectorConfig {
            path: dir.path().join("heads.pt"),
            categories,
            classes: m,
            file_fnv1a: None,
        }));
        let net = ActorCritic::new(&cfg, Device::Cpu, 0).unwrap();
        assert_eq!(cfg.detector_width(), 18);
        assert_eq!(
            cfg.gru_input(),
            cfg.visual_width() + cfg.weight_width() + 18
        );
        // target 1 (Apple) is category 14 in the reversed order
        let frame = obs(16, Some(1), 40);
        let o = net.observe(&[&frame], &[false]).unwrap();
        let offset = 1000.0 * f64::from(o.visual.mean(Kind::Float));
        let read = net
            .trunk
            .detector()
            .unwrap()
            .read(&o.visual, o.goal.as_ref().unwrap());
        let got: Vec<f64> = Vec::<f32>::from(&read).into_iter().map(f64::from).collect();
        let mut want = vec![14.0, 17.0 + 14.0];
        want.extend((0..16).map(|c| (2 * 17 + 14 * 16 + c) as f64));
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert!(
                (g - (w + offset)).abs() < 1e-2,
                "{got:?} vs {want:?} + {offset}"
            );
        }
        // and the network runs with it
        let out = run_once(&net, &[frame], &[1.0]);
        assert_eq!(out.logits.size(), vec![1, 1, 6]);
    }
}
