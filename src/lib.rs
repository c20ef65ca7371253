//! promptnav: a MuJoCo-backed benchmark for promptable, multi-objective embodied navigation.
//!
//! Data flows one way: `house` (procedural `HouseSpec`) → `mjcf` (MJCF text with the robot) →
//! `sim` (compiled world, actions, contacts) → `task` / `env` → `policy` / `train` / `eval` →
//! `prefs`. See ARCHITECTURE.md.
#![warn(missing_docs)]

pub mod house;
pub mod prefs;
pub mod task;
