//! Running an evaluation: every (policy × configuration × episode) rollout, in parallel across
//! cores (one `NavEnv` per worker thread, which keeps the agent it last made for its next job
//! of the same policy and configuration: a checkpoint load costs about as much as three env
//! steps), each finished episode appended at once to
//! `records.jsonl` as one atomic line, so an interrupted run resumes where it stopped,
//! redoing no finished episode and losing none. Records carry everything the tables need; the
//! file's line order follows completion, tables sort.
//!
//! Seeds: an episode's seed is derived from (run seed, episode id) only, so every policy and
//! configuration meets the same randomness on the same episode (common random numbers).

use super::configs::WeightConfig;
use super::record::{
    outcome_fields, EpisodeRecord, RecordError, RecordKey, RecordWriter, RECORD_SCHEMA_VERSION,
};
use crate::agents::Agent;
use crate::env::bank::HouseBank;
use crate::env::nav::{EnvConfig, NavEnv};
use crate::env::{play, Env, EnvError};
use crate::task::episode::Episode;
use crate::task::{TaskKind, Weights};
use std::collections::BTreeSet;
use std::path::Path;

/// Makes the agent that plays `config` for policy `policy` (one per worker and job).
pub trait AgentFactory: Sync {
    /// Policy names, in the order they are evaluated.
    fn policies(&self) -> Vec<String>;
    /// A fresh agent for `policy` under `config`. A worker plays every job of that policy
    /// and configuration it meets in a row with this one agent, reset ([`Agent::reset`]) at
    /// each episode's start.
    ///
    /// # Errors
    /// The policy cannot be loaded (a message naming the file and what differs).
    fn make(&self, policy: &str, config: &WeightConfig) -> Result<Box<dyn Agent>, String>;
}

/// One rollout to do.
#[derive(Debug, Clone)]
pub struct Job<'a> {
    /// Policy name.
    pub policy: String,
    /// Configuration.
    pub config: &'a WeightConfig,
    /// Episode.
    pub episode: &'a Episode,
}

impl Job<'_> {
    /// The record key this job produces.
    pub fn key(&self) -> RecordKey {
        (
            self.policy.clone(),
            self.config.name.clone(),
            self.episode.id.clone(),
        )
    }
}

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// An episode could not be played.
    #[error("{policy} / {config} / {episode}: {error}")]
    Env {
        /// Policy.
        policy: String,
        /// Configuration.
        config: String,
        /// Episode id.
        episode: String,
        /// The env's error.
        error: EnvError,
    },
    /// A policy could not be loaded.
    #[error("policy {policy}: {why}")]
    Policy {
        /// Policy.
        policy: String,
        /// What is wrong.
        why: String,
    },
    /// The records file failed.
    #[error(transparent)]
    Records(#[from] RecordError),
}

/// Plays one episode of the episode list `split` (its label, as records carry it) with
/// `agent` under `config`'s weights ([`play`]) and returns its record.
///
/// # Errors
/// The env rejects the episode or fails while stepping.
pub fn rollout(
    env: &mut NavEnv,
    agent: &mut dyn Agent,
    policy: &str,
    config: &WeightConfig,
    split: &str,
    episode: &Episode,
    seed: u64,
) -> Result<EpisodeRecord, EnvError> {
    let total = play(env, agent, &config.weights, episode, seed)?;
    let m = env.metrics().ok_or(EnvError::NeedsReset)?;
    let task = env.task();
    let sub_rewards = task
        .objectives()
        .iter()
        .map(|o| {
            (
                o.name().to_string(),
                m.sub_rewards.get(o.name()).copied().unwrap_or(0.0),
            )
        })
        .collect();
    let objectnav = task == TaskKind::ObjectNav;
    let [goal_seen, goal_reached, stopped_wrong, timed_out] = outcome_fields(m.outcome);
    Ok(EpisodeRecord {
        schema_version: RECORD_SCHEMA_VERSION,
        policy: policy.to_string(),
        config: config.name.clone(),
        weights: config.weights.as_slice().to_vec(),
        task,
        split: split.to_string(),
        episode_id: episode.id.clone(),
        house: episode.house.clone(),
        seed,
        success: m.success,
        spl: objectnav.then_some(m.spl),
        spl_geodesic: objectnav.then_some(m.spl_geodesic),
        distance_to_goal: objectnav.then_some(m.distance_to_goal),
        plopl: (!objectnav).then_some(m.spl),
        distance_to_furthest: (!objectnav).then_some(m.distance_to_goal),
        goal_seen,
        goal_reached,
        stopped_wrong,
        timed_out,
        gave_up: agent.gave_up(),
        episode_length: m.episode_length,
        path_length: m.path_length,
        collisions: m.collisions,
        failed_moves: m.failed_moves,
        sub_rewards,
        total_reward: total,
        trajectory: env.trajectory().to_vec(),
        collision_points: env.collision_points().to_vec(),
        actions: env.actions_taken().to_vec(),
    })
}

/// The seed an evaluation with run seed `run_seed` plays episode `episode_id` with (the
/// agent's sampling stream and the env's), whatever the policy and configuration.
pub fn episode_seed(run_seed: u64, episode_id: &str) -> u64 {
    crate::seeding::derive_named(run_seed, "eval-episode", episode_id)
}

/// The jobs of a run, in a fixed order: policies, then configurations, then episodes.
pub fn jobs<'a>(
    policies: &[String],
    configs: &'a [WeightConfig],
    episodes: &'a [Episode],
) -> Vec<Job<'a>> {
    let mut out = Vec::new();
    for p in policies {
        for c in configs {
            for e in episodes {
                out.push(Job {
                    policy: p.clone(),
                    config: c,
                    episode: e,
                });
            }
        }
    }
    out
}

/// Runs `jobs` (episodes of the episode list labelled `split`) not yet in `records` on
/// `threads` workers, appending each record as it finishes; `tick` is called per finished
/// episode. Returns how many were run.
///
/// # Errors
/// The first failing rollout or records-file error (records already written stay); a records
/// file holding another split's records.
#[allow(clippy::too_many_arguments)]
pub fn run_jobs(
    jobs: &[Job],
    split: &str,
    task: TaskKind,
    bank: &HouseBank,
    env_cfg: EnvConfig,
    factory: &dyn AgentFactory,
    seed: u64,
    threads: usize,
    records: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<usize, RunError> {
    let done: BTreeSet<RecordKey> = super::record::completed_keys(records, split)?;
    let todo: Vec<&Job> = jobs.iter().filter(|j| !done.contains(&j.key())).collect();
    let (mut writer, torn) = RecordWriter::open(records)?;
    if let Some(t) = torn {
        eprintln!("warning: {t}");
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel::<Result<EpisodeRecord, RunError>>();
    let mut written = 0;
    let mut first_err = None;
    std::thread::scope(|s| {
        for _ in 0..threads.max(1).min(todo.len().max(1)) {
            let tx = tx.clone();
            let (todo, next, stop) = (&todo, &next, &stop);
            s.spawn(move || {
                let mut env = NavEnv::new(bank.clone(), task, env_cfg);
                // the agent of the last job: (policy, configuration name, agent)
                let mut kept: Option<(String, String, Box<dyn Agent>)> = None;
                loop {
                    if stop.load(std::sync::atomic::Ordering::Relaxed) {
                        return;
                    }
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(job) = todo.get(k) else {
                        return;
                    };
                    let result = kept_agent(&mut kept, factory, job).and_then(|agent| {
                        let seed = episode_seed(seed, &job.episode.id);
                        rollout(
                            &mut env,
                            agent,
                            &job.policy,
                            job.config,
                            split,
                            job.episode,
                            seed,
                        )
                        .map_err(|error| RunError::Env {
                            policy: job.policy.clone(),
                            config: job.config.name.clone(),
                            episode: job.episode.id.clone(),
                            error,
                        })
                    });
                    if tx.send(result).is_err() {
                        return;
                    }
                }
            });
        }
        drop(tx);
        for r in rx {
            match r.and_then(|rec| writer.append(&rec).map_err(RunError::from)) {
                Ok(()) => {
                    written += 1;
                    tick();
                }
                Err(e) => {
                    stop.store(true, std::sync::atomic::Ordering::Relaxed);
                    first_err.get_or_insert(e);
                }
            }
        }
    });
    match first_err {
        Some(e) => Err(e),
        None => Ok(written),
    }
}

/// The agent for `job`: the one in `kept` when it was made for the same policy and
/// configuration, else a new one from `factory`, which `kept` then holds.
fn kept_agent<'k>(
    kept: &'k mut Option<(String, String, Box<dyn Agent>)>,
    factory: &dyn AgentFactory,
    job: &Job,
) -> Result<&'k mut dyn Agent, RunError> {
    let same =
        |(p, c, _): &(String, String, Box<dyn Agent>)| *p == job.policy && *c == job.config.name;
    let entry = match kept.take() {
        Some(k) if same(&k) => k,
        old => {
            drop(old); // never two networks at once
            let agent = factory
                .make(&job.policy, job.config)
                .map_err(|why| RunError::Policy {
                    policy: job.policy.clone(),
                    why,
                })?;
            (job.policy.clone(), job.config.name.clone(), agent)
        }
    };
    Ok(kept.insert(entry).2.as_mut())
}

/// An [`AgentFactory`] for the built-in reference agents (`random`, `oracle`).
#[derive(Debug, Clone)]
pub struct ReferenceAgents(pub Vec<String>);

impl AgentFactory for ReferenceAgents {
    fn policies(&self) -> Vec<String> {
        self.0.clone()
    }

    fn make(&self, policy: &str, _config: &WeightConfig) -> Result<Box<dyn Agent>, String> {
        match policy {
            "random" => Ok(Box::new(crate::agents::RandomAgent::default())),
            "oracle" => Ok(Box::new(crate::agents::OracleAgent::default())),
            "explorer" => Ok(Box::new(crate::agents::ExplorerAgent::default())),
            other => Err(format!(
                "'{other}' is not random, oracle, explorer or a checkpoint"
            )),
        }
    }
}

/// Uniform weights for `task` as a one-entry configuration list (for reference agents).
pub fn uniform_only(task: TaskKind) -> Vec<WeightConfig> {
    vec![WeightConfig::new("uniform", Weights::uniform(task))]
}

#[cfg(all(test, feature = "tch"))]
mod tests {
    use super::*;
    use crate::agents::{PolicyAgent, RandomAgent};
    use crate::house::fixture;
    use crate::mjcf::robot::Robot;
    use crate::task::episode::HouseContext;
    use std::collections::BTreeMap;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// The shipped FleeNav policy (stateful: a GRU state, its previous action and a sampling
    /// stream) and the random agent, counting how many agents it made.
    struct Counting(AtomicUsize);

    impl AgentFactory for Counting {
        fn policies(&self) -> Vec<String> {
            vec!["fleenav-codebook".into(), "random".into()]
        }

        fn make(&self, policy: &str, _config: &WeightConfig) -> Result<Box<dyn Agent>, String> {
            self.0.fetch_add(1, Ordering::Relaxed);
            if policy == "random" {
                return Ok(Box::new(RandomAgent::default()));
            }
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/fleenav-codebook");
            PolicyAgent::load(&dir, TaskKind::FleeNav, policy)
                .map(|a| Box::new(a) as Box<dyn Agent>)
                .map_err(|e| e.to_string())
        }
    }

    #[test]
    fn a_worker_keeps_its_agent_across_jobs_and_plays_as_a_fresh_agent_would() {
        let house = fixture::two_rooms();
        let mut rng = crate::seeding::rng(5, "run-test", 0);
        let episodes = crate::task::sampling::sample(
            &HouseContext::new(house.clone()),
            TaskKind::FleeNav,
            3,
            "t",
            &mut [0; 16],
            &mut rng,
        );
        let bank = HouseBank::from_specs(vec![house], Robot::builtin()).unwrap();
        let mut te = Weights::uniform(TaskKind::FleeNav).as_slice().to_vec();
        te[1] = 10.0;
        let configs = vec![
            WeightConfig::new("uniform", Weights::uniform(TaskKind::FleeNav)),
            WeightConfig::new("TE x10", Weights::new(TaskKind::FleeNav, &te).unwrap()),
        ];
        let factory = Counting(AtomicUsize::new(0));
        let all = jobs(&factory.policies(), &configs, &episodes);
        let env_cfg = EnvConfig {
            width: 64,
            height: 64,
            ..EnvConfig::default()
        };
        let dir = tempfile::tempdir().unwrap();
        let records = dir.path().join("records.jsonl");
        let task = TaskKind::FleeNav;
        let n = run_jobs(
            &all,
            "t",
            task,
            &bank,
            env_cfg,
            &factory,
            7,
            1,
            &records,
            &|| {},
        )
        .unwrap();
        assert_eq!(n, 12);
        assert_eq!(
            factory.0.load(Ordering::Relaxed),
            4,
            "one agent per policy and configuration"
        );
        let kept: BTreeMap<RecordKey, String> = crate::eval::record::read_records(&records)
            .unwrap()
            .records
            .iter()
            .map(|r| {
                let key = (r.policy.clone(), r.config.clone(), r.episode_id.clone());
                (key, serde_json::to_string(r).unwrap())
            })
            .collect();
        // every policy and configuration plays an episode with the same seed, so paired
        // comparisons over episodes are common-random-number comparisons
        let recs = crate::eval::record::read_records(&records).unwrap().records;
        for r in &recs {
            assert_eq!(r.seed, episode_seed(7, &r.episode_id), "{}", r.config);
        }
        let seeds: std::collections::BTreeSet<u64> = recs.iter().map(|r| r.seed).collect();
        let episodes: std::collections::BTreeSet<&str> =
            recs.iter().map(|r| r.episode_id.as_str()).collect();
        assert_eq!(seeds.len(), episodes.len(), "one seed per episode");
        let mut env = NavEnv::new(bank.clone(), task, env_cfg);
        for job in &all {
            let mut fresh = factory.make(&job.policy, job.config).unwrap();
            let seed = episode_seed(7, &job.episode.id);
            let r = rollout(
                &mut env,
                fresh.as_mut(),
                &job.policy,
                job.config,
                "t",
                job.episode,
                seed,
            )
            .unwrap();
            assert!(
                kept[&job.key()] == serde_json::to_string(&r).unwrap(),
                "{:?}: a kept agent played differently from a fresh one",
                job.key()
            );
        }
    }
}
