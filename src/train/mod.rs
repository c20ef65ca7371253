//! Training (tch): PPO and imitation of an expert over any [`crate::env::VectorEnv`] ([`ppo`],
//! [`imitation`], one rollout collector for both), its optimiser with a
//! serialisable state ([`adam`]), checkpoints (in `policy::checkpoint_dir`'s layout), metric logs ([`metrics`]) and
//! the training-curve plot ([`plot`]), plus a tiny weight-conditioned env to test it on
//! ([`synthetic`]).

pub mod adam;
mod config;
mod config_error;
pub mod curriculum;
pub mod imitation;
mod interface;
pub mod metrics;
pub mod plot;
pub mod ppo;
pub mod prompts;
mod rollout;
mod state;
mod storage;
pub mod synthetic;
#[cfg(test)]
mod tests;

pub use config::{PpoConfig, Sizes};
pub use config_error::ConfigError;
pub use curriculum::{Curriculum, Pool};
pub use imitation::{BcConfig, CriticWarmup, ImitationConfig};
pub use interface::{
    EpisodeSource, Flow, SourceError, TrainError, TrainOptions, TrainSummary, UpdateReport,
};
pub use ppo::train;
pub use prompts::{PromptKind, PromptMix};
