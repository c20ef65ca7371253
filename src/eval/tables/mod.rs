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
//! Every row also has its safety sub-reward and collisions per step (sums over the row's
//! episodes divided by the sum of their lengths, with intervals from the row's resamples,
//! `docs/metrics.md#safety-and-collisions-per-step`), ObjectNav rows a give-up share (End away
//! from the goal with no goal ever seen, `docs/metrics.md#give-up-share`) beside the
//! breakdown. Each prioritised configuration of a method that also has uniform weights gets a
//! [`Prompt`]: its rank on its own objective among the method's configurations, the paired
//! difference to the best other one and its wins, ties and losses against uniform, over the
//! episodes both played (`docs/metrics.md#prompt-table`).
//!
//! Every table names the episode list its records were played on (the records' `split`:
//! `val@1`, `custom:…`); records of two episode lists, or of one split's two versions, are
//! refused rather than averaged together.
//!
//! Output is Markdown, CSV and JSON, byte-identical for the same records and options.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

use super::configs::{priority_of, standard_factors, table_objectives};
use super::record::{first_duplicate, split_text, EpisodeRecord, InvalidRecord, RecordKey};
use super::text::{csv_line, fixed, json_text, markdown_table, write_report};
pub use crate::stats::Estimate;
use crate::stats::{bootstrap, bootstrap_statistics, mean, Statistic};
use crate::task::nav::{FailureMode, Outcome};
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

mod aggregate;
mod columns;
mod prompt;
mod render;
mod summary;
#[cfg(test)]
mod tests;

pub use aggregate::aggregate;
pub(super) use aggregate::{split_line, task_title};
use columns::*;
pub(super) use columns::{estimate_fields, estimate_header, interval_text};
pub use columns::{Cell, Column, Failures, Row, Share};
use prompt::{prompt_fields, PROMPT_KEYS};
pub use prompt::{Prompt, PromptCount, WinTieLoss};
use render::{lead_cells, LEAD};
pub use summary::{MeanStd, Summary, SummaryRow};

/// The records of each (method, configuration), episodes in id order.
type Groups<'a> = BTreeMap<(String, String), Vec<&'a EpisodeRecord>>;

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
    /// Per method with a uniform and prioritised configurations, and per factor: how many of
    /// its configurations of that factor are best or tied on their own objective.
    pub prompt_counts: Vec<PromptCount>,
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
