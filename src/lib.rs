//! promptnav: a MuJoCo-backed benchmark for promptable, multi-objective embodied navigation.
//!
//! Data flows one way: `house` (procedural `HouseSpec`) → `mjcf` (MJCF text with the robot) →
//! `task` (objectives, rewards, episodes, actions, splits) → `sim` (compiled world carrying out
//! the actions) → `render` → `env` → `policy` → `agents` → `eval` / `dataset` → `pretrain` →
//! `train`, with `prefs` (pure preference inference) on `task` alone, and `bench`, `error` and
//! `cli` on top. ARCHITECTURE.md lists the layers; `tests/it/layering.rs` enforces them.
#![warn(missing_docs)]

#[cfg(feature = "mujoco")]
pub mod agents;
#[cfg(feature = "mujoco")]
pub mod bench;
#[cfg(feature = "mujoco")]
pub mod cli;
#[cfg(feature = "mujoco")]
pub mod dataset;
pub mod env;
pub mod error;
pub mod eval;
pub mod hash;
pub mod house;
pub mod io;
pub mod mjcf;
#[cfg(feature = "tch")]
pub mod policy;
pub mod prefs;
#[cfg(all(feature = "tch", feature = "mujoco"))]
pub mod pretrain;
pub mod render;
pub mod seeding;
#[cfg(feature = "mujoco")]
pub mod sim;
pub mod stats;
pub mod task;
#[cfg(feature = "tch")]
pub mod train;
