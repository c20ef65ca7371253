//! Benchmark evaluation: per-episode records and their JSONL files, named weight
//! configurations, aggregated tables with bootstrap confidence intervals in the layout of the
//! paper's supplement (Tables 1, 2 and 4; [`prefs_table`] for Table 3 of preference
//! inference), Pareto fronts and MORL metrics, the gap between promptable methods and the
//! Prioritized set of dedicated policies ([`gap`]), scatter plots, merging of sharded runs, and
//! (with MuJoCo) the runners: [`run`] for benchmark evaluations, [`source`] for the cached
//! rollouts preference inference asks for, [`infer`] for preference sessions with a person or
//! a simulated user over those rollouts, and [`pictures`] for an evaluation's trajectory maps,
//! GIFs and filmstrips.
//!
//! Everything but the runners consumes [`record::EpisodeRecord`]s, so the module builds without
//! MuJoCo (`--no-default-features`). Protocol: `docs/metrics.md`, and
//! `docs/decisions.md#evaluation`.

pub mod configs;
pub mod gap;
#[cfg(feature = "mujoco")]
pub mod infer;
pub mod merge;
pub mod pareto;
#[cfg(feature = "mujoco")]
pub mod pictures;
pub mod plots;
pub mod prefs_table;
pub mod record;
#[cfg(feature = "mujoco")]
pub mod run;
#[cfg(feature = "mujoco")]
pub mod source;
pub mod tables;
mod text;

pub use configs::{ConfigError, WeightConfig};
pub use gap::{gap_report, GapReport};
pub use merge::{merge_shards, shard_slice, MergeError, ShardMeta};
pub use pareto::{hypervolume, non_dominated, MorlReport, ParetoError};
pub use plots::{pareto_pair_plots, PlotError, ScatterPlot};
pub use record::{completed_keys, read_records, EpisodeRecord, RecordError, RecordWriter};
pub use tables::{MethodMap, Table, TableError, TableOptions};
