//! What the trainer exchanges with its caller: where episodes come from ([`EpisodeSource`]),
//! the run's options, the per-update report and its answer ([`Flow`]), the summary, and
//! [`TrainError`].

use super::config_error::ConfigError;
use super::metrics::Row;
use crate::env::EnvError;
use crate::io::IoError;
use crate::policy::PolicyError;
use std::path::PathBuf;

/// Why an [`EpisodeSource`] failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SourceError {
    /// It has no episode to give (an empty pool, an unreadable dataset …).
    #[error("no episode: {0}")]
    NoEpisode(String),
    /// A checkpoint's saved source state is not one this source wrote.
    #[error("saved source state not understood: {0}")]
    State(String),
}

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
    fn episode(&mut self, env: usize, index: u64, seed: u64) -> Result<E, SourceError>;

    /// Told the run's env step before every rollout (and so on resume); a source staged by a
    /// curriculum ([`super::Pool`]) moves to the stage in force and returns it, the others
    /// return `None`.
    fn at_step(&mut self, _global_step: u64) -> Option<usize> {
        None
    }

    /// State to put into checkpoints (`null` for stateless sources).
    fn state(&self) -> serde_json::Value {
        serde_json::Value::Null
    }

    /// Restores [`EpisodeSource::state`] output.
    ///
    /// # Errors
    /// The state is not one this source wrote.
    fn restore(&mut self, _state: &serde_json::Value) -> Result<(), SourceError> {
        Ok(())
    }
}

impl<E, F: FnMut(usize, u64, u64) -> E> EpisodeSource<E> for F {
    fn episode(&mut self, env: usize, index: u64, seed: u64) -> Result<E, SourceError> {
        Ok(self(env, index, seed))
    }
}

/// How to run [`train`](super::train).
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
    #[error("episode {index} of env {env}: {error}")]
    Episode {
        /// The env.
        env: usize,
        /// The episode index.
        index: u64,
        /// What the source said.
        error: SourceError,
    },
    /// The envs, config and network do not fit together.
    #[error("setup: {0}")]
    Setup(String),
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The training curves could not be drawn.
    #[error(transparent)]
    Curves(#[from] super::plot::CurveError),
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
