//! Settings of the map-aware explorer, the expert that imitation learns from
//! (`crate::agents::ExplorerAgent` plays it; training records these settings so that a run
//! resumed with another expert is refused).

use serde::{Deserialize, Serialize};

/// The explorer's settings (TOML/JSON; unknown fields are errors).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExplorerConfig {
    /// Range (m) within which lattice points in the field of view count as seen.
    pub sight_m: f64,
    /// Radius (m) around the robot within which every lattice point counts as seen.
    pub near_m: f64,
    /// Goal pixels (of the env's frame) from which a goal counts as seen.
    pub min_goal_pixels: u32,
    /// Steps after which a frontier target that has not been reached is dropped.
    pub patience: u32,
    /// Sweeps over the house: once every point is seen without a goal, the map is cleared
    /// and the next sweep counts points as seen within half the range of the one before.
    pub sweeps: u32,
    /// A clear view before End: where End would succeed but the goal shows fewer pixels than
    /// this, keep approaching and facing it (for at most [`ExplorerConfig::clear_patience`]
    /// steps) before calling End. 0 (the default): End as soon as End succeeds.
    pub end_min_goal_pixels: u32,
    /// Steps spent seeking a clearer view before End anyway.
    pub clear_patience: u32,
    /// FleeNav: 30° turns the expert makes in place at the start, with the camera level,
    /// before it follows the path to the furthest point (0, the default: none; 12: a full
    /// turn; at most 24), so that the route it then takes leaves by a side of the room the
    /// student has seen. In issue 17's pilot F4 a full turn made the student worse
    /// (`results/pilots/issue17-fleenav.md`).
    pub flee_scan_turns: u32,
}

impl Default for ExplorerConfig {
    fn default() -> Self {
        ExplorerConfig {
            sight_m: 2.5,
            near_m: 0.5,
            min_goal_pixels: 2,
            patience: 40,
            sweeps: 2,
            end_min_goal_pixels: 0,
            clear_patience: 8,
            flee_scan_turns: 0,
        }
    }
}
