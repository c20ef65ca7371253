//! Training (tch): PPO and imitation of an expert over any [`crate::env::VectorEnv`] ([`ppo`],
//! [`imitation`], one rollout collector for both), its optimiser with a
//! serialisable state ([`adam`]), checkpoints ([`checkpoint`]), metric logs ([`metrics`]) and
//! the training-curve plot ([`plot`]), plus a tiny weight-conditioned env to test it on
//! ([`synthetic`]).

pub mod adam;
pub mod checkpoint;
mod config;
pub mod imitation;
pub mod metrics;
pub mod plot;
pub mod ppo;
mod rollout;
mod state;
pub mod synthetic;
#[cfg(test)]
mod tests;

pub use config::ConfigError;
pub use imitation::{CriticWarmup, ImitationConfig};
pub use ppo::{
    train, EpisodeSource, Flow, PpoConfig, Sizes, TrainError, TrainOptions, TrainSummary,
    UpdateReport,
};
