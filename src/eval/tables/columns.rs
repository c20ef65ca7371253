//! The table's columns and cells: what each column shows, rows of cells with their
//! intervals, and the failure breakdown of ObjectNav rows.

use super::*;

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
    pub(super) fn decimals(self) -> usize {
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
    /// The safety sub-reward per step: the sum of the row's safety sub-rewards over the sum
    /// of its episode lengths (a ratio of means), with its interval from the row's resamples
    /// (`docs/metrics.md#safety-and-collisions-per-step`).
    pub safety_per_step: Estimate,
    /// Collisions per step: the row's collisions over its steps, as `safety_per_step`.
    pub collisions_per_step: Estimate,
    /// A prioritised configuration of a method that also has uniform weights: how it does on
    /// its own objective among the method's configurations ([`Prompt`]); `None` otherwise.
    pub prompt: Option<Prompt>,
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
    /// The give-up share: episodes that called End away from the goal without a goal instance
    /// ever seen (`stopped_wrong` and not `goal_seen`), a part of the stopped-wrong share
    /// (`docs/metrics.md#give-up-share`).
    pub give_up: Estimate,
}

impl Failures {
    /// The per-episode values behind the breakdown: `goal_reached`, then one indicator per
    /// category of [`FailureMode::ALL`], then the give-up indicator; `None` if a record lacks
    /// the flags.
    pub(super) fn values(recs: &[&EpisodeRecord]) -> Option<Vec<Vec<f64>>> {
        let flags: Vec<(Outcome, FailureMode)> = recs
            .iter()
            .map(|r| Some((r.outcome()?, r.failure_mode()?)))
            .collect::<Option<_>>()?;
        let mut values = vec![flags
            .iter()
            .map(|(o, _)| f64::from(o.goal_reached))
            .collect()];
        values.extend(
            FailureMode::ALL
                .iter()
                .map(|&m| flags.iter().map(|&(_, f)| f64::from(f == m)).collect()),
        );
        values.push(
            flags
                .iter()
                .map(|(o, _)| f64::from(o.stopped_wrong && !o.goal_seen))
                .collect(),
        );
        Some(values)
    }

    /// The breakdown from the estimates of [`Failures::values`], in that order.
    pub(super) fn from_estimates(estimates: &[Estimate]) -> Failures {
        let modes = FailureMode::ALL.len();
        Failures {
            oracle_stop_success: estimates[0],
            shares: FailureMode::ALL
                .iter()
                .zip(&estimates[1..=modes])
                .map(|(&mode, &share)| Share { mode, share })
                .collect(),
            give_up: estimates[modes + 1],
        }
    }

    /// The share of `mode`.
    pub fn share(&self, mode: FailureMode) -> Option<Estimate> {
        self.shares.iter().find(|s| s.mode == mode).map(|s| s.share)
    }
}

/// Machine name of a failure category in CSV (its JSON name).
pub(super) fn mode_key(mode: FailureMode) -> &'static str {
    match mode {
        FailureMode::Success => "success",
        FailureMode::NeverSaw => "never_saw",
        FailureMode::SawNotReached => "saw_not_reached",
        FailureMode::ReachedNotStopped => "reached_not_stopped",
        FailureMode::StoppedWrong => "stopped_wrong",
    }
}

/// Header of a failure category in Markdown: its label, capitalised.
pub(super) fn mode_header(mode: FailureMode) -> String {
    let mut chars = mode.label().chars();
    chars
        .next()
        .map(|c| c.to_uppercase().chain(chars).collect())
        .unwrap_or_default()
}

/// Whether the task's tables have the failure breakdown (ObjectNav).
pub(super) fn has_failures(task: TaskKind) -> bool {
    task == TaskKind::ObjectNav
}

/// Markdown header of the give-up share.
pub(super) const GIVE_UP_HEADER: &str = "Gave up";
/// Machine name (CSV, JSON) of the give-up share.
pub(super) const GIVE_UP_KEY: &str = "give_up";
/// Markdown headers of the per-step ratios.
pub(super) const PER_STEP_HEADERS: [&str; 2] = ["Safety per step", "Collisions per step"];
/// Machine names (CSV, JSON) of the per-step ratios.
pub(super) const PER_STEP_KEYS: [&str; 2] = ["safety_per_step", "collisions_per_step"];

/// Markdown header of the oracle-stop success.
pub(super) const ORACLE_HEADER: &str = "Oracle-stop Success";
/// Machine name (CSV, JSON) of the oracle-stop success.
pub(super) const ORACLE_KEY: &str = "oracle_stop_success";

/// `mean [low, high]` with `d` decimals, `–` for none.
pub(in crate::eval) fn interval_text(e: Option<Estimate>, d: usize) -> String {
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
pub(in crate::eval) fn estimate_header(key: &str) -> [String; 3] {
    ["mean", "ci_low", "ci_high"].map(|s| format!("{key}_{s}"))
}

/// CSV fields of an estimate (shortest round-trip numbers), empty for none.
pub(in crate::eval) fn estimate_fields(e: Option<Estimate>) -> [String; 3] {
    e.map_or([(); 3].map(|_| String::new()), |e| {
        [e.mean, e.ci_low, e.ci_high].map(|v| v.to_string())
    })
}

impl Row {
    /// The cell of `column`, if the table has it.
    pub fn cell(&self, column: Column) -> Option<&Cell> {
        self.cells.iter().find(|c| c.column == column)
    }

    /// Whether the row's weights are uniform.
    pub fn is_uniform(&self) -> bool {
        self.weights
            .iter()
            .all(|&w| (w - self.weights[0]).abs() <= 1e-12)
    }

    /// The per-step ratios in the order of [`PER_STEP_KEYS`].
    pub(super) fn per_step(&self) -> [Estimate; 2] {
        [self.safety_per_step, self.collisions_per_step]
    }
}
