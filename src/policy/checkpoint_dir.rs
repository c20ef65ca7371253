//! A training run's checkpoints on disk: `<run>/checkpoints/update-<NNNNNNNNNN>/`, one
//! directory per saved update, each complete or absent. The layout lives with the policy so
//! that whatever loads a trained policy (an agent, eval) finds a run's newest checkpoint
//! without depending on the trainer that writes them.
//!
//! A checkpoint is written into `.update-<N>.tmp/` (every file through
//! [`crate::io::write_atomic`], which syncs it), and that directory is renamed to `update-<N>`
//! only when every file is there; then older checkpoints beyond the `keep` newest are deleted.
//! A run killed at any point leaves either the previous checkpoints untouched plus a stale
//! temporary directory (ignored, removed by the next save) or the new checkpoint complete.
//! [`CheckpointDir::latest`] is the highest-numbered complete directory.
//!
//! Contents: the policy files (`model.ot`, `network.json`, `meta.json`, see
//! [`super::checkpoint`]) plus the trainer's own: `trainer.json` (counters, RNG states, per-env
//! episode state) and `trainer.ot` (Adam's moments and steps, the GRU state).

use crate::io::IoError;
use std::path::{Path, PathBuf};

/// The folder of a run directory that holds its checkpoints.
pub const CHECKPOINTS: &str = "checkpoints";

/// Prefix of complete checkpoint directories.
const PREFIX: &str = "update-";

/// The checkpoints of one run.
#[derive(Debug, Clone)]
pub struct CheckpointDir {
    root: PathBuf,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> IoError + '_ {
    move |error| IoError {
        path: path.to_path_buf(),
        error,
    }
}

impl CheckpointDir {
    /// The checkpoints under `root` (created on the first save).
    pub fn new(root: impl Into<PathBuf>) -> CheckpointDir {
        CheckpointDir { root: root.into() }
    }

    /// The checkpoints of the training run in `run` (its [`CHECKPOINTS`] folder).
    pub fn of_run(run: &Path) -> CheckpointDir {
        CheckpointDir::new(run.join(CHECKPOINTS))
    }

    /// The directory holding the checkpoints.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Every complete checkpoint as `(update, path)`, oldest first.
    ///
    /// # Errors
    /// The directory exists but cannot be listed.
    pub fn list(&self) -> Result<Vec<(u64, PathBuf)>, IoError> {
        let entries = match std::fs::read_dir(&self.root) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => return Err(io_err(&self.root)(e)),
        };
        let mut out = Vec::new();
        for entry in entries {
            let entry = entry.map_err(io_err(&self.root))?;
            let name = entry.file_name();
            let update = name
                .to_str()
                .and_then(|n| n.strip_prefix(PREFIX))
                .and_then(|n| n.parse::<u64>().ok());
            if let (Some(u), true) = (update, entry.path().is_dir()) {
                out.push((u, entry.path()));
            }
        }
        out.sort();
        Ok(out)
    }

    /// The newest complete checkpoint, if any.
    ///
    /// # Errors
    /// As [`CheckpointDir::list`].
    pub fn latest(&self) -> Result<Option<(u64, PathBuf)>, IoError> {
        Ok(self.list()?.pop())
    }

    /// A fresh, empty temporary directory for the checkpoint of `update` (a stale one from a
    /// killed run is removed first).
    ///
    /// # Errors
    /// The directory cannot be created.
    pub fn stage(&self, update: u64) -> Result<PathBuf, IoError> {
        let tmp = self.root.join(format!(".{PREFIX}{update:010}.tmp"));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io_err(&tmp))?;
        }
        std::fs::create_dir_all(&tmp).map_err(io_err(&tmp))?;
        Ok(tmp)
    }

    /// Publishes a staged directory as the checkpoint of `update`, then deletes all but the
    /// `keep` newest checkpoints. Returns the checkpoint's path.
    ///
    /// # Errors
    /// A checkpoint of that update already exists; the rename or the deletion fails.
    pub fn commit(&self, staged: &Path, update: u64, keep: usize) -> Result<PathBuf, IoError> {
        let dest = self.root.join(format!("{PREFIX}{update:010}"));
        if dest.exists() {
            return Err(IoError {
                path: dest,
                error: std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "a checkpoint of this update already exists",
                ),
            });
        }
        std::fs::rename(staged, &dest).map_err(io_err(&dest))?;
        // make the rename durable before deleting anything older
        std::fs::File::open(&self.root)
            .and_then(|d| d.sync_all())
            .map_err(io_err(&self.root))?;
        let all = self.list()?;
        for (_, old) in all.iter().take(all.len().saturating_sub(keep.max(1))) {
            std::fs::remove_dir_all(old).map_err(io_err(old))?;
        }
        Ok(dest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::write_atomic;

    #[test]
    fn only_committed_directories_count_and_old_ones_are_pruned() {
        let dir = tempfile::tempdir().unwrap();
        let c = CheckpointDir::new(dir.path().join("checkpoints"));
        assert_eq!(c.latest().unwrap(), None);
        for u in [1u64, 2, 3] {
            let s = c.stage(u).unwrap();
            write_atomic(&s.join("x"), &u.to_le_bytes()).unwrap();
            c.commit(&s, u, 2).unwrap();
        }
        let all: Vec<u64> = c.list().unwrap().into_iter().map(|(u, _)| u).collect();
        assert_eq!(all, vec![2, 3]);
        // a kill after staging: the staged directory is ignored, then replaced
        let s = c.stage(4).unwrap();
        write_atomic(&s.join("x"), b"partial").unwrap();
        let (u, p) = c.latest().unwrap().unwrap();
        assert_eq!(u, 3);
        assert_eq!(std::fs::read(p.join("x")).unwrap(), 3u64.to_le_bytes());
        let s = c.stage(4).unwrap();
        assert!(!s.join("x").exists());
        // the same update twice is refused
        let s3 = c.stage(3).unwrap();
        assert!(c.commit(&s3, 3, 2).is_err());
    }
}
