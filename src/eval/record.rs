//! Per-episode evaluation records and their JSONL files.
//!
//! One [`EpisodeRecord`] per (policy, configuration, episode) is appended to `records.jsonl` as
//! one line. [`RecordWriter::append`] writes the whole line (newline included) with a single
//! `write_all` on a file opened with `O_APPEND`, then flushes and `fsync`s it, so a crash leaves
//! at most one torn line at the very end. Readers ([`read_records`]) detect such a tail (the file
//! does not end in a newline), skip it and report it as a [`TornTail`] instead of failing the
//! whole file; [`RecordWriter::open`] cuts it off before appending again. An interrupted run
//! resumes by skipping [`completed_keys`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::task::nav::{FailureMode, Outcome};
use crate::task::{Action, TaskKind, Weights};

/// Current version of the record format (the `schema_version` field).
pub const RECORD_SCHEMA_VERSION: u32 = 1;

/// The identity of a record: (policy, configuration name, episode id).
pub type RecordKey = (String, String, String);

/// The outcome of one evaluation episode.
///
/// Task-specific metrics are `Option`s: ObjectNav records carry `spl`, `spl_geodesic` and
/// `distance_to_goal`; FleeNav records carry `plopl` and `distance_to_furthest`; the other
/// task's fields are `None` (absent or `null` in JSON). [`EpisodeRecord::validate`] enforces
/// this and the rest of the contract.
///
/// The ObjectNav failure flags (`goal_seen`, `goal_reached`, `stopped_wrong`, `timed_out`, the
/// env's [`Outcome`]) come all four or not at all: records written before the flags existed
/// lack them and still read, they simply have no failure breakdown ([`EpisodeRecord::outcome`]
/// is `None`; the tables show `–` in the oracle-stop and breakdown cells of a row with such a
/// record). FleeNav records never have them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Format version, [`RECORD_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Name of the evaluated policy (one checkpoint).
    pub policy: String,
    /// Name of the weight configuration (`uniform`, `TE x10`, ...).
    pub config: String,
    /// The normalised weights fed to the policy, in the task's objective order.
    pub weights: Vec<f64>,
    /// The task.
    pub task: TaskKind,
    /// The episode list the episode comes from: a built-in split with its version (`val@1`,
    /// [`crate::task::splits::label`]) or a custom file by its hash (`custom:…`,
    /// [`crate::task::splits::custom_label`]). Empty (absent in JSON) on records written before
    /// splits had versions.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub split: String,
    /// Episode id from the fixed evaluation episode list.
    pub episode_id: String,
    /// House id (spec file stem) the episode was played in.
    pub house: String,
    /// Seed of the episode (policy sampling and anything else random in the rollout).
    pub seed: u64,
    /// ObjectNav: 0 or 1. FleeNav: normalised success `e_T / F` (0 on timeout).
    pub success: f64,
    /// ObjectNav: SPL on the Euclidean shortest distance (the released config).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spl: Option<f64>,
    /// ObjectNav: SPL on the geodesic shortest path (secondary metric, `docs/metrics.md#spl`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spl_geodesic: Option<f64>,
    /// ObjectNav: distance to the nearest goal at the end, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_to_goal: Option<f64>,
    /// FleeNav: `min(ℓ, F) / F`, not multiplied by success.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plopl: Option<f64>,
    /// FleeNav: distance from the final position to the furthest point, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_to_furthest: Option<f64>,
    /// ObjectNav: a goal instance had at least one segmentation pixel in some state (any
    /// distance, the start included). Absent on records written before the flag existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_seen: Option<bool>,
    /// ObjectNav: in some state the success condition held, so End there would have
    /// succeeded (the "oracle-stop" success).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_reached: Option<bool>,
    /// ObjectNav: End was called where it did not succeed (End away from the goal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped_wrong: Option<bool>,
    /// ObjectNav: the episode was cut without End (the step limit or a simulator warning).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timed_out: Option<bool>,
    /// Why the agent ended the episode on its own (an expert that found no way on), if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gave_up: Option<String>,
    /// Steps taken, End included.
    pub episode_length: u32,
    /// Travelled x–y distance in metres, every move counted (`docs/decisions.md#path-length`).
    pub path_length: f64,
    /// Steps in which the robot touched a non-floor geom.
    pub collisions: u32,
    /// MoveAhead actions that did not move the robot.
    pub failed_moves: u32,
    /// Unweighted per-episode sums of every objective's sub-reward, keyed by
    /// [`crate::task::Objective::name`]; exactly the task's objectives.
    pub sub_rewards: BTreeMap<String, f64>,
    /// Sum of the scalarised per-step rewards (success reward included).
    pub total_reward: f64,
    /// `(x_m, y_m, yaw_deg, pitch_deg)`: the start pose, then the pose after each step
    /// (`episode_length + 1` entries), or empty when trajectories are not kept.
    #[serde(default)]
    pub trajectory: Vec<[f64; 4]>,
    /// `(x_m, y_m)` of the robot at every collision.
    #[serde(default)]
    pub collision_points: Vec<[f64; 2]>,
    /// Action indices in the official order, one per step (`episode_length` entries), or empty
    /// when not kept.
    #[serde(default)]
    pub actions: Vec<u8>,
}

/// A contract violation in one record: the field and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("field `{field}`: {reason}")]
pub struct InvalidRecord {
    /// Dotted path of the field (`sub_rewards.safety`).
    pub field: String,
    /// What is wrong, with the offending value.
    pub reason: String,
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> InvalidRecord {
    InvalidRecord {
        field: field.into(),
        reason: reason.into(),
    }
}

fn finite(field: &str, v: f64) -> Result<(), InvalidRecord> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, format!("not a finite number ({v})")))
    }
}

/// Checks that an optional field of `owner`'s records is absent on another task's record.
fn only_for<T: std::fmt::Display>(
    field: &str,
    value: Option<T>,
    owner: TaskKind,
    task: TaskKind,
) -> Result<(), InvalidRecord> {
    match value {
        Some(v) if owner != task => Err(invalid(
            field,
            format!("{v} given, but only {} records have it", owner.name()),
        )),
        _ => Ok(()),
    }
}

/// Checks that an optional metric is present exactly for its own task.
fn task_metric(
    field: &str,
    value: Option<f64>,
    owner: TaskKind,
    task: TaskKind,
) -> Result<(), InvalidRecord> {
    only_for(field, value, owner, task)?;
    match value {
        Some(v) => finite(field, v),
        None if owner == task => Err(invalid(
            field,
            format!("missing (required for {})", task.name()),
        )),
        None => Ok(()),
    }
}

/// The record fields of ObjectNav failure flags (`None`: no flags, as for FleeNav), in the
/// order `[goal_seen, goal_reached, stopped_wrong, timed_out]`.
pub fn outcome_fields(outcome: Option<Outcome>) -> [Option<bool>; 4] {
    match outcome {
        Some(o) => [o.goal_seen, o.goal_reached, o.stopped_wrong, o.timed_out].map(Some),
        None => [None; 4],
    }
}

impl EpisodeRecord {
    /// The record's identity, used for resuming and for overlap checks.
    pub fn key(&self) -> RecordKey {
        (
            self.policy.clone(),
            self.config.clone(),
            self.episode_id.clone(),
        )
    }

    /// The ObjectNav failure flags, if the record has all four (`None` for FleeNav and for
    /// records written before the flags existed).
    pub fn outcome(&self) -> Option<Outcome> {
        Some(Outcome {
            goal_seen: self.goal_seen?,
            goal_reached: self.goal_reached?,
            stopped_wrong: self.stopped_wrong?,
            timed_out: self.timed_out?,
        })
    }

    /// The episode's failure category ([`FailureMode::of`]), if the record has the flags.
    pub fn failure_mode(&self) -> Option<FailureMode> {
        self.outcome()
            .map(|o| FailureMode::of(self.success == 1.0, &o))
    }

    /// The failure flags with their field names, in field order.
    fn failure_flags(&self) -> [(&'static str, Option<bool>); 4] {
        [
            ("goal_seen", self.goal_seen),
            ("goal_reached", self.goal_reached),
            ("stopped_wrong", self.stopped_wrong),
            ("timed_out", self.timed_out),
        ]
    }

    /// The failure flags' part of the contract: only on ObjectNav records, all four or none,
    /// and consistent with success and with each other.
    fn validate_outcome(&self) -> Result<(), InvalidRecord> {
        let flags = self.failure_flags();
        for (field, v) in flags {
            only_for(field, v, TaskKind::ObjectNav, self.task)?;
        }
        let Some(o) = self.outcome() else {
            let given = flags.iter().find(|f| f.1.is_some());
            let missing = flags.iter().find(|f| f.1.is_none());
            if let (Some((given, _)), Some((missing, _))) = (given, missing) {
                return Err(invalid(
                    *missing,
                    format!(
                        "missing while `{given}` is given (the four failure flags come \
                         together, or none on records written before them)"
                    ),
                ));
            }
            return Ok(());
        };
        if o.stopped_wrong && o.timed_out {
            return Err(invalid(
                "timed_out",
                "true, but `stopped_wrong` is true too (an episode ends with End or is cut, \
                 not both)",
            ));
        }
        if self.success == 1.0 {
            let want = [true, true, false, false];
            if let Some(((field, _), want)) = flags
                .iter()
                .zip(want)
                .find(|((_, v), want)| *v != Some(*want))
            {
                return Err(invalid(
                    *field,
                    format!("{} on a successful episode (success 1 needs {want})", !want),
                ));
            }
        } else if !o.stopped_wrong && !o.timed_out {
            return Err(invalid(
                "stopped_wrong",
                "false on a failed episode that did not time out (a failed End stops wrong)",
            ));
        }
        Ok(())
    }

    /// The weights as a validated [`Weights`].
    ///
    /// # Errors
    /// As [`EpisodeRecord::validate`] for the `weights` field.
    pub fn weights(&self) -> Result<Weights, InvalidRecord> {
        Weights::on_simplex(self.task, &self.weights).map_err(|e| invalid("weights", e.to_string()))
    }

    /// Checks the record contract: schema version, non-empty names, weights on the task's
    /// simplex, exactly the task's sub-rewards, the task's metrics present (and only those),
    /// finite numbers, ObjectNav success 0 or 1, valid action indices and consistent lengths.
    /// The ObjectNav failure flags may be absent (older records), but come all four or none,
    /// never on FleeNav records, `stopped_wrong` and `timed_out` not both; success means a goal
    /// seen and reached, neither stopped wrong nor timed out; a failure either stopped wrong
    /// or timed out.
    ///
    /// # Errors
    /// The first violation found, naming the field and the value.
    pub fn validate(&self) -> Result<(), InvalidRecord> {
        if self.schema_version != RECORD_SCHEMA_VERSION {
            return Err(invalid(
                "schema_version",
                format!(
                    "unsupported version {} (this build reads {RECORD_SCHEMA_VERSION})",
                    self.schema_version
                ),
            ));
        }
        for (field, v) in [
            ("policy", &self.policy),
            ("config", &self.config),
            ("episode_id", &self.episode_id),
        ] {
            if v.is_empty() {
                return Err(invalid(field, "empty"));
            }
        }
        self.weights()?;
        for o in self.task.objectives() {
            match self.sub_rewards.get(o.name()) {
                Some(&v) => finite(&format!("sub_rewards.{}", o.name()), v)?,
                None => return Err(invalid(format!("sub_rewards.{}", o.name()), "missing")),
            }
        }
        if let Some(k) = self
            .sub_rewards
            .keys()
            .find(|k| self.task.objectives().iter().all(|o| o.name() != *k))
        {
            return Err(invalid(
                format!("sub_rewards.{k}"),
                format!("not an objective of {}", self.task.name()),
            ));
        }
        finite("success", self.success)?;
        match self.task {
            TaskKind::ObjectNav if self.success != 0.0 && self.success != 1.0 => {
                return Err(invalid(
                    "success",
                    format!("{} (ObjectNav success is 0 or 1)", self.success),
                ))
            }
            TaskKind::FleeNav if self.success < 0.0 => {
                return Err(invalid("success", format!("{} is negative", self.success)))
            }
            _ => {}
        }
        let (on, flee) = (TaskKind::ObjectNav, TaskKind::FleeNav);
        task_metric("spl", self.spl, on, self.task)?;
        task_metric("spl_geodesic", self.spl_geodesic, on, self.task)?;
        task_metric("distance_to_goal", self.distance_to_goal, on, self.task)?;
        task_metric("plopl", self.plopl, flee, self.task)?;
        task_metric(
            "distance_to_furthest",
            self.distance_to_furthest,
            flee,
            self.task,
        )?;
        self.validate_outcome()?;
        finite("path_length", self.path_length)?;
        finite("total_reward", self.total_reward)?;
        let steps = self.episode_length as usize;
        if !self.trajectory.is_empty() && self.trajectory.len() != steps + 1 {
            return Err(invalid(
                "trajectory",
                format!(
                    "{} poses for {steps} steps (expected {} or none)",
                    self.trajectory.len(),
                    steps + 1
                ),
            ));
        }
        if let Some(p) = self.trajectory.iter().flatten().find(|v| !v.is_finite()) {
            return Err(invalid("trajectory", format!("not a finite number ({p})")));
        }
        if let Some(p) = self
            .collision_points
            .iter()
            .flatten()
            .find(|v| !v.is_finite())
        {
            return Err(invalid(
                "collision_points",
                format!("not a finite number ({p})"),
            ));
        }
        if !self.actions.is_empty() && self.actions.len() != steps {
            return Err(invalid(
                "actions",
                format!("{} actions for {steps} steps", self.actions.len()),
            ));
        }
        if let Some((i, a)) = self
            .actions
            .iter()
            .enumerate()
            .find(|(_, &a)| Action::from_index(a.into()).is_none())
        {
            return Err(invalid(
                format!("actions[{i}]"),
                format!("{a} is not an action index (0..{})", Action::ALL.len()),
            ));
        }
        Ok(())
    }
}

/// Why a record file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The file could not be opened, read or written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    /// A line is not a valid record.
    #[error("{}:{line}: field `{field}`: {reason}", path.display())]
    Bad {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Dotted path of the field (`.` for the line as a whole).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The same (policy, config, episode) appears twice.
    #[error("{}:{line}: duplicate record for policy '{}', config '{}', episode '{}' (first on line {first})", path.display(), key.0, key.1, key.2)]
    Duplicate {
        /// The file.
        path: PathBuf,
        /// Line of the second occurrence.
        line: usize,
        /// Line of the first occurrence.
        first: usize,
        /// The key.
        key: RecordKey,
    },
    /// The file holds records of another episode list than the one being played.
    #[error(
        "{}: its records are of episode list {} (episode '{episode}' among them), not \
         {expected}; write to a new file or folder", path.display(), split_text(found)
    )]
    OtherSplit {
        /// The file.
        path: PathBuf,
        /// The episode id of the first such record.
        episode: String,
        /// Its split label (empty: written before split versions).
        found: String,
        /// The split being played, as [`split_text`] shows it.
        expected: String,
    },
    /// A record handed to [`RecordWriter::append`] breaks the contract.
    #[error("{}: refusing to append an invalid record: {error}", path.display())]
    InvalidAppend {
        /// The file.
        path: PathBuf,
        /// The violation.
        error: InvalidRecord,
    },
}

/// A torn last line (an interrupted append) that was skipped or cut off.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TornTail {
    /// The file.
    pub path: PathBuf,
    /// 1-based line number of the torn line.
    pub line: usize,
    /// Its length in bytes.
    pub bytes: usize,
}

impl std::fmt::Display for TornTail {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "warning: {}:{}: ignoring a torn last line of {} bytes (an interrupted append); \
             that episode will be run again",
            self.path.display(),
            self.line,
            self.bytes
        )
    }
}

/// The records of one file, plus the torn tail that was skipped, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordFile {
    /// Valid records in file order.
    pub records: Vec<EpisodeRecord>,
    /// The skipped torn last line; callers should print it as a warning.
    pub torn_tail: Option<TornTail>,
}

/// Parses one JSONL line into a validated record.
fn parse_line(path: &Path, line: usize, text: &str) -> Result<EpisodeRecord, RecordError> {
    let bad = |field: String, reason: String| RecordError::Bad {
        path: path.to_path_buf(),
        line,
        field,
        reason,
    };
    let mut de = serde_json::Deserializer::from_str(text);
    let rec: EpisodeRecord = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = e.path().to_string();
        bad(field, e.into_inner().to_string())
    })?;
    de.end()
        .map_err(|e| bad(".".into(), format!("trailing characters: {e}")))?;
    rec.validate().map_err(|e| bad(e.field, e.reason))?;
    Ok(rec)
}

/// Reads a JSONL record file. Blank lines are skipped; a last line without a newline is an
/// interrupted append and is skipped too, reported in [`RecordFile::torn_tail`].
///
/// # Errors
/// The file cannot be read; any complete line is malformed or breaks the record contract
/// (the error names file, line and field); a key appears twice.
pub fn read_records(path: &Path) -> Result<RecordFile, RecordError> {
    let (lines, torn) = crate::io::read_jsonl(path)?;
    let torn_tail = torn.map(|t| TornTail {
        path: path.to_path_buf(),
        line: t.line,
        bytes: t.bytes,
    });
    let mut records = Vec::new();
    let mut numbers = Vec::new();
    for (line, text) in &lines {
        records.push(parse_line(path, *line, text)?);
        numbers.push(*line);
    }
    if let Some((first, second)) = first_duplicate(&records) {
        return Err(RecordError::Duplicate {
            path: path.to_path_buf(),
            line: numbers[second],
            first: numbers[first],
            key: records[second].key(),
        });
    }
    Ok(RecordFile { records, torn_tail })
}

/// Positions `(first, second)` of the first record whose key occurred before, if any.
pub fn first_duplicate<'a, I>(records: I) -> Option<(usize, usize)>
where
    I: IntoIterator<Item = &'a EpisodeRecord>,
{
    let mut seen: BTreeMap<RecordKey, usize> = BTreeMap::new();
    for (i, r) in records.into_iter().enumerate() {
        if let Some(&first) = seen.get(&r.key()) {
            return Some((first, i));
        }
        seen.insert(r.key(), i);
    }
    None
}

/// A split label for messages: the label, or what an empty one means.
pub fn split_text(split: &str) -> String {
    if split.is_empty() {
        "(none: written before split versions)".into()
    } else {
        format!("'{split}'")
    }
}

/// Checks that every record of `path` was played on the episode list `split`, so a resumed
/// run or a cache never mixes two versions of a split (their episode ids are the same).
///
/// # Errors
/// [`RecordError::OtherSplit`] naming the first record of another split.
pub fn check_split(path: &Path, records: &[EpisodeRecord], split: &str) -> Result<(), RecordError> {
    match records.iter().find(|r| r.split != split) {
        Some(r) => Err(RecordError::OtherSplit {
            path: path.to_path_buf(),
            episode: r.episode_id.clone(),
            found: r.split.clone(),
            expected: split_text(split),
        }),
        None => Ok(()),
    }
}

/// The keys already present in a record file of episode list `split` (empty if the file does
/// not exist), so an interrupted run can skip them. A torn last line is not counted (its
/// episode is run again).
///
/// # Errors
/// As [`read_records`]; records of another split ([`check_split`]).
pub fn completed_keys(path: &Path, split: &str) -> Result<BTreeSet<RecordKey>, RecordError> {
    if !path.exists() {
        return Ok(BTreeSet::new());
    }
    let file = read_records(path)?;
    check_split(path, &file.records, split)?;
    Ok(file.records.iter().map(EpisodeRecord::key).collect())
}

/// Appends records to a JSONL file, one atomic line each ([`crate::io::JsonlAppender`]).
#[derive(Debug)]
pub struct RecordWriter {
    out: crate::io::JsonlAppender,
}

impl RecordWriter {
    /// Opens (or creates) `path` for appending. A torn last line left by a crash is cut off
    /// first, so the next record starts on a line of its own; it is returned for a warning.
    ///
    /// # Errors
    /// The file cannot be opened, read or truncated.
    pub fn open(path: &Path) -> Result<(RecordWriter, Option<TornTail>), RecordError> {
        let (out, torn) = crate::io::JsonlAppender::open(path)?;
        let torn = torn.map(|t| TornTail {
            path: path.to_path_buf(),
            line: t.line,
            bytes: t.bytes,
        });
        Ok((RecordWriter { out }, torn))
    }

    /// Validates `record` and appends it as one line: a single `write_all` of the whole line,
    /// then flush and `fsync`.
    ///
    /// # Errors
    /// The record breaks the contract ([`EpisodeRecord::validate`]), or the write fails.
    pub fn append(&mut self, record: &EpisodeRecord) -> Result<(), RecordError> {
        record
            .validate()
            .map_err(|error| RecordError::InvalidAppend {
                path: self.out.path().to_path_buf(),
                error,
            })?;
        Ok(self.out.append(record)?)
    }
}

/// Hand-made records for the tests of this module and its siblings.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;
    use crate::task::Objective;

    /// The failure flags of a success (`success` 1) or of a timeout that never saw a goal.
    pub fn outcome_of(success: f64) -> Outcome {
        let won = success == 1.0;
        Outcome {
            goal_seen: won,
            goal_reached: won,
            stopped_wrong: false,
            timed_out: !won,
        }
    }

    /// A valid ObjectNav record with the given identity, success and sub-rewards in weight
    /// order `[TE, PE, HE, S, OE]`; SPL is `0.5 · success`, distance to goal `1.0`; failure
    /// flags [`outcome_of`] the success.
    pub fn objectnav(
        policy: &str,
        config: &str,
        episode: &str,
        success: f64,
        sub: [f64; 5],
    ) -> EpisodeRecord {
        let task = TaskKind::ObjectNav;
        let [goal_seen, goal_reached, stopped_wrong, timed_out] =
            outcome_fields(Some(outcome_of(success)));
        EpisodeRecord {
            schema_version: RECORD_SCHEMA_VERSION,
            policy: policy.into(),
            config: config.into(),
            weights: Weights::uniform(task).as_slice().to_vec(),
            task,
            split: "val@1".into(),
            episode_id: episode.into(),
            house: "house-00000".into(),
            seed: 7,
            success,
            spl: Some(0.5 * success),
            spl_geodesic: Some(0.4 * success),
            distance_to_goal: Some(1.0),
            plopl: None,
            distance_to_furthest: None,
            goal_seen,
            goal_reached,
            stopped_wrong,
            timed_out,
            gave_up: None,
            episode_length: 2,
            path_length: 0.25,
            collisions: 0,
            failed_moves: 0,
            sub_rewards: task
                .objectives()
                .iter()
                .zip(sub)
                .map(|(o, v)| (o.name().to_string(), v))
                .collect(),
            total_reward: sub.iter().sum::<f64>() / 5.0,
            trajectory: vec![
                [0.0, 0.0, 0.0, 30.0],
                [0.25, 0.0, 0.0, 30.0],
                [0.25, 0.0, 0.0, 30.0],
            ],
            collision_points: vec![],
            actions: vec![0, 3],
        }
    }

    /// A valid FleeNav record (sub-rewards in weight order `[flee, TE, HE, S]`).
    pub fn fleenav(
        policy: &str,
        config: &str,
        episode: &str,
        success: f64,
        sub: [f64; 4],
    ) -> EpisodeRecord {
        let task = TaskKind::FleeNav;
        EpisodeRecord {
            task,
            weights: Weights::uniform(task).as_slice().to_vec(),
            spl: None,
            spl_geodesic: None,
            distance_to_goal: None,
            plopl: Some(0.9),
            distance_to_furthest: Some(2.0),
            sub_rewards: task
                .objectives()
                .iter()
                .zip(sub)
                .map(|(o, v)| (o.name().to_string(), v))
                .collect(),
            ..objectnav(policy, config, episode, success, [0.0; 5])
        }
        .with_outcome(None)
    }

    impl EpisodeRecord {
        /// The same record with weights "prioritise `o` by `factor`".
        pub fn prioritized(mut self, o: Objective, factor: f64) -> Self {
            self.weights = Weights::prioritized(self.task, o, factor)
                .as_slice()
                .to_vec();
            self
        }

        /// The same record with these failure flags (`None`: a record from before them).
        pub fn with_outcome(mut self, o: Option<Outcome>) -> Self {
            [
                self.goal_seen,
                self.goal_reached,
                self.stopped_wrong,
                self.timed_out,
            ] = outcome_fields(o);
            self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::objectnav;
    use super::*;
    use std::fs::OpenOptions;
    use std::io::Write;

    fn rec(ep: &str) -> EpisodeRecord {
        objectnav("pb", "uniform", ep, 1.0, [-0.02, 1.0, 0.3, -0.5, 0.8])
    }

    #[test]
    fn append_then_read_round_trips_and_lists_completed_keys() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("records.jsonl");
        assert!(completed_keys(&p, "val@1").unwrap().is_empty());
        let (mut w, torn) = RecordWriter::open(&p).unwrap();
        assert!(torn.is_none());
        w.append(&rec("e0")).unwrap();
        w.append(&rec("e1")).unwrap();
        drop(w);
        let file = read_records(&p).unwrap();
        assert_eq!(file.records, vec![rec("e0"), rec("e1")]);
        assert!(file.torn_tail.is_none());
        let keys = completed_keys(&p, "val@1").unwrap();
        let want: BTreeSet<RecordKey> = ["e0", "e1"]
            .iter()
            .map(|e| ("pb".to_string(), "uniform".to_string(), e.to_string()))
            .collect();
        assert_eq!(keys, want);
        // reopening appends after the existing lines
        let (mut w, _) = RecordWriter::open(&p).unwrap();
        w.append(&rec("e2")).unwrap();
        assert_eq!(read_records(&p).unwrap().records.len(), 3);
    }

    #[test]
    fn records_name_their_split_and_old_ones_without_it_still_load() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("records.jsonl");
        let (mut w, _) = RecordWriter::open(&p).unwrap();
        w.append(&rec("e0")).unwrap();
        drop(w);
        assert!(std::fs::read_to_string(&p)
            .unwrap()
            .contains(r#""split":"val@1""#));
        // resuming on another version of the split is refused, naming both
        let e = completed_keys(&p, "val@2").unwrap_err();
        assert!(matches!(e, RecordError::OtherSplit { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("'val@1'") && text.contains("'val@2'"),
            "{text}"
        );
        // a record written before split versions: no field, an empty split
        let mut old = serde_json::to_value(rec("e1")).unwrap();
        old.as_object_mut().unwrap().remove("split");
        let q = dir.path().join("old.jsonl");
        std::fs::write(&q, format!("{old}\n")).unwrap();
        let file = read_records(&q).unwrap();
        assert_eq!(file.records[0].split, "");
        assert_eq!(
            serde_json::to_value(&file.records[0]).unwrap(),
            old,
            "an old record writes back as it was"
        );
        let e = completed_keys(&q, "val@1").unwrap_err().to_string();
        assert!(e.contains("written before split versions"), "{e}");
    }

    #[test]
    fn torn_last_line_is_ignored_with_a_warning_and_cut_before_appending() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("records.jsonl");
        let (mut w, _) = RecordWriter::open(&p).unwrap();
        w.append(&rec("e0")).unwrap();
        w.append(&rec("e1")).unwrap();
        drop(w);
        // simulate a crash in the middle of the third append
        let full = serde_json::to_string(&rec("e2")).unwrap();
        let mut f = OpenOptions::new().append(true).open(&p).unwrap();
        f.write_all(&full.as_bytes()[..full.len() / 2]).unwrap();
        drop(f);
        let file = read_records(&p).unwrap();
        assert_eq!(file.records.len(), 2);
        let torn = file.torn_tail.unwrap();
        assert_eq!(torn.line, 3);
        assert_eq!(torn.bytes, full.len() / 2);
        assert!(torn.to_string().contains("records.jsonl:3"), "{torn}");
        let keys = completed_keys(&p, "val@1").unwrap();
        assert_eq!(keys.len(), 2, "the torn episode must be run again");
        // resuming cuts the fragment off, so the new line stands alone
        let (mut w, torn) = RecordWriter::open(&p).unwrap();
        assert_eq!(torn.map(|t| t.line), Some(3));
        w.append(&rec("e2")).unwrap();
        let file = read_records(&p).unwrap();
        assert!(file.torn_tail.is_none());
        assert_eq!(file.records, vec![rec("e0"), rec("e1"), rec("e2")]);
    }

    #[test]
    fn a_torn_first_and_only_line_is_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("records.jsonl");
        std::fs::write(&p, "{\"schema_version\": 1, \"pol").unwrap();
        let file = read_records(&p).unwrap();
        assert!(file.records.is_empty());
        assert_eq!(file.torn_tail.map(|t| t.line), Some(1));
    }

    #[test]
    fn bad_lines_name_file_line_and_field() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.jsonl");
        let good = serde_json::to_string(&rec("e0")).unwrap();
        // wrong type in a nested field
        let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
        v["sub_rewards"]["safety"] = serde_json::json!("high");
        std::fs::write(&p, format!("{good}\n\n{v}\n")).unwrap();
        let e = read_records(&p).unwrap_err().to_string();
        assert!(e.contains("r.jsonl:3"), "{e}");
        assert!(e.contains("sub_rewards.safety"), "{e}");
        // a missing field
        let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
        v.as_object_mut().unwrap().remove("episode_length");
        std::fs::write(&p, format!("{v}\n")).unwrap();
        let e = read_records(&p).unwrap_err().to_string();
        assert!(
            e.contains("r.jsonl:1") && e.contains("episode_length"),
            "{e}"
        );
        // a contract violation: a FleeNav metric on an ObjectNav record
        let mut r = rec("e0");
        r.plopl = Some(0.5);
        std::fs::write(&p, format!("{}\n", serde_json::to_string(&r).unwrap())).unwrap();
        let e = read_records(&p).unwrap_err().to_string();
        assert!(e.contains("`plopl`") && e.contains("0.5"), "{e}");
        // an unknown sub-reward name
        let mut r = rec("e0");
        r.sub_rewards.insert("flee".into(), 1.0);
        std::fs::write(&p, format!("{}\n", serde_json::to_string(&r).unwrap())).unwrap();
        let e = read_records(&p).unwrap_err().to_string();
        assert!(e.contains("sub_rewards.flee"), "{e}");
        // a duplicate key
        std::fs::write(&p, format!("{good}\n{good}\n")).unwrap();
        let e = read_records(&p).unwrap_err();
        assert!(
            matches!(
                e,
                RecordError::Duplicate {
                    line: 2,
                    first: 1,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn validate_rejects_broken_records_and_append_refuses_them() {
        type Breaker = fn(&mut EpisodeRecord);
        let cases: Vec<(Breaker, &str)> = vec![
            (|r| r.schema_version = 9, "schema_version"),
            (|r| r.weights = vec![0.5; 5], "weights"),
            (|r| r.weights = vec![0.25; 4], "weights"),
            (|r| r.success = 0.5, "success"),
            (|r| r.spl = None, "spl"),
            (|r| r.path_length = f64::NAN, "path_length"),
            (
                |r| {
                    r.sub_rewards.remove("safety");
                },
                "sub_rewards.safety",
            ),
            (|r| r.actions = vec![0, 9], "actions[1]"),
            (|r| r.actions = vec![0], "actions"),
            (|r| r.trajectory.truncate(1), "trajectory"),
            (|r| r.episode_id.clear(), "episode_id"),
            // the failure flags come all four or none
            (|r| r.goal_seen = None, "goal_seen"),
            (|r| r.timed_out = None, "timed_out"),
            // a success saw and reached a goal, and ended with End
            (|r| r.goal_seen = Some(false), "goal_seen"),
            (|r| r.goal_reached = Some(false), "goal_reached"),
            (|r| r.stopped_wrong = Some(true), "stopped_wrong"),
            (|r| r.timed_out = Some(true), "timed_out"),
            // a failure stopped wrong or timed out, not both and not neither
            (
                |r| {
                    r.success = 0.0;
                    r.stopped_wrong = Some(true);
                    r.timed_out = Some(true);
                },
                "timed_out",
            ),
            (|r| r.success = 0.0, "stopped_wrong"),
        ];
        let dir = tempfile::tempdir().unwrap();
        let (mut w, _) = RecordWriter::open(&dir.path().join("r.jsonl")).unwrap();
        for (break_it, field) in cases {
            let mut r = rec("e");
            break_it(&mut r);
            let e = r.validate().unwrap_err();
            assert_eq!(e.field, field, "{e}");
            assert!(matches!(
                w.append(&r),
                Err(RecordError::InvalidAppend { .. })
            ));
        }
        assert!(read_records(&dir.path().join("r.jsonl"))
            .unwrap()
            .records
            .is_empty());
    }

    #[test]
    fn failure_flags_are_objectnav_only_and_follow_how_the_episode_ended() {
        let o = |goal_seen, goal_reached, stopped_wrong, timed_out| Outcome {
            goal_seen,
            goal_reached,
            stopped_wrong,
            timed_out,
        };
        // every consistent failure is valid, and falls in its category
        for (outcome, mode) in [
            (o(false, false, false, true), FailureMode::NeverSaw),
            (o(true, false, false, true), FailureMode::SawNotReached),
            (o(true, true, false, true), FailureMode::ReachedNotStopped),
            (o(false, false, true, false), FailureMode::StoppedWrong),
            (o(true, true, true, false), FailureMode::StoppedWrong),
        ] {
            let r = objectnav("pb", "uniform", "e", 0.0, [0.0; 5]).with_outcome(Some(outcome));
            assert_eq!(r.validate(), Ok(()), "{outcome:?}");
            assert_eq!(r.outcome(), Some(outcome));
            assert_eq!(r.failure_mode(), Some(mode));
        }
        assert_eq!(rec("e").failure_mode(), Some(FailureMode::Success));
        // FleeNav records have no flags
        let mut f = super::fixtures::fleenav("pb", "uniform", "e", 0.5, [0.0; 4]);
        assert_eq!((f.validate(), f.outcome()), (Ok(()), None));
        f.stopped_wrong = Some(false);
        let e = f.validate().unwrap_err();
        assert_eq!(e.field, "stopped_wrong", "{e}");
        assert!(e.reason.contains("only objectnav records"), "{e}");
        // a half-given set names the first missing flag and the given one
        let mut r = rec("e");
        (r.goal_reached, r.stopped_wrong) = (None, None);
        let e = r.validate().unwrap_err();
        assert_eq!(e.field, "goal_reached", "{e}");
        assert!(e.reason.contains("`goal_seen` is given"), "{e}");
    }

    #[test]
    fn records_from_before_the_failure_flags_still_read() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.jsonl");
        let new = serde_json::to_string(&rec("e0")).unwrap();
        for key in ["goal_seen", "goal_reached", "stopped_wrong", "timed_out"] {
            assert!(new.contains(&format!("\"{key}\":")), "{new}");
        }
        let mut old: serde_json::Value = serde_json::from_str(&new).unwrap();
        for key in ["goal_seen", "goal_reached", "stopped_wrong", "timed_out"] {
            old.as_object_mut().unwrap().remove(key);
        }
        old["episode_id"] = "e1".into();
        std::fs::write(&p, format!("{new}\n{old}\n")).unwrap();
        let file = read_records(&p).unwrap();
        assert_eq!(file.records.len(), 2);
        assert_eq!(file.records[1], rec("e1").with_outcome(None));
        assert_eq!(file.records[1].outcome(), None);
        assert_eq!(file.records[1].failure_mode(), None);
        // and are written back without the flags
        let back = serde_json::to_string(&file.records[1]).unwrap();
        assert!(
            !back.contains("goal_seen") && !back.contains("timed_out"),
            "{back}"
        );
    }
}
