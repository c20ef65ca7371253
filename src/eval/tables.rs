//! Aggregated result tables in the layout of the supplement's Tables 1 and 2, and the
//! Table-4-style summary (`docs/metrics.md#table-statistics`).
//!
//! Rows are (method × configuration). A method is a set of policies ([`MethodMap`]): the
//! Prioritized EmbCLIP baseline is one policy per configuration, shown as one method; each row
//! must come from a single policy. Rows are ordered by method name, then uniform weights first,
//! then prioritised configurations in the table's column order (ObjectNav TE, PE, HE, OE, S;
//! FleeNav TE, HE, S) with ascending factor, then any other configuration by name.
//!
//! Every cell is the mean over the row's episodes with a 95 % percentile-bootstrap confidence
//! interval: B resamples of the episodes (with replacement, the same resample for all columns
//! of a row), seeded per row from (seed, `eval/bootstrap/<method>/<config>`), episodes taken in
//! episode-id order, so the same records always give the same numbers whatever their order
//! or sharding. Sub-rewards (per-episode sums of the unweighted terms) are also shown
//! normalised: per-column min–max over all rows' means (`docs/decisions.md#table-normalisation`;
//! a column whose rows all share one mean maps to 1), with the min and max stated under the
//! table; the best (highest) mean of every sub-reward column is marked, all of them on ties.
//!
//! ObjectNav tables also break every row down by how its episodes ended ([`Failures`]): the
//! oracle-stop success (the share of episodes in which the success condition held at some
//! state, so End there would have succeeded; a column of the main table) and the share of
//! episodes in each [`FailureMode`] (a section of its own; the shares sum to 1, and the
//! stopped-wrong share is the share that called End away from the goal), with intervals from
//! the same resamples as the row's other columns. Rows with a record written before the
//! failure flags existed have no breakdown: their cells show `–` in Markdown, stay empty in
//! CSV and are `null` in JSON.
//!
//! Every table names the episode list its records were played on (the records' `split`:
//! `val@1`, `custom:…`); records of two episode lists, or of one split's two versions, are
//! refused rather than averaged together.
//!
//! Output is Markdown, CSV and JSON, byte-identical for the same records and options.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

use super::configs::{priority_of, table_objectives};
use super::record::{first_duplicate, split_text, EpisodeRecord, InvalidRecord, RecordKey};
use super::text::{csv_line, fixed, json_text, markdown_table, write_files};
pub use crate::stats::Estimate;
use crate::stats::{bootstrap, mean};
use crate::task::nav::FailureMode;
use crate::task::{Objective, TaskKind};

/// Maps policy names to method names. Unmapped policies are methods of their own name.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MethodMap(BTreeMap<String, String>);

impl MethodMap {
    /// An empty map (every policy is its own method).
    pub fn new() -> Self {
        MethodMap::default()
    }

    /// Shows `policy` as `method`.
    pub fn insert(&mut self, policy: impl Into<String>, method: impl Into<String>) {
        self.0.insert(policy.into(), method.into());
    }

    /// The method `policy` belongs to.
    pub fn method<'a>(&'a self, policy: &'a str) -> &'a str {
        self.0.get(policy).map_or(policy, String::as_str)
    }
}

impl<P: Into<String>, M: Into<String>> FromIterator<(P, M)> for MethodMap {
    fn from_iter<I: IntoIterator<Item = (P, M)>>(iter: I) -> Self {
        MethodMap(
            iter.into_iter()
                .map(|(p, m)| (p.into(), m.into()))
                .collect(),
        )
    }
}

/// Bootstrap settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TableOptions {
    /// Number of bootstrap resamples B (default 1000).
    pub resamples: usize,
    /// Confidence level of the interval (default 0.95).
    pub confidence: f64,
    /// Run seed for the resampling streams (default 0).
    pub seed: u64,
}

impl Default for TableOptions {
    fn default() -> Self {
        TableOptions {
            resamples: 1000,
            confidence: 0.95,
            seed: 0,
        }
    }
}

/// One column of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// Success (ObjectNav 0/1, FleeNav normalised).
    Success,
    /// SPL (ObjectNav).
    Spl,
    /// SPL on geodesic distances (ObjectNav).
    SplGeodesic,
    /// Distance to goal at the end (ObjectNav).
    DistanceToGoal,
    /// PLOPL (FleeNav).
    Plopl,
    /// Distance to the furthest point at the end (FleeNav).
    DistanceToFurthest,
    /// Episode length in steps.
    EpisodeLength,
    /// Per-episode sum of one unweighted sub-reward.
    SubReward(Objective),
}

impl Column {
    /// The task's columns: metrics, then sub-rewards in the table order of
    /// [`table_objectives`], then the task's remaining objectives (FleeNav: flee).
    pub fn for_task(task: TaskKind) -> Vec<Column> {
        let mut cols = match task {
            TaskKind::ObjectNav => vec![
                Column::Success,
                Column::Spl,
                Column::SplGeodesic,
                Column::DistanceToGoal,
                Column::EpisodeLength,
            ],
            TaskKind::FleeNav => vec![
                Column::Success,
                Column::Plopl,
                Column::DistanceToFurthest,
                Column::EpisodeLength,
            ],
        };
        let shown = table_objectives(task);
        let rest = task.objectives().iter().filter(|o| !shown.contains(o));
        cols.extend(shown.iter().chain(rest).map(|&o| Column::SubReward(o)));
        cols
    }

    /// Machine name, used in CSV and JSON (`success`, `spl_geodesic`, `time_efficiency`).
    pub fn key(self) -> &'static str {
        match self {
            Column::Success => "success",
            Column::Spl => "spl",
            Column::SplGeodesic => "spl_geodesic",
            Column::DistanceToGoal => "distance_to_goal",
            Column::Plopl => "plopl",
            Column::DistanceToFurthest => "distance_to_furthest",
            Column::EpisodeLength => "episode_length",
            Column::SubReward(o) => o.name(),
        }
    }

    /// Header in the Markdown tables (the paper's wording and abbreviations).
    pub fn header(self) -> &'static str {
        match self {
            Column::Success => "Success",
            Column::Spl => "SPL",
            Column::SplGeodesic => "SPL (geodesic)",
            Column::DistanceToGoal => "Distance to Goal",
            Column::Plopl => "PLOPL",
            Column::DistanceToFurthest => "Distance to Furthest",
            Column::EpisodeLength => "Episode Length",
            Column::SubReward(o) => o.short(),
        }
    }

    /// Whether this is a sub-reward column (normalised and best-marked).
    pub fn is_sub_reward(self) -> bool {
        matches!(self, Column::SubReward(_))
    }

    /// The column's value for one record (`None` if the record lacks it).
    pub fn value(self, r: &EpisodeRecord) -> Option<f64> {
        match self {
            Column::Success => Some(r.success),
            Column::Spl => r.spl,
            Column::SplGeodesic => r.spl_geodesic,
            Column::DistanceToGoal => r.distance_to_goal,
            Column::Plopl => r.plopl,
            Column::DistanceToFurthest => r.distance_to_furthest,
            Column::EpisodeLength => Some(f64::from(r.episode_length)),
            Column::SubReward(o) => r.sub_rewards.get(o.name()).copied(),
        }
    }

    /// Decimal places in Markdown.
    fn decimals(self) -> usize {
        match self {
            Column::EpisodeLength => 2,
            _ => 3,
        }
    }
}

impl Serialize for Column {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.key())
    }
}

/// One cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cell {
    /// The column.
    pub column: Column,
    /// Raw mean and interval.
    #[serde(flatten)]
    pub raw: Estimate,
    /// Sub-reward columns: the min–max-normalised mean and interval.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normalised: Option<Estimate>,
    /// Sub-reward columns: whether this row has the column's best mean.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub best: Option<bool>,
}

/// One row: a method under one configuration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Method name.
    pub method: String,
    /// Policy the row's episodes came from.
    pub policy: String,
    /// Configuration name.
    pub config: String,
    /// Prioritised objective read off the weights, if any.
    pub prioritized: Option<Objective>,
    /// Its factor.
    pub factor: Option<f64>,
    /// The configuration's weights, in the task's objective order.
    pub weights: Vec<f64>,
    /// Number of episodes.
    pub episodes: usize,
    /// One cell per table column.
    pub cells: Vec<Cell>,
    /// ObjectNav: the failure breakdown, when every record of the row has the failure flags
    /// (`None` for FleeNav and for rows with records written before the flags existed).
    pub failures: Option<Failures>,
}

/// One failure category's share of a row's episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Share {
    /// The category.
    pub mode: FailureMode,
    /// Share of the row's episodes in it, with its interval.
    #[serde(flatten)]
    pub share: Estimate,
}

/// How an ObjectNav row's episodes ended, beyond success.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failures {
    /// Share of episodes in which the success condition held at some state (`goal_reached`):
    /// the success of the same paths with a perfect stop decision.
    pub oracle_stop_success: Estimate,
    /// Share of episodes in each category of [`FailureMode::ALL`], in that order; the means
    /// sum to 1.
    pub shares: Vec<Share>,
}

impl Failures {
    /// The per-episode values behind the breakdown: `goal_reached`, then one indicator per
    /// category of [`FailureMode::ALL`]; `None` if a record lacks the flags.
    fn values(recs: &[&EpisodeRecord]) -> Option<Vec<Vec<f64>>> {
        let flags: Vec<(bool, FailureMode)> = recs
            .iter()
            .map(|r| Some((r.outcome()?.goal_reached, r.failure_mode()?)))
            .collect::<Option<_>>()?;
        let mut values = vec![flags.iter().map(|&(g, _)| f64::from(g)).collect()];
        values.extend(
            FailureMode::ALL
                .iter()
                .map(|&m| flags.iter().map(|&(_, f)| f64::from(f == m)).collect()),
        );
        Some(values)
    }

    /// The breakdown from the estimates of [`Failures::values`], in that order.
    fn from_estimates(estimates: &[Estimate]) -> Failures {
        Failures {
            oracle_stop_success: estimates[0],
            shares: FailureMode::ALL
                .iter()
                .zip(&estimates[1..])
                .map(|(&mode, &share)| Share { mode, share })
                .collect(),
        }
    }

    /// The share of `mode`.
    pub fn share(&self, mode: FailureMode) -> Option<Estimate> {
        self.shares.iter().find(|s| s.mode == mode).map(|s| s.share)
    }
}

/// Machine name of a failure category in CSV (its JSON name).
fn mode_key(mode: FailureMode) -> &'static str {
    match mode {
        FailureMode::Success => "success",
        FailureMode::NeverSaw => "never_saw",
        FailureMode::SawNotReached => "saw_not_reached",
        FailureMode::ReachedNotStopped => "reached_not_stopped",
        FailureMode::StoppedWrong => "stopped_wrong",
    }
}

/// Header of a failure category in Markdown: its label, capitalised.
fn mode_header(mode: FailureMode) -> String {
    let mut chars = mode.label().chars();
    chars
        .next()
        .map(|c| c.to_uppercase().chain(chars).collect())
        .unwrap_or_default()
}

/// Whether the task's tables have the failure breakdown (ObjectNav).
fn has_failures(task: TaskKind) -> bool {
    task == TaskKind::ObjectNav
}

/// Markdown header of the oracle-stop success.
const ORACLE_HEADER: &str = "Oracle-stop Success";
/// Machine name (CSV, JSON) of the oracle-stop success.
const ORACLE_KEY: &str = "oracle_stop_success";

/// `mean [low, high]` with `d` decimals, `–` for none.
fn interval_text(e: Option<Estimate>, d: usize) -> String {
    e.map_or("–".into(), |e| {
        format!(
            "{} [{}, {}]",
            fixed(e.mean, d),
            fixed(e.ci_low, d),
            fixed(e.ci_high, d)
        )
    })
}

/// CSV header fields `<key>_mean`, `<key>_ci_low`, `<key>_ci_high`.
fn estimate_header(key: &str) -> [String; 3] {
    ["mean", "ci_low", "ci_high"].map(|s| format!("{key}_{s}"))
}

/// CSV fields of an estimate (shortest round-trip numbers), empty for none.
fn estimate_fields(e: Option<Estimate>) -> [String; 3] {
    e.map_or([(); 3].map(|_| String::new()), |e| {
        [e.mean, e.ci_low, e.ci_high].map(|v| v.to_string())
    })
}

impl Row {
    /// The cell of `column`, if the table has it.
    pub fn cell(&self, column: Column) -> Option<&Cell> {
        self.cells.iter().find(|c| c.column == column)
    }
}

/// The min and max used to normalise one sub-reward column.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Range {
    /// The column.
    pub column: Column,
    /// Smallest row mean.
    pub min: f64,
    /// Largest row mean.
    pub max: f64,
}

/// An aggregated table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    /// Version of the JSON layout.
    pub schema_version: u32,
    /// The task.
    pub task: TaskKind,
    /// The records' episode list ([`EpisodeRecord::split`]; empty for records written before
    /// split versions).
    pub split: String,
    /// Bootstrap settings used.
    pub bootstrap: TableOptions,
    /// Columns, in order.
    pub columns: Vec<Column>,
    /// Rows, in order.
    pub rows: Vec<Row>,
    /// Normalisation ranges of the sub-reward columns.
    pub normalisation: Vec<Range>,
}

/// Why records could not be aggregated or a table not written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TableError {
    /// No records.
    #[error("no records to aggregate")]
    Empty,
    /// Records of two episode lists (two splits, or two versions of one).
    #[error(
        "records mix episode lists: {} and {} (a table compares one version of one split)",
        split_text(first),
        split_text(other)
    )]
    MixedSplits {
        /// Split of the first record.
        first: String,
        /// Another split found.
        other: String,
    },
    /// Records of two tasks.
    #[error("records mix tasks: {first} and {other}")]
    MixedTasks {
        /// Task of the first record.
        first: &'static str,
        /// Another task found.
        other: &'static str,
    },
    /// A record breaks the record contract.
    #[error("record (policy '{}', config '{}', episode '{}'): {error}", key.0, key.1, key.2)]
    Invalid {
        /// The record's key.
        key: RecordKey,
        /// The violation.
        error: InvalidRecord,
    },
    /// The same key twice.
    #[error("duplicate record: policy '{}', config '{}', episode '{}'", key.0, key.1, key.2)]
    Duplicate {
        /// The key.
        key: RecordKey,
    },
    /// One row would mix two policies of a method.
    #[error(
        "method '{method}' has records of two policies ('{a}', '{b}') for configuration '{config}'"
    )]
    MixedPolicies {
        /// The method.
        method: String,
        /// The configuration.
        config: String,
        /// One policy.
        a: String,
        /// The other.
        b: String,
    },
    /// One row's records disagree about the configuration's weights.
    #[error("configuration '{config}' of method '{method}' has records with different weights")]
    MixedWeights {
        /// The method.
        method: String,
        /// The configuration.
        config: String,
    },
    /// Bad bootstrap settings.
    #[error("bad bootstrap options: {0}")]
    Options(String),
    /// A file could not be written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

/// Sort key of a row within its method: uniform, then prioritised in table order by factor,
/// then the rest by name.
fn row_rank(task: TaskKind, row: &Row) -> (u8, usize, f64) {
    let uniform = row
        .weights
        .iter()
        .all(|&w| (w - row.weights[0]).abs() <= 1e-12);
    match (uniform, row.prioritized, row.factor) {
        (true, _, _) => (0, 0, 0.0),
        (false, Some(o), Some(f)) => {
            let order = table_objectives(task)
                .iter()
                .chain(task.objectives())
                .position(|&t| t == o)
                .unwrap_or(usize::MAX);
            (1, order, f)
        }
        _ => (2, 0, 0.0),
    }
}

/// Aggregates records into a table.
///
/// # Errors
/// No records, records of two tasks or two episode lists, an invalid record, a duplicate key, a row mixing two
/// policies of a method or two weight vectors, or bad options.
pub fn aggregate(
    records: &[EpisodeRecord],
    methods: &MethodMap,
    opts: &TableOptions,
) -> Result<Table, TableError> {
    if opts.resamples == 0 {
        return Err(TableError::Options("resamples must be at least 1".into()));
    }
    if !(opts.confidence > 0.0 && opts.confidence < 1.0) {
        return Err(TableError::Options(format!(
            "confidence {} is not in (0, 1)",
            opts.confidence
        )));
    }
    let first = records.first().ok_or(TableError::Empty)?;
    let (task, split) = (first.task, first.split.clone());
    for r in records {
        if r.task != task {
            return Err(TableError::MixedTasks {
                first: task.name(),
                other: r.task.name(),
            });
        }
        if r.split != split {
            return Err(TableError::MixedSplits {
                first: split,
                other: r.split.clone(),
            });
        }
        r.validate().map_err(|error| TableError::Invalid {
            key: r.key(),
            error,
        })?;
    }
    if let Some((_, second)) = first_duplicate(records) {
        return Err(TableError::Duplicate {
            key: records[second].key(),
        });
    }
    // group by (method, config), episodes in id order
    let mut groups: BTreeMap<(String, String), Vec<&EpisodeRecord>> = BTreeMap::new();
    for r in records {
        let key = (methods.method(&r.policy).to_string(), r.config.clone());
        groups.entry(key).or_default().push(r);
    }
    let columns = Column::for_task(task);
    let mut rows = Vec::with_capacity(groups.len());
    for ((method, config), mut recs) in groups {
        recs.sort_by(|a, b| a.episode_id.cmp(&b.episode_id));
        let first = recs[0];
        if let Some(other) = recs.iter().find(|r| r.policy != first.policy) {
            return Err(TableError::MixedPolicies {
                method,
                config,
                a: first.policy.clone(),
                b: other.policy.clone(),
            });
        }
        let same_weights = |r: &&EpisodeRecord| {
            r.weights
                .iter()
                .zip(&first.weights)
                .all(|(a, b)| (a - b).abs() <= 1e-12)
        };
        if !recs.iter().all(same_weights) {
            return Err(TableError::MixedWeights { method, config });
        }
        let mut values: Vec<Vec<f64>> = columns
            .iter()
            .map(|&c| recs.iter().filter_map(|r| c.value(r)).collect())
            .collect();
        // the breakdown's values ride on the same resamples (the resampled episodes do not
        // depend on the number of columns, so the other cells are unchanged by them)
        let failure_values = Failures::values(&recs);
        let with_failures = failure_values.is_some();
        values.extend(failure_values.into_iter().flatten());
        let mut rng =
            crate::seeding::rng(opts.seed, &format!("eval/bootstrap/{method}/{config}"), 0);
        let mut estimates = bootstrap(&values, opts.resamples, opts.confidence, &mut rng);
        let failures =
            with_failures.then(|| Failures::from_estimates(&estimates.split_off(columns.len())));
        let priority = first
            .weights()
            .map_err(|error| TableError::Invalid {
                key: first.key(),
                error,
            })
            .map(|w| priority_of(&w))?;
        rows.push(Row {
            policy: first.policy.clone(),
            prioritized: priority.map(|p| p.0),
            factor: priority.map(|p| p.1),
            weights: first.weights.clone(),
            episodes: recs.len(),
            cells: columns
                .iter()
                .zip(estimates)
                .map(|(&column, raw)| Cell {
                    column,
                    raw,
                    normalised: None,
                    best: None,
                })
                .collect(),
            failures,
            method,
            config,
        });
    }
    rows.sort_by(|a, b| {
        let (ra, rb) = (row_rank(task, a), row_rank(task, b));
        a.method
            .cmp(&b.method)
            .then(ra.0.cmp(&rb.0))
            .then(ra.1.cmp(&rb.1))
            .then(ra.2.total_cmp(&rb.2))
            .then(a.config.cmp(&b.config))
    });
    let normalisation = normalise(&mut rows, &columns);
    Ok(Table {
        schema_version: 1,
        task,
        split,
        bootstrap: *opts,
        columns,
        rows,
        normalisation,
    })
}

/// Fills the normalised view and the best marks of the sub-reward columns; returns the ranges.
fn normalise(rows: &mut [Row], columns: &[Column]) -> Vec<Range> {
    let mut ranges = Vec::new();
    for (c, &column) in columns.iter().enumerate() {
        if !column.is_sub_reward() {
            continue;
        }
        let means = rows.iter().map(|r| r.cells[c].raw.mean);
        let min = means.clone().fold(f64::INFINITY, f64::min);
        let max = means.fold(f64::NEG_INFINITY, f64::max);
        let span = max - min;
        for row in rows.iter_mut() {
            let cell = &mut row.cells[c];
            cell.normalised = Some(
                cell.raw
                    .map(|v| if span > 0.0 { (v - min) / span } else { 1.0 }),
            );
            cell.best = Some(cell.raw.mean == max);
        }
        ranges.push(Range { column, min, max });
    }
    ranges
}

/// The task's name as the paper writes it.
pub(super) fn task_title(task: TaskKind) -> &'static str {
    match task {
        TaskKind::ObjectNav => "ObjectNav",
        TaskKind::FleeNav => "FleeNav",
    }
}

/// The Markdown line naming a table's episode list.
pub(super) fn split_line(split: &str) -> String {
    if split.is_empty() {
        "Episodes: not recorded (records written before split versions).\n\n".into()
    } else {
        format!("Episodes: `{split}`.\n\n")
    }
}

fn prioritized_label(row: &Row) -> String {
    match (row.prioritized, row.factor) {
        (Some(o), Some(f)) => format!("{} ×{f}", o.short()),
        _ => "–".into(),
    }
}

/// The Markdown headers of a row's identity.
const LEAD: [&str; 4] = ["Method", "Configuration", "Prioritized", "Episodes"];

/// A row's identity cells, under [`LEAD`].
fn lead_cells(row: &Row) -> Vec<String> {
    vec![
        row.method.clone(),
        row.config.clone(),
        prioritized_label(row),
        row.episodes.to_string(),
    ]
}

impl Table {
    /// The Markdown report: the raw table (mean and interval per cell), then the paper's view
    /// (metric means raw, sub-reward means normalised), each with best sub-rewards in bold, and
    /// the normalisation ranges under it; ObjectNav tables have the oracle-stop success after
    /// Success and end with the failure breakdown.
    pub fn to_markdown(&self) -> String {
        let pct = fixed(self.bootstrap.confidence * 100.0, 0);
        let failures = has_failures(self.task);
        let mut header: Vec<String> = LEAD.map(String::from).to_vec();
        header.extend(self.columns.iter().map(|c| c.header().to_string()));
        // the oracle-stop success goes right after Success (the first column)
        let oracle_at = LEAD.len() + 1;
        if failures {
            header.insert(oracle_at, ORACLE_HEADER.into());
        }
        let right: Vec<bool> = (0..header.len()).map(|i| i >= 3).collect();
        let bold = |cell: &Cell, text: String| {
            if cell.best == Some(true) {
                format!("**{text}**")
            } else {
                text
            }
        };
        let oracle = |r: &Row| r.failures.as_ref().map(|f| f.oracle_stop_success);
        let view = |cell: &dyn Fn(&Cell) -> String, oracle_text: &dyn Fn(&Row) -> String| {
            self.rows
                .iter()
                .map(|r| {
                    let mut cells = lead_cells(r);
                    cells.extend(r.cells.iter().map(|c| bold(c, cell(c))));
                    if failures {
                        cells.insert(oracle_at, oracle_text(r));
                    }
                    cells
                })
                .collect::<Vec<_>>()
        };
        let raw_rows = view(&|c| interval_text(Some(c.raw), c.column.decimals()), &|r| {
            interval_text(oracle(r), 3)
        });
        let norm_rows = view(
            &|c| {
                fixed(
                    c.normalised.map_or(c.raw.mean, |n| n.mean),
                    c.column.decimals(),
                )
            },
            &|r| oracle(r).map_or("–".into(), |e| fixed(e.mean, 3)),
        );
        let oracle_note = if failures {
            format!(
                " {ORACLE_HEADER}: the share of episodes in which the success condition held \
                 at some state (End there would have succeeded; – where the records lack the \
                 failure flags)."
            )
        } else {
            String::new()
        };
        let mut out = format!(
            "# {} evaluation\n\n{}## Raw values\n\nMean over episodes [{pct} % \
             percentile-bootstrap interval, B = {}, seed {}]. Sub-rewards ({}) are per-episode \
             sums of the unweighted terms; the best mean of each is in bold.{oracle_note}\n\n",
            task_title(self.task),
            split_line(&self.split),
            self.bootstrap.resamples,
            self.bootstrap.seed,
            self.sub_reward_headers().join(", "),
        );
        out += &markdown_table(&header, &right, &raw_rows);
        out += "\n## Normalised sub-rewards\n\nMetrics as above (means); sub-rewards min–max \
                normalised per column over all rows (1 = best row, 0 = worst; a column with \
                one value throughout is 1). Best in bold.\n\n";
        out += &markdown_table(&header, &right, &norm_rows);
        out += &format!("\nNormalisation over {} rows:\n\n", self.rows.len());
        for r in &self.normalisation {
            out += &format!(
                "- {}: min {}, max {}\n",
                r.column.header(),
                fixed(r.min, 3),
                fixed(r.max, 3)
            );
        }
        if failures {
            out += &self.failures_markdown(&pct);
        }
        out
    }

    /// The failure-breakdown section of the Markdown report.
    fn failures_markdown(&self, pct: &str) -> String {
        let mut header: Vec<String> = LEAD.map(String::from).to_vec();
        header.extend(FailureMode::ALL.iter().map(|&m| mode_header(m)));
        let right: Vec<bool> = (0..header.len()).map(|i| i >= 3).collect();
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| {
                let mut cells = lead_cells(r);
                cells.extend(
                    FailureMode::ALL
                        .iter()
                        .map(|&m| interval_text(r.failures.as_ref().and_then(|f| f.share(m)), 3)),
                );
                cells
            })
            .collect();
        format!(
            "\n## Failure breakdown\n\nShare of each row's episodes in each category [{pct} % \
             interval, from the resamples above]; the five shares sum to 1. Success: End with \
             the success condition holding. Never saw a goal / Saw, never reached / Reached, \
             did not stop: cut without End (step limit or simulator warning) with no goal pixel \
             ever in view / a goal seen but the success condition never holding / the success \
             condition holding at some state. Stopped wrong: End away from the goal. Rows \
             whose records predate the failure flags show –.\n\n"
        ) + &markdown_table(&header, &right, &rows)
    }

    fn sub_reward_headers(&self) -> Vec<&'static str> {
        self.columns
            .iter()
            .filter(|c| c.is_sub_reward())
            .map(|c| c.header())
            .collect()
    }

    /// The CSV: one line per row; for each column `<key>_mean`, `<key>_ci_low`,
    /// `<key>_ci_high`, and for sub-rewards also `<key>_norm`, `<key>_norm_ci_low`,
    /// `<key>_norm_ci_high` and `<key>_best` (`true`/`false`). ObjectNav tables then have
    /// the same three fields for `oracle_stop_success` and for each category's share
    /// `share_<category>` (`share_success`, `share_never_saw`, `share_saw_not_reached`,
    /// `share_reached_not_stopped`, `share_stopped_wrong`), empty where the records lack the
    /// failure flags. The last field is the table's `split`. Numbers in shortest round-trip
    /// form.
    pub fn to_csv(&self) -> String {
        let failures = has_failures(self.task);
        let mut header: Vec<String> = [
            "method",
            "policy",
            "config",
            "prioritized",
            "factor",
            "episodes",
        ]
        .map(String::from)
        .to_vec();
        for c in &self.columns {
            let k = c.key();
            header.extend(estimate_header(k));
            if c.is_sub_reward() {
                header.extend(
                    ["norm", "norm_ci_low", "norm_ci_high", "best"].map(|s| format!("{k}_{s}")),
                );
            }
        }
        if failures {
            header.extend(estimate_header(ORACLE_KEY));
            for &m in &FailureMode::ALL {
                header.extend(estimate_header(&format!("share_{}", mode_key(m))));
            }
        }
        header.push("split".into());
        let mut out = csv_line(&header);
        for r in &self.rows {
            let mut f = vec![
                r.method.clone(),
                r.policy.clone(),
                r.config.clone(),
                r.prioritized
                    .map_or(String::new(), |o| o.short().to_string()),
                r.factor.map_or(String::new(), |f| f.to_string()),
                r.episodes.to_string(),
            ];
            for c in &r.cells {
                f.extend(estimate_fields(Some(c.raw)));
                if let (Some(n), Some(best)) = (c.normalised, c.best) {
                    f.extend(estimate_fields(Some(n)));
                    f.push(best.to_string());
                }
            }
            if failures {
                let fl = r.failures.as_ref();
                f.extend(estimate_fields(fl.map(|x| x.oracle_stop_success)));
                for &m in &FailureMode::ALL {
                    f.extend(estimate_fields(fl.and_then(|x| x.share(m))));
                }
            }
            f.push(self.split.clone());
            out += &csv_line(&f);
        }
        out
    }

    /// The JSON form of the whole table (pretty-printed, final newline).
    pub fn to_json(&self) -> String {
        json_text(self)
    }

    /// Writes `<stem>.md`, `<stem>.csv` and `<stem>.json` into `dir` and returns their paths.
    ///
    /// # Errors
    /// A file cannot be written (the old one, if any, is kept).
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, TableError> {
        Ok(write_files(
            dir,
            stem,
            &[
                ("md", &self.to_markdown()),
                ("csv", &self.to_csv()),
                ("json", &self.to_json()),
            ],
        )?)
    }

    /// The Table-4-style summary of this table.
    pub fn summary(&self) -> Summary {
        let second = match self.task {
            TaskKind::ObjectNav => Column::Spl,
            TaskKind::FleeNav => Column::Plopl,
        };
        let mut by_method: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
        for r in &self.rows {
            by_method.entry(&r.method).or_default().push(r);
        }
        let stat = |rows: &[&Row], col: Column| {
            let v: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.cell(col).map(|c| c.raw.mean))
                .collect();
            MeanStd::of(&v)
        };
        // over the method's configurations, if every one has the breakdown
        let failure_stat = |rows: &[&Row], pick: &dyn Fn(&Failures) -> Option<Estimate>| {
            rows.iter()
                .map(|r| r.failures.as_ref().and_then(pick).map(|e| e.mean))
                .collect::<Option<Vec<f64>>>()
                .map(|v| MeanStd::of(&v))
        };
        Summary {
            schema_version: 1,
            task: self.task,
            split: self.split.clone(),
            second,
            rows: by_method
                .into_iter()
                .map(|(method, rows)| SummaryRow {
                    method: method.to_string(),
                    configs: rows.len(),
                    success: stat(&rows, Column::Success),
                    second: stat(&rows, second),
                    oracle_stop_success: failure_stat(&rows, &|f| Some(f.oracle_stop_success)),
                    stopped_wrong: failure_stat(&rows, &|f| f.share(FailureMode::StoppedWrong)),
                })
                .collect(),
        }
    }
}

/// A mean and population standard deviation over configurations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanStd {
    /// Mean of the configurations' means.
    pub mean: f64,
    /// Population standard deviation (divide by the number of configurations).
    pub std: f64,
}

impl MeanStd {
    /// The mean and population standard deviation of `values`.
    fn of(values: &[f64]) -> MeanStd {
        let m = mean(values.iter().copied());
        let var = mean(values.iter().map(|x| (x - m) * (x - m)));
        MeanStd {
            mean: m,
            std: var.sqrt(),
        }
    }
}

/// One method of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    /// Method name.
    pub method: String,
    /// Number of configurations averaged.
    pub configs: usize,
    /// Success over configurations.
    pub success: MeanStd,
    /// SPL (ObjectNav) or PLOPL (FleeNav) over configurations.
    pub second: MeanStd,
    /// ObjectNav: the oracle-stop success over configurations (`None` for FleeNav, and when
    /// a configuration's records lack the failure flags).
    pub oracle_stop_success: Option<MeanStd>,
    /// ObjectNav: the share of episodes that stopped wrong (End away from the goal) over
    /// configurations (`None` as for `oracle_stop_success`).
    pub stopped_wrong: Option<MeanStd>,
}

/// The Table-4-style summary (encoder ablation): per method, mean ± std over its
/// configurations of the per-configuration mean Success and SPL (FleeNav: PLOPL); ObjectNav
/// also the oracle-stop success and the stopped-wrong share.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Version of the JSON layout.
    pub schema_version: u32,
    /// The task.
    pub task: TaskKind,
    /// The records' episode list, as [`Table::split`].
    pub split: String,
    /// The second metric (SPL or PLOPL).
    pub second: Column,
    /// One row per method, by name.
    pub rows: Vec<SummaryRow>,
}

impl Summary {
    /// Markdown: `| Method | Configurations | Success | SPL |` with `mean ± std`; ObjectNav
    /// adds `| Oracle-stop Success | Stopped wrong |` (`–` where the records lack the failure
    /// flags).
    pub fn to_markdown(&self) -> String {
        let failures = has_failures(self.task);
        let mut header = vec![
            "Method".to_string(),
            "Configurations".to_string(),
            "Success".to_string(),
            self.second.header().to_string(),
        ];
        if failures {
            header.extend([
                ORACLE_HEADER.to_string(),
                mode_header(FailureMode::StoppedWrong),
            ]);
        }
        let pm = |m: Option<MeanStd>| {
            m.map_or("–".into(), |m| {
                format!("{} ± {}", fixed(m.mean, 3), fixed(m.std, 3))
            })
        };
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| {
                let mut cells = vec![
                    r.method.clone(),
                    r.configs.to_string(),
                    pm(Some(r.success)),
                    pm(Some(r.second)),
                ];
                if failures {
                    cells.extend([pm(r.oracle_stop_success), pm(r.stopped_wrong)]);
                }
                cells
            })
            .collect();
        let right: Vec<bool> = (0..header.len()).map(|i| i >= 1).collect();
        format!(
            "# {} summary\n\n{}Mean ± population std over configurations of the \
             per-configuration means.\n\n",
            task_title(self.task),
            split_line(&self.split)
        ) + &markdown_table(&header, &right, &rows)
    }

    /// CSV: `method,configs,success_mean,success_std,<spl|plopl>_mean,<spl|plopl>_std`;
    /// ObjectNav adds `oracle_stop_success_mean,oracle_stop_success_std,stopped_wrong_mean,
    /// stopped_wrong_std` (empty where the records lack the failure flags); then `split`.
    pub fn to_csv(&self) -> String {
        let failures = has_failures(self.task);
        let mut keys = vec!["success", self.second.key()];
        if failures {
            keys.extend([ORACLE_KEY, mode_key(FailureMode::StoppedWrong)]);
        }
        let mut header = vec!["method".to_string(), "configs".to_string()];
        header.extend(
            keys.iter()
                .flat_map(|k| [format!("{k}_mean"), format!("{k}_std")]),
        );
        header.push("split".into());
        let mut out = csv_line(&header);
        let fields = |m: Option<MeanStd>| {
            m.map_or([String::new(), String::new()], |m| {
                [m.mean.to_string(), m.std.to_string()]
            })
        };
        for r in &self.rows {
            let mut f = vec![r.method.clone(), r.configs.to_string()];
            f.extend(fields(Some(r.success)));
            f.extend(fields(Some(r.second)));
            if failures {
                f.extend(fields(r.oracle_stop_success));
                f.extend(fields(r.stopped_wrong));
            }
            f.push(self.split.clone());
            out += &csv_line(&f);
        }
        out
    }

    /// Writes `<stem>.md`, `<stem>.csv` and `<stem>.json` into `dir` and returns their paths.
    ///
    /// # Errors
    /// A file cannot be written.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, TableError> {
        Ok(write_files(
            dir,
            stem,
            &[
                ("md", &self.to_markdown()),
                ("csv", &self.to_csv()),
                ("json", &json_text(self)),
            ],
        )?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::record::fixtures::{fleenav, objectnav, outcome_of};
    use crate::task::nav::Outcome;
    use Objective::*;

    /// Success values 1, 0, 1, 1 (mean 0.75); TE −0.1, −0.2, −0.3, −0.4 (mean −0.25); PE 1.0
    /// throughout; HE 0, 1, 2, 3 (mean 1.5); S and OE −1 and 2 · TE.
    fn four(policy: &str, config: &str) -> Vec<EpisodeRecord> {
        [1.0, 0.0, 1.0, 1.0]
            .iter()
            .enumerate()
            .map(|(i, &s)| {
                let te = -0.1 * (i + 1) as f64;
                objectnav(
                    policy,
                    config,
                    &format!("ep{i}"),
                    s,
                    [te, 1.0, i as f64, -1.0, 2.0 * te],
                )
            })
            .collect()
    }

    fn cell(t: &Table, row: usize, col: Column) -> Cell {
        *t.rows[row].cell(col).unwrap()
    }

    #[test]
    fn means_are_exact_and_intervals_contain_them() {
        let t = aggregate(
            &four("pb", "uniform"),
            &MethodMap::new(),
            &TableOptions::default(),
        )
        .unwrap();
        assert_eq!(t.rows.len(), 1);
        assert_eq!(t.rows[0].episodes, 4);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(cell(&t, 0, Column::Success).raw.mean, 0.75));
        assert!(close(cell(&t, 0, Column::Spl).raw.mean, 0.375));
        assert!(close(
            cell(&t, 0, Column::SubReward(TimeEfficiency)).raw.mean,
            -0.25
        ));
        assert!(close(
            cell(&t, 0, Column::SubReward(HouseExploration)).raw.mean,
            1.5
        ));
        assert!(close(cell(&t, 0, Column::EpisodeLength).raw.mean, 2.0));
        for c in &t.rows[0].cells {
            assert!(
                c.raw.ci_low <= c.raw.mean && c.raw.mean <= c.raw.ci_high,
                "{c:?}"
            );
        }
        // success: resampled means are multiples of 1/4 in [0, 1]
        let s = cell(&t, 0, Column::Success).raw;
        assert!(s.ci_low >= 0.0 && s.ci_high <= 1.0 && s.ci_low < s.ci_high);
        // constant columns have zero-width intervals
        for col in [
            Column::SubReward(PathEfficiency),
            Column::SubReward(Safety),
            Column::EpisodeLength,
        ] {
            let e = cell(&t, 0, col).raw;
            assert_eq!((e.ci_low, e.ci_high), (e.mean, e.mean), "{col:?}");
        }
    }

    #[test]
    fn intervals_shrink_with_more_data() {
        let base = four("pb", "uniform");
        let many: Vec<EpisodeRecord> = (0..25)
            .flat_map(|k| {
                base.iter().map(move |r| EpisodeRecord {
                    episode_id: format!("{}-{k}", r.episode_id),
                    ..r.clone()
                })
            })
            .collect();
        let opts = TableOptions::default();
        let small = aggregate(&base, &MethodMap::new(), &opts).unwrap();
        let large = aggregate(&many, &MethodMap::new(), &opts).unwrap();
        for col in [Column::Success, Column::SubReward(HouseExploration)] {
            let (a, b) = (cell(&small, 0, col).raw, cell(&large, 0, col).raw);
            assert!((a.mean - b.mean).abs() < 1e-12);
            let (wa, wb) = (a.ci_high - a.ci_low, b.ci_high - b.ci_low);
            // 25× the data: the width shrinks by about 5×
            assert!(wb < wa / 3.0, "{col:?}: {wa} → {wb}");
            assert!(b.ci_low <= b.mean && b.mean <= b.ci_high);
        }
    }

    /// Three rows with known HE means 1.5, 3.5 and 0.5 (min 0.5, max 3.5).
    fn three_rows() -> Vec<EpisodeRecord> {
        let mut recs = four("pb", "uniform");
        let shift = |mut r: EpisodeRecord, config: &str, policy: &str, he: f64, o: Objective| {
            r.config = config.into();
            r.policy = policy.into();
            *r.sub_rewards.get_mut("house_exploration").unwrap() += he;
            r.prioritized(o, 10.0)
        };
        recs.extend(
            four("pb", "x")
                .into_iter()
                .map(|r| shift(r, "HE x10", "pb", 2.0, HouseExploration)),
        );
        recs.extend(
            four("b", "x")
                .into_iter()
                .map(|r| shift(r, "TE x10", "embclip-te", -1.0, TimeEfficiency)),
        );
        recs
    }

    fn methods() -> MethodMap {
        [
            ("pb", "Promptable Behaviors"),
            ("embclip-te", "Prioritized EmbCLIP"),
            ("embclip-he", "Prioritized EmbCLIP"),
        ]
        .into_iter()
        .collect()
    }

    #[test]
    fn normalised_view_and_best_marks() {
        let t = aggregate(&three_rows(), &methods(), &TableOptions::default()).unwrap();
        let order: Vec<(&str, &str)> = t
            .rows
            .iter()
            .map(|r| (r.method.as_str(), r.config.as_str()))
            .collect();
        assert_eq!(
            order,
            [
                ("Prioritized EmbCLIP", "TE x10"),
                ("Promptable Behaviors", "uniform"),
                ("Promptable Behaviors", "HE x10")
            ]
        );
        let he = Column::SubReward(HouseExploration);
        let r = t.normalisation.iter().find(|r| r.column == he).unwrap();
        assert_eq!((r.min, r.max), (0.5, 3.5));
        let norm: Vec<f64> = (0..3)
            .map(|i| cell(&t, i, he).normalised.unwrap().mean)
            .collect();
        assert_eq!(norm, [0.0, 1.0 / 3.0, 1.0]);
        let best: Vec<bool> = (0..3).map(|i| cell(&t, i, he).best.unwrap()).collect();
        assert_eq!(best, [false, false, true]);
        // the normalised interval is the same affine map of the raw one
        let c = cell(&t, 1, he);
        assert!((c.normalised.unwrap().ci_low - (c.raw.ci_low - 0.5) / 3.0).abs() < 1e-12);
        // PE is 1.0 in every row: all rows tie for best and normalise to 1
        let pe = Column::SubReward(PathEfficiency);
        for i in 0..3 {
            assert_eq!(cell(&t, i, pe).best, Some(true));
            assert_eq!(cell(&t, i, pe).normalised.unwrap().mean, 1.0);
        }
        // metrics are neither normalised nor marked
        assert_eq!(cell(&t, 0, Column::Success).best, None);
        assert_eq!(t.rows[0].prioritized, Some(TimeEfficiency));
        assert_eq!(t.rows[0].factor, Some(10.0));
        // Markdown: bold best, stated ranges, paper column order TE, PE, HE, OE, S
        let md = t.to_markdown();
        assert!(
            md.contains("**3.500 [") && md.contains("| **1.000** |"),
            "{md}"
        );
        assert!(md.contains("- HE: min 0.500, max 3.500"), "{md}");
        assert!(md.contains("| TE | PE | HE | OE | S |"), "{md}");
        let csv = t.to_csv();
        let header = csv.lines().next().unwrap();
        assert!(
            header.contains("house_exploration_norm,") && header.contains("house_exploration_best")
        );
        assert!(csv.lines().nth(3).unwrap().contains(",true"));
    }

    #[test]
    fn fleenav_tables_use_its_metrics() {
        let recs: Vec<EpisodeRecord> = (0..3)
            .map(|i| {
                fleenav(
                    "pb",
                    "uniform",
                    &format!("e{i}"),
                    0.8,
                    [3.0, -0.5, 1.0, -0.2],
                )
            })
            .collect();
        let t = aggregate(&recs, &MethodMap::new(), &TableOptions::default()).unwrap();
        let keys: Vec<&str> = t.columns.iter().map(|c| c.key()).collect();
        assert_eq!(
            keys,
            [
                "success",
                "plopl",
                "distance_to_furthest",
                "episode_length",
                "time_efficiency",
                "house_exploration",
                "safety",
                "flee"
            ]
        );
        assert!((cell(&t, 0, Column::Plopl).raw.mean - 0.9).abs() < 1e-12);
        assert_eq!(t.summary().second, Column::Plopl);
        // no failure breakdown: FleeNav records have no flags
        assert_eq!(t.rows[0].failures, None);
        let md = t.to_markdown();
        assert!(
            !md.contains("Oracle") && !md.contains("Failure breakdown"),
            "{md}"
        );
        assert!(!t.to_csv().contains("oracle") && !t.to_csv().contains("share_"));
        let s = t.summary();
        assert_eq!(s.rows[0].oracle_stop_success, None);
        assert!(!s.to_markdown().contains("Oracle"));
        assert_eq!(
            s.to_csv().lines().next().unwrap(),
            "method,configs,success_mean,success_std,plopl_mean,plopl_std,split"
        );
    }

    #[test]
    fn tables_name_their_split_and_refuse_two() {
        let o = TableOptions::default();
        let recs = four("pb", "uniform");
        let t = aggregate(&recs, &MethodMap::new(), &o).unwrap();
        assert_eq!(t.split, "val@1");
        assert!(t
            .to_markdown()
            .contains("\n\nEpisodes: `val@1`.\n\n## Raw values"));
        let csv = t.to_csv();
        assert!(csv.lines().next().unwrap().ends_with(",split"), "{csv}");
        assert!(csv.lines().skip(1).all(|l| l.ends_with(",val@1")), "{csv}");
        assert!(t.to_json().contains("\"split\": \"val@1\""));
        let s = t.summary();
        assert_eq!(s.split, "val@1");
        assert!(s.to_markdown().contains("Episodes: `val@1`."));
        assert!(s.to_csv().lines().nth(1).unwrap().ends_with(",val@1"));
        // one record of the next version of the split: refused, naming both
        let mut mixed = recs.clone();
        mixed[2].split = "val@2".into();
        let e = aggregate(&mixed, &MethodMap::new(), &o).unwrap_err();
        assert!(matches!(e, TableError::MixedSplits { .. }), "{e}");
        assert!(e.to_string().contains("'val@1'") && e.to_string().contains("'val@2'"));
        // nor with records from before split versions
        mixed[2].split.clear();
        let e = aggregate(&mixed, &MethodMap::new(), &o).unwrap_err();
        assert!(
            e.to_string().contains("written before split versions"),
            "{e}"
        );
    }

    #[test]
    fn bad_inputs_are_errors() {
        let o = TableOptions::default();
        assert!(matches!(
            aggregate(&[], &MethodMap::new(), &o),
            Err(TableError::Empty)
        ));
        let mut recs = four("pb", "uniform");
        recs.push(recs[0].clone());
        assert!(matches!(
            aggregate(&recs, &MethodMap::new(), &o),
            Err(TableError::Duplicate { .. })
        ));
        // two baseline policies under one method for the same configuration
        let mut recs = four("embclip-te", "uniform");
        recs.extend(four("embclip-he", "uniform").into_iter().map(|mut r| {
            r.episode_id += "b";
            r
        }));
        let e = aggregate(&recs, &methods(), &o).unwrap_err();
        assert!(matches!(e, TableError::MixedPolicies { .. }), "{e}");
        let mut recs = four("pb", "uniform");
        recs[1] = recs[1].clone().prioritized(Safety, 4.0);
        assert!(matches!(
            aggregate(&recs, &MethodMap::new(), &o),
            Err(TableError::MixedWeights { .. })
        ));
        let mut recs = four("pb", "uniform");
        recs.push(fleenav("pb", "uniform", "f", 0.5, [0.0; 4]));
        assert!(matches!(
            aggregate(&recs, &MethodMap::new(), &o),
            Err(TableError::MixedTasks { .. })
        ));
        let mut recs = four("pb", "uniform");
        recs[2].spl = None;
        let e = aggregate(&recs, &MethodMap::new(), &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ep2") && e.contains("`spl`"), "{e}");
        let bad = TableOptions {
            confidence: 1.0,
            ..o
        };
        assert!(matches!(
            aggregate(&four("pb", "u"), &MethodMap::new(), &bad),
            Err(TableError::Options(_))
        ));
    }

    #[test]
    fn summary_is_mean_and_population_std_over_configurations() {
        // success means per configuration: 0.75 (uniform) and 0.25 (HE x10); oracle-stop
        // success the same (uniform's failures time out never seeing a goal, HE x10's stop
        // wrong without reaching one), stopped wrong 0 and 0.75
        let mut recs = four("pb", "uniform");
        recs.extend(four("pb", "x").into_iter().map(|r| {
            let s = 1.0 - r.success;
            let wrong = Outcome {
                goal_seen: true,
                goal_reached: false,
                stopped_wrong: true,
                timed_out: false,
            };
            EpisodeRecord {
                config: "HE x10".into(),
                success: s,
                spl: Some(0.5 * s),
                spl_geodesic: Some(0.4 * s),
                ..r
            }
            .prioritized(HouseExploration, 10.0)
            .with_outcome(Some(if s == 1.0 { outcome_of(s) } else { wrong }))
        }));
        let s = aggregate(&recs, &MethodMap::new(), &TableOptions::default())
            .unwrap()
            .summary();
        assert_eq!(s.rows.len(), 1);
        let r = &s.rows[0];
        assert_eq!(r.configs, 2);
        assert!((r.success.mean - 0.5).abs() < 1e-12 && (r.success.std - 0.25).abs() < 1e-12);
        assert!((r.second.mean - 0.25).abs() < 1e-12 && (r.second.std - 0.125).abs() < 1e-12);
        let (o, w) = (r.oracle_stop_success.unwrap(), r.stopped_wrong.unwrap());
        assert!((o.mean - 0.5).abs() < 1e-12 && (o.std - 0.25).abs() < 1e-12);
        assert!((w.mean - 0.375).abs() < 1e-12 && (w.std - 0.375).abs() < 1e-12);
        let md = s.to_markdown();
        assert!(
            md.contains(
                "| Method | Configurations | Success | SPL | Oracle-stop Success | Stopped wrong |"
            ),
            "{md}"
        );
        assert!(
            md.contains(
                "| pb | 2 | 0.500 ± 0.250 | 0.250 ± 0.125 | 0.500 ± 0.250 | 0.375 ± 0.375 |"
            ),
            "{md}"
        );
        let csv = s.to_csv();
        assert_eq!(
            csv.lines().next().unwrap(),
            "method,configs,success_mean,success_std,spl_mean,spl_std,oracle_stop_success_mean,\
             oracle_stop_success_std,stopped_wrong_mean,stopped_wrong_std,split"
        );
        assert_eq!(
            csv.lines().nth(1).unwrap(),
            "pb,2,0.5,0.25,0.25,0.125,0.5,0.25,0.375,0.375,val@1"
        );
        // a configuration of records from before the failure flags: no failure summary
        let old: Vec<EpisodeRecord> = recs
            .into_iter()
            .map(|r| {
                if r.config == "uniform" {
                    r.with_outcome(None)
                } else {
                    r
                }
            })
            .collect();
        let s = aggregate(&old, &MethodMap::new(), &TableOptions::default())
            .unwrap()
            .summary();
        assert_eq!(
            (s.rows[0].oracle_stop_success, s.rows[0].stopped_wrong),
            (None, None)
        );
        assert!(
            s.to_markdown()
                .contains("| pb | 2 | 0.500 ± 0.250 | 0.250 ± 0.125 | – | – |"),
            "{}",
            s.to_markdown()
        );
        assert_eq!(
            s.to_csv().lines().nth(1).unwrap(),
            "pb,2,0.5,0.25,0.25,0.125,,,,,val@1"
        );
    }

    /// Four episodes with known flags: a success; a timeout after reaching the goal; an End
    /// away from the goal after reaching it; a timeout that never saw a goal.
    fn four_outcomes() -> Vec<EpisodeRecord> {
        let o = |goal_seen, goal_reached, stopped_wrong, timed_out| Outcome {
            goal_seen,
            goal_reached,
            stopped_wrong,
            timed_out,
        };
        let flags = [
            (1.0, o(true, true, false, false)),
            (0.0, o(true, true, false, true)),
            (0.0, o(true, true, true, false)),
            (0.0, o(false, false, false, true)),
        ];
        flags
            .into_iter()
            .enumerate()
            .map(|(i, (s, f))| {
                objectnav(
                    "pb",
                    "uniform",
                    &format!("ep{i}"),
                    s,
                    [-0.1 * i as f64, 1.0, i as f64, -1.0, 0.0],
                )
                .with_outcome(Some(f))
            })
            .collect()
    }

    #[test]
    fn failure_breakdown_and_oracle_stop_success_are_exact() {
        let opts = TableOptions::default();
        let t = aggregate(&four_outcomes(), &MethodMap::new(), &opts).unwrap();
        let f = t.rows[0].failures.as_ref().unwrap();
        // goal_reached in three episodes of four
        assert_eq!(f.oracle_stop_success.mean, 0.75);
        let shares: Vec<(FailureMode, f64)> =
            f.shares.iter().map(|s| (s.mode, s.share.mean)).collect();
        assert_eq!(
            shares,
            [
                (FailureMode::Success, 0.25),
                (FailureMode::NeverSaw, 0.25),
                (FailureMode::SawNotReached, 0.0),
                (FailureMode::ReachedNotStopped, 0.25),
                (FailureMode::StoppedWrong, 0.25),
            ]
        );
        assert_eq!(shares.iter().map(|s| s.1).sum::<f64>(), 1.0);
        // the success share is the Success column, interval included (the same resamples)
        assert_eq!(
            f.share(FailureMode::Success),
            Some(cell(&t, 0, Column::Success).raw)
        );
        // an empty category has a zero-width interval; the others lie in [0, 1] around the mean
        assert_eq!(
            f.share(FailureMode::SawNotReached)
                .map(|e| (e.ci_low, e.ci_high)),
            Some((0.0, 0.0))
        );
        for e in f
            .shares
            .iter()
            .map(|s| s.share)
            .chain([f.oracle_stop_success])
        {
            assert!(
                0.0 <= e.ci_low && e.ci_low <= e.mean && e.mean <= e.ci_high && e.ci_high <= 1.0,
                "{e:?}"
            );
        }
        // the breakdown leaves the other cells as they were without it
        let old: Vec<EpisodeRecord> = four_outcomes()
            .into_iter()
            .map(|r| r.with_outcome(None))
            .collect();
        let without = aggregate(&old, &MethodMap::new(), &opts).unwrap();
        assert_eq!(without.rows[0].failures, None);
        assert_eq!(without.rows[0].cells, t.rows[0].cells);
        // Markdown: the oracle column after Success, and a breakdown section
        let md = t.to_markdown();
        assert!(
            md.contains("| Episodes | Success | Oracle-stop Success | SPL |"),
            "{md}"
        );
        let oracle = interval_text(Some(f.oracle_stop_success), 3);
        assert!(
            md.contains(&format!(
                "| 4 | 0.250 [{}",
                fixed(cell(&t, 0, Column::Success).raw.ci_low, 3)
            )),
            "{md}"
        );
        assert!(md.contains(&format!("] | {oracle} | 0.125 [")), "{md}");
        assert!(md.contains("| 4 | 0.250 | 0.750 | 0.125 |"), "{md}");
        let section = md
            .split("## Failure breakdown")
            .nth(1)
            .expect("a breakdown section");
        assert!(
            section.contains("| Method | Configuration | Prioritized | Episodes | Success | Never saw a goal | Saw, never reached | Reached, did not stop | Stopped wrong |"),
            "{section}"
        );
        assert!(
            section.contains("| 0.000 [0.000, 0.000] | 0.250 ["),
            "{section}"
        );
        // CSV: the oracle and share fields at the end of the line
        let csv = t.to_csv();
        let (head, line) = (csv.lines().next().unwrap(), csv.lines().nth(1).unwrap());
        let fields: BTreeMap<&str, &str> = head.split(',').zip(line.split(',')).collect();
        assert_eq!(fields["oracle_stop_success_mean"], "0.75");
        assert_eq!(fields["share_never_saw_mean"], "0.25");
        assert_eq!(fields["share_saw_not_reached_ci_high"], "0");
        assert_eq!(fields["share_success_ci_low"], fields["success_ci_low"]);
        assert!(
            head.ends_with(
                ",share_stopped_wrong_mean,share_stopped_wrong_ci_low,share_stopped_wrong_ci_high,\
                 split"
            ),
            "{head}"
        );
        // JSON: the breakdown per row, categories by their names
        let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
        let fj = &json["rows"][0]["failures"];
        assert_eq!(fj["oracle_stop_success"]["mean"], 0.75);
        assert_eq!(fj["shares"][4]["mode"], "stopped_wrong");
        assert_eq!(fj["shares"][3]["mean"], 0.25);
    }

    #[test]
    fn rows_of_records_without_failure_flags_show_dashes() {
        // HE x10: records from before the flags; TE x10: one such record among new ones
        let mut recs = four_outcomes();
        recs.extend(four_outcomes().into_iter().map(|r| {
            EpisodeRecord {
                config: "HE x10".into(),
                ..r
            }
            .prioritized(HouseExploration, 10.0)
            .with_outcome(None)
        }));
        recs.extend(four_outcomes().into_iter().enumerate().map(|(i, r)| {
            let r = EpisodeRecord {
                config: "TE x10".into(),
                ..r
            }
            .prioritized(TimeEfficiency, 10.0);
            if i == 2 {
                r.with_outcome(None)
            } else {
                r
            }
        }));
        let t = aggregate(&recs, &MethodMap::new(), &TableOptions::default()).unwrap();
        let configs: Vec<(&str, bool)> = t
            .rows
            .iter()
            .map(|r| (r.config.as_str(), r.failures.is_some()))
            .collect();
        assert_eq!(
            configs,
            [("uniform", true), ("TE x10", false), ("HE x10", false)]
        );
        let md = t.to_markdown();
        assert!(
            md.contains("| pb | HE x10 | HE ×10 | 4 | 0.250 | – | 0.125 |"),
            "{md}"
        );
        let section = md.split("## Failure breakdown").nth(1).unwrap();
        assert!(
            section.contains("| pb | TE x10 | TE ×10 | 4 | – | – | – | – | – |"),
            "{section}"
        );
        let csv = t.to_csv();
        assert!(
            csv.lines()
                .nth(2)
                .unwrap()
                .ends_with(&(",".repeat(18) + ",val@1")),
            "{csv}"
        );
        let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
        assert!(json["rows"][2]["failures"].is_null());
        assert!(json["rows"][0]["failures"].is_object());
    }

    #[test]
    fn failure_categories_are_named_as_in_json() {
        for m in FailureMode::ALL {
            assert_eq!(serde_json::to_value(m).unwrap(), mode_key(m));
        }
        assert_eq!(
            mode_header(FailureMode::ReachedNotStopped),
            "Reached, did not stop"
        );
    }

    #[test]
    fn output_is_deterministic_and_independent_of_record_order() {
        let dir = tempfile::tempdir().unwrap();
        let recs = three_rows();
        let mut shuffled = recs.clone();
        shuffled.reverse();
        shuffled.swap(1, 5);
        let o = TableOptions::default();
        let a = aggregate(&recs, &methods(), &o).unwrap();
        let b = aggregate(&shuffled, &methods(), &o).unwrap();
        let pa = a.write(dir.path(), "a").unwrap();
        let pb = b.write(dir.path(), "b").unwrap();
        assert_eq!(pa.len(), 3);
        for (x, y) in pa.iter().zip(&pb) {
            assert_eq!(
                std::fs::read(x).unwrap(),
                std::fs::read(y).unwrap(),
                "{}",
                x.display()
            );
        }
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&pa[2]).unwrap()).unwrap();
        assert_eq!(json["rows"][0]["cells"][0]["column"], "success");
        assert_eq!(json["normalisation"][2]["column"], "house_exploration");
        // another seed moves the intervals (of data with many distinct values), not the means
        let spread: Vec<EpisodeRecord> = (0..30)
            .map(|i| {
                objectnav(
                    "pb",
                    "uniform",
                    &format!("e{i}"),
                    1.0,
                    [0.0, 0.0, (i * 7 % 11) as f64, 0.0, 0.0],
                )
            })
            .collect();
        let he = Column::SubReward(HouseExploration);
        let x = aggregate(&spread, &methods(), &o).unwrap();
        let y = aggregate(&spread, &methods(), &TableOptions { seed: 1, ..o }).unwrap();
        let (ex, ey) = (cell(&x, 0, he).raw, cell(&y, 0, he).raw);
        assert_eq!(ex.mean, ey.mean);
        assert_ne!((ex.ci_low, ex.ci_high), (ey.ci_low, ey.ci_high));
    }

    /// Writes the three-row table and its summary to `target/eval-table-sample.*` for looking at.
    #[test]
    #[ignore = "writes target/eval-table-sample.* for a person to look at"]
    fn sample_table() {
        let t = aggregate(&three_rows(), &methods(), &TableOptions::default()).unwrap();
        t.write(Path::new("target"), "eval-table-sample").unwrap();
        t.summary()
            .write(Path::new("target"), "eval-summary-sample")
            .unwrap();
    }
}
