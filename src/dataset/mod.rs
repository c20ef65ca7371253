//! The frame dataset for pretraining an EmbCLIP-like visual encoder on the simulator's own
//! labels: robot-camera RGB frames from random reachable poses and from poses along oracle
//! ObjectNav trajectories, each labelled from one segmentation and one depth render of the same
//! view (see [`labels`]). Written by `promptnav dataset frames`; read by the pretraining code
//! through [`Dataset::open`] and [`read_shard`].
//!
//! On disk (schema [`DATASET_SCHEMA_VERSION`]):
//!
//! ```text
//! <out>/dataset.json              DatasetMeta: config (size, grid, count, shard size, seed,
//!                                 oracle fraction), near distance, label set, houses + splits
//! <out>/shard-00000/              one folder per shard of `shard_size` frames, renamed into
//!       frame-00000000.png        place once complete (so a shard folder is all or nothing);
//!       frame-00000001.png        RGB (h × w × 3), named by the global frame index
//!       labels.jsonl              one FrameRecord per line, in frame order
//! <out>/stats.json                per-category and per-class counts, once every shard exists
//! ```
//!
//! Frame i belongs to shard ⌊i / shard_size⌋ and comes from house ⌊i · H / N⌋ of the sorted
//! house list; it is posed along an oracle trajectory when ⌊(i + 1)·f⌋ > ⌊i·f⌋ (exactly a
//! fraction f of the frames; with `--oracle-tail K` only the last K poses of each trajectory,
//! the approach to the goal), else at a uniformly random reachable lattice point (yaw a
//! multiple of 30°, pitch in {−30, 0, 30, 60}°, positive looking down). Each shard depends only
//! on the arguments and its own seeds, so any thread count gives the same bytes, and a rerun
//! skips the shards already there.

pub mod camera;
pub mod labels;
pub mod meta;
pub mod poses;
pub mod shard;
pub mod write;

pub use camera::FrameCamera;
pub use labels::{FrameLabels, LabelSet, Labeller, STRUCTURE_CLASSES};
pub use meta::{DatasetMeta, FramesConfig, HouseEntry, DATASET_FILE, DATASET_SCHEMA_VERSION};
pub use poses::PoseSource;
pub use shard::{read_shard, Dataset, FrameRecord, Shard, Stats};
pub use write::{prepare, write_shards};

use crate::env::bank::BankError;
use crate::env::EnvError;
use crate::render::camera::RenderError;

/// Why a dataset could not be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// An argument has a value that cannot be used.
    #[error("{field} {value}: {why}")]
    Config {
        /// The argument.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        why: String,
    },
    /// An existing dataset differs from what was asked for.
    #[error("{path}: {field} differs: the dataset has {folder}, asked for {run}")]
    Mismatch {
        /// The dataset's `dataset.json`.
        path: String,
        /// The first field that differs.
        field: &'static str,
        /// The dataset's value.
        folder: String,
        /// The asked-for value.
        run: String,
    },
    /// A folder that is not a frames dataset (or a `dataset.json` this build cannot read).
    #[error("{path}: not a promptnav frames dataset: {why}")]
    NotDataset {
        /// The folder or file.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// A house holds an object whose category is not in the label set.
    #[error(
        "house {house}: object {object} has category '{category}', which is not in the label \
         set (use the asset library the houses were generated with)"
    )]
    Category {
        /// House id.
        house: String,
        /// Object id.
        object: String,
        /// Its category.
        category: String,
    },
    /// A house without a reachable lattice point to pose the robot at.
    #[error("house {house}: no reachable lattice point to place the robot at")]
    NoPoses {
        /// House id.
        house: String,
    },
    /// A shard folder or file that is incomplete or malformed.
    #[error("{path}: {why}")]
    Damaged {
        /// The file or folder.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// A house could not be loaded or compiled.
    #[error(transparent)]
    House(#[from] BankError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// An oracle rollout failed.
    #[error("house {house}: oracle rollout failed: {error}")]
    Env {
        /// House id.
        house: String,
        /// The env's error.
        error: EnvError,
    },
    /// A file could not be written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

impl DatasetError {
    /// Whether the error is the input's fault (bad arguments, files or folders: exit code 2)
    /// rather than a failure while working.
    pub fn is_input(&self) -> bool {
        match self {
            DatasetError::Config { .. }
            | DatasetError::Mismatch { .. }
            | DatasetError::NotDataset { .. }
            | DatasetError::Category { .. }
            | DatasetError::NoPoses { .. }
            | DatasetError::Damaged { .. } => true,
            DatasetError::House(e) => matches!(e, BankError::Spec(_)),
            DatasetError::Render(_) | DatasetError::Env { .. } | DatasetError::Io(_) => false,
        }
    }
}
