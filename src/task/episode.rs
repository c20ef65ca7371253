//! Episodes as plain data (habitat's `NavigationEpisode`), the per-house context a task needs
//! (navigation grid, visibility index, reachability matrix), and goal geometry.

use super::terms::Reachability;
use super::TaskKind;
use crate::house::navgrid::{NavGrid, LATTICE_STEP_M};
use crate::house::visibility::VisibilityIndex;
use crate::house::{HouseSpec, Pose, TARGET_CATEGORIES};
use serde::{Deserialize, Serialize};

/// Version of the episode JSON layout.
pub const EPISODE_SCHEMA_VERSION: u32 = 1;

/// One episode: a house, a start pose and (ObjectNav) a target category with its goal
/// instances, plus the shortest-path lengths used by SPL.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Episode {
    /// Must equal [`EPISODE_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Episode id, unique within its dataset.
    pub id: String,
    /// Task.
    pub task: TaskKind,
    /// House id (`house-XXXXX`); the house file is `<houses dir>/<house>.json`.
    pub house: String,
    /// Start pose (yaw a multiple of 30°, pitch 30° down for sampled episodes).
    pub start: Pose,
    /// ObjectNav target category (one of the 16).
    pub target: Option<String>,
    /// Ids of the goal instances (all observable instances of the target category).
    pub goal_ids: Vec<String>,
    /// ObjectNav: Euclidean distance (3-D, agent point to the nearest goal AABB centre) at the
    /// start — the released code's ℓ* for SPL. FleeNav: the distance to the furthest point.
    pub shortest_path_l2: f64,
    /// Geodesic shortest path from the start to the nearest goal view point (ObjectNav) or to
    /// the furthest reachable point (FleeNav), on the navigation grid; `None` if unreachable.
    pub shortest_path_geodesic: Option<f64>,
}

impl Episode {
    /// Index of the target in the official 16-category order.
    pub fn target_index(&self) -> Option<usize> {
        let t = self.target.as_deref()?;
        TARGET_CATEGORIES.iter().position(|c| *c == t)
    }
}

/// Everything about a house that tasks reuse across episodes, built once.
#[derive(Debug, Clone)]
pub struct HouseContext {
    /// The house.
    pub spec: HouseSpec,
    /// Its navigation grid and reachable lattice.
    pub nav: NavGrid,
    /// Ray-casting index over its solids.
    pub vis: VisibilityIndex,
    /// The safety term's reachability matrix over the lattice.
    pub reach: Reachability,
}

/// Height of the agent point used for Euclidean goal distances (the camera height, as the
/// AI2-THOR agent position the official code measures from).
pub const AGENT_POINT_HEIGHT_M: f64 = 0.8698;

impl HouseContext {
    /// Builds the context of `spec`.
    pub fn new(spec: HouseSpec) -> HouseContext {
        let nav = NavGrid::build(&spec);
        let vis = VisibilityIndex::new(&spec);
        let reach = Reachability::new(nav.lattice(), LATTICE_STEP_M);
        HouseContext {
            spec,
            nav,
            vis,
            reach,
        }
    }

    /// Object indices of the given ids (unknown ids are skipped).
    pub fn object_indices(&self, ids: &[String]) -> Vec<usize> {
        ids.iter()
            .filter_map(|id| self.spec.objects.iter().position(|o| &o.id == id))
            .collect()
    }

    /// Euclidean 3-D distance from the agent point above (x, y) to the nearest AABB centre of
    /// `goals` (∞ when there are none).
    pub fn l2_to_goals(&self, x: f64, y: f64, goals: &[usize]) -> f64 {
        goals
            .iter()
            .map(|&g| {
                let c = self.spec.objects[g].aabb.center();
                let d = [c[0] - x, c[1] - y, c[2] - AGENT_POINT_HEIGHT_M];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// View points of all `goals` (reachable lattice points within 1 m that see one).
    pub fn goal_viewpoints(&self, goals: &[usize]) -> Vec<[f64; 2]> {
        goals
            .iter()
            .flat_map(|&g| self.vis.viewpoints(&self.spec, &self.nav, g))
            .collect()
    }
}

/// Why an episodes file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EpisodesFileError {
    /// The file cannot be read.
    #[error("{path}: cannot read episodes file: {error}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        error: std::io::Error,
    },
    /// A line is not a valid episode.
    #[error("{path}:{line}: {why}")]
    Line {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        why: String,
    },
}

/// Reads a JSONL episodes file (one [`Episode`] per line); errors name the file and line.
///
/// # Errors
/// Unreadable file, malformed line, unknown fields, wrong schema version, duplicate ids, or
/// an ObjectNav target outside the 16 categories.
pub fn read_episodes(path: &std::path::Path) -> Result<Vec<Episode>, EpisodesFileError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|error| EpisodesFileError::Io {
        path: p.clone(),
        error,
    })?;
    let mut out: Vec<Episode> = Vec::new();
    let mut ids = std::collections::BTreeSet::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let err = |why: String| EpisodesFileError::Line {
            path: p.clone(),
            line: i + 1,
            why,
        };
        let e: Episode = serde_json::from_str(line).map_err(|e| err(e.to_string()))?;
        if e.schema_version != EPISODE_SCHEMA_VERSION {
            return Err(err(format!(
                "schema_version = {} is not supported (this promptnav reads {EPISODE_SCHEMA_VERSION})",
                e.schema_version
            )));
        }
        if e.task == TaskKind::ObjectNav && e.target_index().is_none() {
            return Err(err(format!(
                "target = {:?} is not one of the 16 ObjectNav categories",
                e.target
            )));
        }
        if !ids.insert(e.id.clone()) {
            return Err(err(format!("duplicate episode id {}", e.id)));
        }
        out.push(e);
    }
    if out.is_empty() {
        return Err(EpisodesFileError::Line {
            path: p,
            line: 0,
            why: "no episodes in the file".into(),
        });
    }
    Ok(out)
}

/// JSONL text of episodes (one per line, deterministic).
pub fn episodes_jsonl(episodes: &[Episode]) -> String {
    let mut s = String::new();
    for e in episodes {
        s.push_str(&serde_json::to_string(e).expect("episodes serialise"));
        s.push('\n');
    }
    s
}
