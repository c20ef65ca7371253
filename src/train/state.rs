//! Per-env episode state and the checkpointed trainer state: how an episode's weights,
//! mirroring and seeds are drawn, what each env's current episode holds, how a checkpoint is
//! written and read back, and how a resumed run rebuilds every env by replaying its actions.
//!
//! This is the trainer's plumbing (cleanrl would say "try not to modify"); the algorithm is in
//! [`super::ppo`].

use super::adam::Adam;
use super::config::PpoConfig;
use super::interface::{EpisodeSource, TrainError};
use super::storage::Storage;
use crate::env::{Action, Info, Obs, RewardVec, Step, VectorEnv};
use crate::hash::fnv1a;
use crate::policy::checkpoint::{read_json, write_json};
use crate::policy::checkpoint_dir::CheckpointDir;
use crate::policy::{
    json_differences, weight_input, ActorCritic, EncoderKind, NetConfig, PolicyError,
    NO_PREV_ACTION,
};
use crate::seeding;
use crate::task::Weights;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use tch::Tensor;

/// Fields a resumed run may change (they do not change what is computed).
const RESUMABLE_FIELDS: [&str; 4] = [
    "total_steps",
    "threads",
    "checkpoint_interval",
    "checkpoint_keep",
];

// ---------------------------------------------------------------------------------------------
// Per-env episode state
// ---------------------------------------------------------------------------------------------

/// What an episode's random draws decide, all from its own seeded stream.
#[derive(Debug, Clone)]
pub(super) struct Draw {
    pub(super) weights: Weights,
    pub(super) input: Vec<f32>,
    pub(super) mirror: bool,
    pub(super) env_seed: u64,
    pub(super) source_seed: u64,
}

/// The draws of episode `index` of env `env`.
fn draw(cfg: &PpoConfig, net: &NetConfig, fixed: Option<&Weights>, env: usize, index: u64) -> Draw {
    let mut rng = seeding::rng(
        seeding::derive(cfg.seed, "env", env as u64),
        "episode",
        index,
    );
    let (weights, input) = match fixed {
        Some(w) => (w.clone(), weight_input(net, w)),
        // integer mode (docs/policy-and-training.md#weight-encoders): levels i.i.d. uniform in
        // 0..levels, redrawn if all zero
        None if net.encoder == EncoderKind::Lookup => loop {
            let levels: Vec<f64> = (0..net.k())
                .map(|_| rng.random_range(0..net.lookup.levels) as f64)
                .collect();
            if levels.iter().any(|&l| l > 0.0) {
                let w = Weights::new(net.task, &levels).expect("non-negative, not all zero");
                break (w, levels.iter().map(|&l| l as f32).collect());
            }
        },
        None => {
            let w = match &cfg.prompts {
                Some(mix) => mix.draw(net.task, &mut rng).1,
                None => Weights::dirichlet(net.task, &mut rng),
            };
            let input = weight_input(net, &w);
            (w, input)
        }
    };
    let mirror = cfg.mirror && rng.random_bool(cfg.mirror_prob);
    Draw {
        weights,
        input,
        mirror,
        env_seed: rng.random(),
        source_seed: rng.random(),
    }
}

/// Running totals of the current episode.
#[derive(Debug, Clone, Default)]
pub(super) struct EpisodeStats {
    pub(super) ret: f64,
    pub(super) len: u64,
    pub(super) sub: RewardVec,
    /// End would have succeeded in some state so far (ObjectNav's oracle-stop success).
    pub(super) goal_reached: bool,
}

impl EpisodeStats {
    /// The totals of an episode whose first state has `info`.
    pub(super) fn starting(info: &Info) -> EpisodeStats {
        EpisodeStats {
            goal_reached: info.goal.is_some_and(|g| g.end_succeeds()),
            ..EpisodeStats::default()
        }
    }

    pub(super) fn add(&mut self, step: &Step) {
        self.ret += step.reward;
        self.len += 1;
        self.sub.add(&step.sub_rewards);
        self.goal_reached |= step.info.goal.is_some_and(|g| g.end_succeeds());
    }
}

/// One env's current episode.
#[derive(Debug)]
pub(super) struct Slot<E> {
    pub(super) index: u64,
    pub(super) episode: E,
    pub(super) draw: Draw,
    /// Env actions taken so far in this episode (what a resume replays).
    pub(super) actions: Vec<Action>,
    pub(super) stats: EpisodeStats,
    pub(super) obs: Obs,
    /// The info of the state `obs` shows (labels: the expert's action, the goal's sight).
    pub(super) info: Info,
}

impl<E> Slot<E> {
    /// The previous action in the policy's (possibly mirrored) frame.
    pub(super) fn prev_action(&self) -> i64 {
        self.actions.last().map_or(NO_PREV_ACTION, |a| {
            let p = if self.draw.mirror { a.mirrored() } else { *a };
            p.index() as i64
        })
    }
}

/// Resets env `i` to `episode` with the draws' weights and seed.
fn reset_env<V: VectorEnv>(
    venv: &mut V,
    i: usize,
    episode: &V::Episode,
    d: &Draw,
) -> Result<(Obs, Info), TrainError> {
    Ok(venv.reset(i, episode, d.weights.clone(), d.env_seed)?)
}

/// Everything [`begin_episode`] needs besides the env.
pub(super) struct Plan<'a> {
    pub(super) cfg: &'a PpoConfig,
    pub(super) net: &'a NetConfig,
    pub(super) fixed: Option<&'a Weights>,
}

/// Draws, fetches and starts episode `index` of env `i`.
pub(super) fn begin_episode<V, S>(
    venv: &mut V,
    source: &mut S,
    plan: &Plan,
    i: usize,
    index: u64,
) -> Result<Slot<V::Episode>, TrainError>
where
    V: VectorEnv,
    S: EpisodeSource<V::Episode>,
{
    let d = draw(plan.cfg, plan.net, plan.fixed, i, index);
    let episode = source
        .episode(i, index, d.source_seed)
        .map_err(|error| TrainError::Episode {
            env: i,
            index,
            error,
        })?;
    let (obs, info) = reset_env(venv, i, &episode, &d)?;
    Ok(Slot {
        index,
        episode,
        draw: d,
        actions: Vec::new(),
        stats: EpisodeStats::starting(&info),
        obs,
        info,
    })
}

// ---------------------------------------------------------------------------------------------
// Checkpoint state
// ---------------------------------------------------------------------------------------------

/// `trainer.json`: the trainer's state beside the network's files.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrainerState<E> {
    schema_version: u32,
    config: PpoConfig,
    update: u64,
    global_step: u64,
    action_rng: ChaCha8Rng,
    minibatch_rng: ChaCha8Rng,
    episode_source: serde_json::Value,
    envs: Vec<EnvState<E>>,
}

/// One env's current episode in a checkpoint.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvState<E> {
    episode_index: u64,
    episode: E,
    actions: Vec<Action>,
    obs_fnv1a: String,
}

const TRAINER_JSON: &str = "trainer.json";
const TRAINER_TENSORS: &str = "trainer.ot";

fn obs_hash(o: &Obs) -> String {
    format!("{:016x}-{}x{}", fnv1a(&o.rgb), o.width, o.height)
}

/// The mutable state of a run.
pub(super) struct Run<E> {
    pub(super) update: u64,
    pub(super) global_step: u64,
    pub(super) action_rng: ChaCha8Rng,
    pub(super) minibatch_rng: ChaCha8Rng,
    pub(super) slots: Vec<Slot<E>>,
    pub(super) hidden: Tensor,
    /// Imitation: the rollouts kept for training (see [`super::ImitationConfig::aggregate`]).
    pub(super) aggregated: VecDeque<Storage>,
}

impl<E> Run<E> {
    /// A fresh run: episode 0 for every env, zero GRU state, seeded streams.
    ///
    /// # Errors
    /// The episode source or an env's reset fails.
    pub(super) fn start<V, S>(
        venv: &mut V,
        source: &mut S,
        plan: &Plan,
        net: &ActorCritic,
    ) -> Result<Run<E>, TrainError>
    where
        V: VectorEnv<Episode = E>,
        S: EpisodeSource<E>,
    {
        let n = plan.cfg.num_envs;
        let mut slots = Vec::with_capacity(n);
        for i in 0..n {
            slots.push(begin_episode(venv, source, plan, i, 0)?);
        }
        Ok(Run {
            update: 0,
            global_step: 0,
            action_rng: seeding::rng(plan.cfg.seed, "action", 0),
            minibatch_rng: seeding::rng(plan.cfg.seed, "minibatch", 0),
            slots,
            hidden: net.initial_hidden(n),
            aggregated: VecDeque::new(),
        })
    }

    /// Continues from the checkpoint at `path`: loads the parameters and Adam's state into
    /// `net` and `opt` (after checking both configs), restores the episode source and the
    /// streams, and replays every env's current episode — or, with `restart_episodes`, starts
    /// each again from its beginning with a fresh GRU state.
    ///
    /// # Errors
    /// A checkpoint from another config; missing or malformed files; a replay that does not
    /// reproduce the recorded frames.
    pub(super) fn resume<V, S>(
        path: &Path,
        venv: &mut V,
        source: &mut S,
        plan: &Plan,
        (net, opt): (&mut ActorCritic, &mut Adam),
        restart_episodes: bool,
    ) -> Result<Run<E>, TrainError>
    where
        V: VectorEnv<Episode = E>,
        S: EpisodeSource<E>,
        E: DeserializeOwned,
    {
        let (state, hidden, aggregated) = load_checkpoint::<E>(path, plan.cfg, net, opt)?;
        source
            .restore(&state.episode_source)
            .map_err(|e| TrainError::Resume {
                dir: path.to_path_buf(),
                why: format!("episode source: {e}"),
            })?;
        let (slots, hidden) = if restart_episodes {
            (
                restart(venv, plan, state.envs)?,
                net.initial_hidden(plan.cfg.num_envs),
            )
        } else {
            (replay(venv, plan, state.envs, path)?, hidden)
        };
        Ok(Run {
            update: state.update,
            global_step: state.global_step,
            action_rng: state.action_rng,
            minibatch_rng: state.minibatch_rng,
            slots,
            hidden,
            aggregated,
        })
    }
}

impl<E: Serialize> Run<E> {
    /// Writes a complete checkpoint into a fresh staged directory and returns it (not yet
    /// published: see [`CheckpointDir::commit`]).
    fn stage_checkpoint(
        &self,
        dir: &CheckpointDir,
        cfg: &PpoConfig,
        net: &ActorCritic,
        opt: &Adam,
        source_state: serde_json::Value,
    ) -> Result<PathBuf, TrainError> {
        let staged = dir.stage(self.update)?;
        net.save(&staged)?;
        let state = TrainerState {
            schema_version: 1,
            config: cfg.clone(),
            update: self.update,
            global_step: self.global_step,
            action_rng: self.action_rng.clone(),
            minibatch_rng: self.minibatch_rng.clone(),
            episode_source: source_state,
            envs: self
                .slots
                .iter()
                .map(|s| EnvState {
                    episode_index: s.index,
                    episode: &s.episode,
                    actions: s.actions.clone(),
                    obs_fnv1a: obs_hash(&s.obs),
                })
                .collect(),
        };
        write_json(&staged.join(TRAINER_JSON), &state)?;
        let mut named = opt.state();
        named.push(("hidden".into(), self.hidden.shallow_clone()));
        for (i, s) in self.aggregated.iter().enumerate() {
            named.extend(s.named(&format!("aggregated.{i}")));
        }
        let mut bytes = Vec::new();
        Tensor::save_multi_to_stream(&named, &mut bytes)
            .map_err(PolicyError::torch("serialising the optimiser state"))?;
        crate::io::write_atomic(&staged.join(TRAINER_TENSORS), &bytes)?;
        Ok(staged)
    }

    /// Writes and publishes the checkpoint of the current update.
    pub(super) fn save_checkpoint(
        &self,
        dir: &CheckpointDir,
        cfg: &PpoConfig,
        net: &ActorCritic,
        opt: &Adam,
        source_state: serde_json::Value,
    ) -> Result<PathBuf, TrainError> {
        let staged = self.stage_checkpoint(dir, cfg, net, opt, source_state)?;
        Ok(dir.commit(&staged, self.update, cfg.checkpoint_keep)?)
    }
}

/// Loads a checkpoint's trainer state into `net` and `opt` (after checking both configs)
/// and returns it with the saved GRU state and aggregated rollouts.
fn load_checkpoint<E: DeserializeOwned>(
    path: &Path,
    cfg: &PpoConfig,
    net: &mut ActorCritic,
    opt: &mut Adam,
) -> Result<(TrainerState<E>, Tensor, VecDeque<Storage>), TrainError> {
    let resume_err = |why: String| TrainError::Resume {
        dir: path.to_path_buf(),
        why,
    };
    let state: TrainerState<E> = read_json(&path.join(TRAINER_JSON))?;
    let to_value = |c: &PpoConfig| serde_json::to_value(c).unwrap_or_default();
    let differences: Vec<String> = json_differences(
        &to_value(&state.config),
        &to_value(cfg),
        ["checkpoint", "config"],
    )
    .into_iter()
    .filter(|d| {
        !RESUMABLE_FIELDS
            .iter()
            .any(|f| d.starts_with(&format!("{f}:")))
    })
    .collect();
    if !differences.is_empty() {
        return Err(resume_err(format!(
            "config differs: {}",
            differences.join("; ")
        )));
    }
    // the network as a whole, the stop head included (which a fine-tune may change)
    let theirs: NetConfig = read_json(&path.join(crate::policy::checkpoint::NETWORK_FILE))?;
    let differences = theirs.differences(net.config());
    if !differences.is_empty() {
        return Err(resume_err(format!(
            "network differs: {}",
            differences.join("; ")
        )));
    }
    net.load_parameters(path)?;
    let tensors = path.join(TRAINER_TENSORS);
    let named: BTreeMap<String, Tensor> = Tensor::load_multi_with_device(&tensors, net.device())
        .map_err(PolicyError::torch(format!("loading {}", tensors.display())))?
        .into_iter()
        .collect();
    opt.load_state(&named)
        .map_err(|e| resume_err(e.to_string()))?;
    let hidden = named
        .get("hidden")
        .filter(|h| h.size() == [cfg.num_envs as i64, net.config().gru_hidden])
        .ok_or_else(|| resume_err("no GRU state of the right shape".into()))?
        .shallow_clone();
    let aggregated: VecDeque<Storage> = (0..)
        .map_while(|i| Storage::from_named(&named, &format!("aggregated.{i}")))
        .collect();
    Ok((state, hidden, aggregated))
}

/// An action that ends no episode by itself, stepped by envs that wait for their turn in a
/// replay.
const FILLER: Action = Action::RotateLeft;

/// Rebuilds every env's current episode by re-running its recorded actions. All envs step
/// together, so env `i` waits (stepping [`FILLER`] on a throw-away episode) until
/// `longest − len_i` steps have passed, then resets for real and replays. Each final frame
/// must match the checkpoint's hash.
fn replay<V: VectorEnv>(
    venv: &mut V,
    plan: &Plan,
    saved: Vec<EnvState<V::Episode>>,
    path: &Path,
) -> Result<Vec<Slot<V::Episode>>, TrainError> {
    let n = saved.len();
    let draws: Vec<Draw> = saved
        .iter()
        .enumerate()
        .map(|(i, s)| draw(plan.cfg, plan.net, plan.fixed, i, s.episode_index))
        .collect();
    let longest = saved.iter().map(|s| s.actions.len()).max().unwrap_or(0);
    let offset: Vec<usize> = saved.iter().map(|s| longest - s.actions.len()).collect();
    let mut obs: Vec<Option<(Obs, Info)>> = (0..n).map(|_| None).collect();
    let mut stats = vec![EpisodeStats::default(); n];
    for t in 0..=longest {
        for i in 0..n {
            if t == offset[i] || t == 0 {
                let (o, info) = reset_env(venv, i, &saved[i].episode, &draws[i])?;
                stats[i] = EpisodeStats::starting(&info);
                obs[i] = Some((o, info));
            }
        }
        if t == longest {
            break;
        }
        let actions: Vec<Action> = (0..n)
            .map(|i| {
                t.checked_sub(offset[i])
                    .map_or(FILLER, |k| saved[i].actions[k])
            })
            .collect();
        for (i, step) in venv.step(&actions)?.into_iter().enumerate() {
            let ended = step.terminated || step.truncated;
            if t >= offset[i] {
                if ended {
                    return Err(TrainError::Resume {
                        dir: path.to_path_buf(),
                        why: format!(
                            "env {i}'s episode ended during the replay (is the env deterministic?)"
                        ),
                    });
                }
                stats[i].add(&step);
                obs[i] = Some((step.obs, step.info));
            } else if ended {
                obs[i] = Some(reset_env(venv, i, &saved[i].episode, &draws[i])?);
            }
        }
    }
    saved
        .into_iter()
        .zip(draws)
        .zip(obs.into_iter().zip(stats))
        .enumerate()
        .map(|(i, ((s, draw), (o, stats)))| {
            let (obs, info) = o.expect("every env was reset");
            if obs_hash(&obs) != s.obs_fnv1a {
                return Err(TrainError::Resume {
                    dir: path.to_path_buf(),
                    why: format!(
                        "env {i} replays to another frame than recorded (is the env deterministic? \
                         if the simulator changed since this checkpoint, --restart-episodes starts \
                         the current episodes again instead)"
                    ),
                });
            }
            Ok(Slot {
                index: s.episode_index,
                episode: s.episode,
                draw,
                actions: s.actions,
                stats,
                obs,
                info,
            })
        })
        .collect()
}

/// Starts every env's saved episode again from its beginning (see [`Run::resume`]).
fn restart<V: VectorEnv>(
    venv: &mut V,
    plan: &Plan,
    saved: Vec<EnvState<V::Episode>>,
) -> Result<Vec<Slot<V::Episode>>, TrainError> {
    saved
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            let draw = draw(plan.cfg, plan.net, plan.fixed, i, s.episode_index);
            let (obs, info) = reset_env(venv, i, &s.episode, &draw)?;
            Ok(Slot {
                index: s.episode_index,
                episode: s.episode,
                draw,
                actions: Vec::new(),
                stats: EpisodeStats::starting(&info),
                obs,
                info,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::Preset;
    use crate::task::TaskKind;

    fn cfg() -> PpoConfig {
        PpoConfig {
            seed: 9,
            ..PpoConfig::default()
        }
    }

    #[test]
    fn each_episode_draws_its_own_reproducible_weights_and_mirroring() {
        let net = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        let (c, mut mirrored) = (cfg(), 0);
        for index in 0..400 {
            let d = draw(&c, &net, None, 3, index);
            let again = draw(&c, &net, None, 3, index);
            assert_eq!(
                (&d.weights, d.mirror, d.env_seed),
                (&again.weights, again.mirror, again.env_seed)
            );
            let sum: f64 = d.weights.as_slice().iter().sum();
            assert!((sum - 1.0).abs() < 1e-12);
            assert_eq!(d.input, weight_input(&net, &d.weights));
            mirrored += usize::from(d.mirror);
        }
        assert!((160..240).contains(&mirrored), "{mirrored} of 400 mirrored");
        assert_ne!(
            draw(&c, &net, None, 3, 0).weights,
            draw(&c, &net, None, 3, 1).weights
        );
        assert_ne!(
            draw(&c, &net, None, 3, 0).weights,
            draw(&c, &net, None, 4, 0).weights
        );
        let off = PpoConfig {
            mirror: false,
            ..cfg()
        };
        assert!((0..50).all(|i| !draw(&off, &net, None, 0, i).mirror));
        let fixed = Weights::new(TaskKind::ObjectNav, &[1.0, 0.0, 0.0, 0.0, 3.0]).unwrap();
        for i in 0..5 {
            assert_eq!(draw(&c, &net, Some(&fixed), 1, i).weights, fixed);
        }
    }

    #[test]
    fn a_prompt_mixture_decides_the_episodes_weights() {
        let net = NetConfig::preset(Preset::Cpu, TaskKind::ObjectNav, EncoderKind::Codebook);
        // half uniform, half ×10 vertices: every episode's weights are one of the six, in
        // the mixture's shares, and the episode's input is their encoding
        let mixed = PpoConfig {
            prompts: Some(crate::train::PromptMix {
                dirichlet: 0.0,
                uniform: 0.5,
                factors: vec![10.0],
                factor_shares: vec![0.5],
                ..crate::train::PromptMix::default()
            }),
            ..cfg()
        };
        let uniform = Weights::uniform(TaskKind::ObjectNav);
        let mut n_uniform = 0;
        for index in 0..400 {
            let d = draw(&mixed, &net, None, 2, index);
            assert_eq!(d.input, weight_input(&net, &d.weights));
            if d.weights == uniform {
                n_uniform += 1;
            } else {
                let top = d.weights.as_slice()[d.weights.argmax()];
                assert!((top - 10.0 / 14.0).abs() < 1e-12, "{:?}", d.weights);
            }
        }
        assert!(
            (160..240).contains(&n_uniform),
            "{n_uniform} of 400 uniform"
        );
        // without the mixture the same episode draws a Dirichlet(1) vector, as before
        assert_ne!(draw(&cfg(), &net, None, 2, 0).weights, uniform);
    }

    #[test]
    fn the_lookup_encoder_trains_on_integer_levels() {
        let net = NetConfig::preset(Preset::Cpu, TaskKind::FleeNav, EncoderKind::Lookup);
        for index in 0..200 {
            let d = draw(&cfg(), &net, None, 0, index);
            assert!(d
                .input
                .iter()
                .all(|&l| l.fract() == 0.0 && (0.0..=9.0).contains(&l)));
            let total: f32 = d.input.iter().sum();
            assert!(total > 0.0);
            for (w, l) in d.weights.as_slice().iter().zip(&d.input) {
                assert!((w - f64::from(*l / total)).abs() < 1e-6);
            }
        }
    }
}
