//! Trajectory pictures of an evaluation (`promptnav eval --pictures N`): for the first `n`
//! episodes by id and each policy that played them, a top-down map with the path of every
//! configuration (`<episode>-<policy>-map.png`), and for the first configuration by name an
//! egocentric GIF (`<episode>-<policy>.gif`) and filmstrip (`<episode>-<policy>-film.png`) with
//! the target's and visible objects' boxes.
//!
//! [`plan`] chooses what is drawn from the records alone; [`write_pictures`] draws it, replaying
//! the recorded poses in the house (the drawing is [`crate::render::film`]'s).

use std::path::{Path, PathBuf};

use super::record::EpisodeRecord;
use crate::env::bank::{BankError, HouseBank};
use crate::io::{write_atomic, write_png, IoError};
use crate::render::camera::RenderError;
use crate::render::film::{filmstrip, gif, trajectories_map, trajectory_frames, LabelledRun};
use crate::task::episode::Episode;

/// Side of the egocentric frames in pixels.
const FRAME_PX: u32 = 160;
/// Most frames filmed along one trajectory.
const MAX_FRAMES: usize = 24;
/// Frames per filmstrip row.
const FILM_COLUMNS: usize = 6;
/// Time each GIF frame is shown, in milliseconds.
const GIF_DELAY_MS: u32 = 250;

/// The pictures of one episode: one [`PolicyRuns`] per policy that left a trajectory in it.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodePictures<'a> {
    /// The episode.
    pub episode: &'a Episode,
    /// Per policy, in name order.
    pub policies: Vec<PolicyRuns<'a>>,
}

/// One policy's runs of one episode: drawn together on one map, the first one filmed.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyRuns<'a> {
    /// The policy's name.
    pub policy: &'a str,
    /// File-name stem `<episode>-<policy>`, with `/`, space and `:` turned into `_`.
    pub stem: String,
    /// Its records with a trajectory, by configuration name (never empty).
    pub runs: Vec<&'a EpisodeRecord>,
}

/// What [`write_pictures`] draws: the first `n` of `episodes` by id (an episode with no
/// trajectory among `records` is kept, with no policy), each with the policies of `records`
/// that played it.
pub fn plan<'a>(
    records: &'a [EpisodeRecord],
    episodes: &'a [Episode],
    n: usize,
) -> Vec<EpisodePictures<'a>> {
    let mut ids: Vec<&str> = episodes.iter().map(|e| e.id.as_str()).collect();
    ids.sort_unstable();
    let mut out = Vec::new();
    for id in ids.into_iter().take(n) {
        let Some(episode) = episodes.iter().find(|e| e.id == id) else {
            continue;
        };
        let mut names: Vec<&str> = records
            .iter()
            .filter(|r| r.episode_id == id)
            .map(|r| r.policy.as_str())
            .collect();
        names.sort_unstable();
        names.dedup();
        let mut policies = Vec::new();
        for policy in names {
            let mut runs: Vec<&EpisodeRecord> = records
                .iter()
                .filter(|r| r.episode_id == id && r.policy == policy && !r.trajectory.is_empty())
                .collect();
            runs.sort_by(|a, b| a.config.cmp(&b.config));
            if runs.is_empty() {
                continue;
            }
            let stem = format!("{id}-{policy}").replace(['/', ' ', ':'], "_");
            policies.push(PolicyRuns { policy, stem, runs });
        }
        out.push(EpisodePictures { episode, policies });
    }
    out
}

/// Why trajectory pictures could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PictureError {
    /// An episode's house could not be loaded.
    #[error(transparent)]
    House(#[from] BankError),
    /// A trajectory could not be filmed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The GIF could not be encoded.
    #[error(transparent)]
    Encode(#[from] image::ImageError),
    /// A picture or the folder could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
}

/// Draws the pictures [`plan`] chooses into `out` (created unless `n` is 0), the houses taken
/// from `bank`; returns the paths written, in order.
///
/// # Errors
/// A house that cannot be loaded, a trajectory that cannot be rendered, a file that cannot be
/// written.
pub fn write_pictures(
    records: &[EpisodeRecord],
    episodes: &[Episode],
    bank: &HouseBank,
    out: &Path,
    n: usize,
) -> Result<Vec<PathBuf>, PictureError> {
    let mut written = Vec::new();
    if n == 0 {
        return Ok(written);
    }
    std::fs::create_dir_all(out).map_err(|error| IoError {
        path: out.to_path_buf(),
        error,
    })?;
    for pictures in plan(records, episodes, n) {
        let ep = pictures.episode;
        let house = bank.get(&ep.house)?;
        for p in &pictures.policies {
            let lines: Vec<LabelledRun> = p
                .runs
                .iter()
                .map(|r| {
                    (
                        r.config.clone(),
                        r.trajectory.clone(),
                        r.collision_points.clone(),
                    )
                })
                .collect();
            let targets: Vec<String> = ep.target.iter().cloned().collect();
            let map = trajectories_map(&house.ctx.spec, &lines, &targets);
            let path = out.join(format!("{}-map.png", p.stem));
            write_png(&path, map.as_raw(), map.width(), map.height())?;
            written.push(path);
            let goals = house.ctx.object_indices(&ep.goal_ids);
            let first = &p.runs[0].trajectory;
            let fr = trajectory_frames(&house.world, first, &goals, FRAME_PX, MAX_FRAMES)?;
            let strip = filmstrip(&fr, FILM_COLUMNS);
            let path = out.join(format!("{}-film.png", p.stem));
            write_png(&path, strip.as_raw(), strip.width(), strip.height())?;
            written.push(path);
            let path = out.join(format!("{}.gif", p.stem));
            write_atomic(&path, &gif(&fr, GIF_DELAY_MS)?)?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::record::fixtures::objectnav;
    use crate::house::Pose;
    use crate::mjcf::robot::Robot;
    use crate::task::episode::EPISODE_SCHEMA_VERSION;
    use crate::task::TaskKind;

    fn episode(id: &str) -> Episode {
        Episode {
            schema_version: EPISODE_SCHEMA_VERSION,
            id: id.into(),
            task: TaskKind::ObjectNav,
            house: "house-00000".into(),
            start: Pose {
                x: 0.0,
                y: 0.0,
                yaw_deg: 0.0,
                pitch_deg: 30.0,
            },
            target: Some("Television".into()),
            goal_ids: Vec::new(),
            shortest_path_l2: 1.0,
            shortest_path_geodesic: None,
        }
    }

    #[test]
    fn plan_takes_the_first_episodes_by_id_and_groups_runs_by_policy() {
        let episodes = [episode("ep-3"), episode("ep-1"), episode("ep-2")];
        let mut still = objectnav("pb", "aaa", "ep-1", 0.0, [0.0; 5]);
        still.trajectory.clear();
        let records = [
            objectnav("pb", "uniform", "ep-1", 1.0, [0.0; 5]),
            objectnav("baseline:dir/x", "TE x10", "ep-1", 1.0, [0.0; 5]),
            objectnav("pb", "TE x10", "ep-1", 0.0, [0.0; 5]),
            still,
            objectnav("pb", "uniform", "ep-3", 1.0, [0.0; 5]),
        ];
        let chosen = plan(&records, &episodes, 2);
        // ep-1 and ep-2 (ep-3 is third by id); ep-2 has no runs but is kept
        let ids: Vec<&str> = chosen.iter().map(|p| p.episode.id.as_str()).collect();
        assert_eq!(ids, ["ep-1", "ep-2"]);
        assert!(chosen[1].policies.is_empty());
        // policies by name; stems safe as file names; runs by configuration, the run without a
        // trajectory left out
        let p = &chosen[0].policies;
        let names: Vec<(&str, &str)> = p.iter().map(|r| (r.policy, r.stem.as_str())).collect();
        assert_eq!(
            names,
            [("baseline:dir/x", "ep-1-baseline_dir_x"), ("pb", "ep-1-pb")]
        );
        let configs: Vec<&str> = p[1].runs.iter().map(|r| r.config.as_str()).collect();
        assert_eq!(configs, ["TE x10", "uniform"]);
        assert!(plan(&records, &episodes, 0).is_empty());
    }

    #[test]
    fn no_pictures_asked_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("pictures");
        let bank = HouseBank::from_dir(dir.path(), Robot::builtin());
        let records = [objectnav("pb", "uniform", "ep-1", 1.0, [0.0; 5])];
        let written = write_pictures(&records, &[episode("ep-1")], &bank, &out, 0).unwrap();
        assert!(written.is_empty() && !out.exists());
        // one picture asked: the house is missing, and that is the error
        let e = write_pictures(&records, &[episode("ep-1")], &bank, &out, 1).unwrap_err();
        assert!(matches!(e, PictureError::House(_)), "{e}");
        assert!(out.is_dir());
    }
}
