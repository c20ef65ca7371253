//! Sharded evaluation runs: slicing the work list, and merging shard folders back into the
//! records of one run.
//!
//! A shard folder holds `records.jsonl` ([`RECORDS_FILE`]) and `shard.json` ([`SHARD_FILE`],
//! a [`ShardMeta`]). [`merge_shards`] checks that the folders are the shards `0..count` of one
//! run (same count, task, policies, configurations, episode-list hash and split version; every
//! index exactly once), that every record is of the run's split, and that no record appears
//! twice, then returns the records sorted by key, so the
//! tables built from them are byte-identical to those of an unsharded run.
//!
//! [`shard_slice`] deals items round-robin: item k goes to shard `k mod count`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::record::{
    first_duplicate, read_records, split_text, EpisodeRecord, RecordError, RecordKey, TornTail,
};
use super::tables::{aggregate, MethodMap, Table, TableError, TableOptions};
use crate::hash::fnv1a_hex;
use crate::task::TaskKind;

/// Name of a shard's record file.
pub const RECORDS_FILE: &str = "records.jsonl";
/// Name of a shard's metadata file.
pub const SHARD_FILE: &str = "shard.json";

/// What a shard is a part of.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardMeta {
    /// This shard's index, `0..count`.
    pub index: usize,
    /// Number of shards of the run.
    pub count: usize,
    /// The task.
    pub task: TaskKind,
    /// Policies evaluated by the run (all shards), in the run's order.
    pub policies: Vec<String>,
    /// Configuration names of the run (all shards), in the run's order.
    pub configs: Vec<String>,
    /// [`episodes_hash`] of the run's whole episode list.
    pub episodes_hash: String,
    /// The episode list's label (`val@1`, `custom:…`; [`EpisodeRecord::split`]); empty in the
    /// metadata of runs written before split versions.
    #[serde(default)]
    pub split: String,
    /// How actions were carried out, where not the default physics (`None`): kinematic runs
    /// never merge or resume with physics ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_mode: Option<crate::task::action::Mode>,
    /// The physics profile, where not the reference (`None`): records of the two profiles
    /// never merge or resume into each other.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<crate::mjcf::Physics>,
    /// Per policy, in `policies` order, what it plays: the FNV-1a of each checkpoint's
    /// `model.ot` (a `baseline:` set: one per configuration, comma-separated; the reference
    /// agents: empty). A folder of records played by a retrained checkpoint at the same path
    /// is then neither resumed nor merged as if it were this one. Empty in the metadata of
    /// runs written before fingerprints, which therefore differs from any run with a checkpoint.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub policy_fingerprints: Vec<String>,
}

/// The FNV-1a hash of an episode-id list (ids joined by newlines), as 16 hex digits.
pub fn episodes_hash<S: AsRef<str>>(episode_ids: &[S]) -> String {
    let joined: Vec<&str> = episode_ids.iter().map(AsRef::as_ref).collect();
    fnv1a_hex(joined.join("\n").as_bytes())
}

/// Why shards could not be sliced or merged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    /// `count` is 0 or `index` is not below it.
    #[error("shard {index} of {count} does not exist (index must be below count, count above 0)")]
    BadSlice {
        /// The index asked for.
        index: usize,
        /// The shard count.
        count: usize,
    },
    /// No shard folders given.
    #[error("no shard folders to merge")]
    NoShards,
    /// A shard's metadata file is missing or unreadable.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    /// A shard's metadata is malformed.
    #[error("{}: {reason}", path.display())]
    Meta {
        /// The metadata file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// A shard's records could not be read.
    #[error(transparent)]
    Records(#[from] RecordError),
    /// Two shards come from different runs.
    #[error("{} and {} are from different runs: {field} is {a} in one and {b} in the other", first.display(), other.display())]
    Mismatch {
        /// The metadata field that differs.
        field: &'static str,
        /// The first shard folder.
        first: PathBuf,
        /// The other shard folder.
        other: PathBuf,
        /// The first one's value.
        a: String,
        /// The other one's value.
        b: String,
    },
    /// A shard index is out of range.
    #[error("{}: shard index {index} is not below the count {count}", path.display())]
    IndexOutOfRange {
        /// The shard folder.
        path: PathBuf,
        /// Its index.
        index: usize,
        /// The count.
        count: usize,
    },
    /// Two folders claim the same shard index.
    #[error("{} and {} are both shard {index}", first.display(), other.display())]
    DuplicateShard {
        /// The index.
        index: usize,
        /// One folder.
        first: PathBuf,
        /// The other.
        other: PathBuf,
    },
    /// Some shards of the run are not among the folders.
    #[error("missing shards {missing:?} of {count}")]
    Missing {
        /// The missing indices.
        missing: Vec<usize>,
        /// The shard count.
        count: usize,
    },
    /// The same record in two shards (or twice in one).
    #[error("overlapping shards: policy '{}', config '{}', episode '{}' is in {} and in {}", key.0, key.1, key.2, first.display(), other.display())]
    Overlap {
        /// The record's key.
        key: RecordKey,
        /// Folder of the first copy.
        first: PathBuf,
        /// Folder of the second copy.
        other: PathBuf,
    },
    /// A record does not belong to the run its shard claims.
    #[error("{}: record (policy '{}', config '{}', episode '{}') {reason}", path.display(), key.0, key.1, key.2)]
    Foreign {
        /// The shard folder.
        path: PathBuf,
        /// The record's key.
        key: RecordKey,
        /// Why it does not belong.
        reason: String,
    },
    /// The merged records could not be aggregated.
    #[error(transparent)]
    Table(#[from] TableError),
}

/// The items of shard `index` of `count`: item k belongs to shard `k mod count`
/// (round-robin, so every shard gets a mix of the list), in list order. The shards partition
/// the items exactly.
///
/// # Errors
/// `count` is 0 or `index >= count`.
pub fn shard_slice<T>(items: &[T], index: usize, count: usize) -> Result<Vec<&T>, MergeError> {
    if count == 0 || index >= count {
        return Err(MergeError::BadSlice { index, count });
    }
    Ok(items.iter().skip(index).step_by(count).collect())
}

impl ShardMeta {
    /// Writes `shard.json` into `dir` (atomically).
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), MergeError> {
        let text = super::text::json_text(self);
        Ok(crate::io::write_atomic(
            &dir.join(SHARD_FILE),
            text.as_bytes(),
        )?)
    }

    /// Reads `shard.json` from `dir`.
    ///
    /// # Errors
    /// The file is missing, unreadable or malformed.
    pub fn read(dir: &Path) -> Result<ShardMeta, MergeError> {
        let path = dir.join(SHARD_FILE);
        let text = std::fs::read_to_string(&path).map_err(|error| crate::io::IoError {
            path: path.clone(),
            error,
        })?;
        serde_json::from_str(&text).map_err(|e| MergeError::Meta {
            path,
            reason: e.to_string(),
        })
    }

    /// The first field (other than the shard index) in which two shards' metadata differ, with
    /// both values: `None` when they are shards of one run.
    pub fn run_difference(&self, other: &ShardMeta) -> Option<(&'static str, String, String)> {
        fn differ<T: PartialEq + std::fmt::Debug>(
            field: &'static str,
            a: &T,
            b: &T,
        ) -> Option<(&'static str, String, String)> {
            (a != b).then(|| (field, format!("{a:?}"), format!("{b:?}")))
        }
        differ("count", &self.count, &other.count)
            .or_else(|| differ("task", &self.task, &other.task))
            .or_else(|| differ("policies", &self.policies, &other.policies))
            .or_else(|| differ("configs", &self.configs, &other.configs))
            .or_else(|| differ("episodes_hash", &self.episodes_hash, &other.episodes_hash))
            .or_else(|| differ("split", &self.split, &other.split))
            .or_else(|| differ("action_mode", &self.action_mode, &other.action_mode))
            .or_else(|| differ("physics", &self.physics, &other.physics))
            .or_else(|| {
                differ(
                    "policy_fingerprints",
                    &self.policy_fingerprints,
                    &other.policy_fingerprints,
                )
            })
    }
}

/// The records another evaluation folder holds that this run would play identically, so that
/// `eval --reuse DIR` takes them instead of playing them again (a new policy evaluated against
/// a baseline that was already evaluated): `there` must be a run of the same task, episode
/// list, split, action mode and physics as `here`; a record is taken when its policy is in
/// both runs with the same checkpoint fingerprint, its configuration's name and weights are
/// this run's (`weights_of`), its seed is the one this run plays its episode with (`seed_of`,
/// so another run seed is never mixed in), and its key is in `wanted` (this run's jobs not
/// done yet).
///
/// # Errors
/// The run-level field in which `there` differs from `here`, with both values.
pub fn reusable_records(
    here: &ShardMeta,
    there: &ShardMeta,
    records: Vec<EpisodeRecord>,
    weights_of: &dyn Fn(&str) -> Option<Vec<f64>>,
    seed_of: &dyn Fn(&str) -> u64,
    wanted: &std::collections::BTreeSet<RecordKey>,
) -> Result<Vec<EpisodeRecord>, (&'static str, String, String)> {
    fn differ<T: PartialEq + std::fmt::Debug>(
        field: &'static str,
        a: &T,
        b: &T,
    ) -> Result<(), (&'static str, String, String)> {
        match a == b {
            true => Ok(()),
            false => Err((field, format!("{a:?}"), format!("{b:?}"))),
        }
    }
    differ("task", &there.task, &here.task)?;
    differ("episodes_hash", &there.episodes_hash, &here.episodes_hash)?;
    differ("split", &there.split, &here.split)?;
    differ("action_mode", &there.action_mode, &here.action_mode)?;
    differ("physics", &there.physics, &here.physics)?;
    let fingerprints = |m: &ShardMeta| -> BTreeMap<String, String> {
        m.policies
            .iter()
            .cloned()
            .zip(m.policy_fingerprints.iter().cloned())
            .collect()
    };
    let (ours, theirs) = (fingerprints(here), fingerprints(there));
    let same_policy = |p: &str| ours.get(p).is_some_and(|f| theirs.get(p) == Some(f));
    Ok(records
        .into_iter()
        .filter(|r| {
            same_policy(&r.policy)
                && weights_of(&r.config).is_some_and(|w| w == r.weights)
                && r.seed == seed_of(&r.episode_id)
                && wanted.contains(&r.key())
        })
        .collect())
}

/// The records of a whole run, merged from its shards.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// The run's metadata (shard 0's, with `index` 0).
    pub meta: ShardMeta,
    /// All records, sorted by key.
    pub records: Vec<EpisodeRecord>,
    /// Torn last lines skipped in shard record files (print them as warnings).
    pub torn_tails: Vec<TornTail>,
}

impl Merged {
    /// The table of the merged records ([`aggregate`]).
    ///
    /// # Errors
    /// As [`aggregate`].
    pub fn table(&self, methods: &MethodMap, opts: &TableOptions) -> Result<Table, MergeError> {
        Ok(aggregate(&self.records, methods, opts)?)
    }
}

/// Merges the shard folders `dirs` (any order) into the records of one run.
///
/// # Errors
/// No folders; a missing or malformed `shard.json` or `records.jsonl`; shards of different
/// runs (a different split version included); an index out of range, claimed twice or
/// missing; a record in two shards; a record of another task, policy, configuration or split
/// than the metadata says.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<Merged, MergeError> {
    let metas = dirs
        .iter()
        .map(|d| ShardMeta::read(d))
        .collect::<Result<Vec<_>, _>>()?;
    let (first, first_dir) = match (metas.first(), dirs.first()) {
        (Some(m), Some(d)) => (m, d),
        _ => return Err(MergeError::NoShards),
    };
    let mut by_index: BTreeMap<usize, &PathBuf> = BTreeMap::new();
    for (m, dir) in metas.iter().zip(dirs) {
        if let Some((field, a, b)) = first.run_difference(m) {
            return Err(MergeError::Mismatch {
                field,
                first: first_dir.clone(),
                other: dir.clone(),
                a,
                b,
            });
        }
        if m.index >= m.count {
            return Err(MergeError::IndexOutOfRange {
                path: dir.clone(),
                index: m.index,
                count: m.count,
            });
        }
        if let Some(prev) = by_index.insert(m.index, dir) {
            return Err(MergeError::DuplicateShard {
                index: m.index,
                first: prev.clone(),
                other: dir.clone(),
            });
        }
    }
    let missing: Vec<usize> = (0..first.count)
        .filter(|i| !by_index.contains_key(i))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing {
            missing,
            count: first.count,
        });
    }
    let mut records = Vec::new();
    let mut origin = Vec::new();
    let mut torn_tails = Vec::new();
    for (index, dir) in &by_index {
        let file = read_records(&dir.join(RECORDS_FILE))?;
        torn_tails.extend(file.torn_tail);
        for r in file.records {
            let reason = if r.task != first.task {
                Some(format!(
                    "is for {}, the run is {}",
                    r.task.name(),
                    first.task.name()
                ))
            } else if !first.policies.contains(&r.policy) {
                Some("names a policy the run does not list".to_string())
            } else if !first.configs.contains(&r.config) {
                Some("names a configuration the run does not list".to_string())
            } else if r.split != first.split {
                Some(format!(
                    "is of episode list {}, the run is {}",
                    split_text(&r.split),
                    split_text(&first.split)
                ))
            } else {
                None
            };
            if let Some(reason) = reason {
                return Err(MergeError::Foreign {
                    path: (*dir).clone(),
                    key: r.key(),
                    reason,
                });
            }
            records.push(r);
            origin.push(*index);
        }
    }
    if let Some((a, b)) = first_duplicate(&records) {
        return Err(MergeError::Overlap {
            key: records[b].key(),
            first: by_index[&origin[a]].clone(),
            other: by_index[&origin[b]].clone(),
        });
    }
    records.sort_by_key(EpisodeRecord::key);
    Ok(Merged {
        meta: ShardMeta {
            index: 0,
            ..first.clone()
        },
        records,
        torn_tails,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::record::fixtures::{self, objectnav};
    use crate::eval::record::RecordWriter;
    use crate::task::nav::{FailureMode, Outcome};
    use crate::task::Objective;

    #[test]
    fn shard_slices_partition_exactly() {
        let items: Vec<usize> = (0..10).collect();
        let slices: Vec<Vec<usize>> = (0..3)
            .map(|i| {
                shard_slice(&items, i, 3)
                    .unwrap()
                    .into_iter()
                    .copied()
                    .collect()
            })
            .collect();
        assert_eq!(slices, [vec![0, 3, 6, 9], vec![1, 4, 7], vec![2, 5, 8]]);
        let mut all: Vec<usize> = slices.concat();
        all.sort_unstable();
        assert_eq!(all, items);
        // more shards than items: the extra shards are empty
        assert!(shard_slice(&items[..2], 4, 5).unwrap().is_empty());
        assert_eq!(shard_slice(&items, 0, 1).unwrap().len(), 10);
        assert!(matches!(
            shard_slice(&items, 3, 3),
            Err(MergeError::BadSlice { .. })
        ));
        assert!(matches!(
            shard_slice(&items, 0, 0),
            Err(MergeError::BadSlice { .. })
        ));
    }

    /// A run: two policies × two configurations × five episodes; the failures (odd
    /// episodes) time out after reaching the goal (episode 1) or stop wrong without reaching
    /// it (episode 3).
    fn run() -> (ShardMeta, Vec<EpisodeRecord>) {
        let episodes: Vec<String> = (0..5).map(|i| format!("ep{i}")).collect();
        let mut recs = Vec::new();
        for policy in ["pb", "embclip"] {
            for (config, factor) in [("uniform", None), ("S x10", Some(10.0))] {
                for (i, ep) in episodes.iter().enumerate() {
                    let x = i as f64;
                    let success = ((i + 1) % 2) as f64;
                    let outcome = Outcome {
                        goal_reached: i != 3,
                        stopped_wrong: i == 3,
                        timed_out: i == 1,
                        ..fixtures::outcome_of(1.0)
                    };
                    let r = objectnav(policy, config, ep, success, [-0.1 * x, 1.0, x, -x * x, 0.5])
                        .with_outcome(Some(if success == 1.0 {
                            fixtures::outcome_of(1.0)
                        } else {
                            outcome
                        }));
                    recs.push(match factor {
                        Some(f) => r.prioritized(Objective::Safety, f),
                        None => r,
                    });
                }
            }
        }
        let meta = ShardMeta {
            index: 0,
            count: 3,
            task: TaskKind::ObjectNav,
            policies: vec!["pb".into(), "embclip".into()],
            configs: vec!["uniform".into(), "S x10".into()],
            episodes_hash: episodes_hash(&episodes),
            split: "val@1".into(),
            action_mode: None,
            physics: None,
            policy_fingerprints: vec!["00000000000000aa".into(), "bb,cc".into()],
        };
        (meta, recs)
    }

    #[test]
    fn reusable_records_are_those_this_run_would_play_identically() {
        let (there, recs) = run();
        // this run evaluates a new policy beside `embclip`, whose checkpoints are the same
        let here = ShardMeta {
            count: 1,
            policies: vec!["new".into(), "embclip".into()],
            policy_fingerprints: vec!["00000000000000dd".into(), "bb,cc".into()],
            ..there.clone()
        };
        let weights = |r: &EpisodeRecord| r.weights.clone();
        let by_config: BTreeMap<String, Vec<f64>> = recs
            .iter()
            .map(|r| (r.config.clone(), weights(r)))
            .collect();
        let weights_of = |c: &str| by_config.get(c).cloned();
        let seed_of = |_: &str| 7;
        let all: std::collections::BTreeSet<RecordKey> = ["new", "embclip"]
            .iter()
            .flat_map(|p| {
                recs.iter()
                    .map(move |r| (p.to_string(), r.config.clone(), r.episode_id.clone()))
            })
            .collect();
        let taken =
            reusable_records(&here, &there, recs.clone(), &weights_of, &seed_of, &all).unwrap();
        // every record of the shared checkpoints, none of `pb` (not in this run)
        assert_eq!(taken.len(), 10);
        assert!(taken.iter().all(|r| r.policy == "embclip"));
        // a retrained checkpoint at the same name is not reused
        let retrained = ShardMeta {
            policy_fingerprints: vec!["00000000000000dd".into(), "bb,ee".into()],
            ..here.clone()
        };
        let none = reusable_records(
            &retrained,
            &there,
            recs.clone(),
            &weights_of,
            &seed_of,
            &all,
        );
        assert!(none.unwrap().is_empty());
        // nor a record played with another seed (another run seed), nor one already done
        let other_seed = |_: &str| 8;
        let none = reusable_records(&here, &there, recs.clone(), &weights_of, &other_seed, &all);
        assert!(none.unwrap().is_empty());
        let mut wanted = all.clone();
        wanted.remove(&("embclip".into(), "uniform".into(), "ep0".into()));
        let taken = reusable_records(&here, &there, recs.clone(), &weights_of, &seed_of, &wanted);
        assert_eq!(taken.unwrap().len(), 9);
        // nor a configuration of the same name with other weights
        let other_weights = |c: &str| (c == "uniform").then(|| vec![1.0, 0.0, 0.0, 0.0, 0.0]);
        let none = reusable_records(&here, &there, recs.clone(), &other_weights, &seed_of, &all);
        assert!(none.unwrap().is_empty());
        // another episode list is refused, naming the field
        let other_list = ShardMeta {
            episodes_hash: "0".into(),
            ..here.clone()
        };
        let e = reusable_records(&other_list, &there, recs, &weights_of, &seed_of, &all);
        assert_eq!(e.unwrap_err().0, "episodes_hash");
    }

    /// Writes the shards of `recs` into `root/shard-<i>` and returns the folders.
    fn write_shards(root: &Path, meta: &ShardMeta, recs: &[EpisodeRecord]) -> Vec<PathBuf> {
        (0..meta.count)
            .map(|i| {
                let dir = root.join(format!("shard-{i}"));
                std::fs::create_dir_all(&dir).unwrap();
                ShardMeta {
                    index: i,
                    ..meta.clone()
                }
                .write(&dir)
                .unwrap();
                let (mut w, _) = RecordWriter::open(&dir.join(RECORDS_FILE)).unwrap();
                for r in shard_slice(recs, i, meta.count).unwrap() {
                    w.append(r).unwrap();
                }
                dir
            })
            .collect()
    }

    #[test]
    fn merged_shards_give_the_unsharded_tables() {
        let root = tempfile::tempdir().unwrap();
        let (meta, recs) = run();
        let mut dirs = write_shards(root.path(), &meta, &recs);
        dirs.reverse();
        let merged = merge_shards(&dirs).unwrap();
        assert_eq!(merged.records.len(), recs.len());
        assert!(merged.torn_tails.is_empty());
        assert_eq!(merged.meta, meta);
        let methods: MethodMap = [("embclip", "Prioritized EmbCLIP")].into_iter().collect();
        let opts = TableOptions::default();
        let whole = aggregate(&recs, &methods, &opts).unwrap();
        let parts = merged.table(&methods, &opts).unwrap();
        // the failure breakdown is part of what must agree: every row has one, not trivial
        for row in &parts.rows {
            let f = row.failures.as_ref().expect("a failure breakdown");
            assert_eq!(
                f.share(FailureMode::StoppedWrong).map(|e| e.mean),
                Some(0.2)
            );
            assert_eq!(f.oracle_stop_success.mean, 0.8);
        }
        assert_eq!(whole, parts);
        assert_eq!(whole.to_json(), parts.to_json());
        assert_eq!(whole.to_markdown(), parts.to_markdown());
        assert_eq!(whole.to_csv(), parts.to_csv());
    }

    #[test]
    fn broken_shard_sets_are_clear_errors() {
        let root = tempfile::tempdir().unwrap();
        let (meta, recs) = run();
        let dirs = write_shards(root.path(), &meta, &recs);
        // a missing shard
        let e = merge_shards(&dirs[..2]).unwrap_err();
        assert!(
            matches!(&e, MergeError::Missing { missing, count: 3 } if missing == &[2]),
            "{e}"
        );
        // the same shard twice
        let e = merge_shards(&[dirs[0].clone(), dirs[1].clone(), dirs[0].clone()]).unwrap_err();
        assert!(
            matches!(e, MergeError::DuplicateShard { index: 0, .. }),
            "{e}"
        );
        assert!(matches!(merge_shards(&[]), Err(MergeError::NoShards)));
        // a shard of another run
        let other = root.path().join("other");
        std::fs::create_dir_all(&other).unwrap();
        let foreign = ShardMeta {
            index: 2,
            episodes_hash: episodes_hash(&["x"]),
            ..meta.clone()
        };
        foreign.write(&other).unwrap();
        std::fs::copy(dirs[2].join(RECORDS_FILE), other.join(RECORDS_FILE)).unwrap();
        let e = merge_shards(&[dirs[0].clone(), dirs[1].clone(), other.clone()]).unwrap_err();
        let text = e.to_string();
        assert!(
            matches!(
                e,
                MergeError::Mismatch {
                    field: "episodes_hash",
                    ..
                }
            ),
            "{text}"
        );
        assert!(text.contains("other") && text.contains("shard-0"), "{text}");
        // overlapping shards: shard 2 also holds a record of shard 0
        let (mut w, _) = RecordWriter::open(&dirs[2].join(RECORDS_FILE)).unwrap();
        w.append(&recs[0]).unwrap();
        let e = merge_shards(&dirs).unwrap_err();
        assert!(matches!(e, MergeError::Overlap { .. }), "{e}");
        assert!(
            e.to_string().contains("shard-0") && e.to_string().contains("shard-2"),
            "{e}"
        );
        // a record of a configuration the run does not list
        let mut stray = recs[1].clone();
        stray.config = "TE x4".into();
        stray.episode_id = "new".into();
        let (mut w, _) = RecordWriter::open(&dirs[1].join(RECORDS_FILE)).unwrap();
        w.append(&stray).unwrap();
        let solo = root.path().join("solo");
        std::fs::create_dir_all(&solo).unwrap();
        ShardMeta {
            index: 0,
            count: 1,
            ..meta.clone()
        }
        .write(&solo)
        .unwrap();
        std::fs::copy(dirs[1].join(RECORDS_FILE), solo.join(RECORDS_FILE)).unwrap();
        let e = merge_shards(std::slice::from_ref(&solo)).unwrap_err();
        assert!(
            matches!(e, MergeError::Foreign { .. }) && e.to_string().contains("TE x4"),
            "{e}"
        );
        // malformed and missing metadata name the file
        std::fs::write(solo.join(SHARD_FILE), "{\"index\": 0}").unwrap();
        let e = merge_shards(std::slice::from_ref(&solo))
            .unwrap_err()
            .to_string();
        assert!(e.contains("shard.json") && e.contains("count"), "{e}");
        let e = merge_shards(&[root.path().join("nowhere")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("nowhere") && e.contains("shard.json"), "{e}");
    }

    #[test]
    fn shards_of_another_split_version_action_mode_physics_or_checkpoint_are_refused() {
        let root = tempfile::tempdir().unwrap();
        let (meta, recs) = run();
        let dirs = write_shards(root.path(), &meta, &recs);
        // shard 2's metadata differs in one field: the merge names it and both values
        let refused = |m: ShardMeta| {
            m.write(&dirs[2]).unwrap();
            match merge_shards(&dirs).unwrap_err() {
                e @ MergeError::Mismatch { field, .. } => (field, e.to_string()),
                e => panic!("not a mismatch: {e}"),
            }
        };
        // played on val@2
        let (field, text) = refused(ShardMeta {
            index: 2,
            split: "val@2".into(),
            ..meta.clone()
        });
        assert_eq!(field, "split", "{text}");
        assert!(text.contains("val@1") && text.contains("val@2"), "{text}");
        // played in kinematic mode
        let (field, text) = refused(ShardMeta {
            index: 2,
            action_mode: Some(crate::task::action::Mode::Kinematic),
            ..meta.clone()
        });
        assert_eq!(field, "action_mode", "{text}");
        assert!(text.contains("Kinematic"), "{text}");
        // played under the fast physics
        let (field, text) = refused(ShardMeta {
            index: 2,
            physics: Some(crate::mjcf::Physics::Fast),
            ..meta.clone()
        });
        assert_eq!(field, "physics", "{text}");
        assert!(text.contains("Fast"), "{text}");
        // played by a retrained checkpoint at the same path
        let (field, text) = refused(ShardMeta {
            index: 2,
            policy_fingerprints: vec!["00000000000000dd".into(), "bb,cc".into()],
            ..meta.clone()
        });
        assert_eq!(field, "policy_fingerprints", "{text}");
        assert!(text.contains("aa") && text.contains("dd"), "{text}");
        // and a reference-physics run's metadata says nothing about the mode or the physics
        // (older files read the same)
        let physics = std::fs::read_to_string(dirs[0].join(SHARD_FILE)).unwrap();
        assert!(!physics.contains("action_mode"), "{physics}");
        assert!(!physics.contains("physics"), "{physics}");
        // its metadata agrees, but a record in it is of val@2
        ShardMeta {
            index: 2,
            ..meta.clone()
        }
        .write(&dirs[2])
        .unwrap();
        let mut other = recs[2].clone();
        other.split = "val@2".into();
        other.episode_id = "ep-new".into();
        let (mut w, _) = RecordWriter::open(&dirs[2].join(RECORDS_FILE)).unwrap();
        w.append(&other).unwrap();
        let e = merge_shards(&dirs).unwrap_err();
        assert!(
            matches!(e, MergeError::Foreign { .. }) && e.to_string().contains("'val@2'"),
            "{e}"
        );
    }

    #[test]
    fn metadata_and_records_from_before_split_versions_still_merge() {
        let root = tempfile::tempdir().unwrap();
        let (meta, mut recs) = run();
        for r in &mut recs {
            r.split.clear();
        }
        let old = ShardMeta {
            count: 1,
            split: String::new(),
            ..meta
        };
        let dirs = write_shards(root.path(), &old, &recs);
        // what an older promptnav wrote: no `split` in shard.json or in the records
        let text = std::fs::read_to_string(dirs[0].join(SHARD_FILE)).unwrap();
        let stripped = text.replace(",\n  \"split\": \"\"", "");
        assert!(!stripped.contains("split"), "{stripped}");
        std::fs::write(dirs[0].join(SHARD_FILE), stripped).unwrap();
        let lines = std::fs::read_to_string(dirs[0].join(RECORDS_FILE)).unwrap();
        assert!(!lines.contains("\"split\""));
        let merged = merge_shards(&dirs).unwrap();
        assert_eq!(merged.records.len(), recs.len());
        let table = merged
            .table(&MethodMap::new(), &TableOptions::default())
            .unwrap();
        assert_eq!(table.split, "");
        assert!(table.to_markdown().contains("Episodes: not recorded"));
    }

    #[test]
    fn episodes_hash_is_stable_and_order_sensitive() {
        assert_eq!(
            episodes_hash(&["a", "b"]),
            episodes_hash(&["a".to_string(), "b".to_string()])
        );
        assert_ne!(episodes_hash(&["a", "b"]), episodes_hash(&["b", "a"]));
        assert_ne!(episodes_hash(&["ab"]), episodes_hash(&["a", "b"]));
        assert_eq!(episodes_hash::<&str>(&[]), "cbf29ce484222325");
    }
}
