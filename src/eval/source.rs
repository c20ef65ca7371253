//! Real rollouts of a frozen agent for preference inference: a [`RolloutSource`] that plays the
//! agent prompted with the asked weights in one env and keeps every rollout as an
//! [`EpisodeRecord`] (trajectory included, so a front end can film it), cached in memory and,
//! optionally, appended to a JSONL file (`rollouts.jsonl`) so a rerun replays instead of
//! simulating.
//!
//! Episode index `i` of [`RolloutSource`] is `episodes[i mod len]`. A rollout is a pure
//! function of (run seed, weights, episode): its seed is derived from the episode id and the
//! exact weights ([`weights_name`], also the record's configuration name), so two weight vectors
//! in one episode are two independent samples of a stochastic agent (a random agent's paths
//! differ), and the cache key (policy, weights, episode id) is exact.

use std::collections::BTreeMap;
use std::path::Path;

use super::configs::WeightConfig;
use super::record::{check_split, read_records, EpisodeRecord, RecordKey, RecordWriter, TornTail};
use super::run::{rollout, RunError};
use crate::agents::Agent;
use crate::env::bank::HouseBank;
use crate::env::nav::{EnvConfig, NavEnv};
use crate::prefs::{RolloutError, RolloutSource};
use crate::task::episode::Episode;
use crate::task::{TaskKind, Weights};

/// The configuration name of a weight vector: its entries in full precision, so that equal
/// names mean bit-equal weights (`w[0.2,0.2,0.2,0.2,0.2]`).
pub fn weights_name(w: &Weights) -> String {
    let parts: Vec<String> = w.as_slice().iter().map(|v| format!("{v:?}")).collect();
    format!("w[{}]", parts.join(","))
}

/// A frozen agent's rollouts over a fixed episode list, cached (module docs).
pub struct PolicyRollouts {
    task: TaskKind,
    env: NavEnv,
    bank: HouseBank,
    agent: Box<dyn Agent>,
    policy: String,
    split: String,
    episodes: Vec<Episode>,
    seed: u64,
    cache: BTreeMap<RecordKey, EpisodeRecord>,
    writer: Option<RecordWriter>,
    played: usize,
}

impl std::fmt::Debug for PolicyRollouts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "PolicyRollouts({}, {} episodes, {} cached)",
            self.policy,
            self.episodes.len(),
            self.cache.len()
        )
    }
}

impl PolicyRollouts {
    /// Rollouts of `agent` (named `policy` in records) over `episodes` of `task` (the episode
    /// list labelled `split`) in houses from `bank`; with `cache`, records found there are
    /// reused and new ones appended. Returns the torn last line of the cache, if one was cut
    /// off.
    ///
    /// # Errors
    /// [`RunError::Records`] if the cache cannot be read or opened or holds another split's
    /// rollouts, [`RunError::Policy`] if `episodes` is empty.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        bank: HouseBank,
        task: TaskKind,
        env_cfg: EnvConfig,
        agent: Box<dyn Agent>,
        policy: &str,
        split: &str,
        episodes: Vec<Episode>,
        seed: u64,
        cache: Option<&Path>,
    ) -> Result<(PolicyRollouts, Option<TornTail>), RunError> {
        if episodes.is_empty() {
            return Err(RunError::Policy {
                policy: policy.to_string(),
                why: "no episodes to roll out in".into(),
            });
        }
        let mut records = BTreeMap::new();
        let (writer, torn) = match cache {
            Some(path) => {
                if path.exists() {
                    let file = read_records(path)?;
                    check_split(path, &file.records, split)?;
                    for r in file.records {
                        records.insert(r.key(), r);
                    }
                }
                let (w, torn) = RecordWriter::open(path)?;
                (Some(w), torn)
            }
            None => (None, None),
        };
        Ok((
            PolicyRollouts {
                task,
                env: NavEnv::new(bank.clone(), task, env_cfg),
                bank,
                agent,
                policy: policy.to_string(),
                split: split.to_string(),
                episodes,
                seed,
                cache: records,
                writer,
                played: 0,
            },
            torn,
        ))
    }

    /// The task played.
    pub fn task(&self) -> TaskKind {
        self.task
    }

    /// The episode list the rollouts are played on (`val@1`, `custom:…`), as records name it.
    pub fn split(&self) -> &str {
        &self.split
    }

    /// The policy's name in the records.
    pub fn policy(&self) -> &str {
        &self.policy
    }

    /// The episodes.
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// The episode of index `i`.
    pub fn episode(&self, i: u64) -> &Episode {
        &self.episodes[(i % self.episodes.len() as u64) as usize]
    }

    /// The houses.
    pub fn bank(&self) -> &HouseBank {
        &self.bank
    }

    /// Rollouts simulated so far (cache hits not counted).
    pub fn played(&self) -> usize {
        self.played
    }

    /// The seed of a rollout of `weights` in episode `episode`.
    fn rollout_seed(&self, weights: &Weights, episode: &Episode) -> u64 {
        let key = format!("{}|{}", episode.id, weights_name(weights));
        crate::seeding::derive_named(self.seed, "prefs-rollout", &key)
    }

    /// The agent's record for `weights` in episode index `i`: cached, or played now (and
    /// appended to the cache file).
    ///
    /// # Errors
    /// The env fails, or the cache cannot be written.
    pub fn record(&mut self, weights: &Weights, i: u64) -> Result<&EpisodeRecord, RunError> {
        let episode = self.episode(i).clone();
        let key = (
            self.policy.clone(),
            weights_name(weights),
            episode.id.clone(),
        );
        if !self.cache.contains_key(&key) {
            let seed = self.rollout_seed(weights, &episode);
            let policy = self.policy.clone();
            let rec = play_one(
                &mut self.env,
                self.agent.as_mut(),
                &policy,
                weights,
                &self.split,
                &episode,
                seed,
            )?;
            if let Some(w) = &mut self.writer {
                w.append(&rec)?;
            }
            self.played += 1;
            self.cache.insert(key.clone(), rec);
        }
        Ok(&self.cache[&key])
    }

    /// Plays `agent` (another one, e.g. a person or a demonstrator) under `weights` in episode
    /// index `i`, with that episode's seed for `weights`, named `name` in the record; nothing
    /// is cached.
    ///
    /// # Errors
    /// The env fails.
    pub fn play(
        &mut self,
        agent: &mut dyn Agent,
        name: &str,
        weights: &Weights,
        i: u64,
    ) -> Result<EpisodeRecord, RunError> {
        let episode = self.episode(i).clone();
        let seed = self.rollout_seed(weights, &episode);
        play_one(
            &mut self.env,
            agent,
            name,
            weights,
            &self.split,
            &episode,
            seed,
        )
    }
}

/// One rollout under `weights` in an episode of the list labelled `split`, its configuration
/// named by [`weights_name`].
fn play_one(
    env: &mut NavEnv,
    agent: &mut dyn Agent,
    name: &str,
    weights: &Weights,
    split: &str,
    episode: &Episode,
    seed: u64,
) -> Result<EpisodeRecord, RunError> {
    let config = WeightConfig::new(weights_name(weights), weights.clone());
    rollout(env, agent, name, &config, split, episode, seed).map_err(|error| RunError::Env {
        policy: name.to_string(),
        config: config.name.clone(),
        episode: episode.id.clone(),
        error,
    })
}

/// A record's sub-reward sums in its task's weight order.
pub fn sub_reward_vector(rec: &EpisodeRecord) -> Vec<f64> {
    rec.task
        .objectives()
        .iter()
        .map(|o| rec.sub_rewards.get(o.name()).copied().unwrap_or(0.0))
        .collect()
}

impl RolloutSource for PolicyRollouts {
    fn rollout(&mut self, weights: &Weights, episode: u64) -> Result<Vec<f64>, RolloutError> {
        Ok(sub_reward_vector(self.record(weights, episode)?))
    }
}
