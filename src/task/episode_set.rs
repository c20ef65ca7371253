//! Where a run's episodes come from: an episodes file (its houses beside it unless a folder is
//! given) or a built-in split (`name` or `name@version`), generated under a root folder. The
//! command line (`--episodes`, `--houses`) and the Python package open episodes through
//! [`EpisodeSet::open`], so both accept the same inputs and refuse bad ones with the same
//! words.

use super::episode::{read_episodes, Episode, EpisodesFileError};
use super::splits::{self, SplitError};
use super::TaskKind;
use std::path::{Path, PathBuf};

/// An episode list, its label and the folder of its houses.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeSet {
    /// The label records carry (`EpisodeRecord::split`): `val@1` for a built-in split,
    /// `custom:<hash>` for a file.
    pub split: String,
    /// The episodes.
    pub episodes: Vec<Episode>,
    /// The folder of their house files.
    pub houses: PathBuf,
}

/// Why an episode list cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EpisodeSetError {
    /// A built-in split reference that cannot be generated (unknown version, stale folder,
    /// generation failed).
    #[error(transparent)]
    Split(#[from] SplitError),
    /// The episodes file cannot be read or is malformed.
    #[error(transparent)]
    File(#[from] EpisodesFileError),
    /// Neither a file nor a built-in split.
    #[error("--episodes {name}: no such file, and not a built-in split (built-in: {known})")]
    NotFound {
        /// What was given.
        name: String,
        /// The built-in split names.
        known: String,
    },
    /// An episode of the other task.
    #[error("{path}: episode {episode} is a {found} episode, --task is {task}")]
    WrongTask {
        /// The episodes file.
        path: String,
        /// The episode's id.
        episode: String,
        /// Its task.
        found: &'static str,
        /// The task asked for.
        task: &'static str,
    },
    /// An episode's house is not in the houses folder.
    #[error(
        "--episodes {episodes}: episode {episode} is in house {house}, but {dir}/{house}.json is \
         not a file (houses are read from {dir}, {from}); pass --houses with the folder the \
         episodes were sampled from"
    )]
    MissingHouse {
        /// What `--episodes` was.
        episodes: String,
        /// The episode's id.
        episode: String,
        /// Its house.
        house: String,
        /// The houses folder.
        dir: String,
        /// Where that folder came from.
        from: &'static str,
    },
}

impl EpisodeSetError {
    /// Whether a file the caller named does not exist (the Python package raises
    /// `FileNotFoundError` for these; a bare name that is no split is a `ValueError`).
    pub fn is_not_found(&self) -> bool {
        match self {
            EpisodeSetError::MissingHouse { .. } => true,
            EpisodeSetError::File(EpisodesFileError::Io { error, .. }) => {
                error.kind() == std::io::ErrorKind::NotFound
            }
            _ => false,
        }
    }
}

impl EpisodeSet {
    /// The episodes of `task` named by `episodes`: a file (houses from `houses`, else the
    /// file's own folder), or a built-in split materialised under `split_root/<name>` (houses
    /// from `houses`, else the split's own). Every house the episodes name must be in the
    /// houses folder.
    ///
    /// # Errors
    /// Bad input: a missing, unreadable or malformed file that is not a split name, episodes
    /// of another task, an unknown split version, a split folder of another version, a missing
    /// house file. A failure: generating a split.
    pub fn open(
        episodes: &Path,
        houses: Option<&Path>,
        task: TaskKind,
        split_root: &Path,
    ) -> Result<EpisodeSet, EpisodeSetError> {
        let name = episodes.to_string_lossy();
        let (set, from) = if !episodes.exists() && splits::is_reference(&name) {
            let dir = split_root.join(splits::bare_name(&name));
            let m = splits::materialise(&name, task, &dir)?;
            let from = match houses {
                Some(_) => "given by --houses",
                None => "where the split was generated",
            };
            (
                EpisodeSet {
                    split: m.split,
                    episodes: m.episodes,
                    houses: houses.map_or(m.houses, Path::to_path_buf),
                },
                from,
            )
        } else {
            if !episodes.exists() && !name.contains(['/', '.']) {
                return Err(EpisodeSetError::NotFound {
                    name: name.into_owned(),
                    known: splits::builtin()
                        .keys()
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            let eps = read_episodes(episodes)?;
            if let Some(e) = eps.iter().find(|e| e.task != task) {
                return Err(EpisodeSetError::WrongTask {
                    path: episodes.display().to_string(),
                    episode: e.id.clone(),
                    found: e.task.name(),
                    task: task.name(),
                });
            }
            // read_episodes read the file a moment ago: a failure here is a race, reported
            // like an unreadable file
            let bytes = std::fs::read(episodes).map_err(|error| EpisodesFileError::Io {
                path: episodes.display().to_string(),
                error,
            })?;
            let (dir, from) = match houses {
                Some(h) => (h.to_path_buf(), "given by --houses"),
                None => (
                    episodes
                        .parent()
                        .filter(|p| !p.as_os_str().is_empty())
                        .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
                    "the episodes file's folder, as no --houses was given",
                ),
            };
            (
                EpisodeSet {
                    split: splits::custom_label(&bytes),
                    episodes: eps,
                    houses: dir,
                },
                from,
            )
        };
        if let Some(e) = set
            .episodes
            .iter()
            .find(|e| !set.houses.join(format!("{}.json", e.house)).is_file())
        {
            return Err(EpisodeSetError::MissingHouse {
                episodes: name.into_owned(),
                episode: e.id.clone(),
                house: e.house.clone(),
                dir: set.houses.display().to_string(),
                from,
            });
        }
        Ok(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_that_is_neither_file_nor_split_lists_the_splits() {
        let dir = tempfile::tempdir().unwrap();
        let e =
            EpisodeSet::open(Path::new("vall"), None, TaskKind::ObjectNav, dir.path()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("--episodes vall: no such file"), "{msg}");
        assert!(msg.contains("val-mini"), "{msg}");
        assert!(!e.is_not_found());
        // nothing was generated for a name that is no split
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_missing_file_path_is_not_found_and_an_old_version_is_bad_input() {
        let dir = tempfile::tempdir().unwrap();
        let e = EpisodeSet::open(
            &dir.path().join("nope.jsonl"),
            None,
            TaskKind::ObjectNav,
            dir.path(),
        )
        .unwrap_err();
        assert!(matches!(e, EpisodeSetError::File(_)), "{e}");
        assert!(e.is_not_found());
        let e = EpisodeSet::open(
            Path::new("val-mini@99"),
            None,
            TaskKind::ObjectNav,
            dir.path(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("version"), "{e}");
        assert!(!e.is_not_found());
    }

    #[test]
    fn episodes_of_the_other_task_and_missing_houses_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let set =
            EpisodeSet::open(Path::new("val-mini"), None, TaskKind::ObjectNav, dir.path()).unwrap();
        assert_eq!(set.split, "val-mini@1");
        let file = set
            .houses
            .parent()
            .unwrap()
            .join("episodes-objectnav.jsonl");
        let e = EpisodeSet::open(&file, None, TaskKind::FleeNav, dir.path()).unwrap_err();
        assert!(matches!(e, EpisodeSetError::WrongTask { .. }), "{e}");
        // the file's own folder holds no houses (they are in houses/)
        let e = EpisodeSet::open(&file, None, TaskKind::ObjectNav, dir.path()).unwrap_err();
        assert!(matches!(e, EpisodeSetError::MissingHouse { .. }), "{e}");
        assert!(e.is_not_found());
        let ok =
            EpisodeSet::open(&file, Some(&set.houses), TaskKind::ObjectNav, dir.path()).unwrap();
        assert_eq!(ok.episodes, set.episodes);
        assert!(ok.split.starts_with("custom:"), "{}", ok.split);
    }
}
