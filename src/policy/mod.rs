//! The weight-conditioned actor-critic (tch): EmbCLIP's observation pipeline, a reward-weight
//! encoder, a GRU and categorical actor / scalar critic heads
//! (`docs/policy-and-training.md#network`).
//!
//! ```text
//! Obs.rgb ─resize+mirror─▶ trunk (CNN from scratch | frozen TorchScript) ─▶ C×g×g
//!   ─1×1 conv C→128→32 (ReLU, ReLU)─▶ [ObjectNav: ⊕ goal Embedding(16,32) tiled ─1×1 conv 64→128→32]
//!   ─flatten─▶ ⊕ weight embedding (codebook 12K | lookup 12K | raw K | none) ⊕ [prev action 6]
//!   ─GRU (hidden reset at episode starts)─▶ actor Linear(H→6) (orthogonal, gain 0.01)
//!                                          critic Linear(H→1) (orthogonal, gain 1)
//!                                          [aux Linear(H→2): goal in view, End would succeed]
//! ```
//!
//! [`NetConfig`] (serde, JSON) says everything needed to rebuild a network; a checkpoint is
//! that JSON, the `VarStore` file and a small metadata file ([`checkpoint`]). The weight vector
//! is an explicit input ([`PolicyInput::weights`]), never hidden in the observation.

pub mod checkpoint;
pub mod checkpoint_dir;
mod config;
mod encoders;
mod net;
mod stop;
pub(crate) mod trunk;

pub(crate) use config::json_differences;
pub use config::{
    CodebookConfig, ConvLayer, CriticKind, DetectorConfig, EncoderKind, LookupConfig, NetConfig,
    Normalisation, Preset, TrunkConfig, AUX_END_SUCCEEDS, AUX_LABELS, CLIP_NORMALISATION,
    NUM_ACTIONS, NUM_TARGETS,
};
pub use encoders::weight_input;
#[cfg(any(test, feature = "mujoco"))]
pub(crate) use net::seeded;
pub use net::{sample_action, ActorCritic, Observed, PolicyInput, PolicyOutput, NO_PREV_ACTION};
pub use stop::StopRule;

use std::path::PathBuf;

/// Why a network could not be built, fed, saved or loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// A configuration value is unusable.
    #[error("network config: {field} = {value}: {why}")]
    BadConfig {
        /// The field (dotted path).
        field: String,
        /// Its value.
        value: String,
        /// What is wrong.
        why: String,
    },
    /// A checkpoint was built with another configuration than the network it is loaded into.
    #[error("checkpoint {path} does not fit this network: {}", differences.join("; "))]
    ConfigMismatch {
        /// The checkpoint.
        path: PathBuf,
        /// One line per differing field: `field: checkpoint X, network Y`.
        differences: Vec<String>,
    },
    /// An observation does not fit the network.
    #[error("observation {index}: {why}")]
    BadObs {
        /// Index of the observation in the batch.
        index: usize,
        /// What is wrong.
        why: String,
    },
    /// Weights for another task than the network's.
    #[error("weights have {got} entries, the {task} network takes {expected}")]
    WeightsLength {
        /// The network's task.
        task: &'static str,
        /// K of the network.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    /// A JSON file is malformed.
    #[error("{path}: {error}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        error: serde_json::Error,
    },
    /// libtorch failed (loading a tensor file or a TorchScript module, a shape error).
    #[error("{context}: {error}")]
    Torch {
        /// What was being done.
        context: String,
        /// libtorch's message.
        error: tch::TchError,
    },
}

impl PolicyError {
    /// Wraps a libtorch error with what was being done.
    pub(crate) fn torch(context: impl Into<String>) -> impl FnOnce(tch::TchError) -> Self {
        let context = context.into();
        move |error| PolicyError::Torch { context, error }
    }
}
