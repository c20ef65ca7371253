//! Per-update metrics with cleanrl's names, written to `metrics.csv` and `metrics.jsonl`.
//!
//! | name | meaning |
//! |---|---|
//! | `update`, `global_step` | update number (1-based) and env steps so far (all envs) |
//! | `charts/episodic_return` | mean scalar return of the episodes that ended in this update |
//! | `charts/episodic_length` | their mean length (steps) |
//! | `charts/success` | their mean success (ObjectNav: the success rate; FleeNav: the normalised flee distance, as in eval) |
//! | `charts/spl` | their mean SPL (Euclidean ℓ*), when the env reports it |
//! | `charts/oracle_stop_success` | ObjectNav: the share of them in which End would have succeeded at some state |
//! | `charts/stopped_wrong` | ObjectNav: the share of them that called End where it failed |
//! | `charts/sub_reward/<objective>` | their mean unweighted per-objective sum |
//! | `charts/episodes` | how many episodes ended in this update |
//! | `charts/rollout_steps` | the rollout length of this update (staged 32/64/128) |
//! | `charts/learning_rate` | Adam's learning rate |
//! | `charts/SPS` | env steps per second since this process started training |
//! | `timing/rollout_s`, `timing/update_s` | wall seconds of this update's rollout (envs and policy steps) and of its GAE + PPO epochs |
//! | `memory/rss_mib` | the training process's resident size after the update (Linux), so that memory growing with steps shows |
//! | `losses/value_loss` | clipped value loss, ½·max((V−R)², (V_clip−R)²), last minibatch |
//! | `losses/policy_loss` | clipped surrogate loss, last minibatch |
//! | `losses/entropy` | mean policy entropy, last minibatch |
//! | `losses/approx_kl` | mean((r − 1) − log r), last minibatch (Schulman's k3) |
//! | `losses/clipfrac` | fraction of ratios outside [1 − ε, 1 + ε], mean over minibatches |
//! | `losses/explained_variance` | 1 − Var(R − V)/Var(R) over the rollout (`NaN` if Var(R) = 0) |
//! | `losses/grad_norm` | global gradient norm before clipping, last minibatch |
//! | `losses/aux` | goal-perception loss (mean binary cross-entropy), last minibatch, networks with heads |
//! | `aux/ap_goal_in_view`, `aux/ap_end_succeeds` | average precision of the heads' logits for the env's labels over the rollout (before the update) |
//! | `charts/actor_lr_scale` | PPO with a critic warm-up: the factor on every non-critic learning rate (0 while the critic learns alone) |
//! | `imitation/teacher_forcing` | imitation: the probability that the expert's action is carried out |
//! | `imitation/expert_share` | imitation: the share of labelled steps where it was |
//! | `imitation/accuracy` | imitation, and PPO with `[bc]`: the share of labelled steps where the student's most likely action was the expert's (before the update) |
//! | `imitation/p_end_at_end`, `imitation/p_end_elsewhere` | imitation: the student's mean probability of End where the expert calls End, and where it does not (the stop decision's discrimination) |
//! | `losses/imitation` | imitation, and PPO with `[bc]`: cross-entropy to the expert's actions, last minibatch (in imitation `losses/value_loss` is then the critic's unclipped loss on the rollout's returns) |
//! | `losses/advisor_imitation` | networks with ADVISOR's auxiliary actor (`advisor_head`), in imitation and in PPO with `bc.advisor_alpha`: its cross-entropy to the expert's actions, last minibatch |
//! | `charts/curriculum_stage` | with a `[curriculum]`: the stage (0, 1, …) whose episodes this update's new episodes came from |
//! | `advisor/weight` | PPO with `bc.advisor_alpha`: the mean imitation weight `w` over the labelled steps, last minibatch (in `[bc]` PPO `losses/imitation` is then the weighted `mean(w · CE)`) |
//!
//! Episode columns are empty (CSV) or absent (JSONL) in updates where no episode ended. On
//! resume both files are rewritten to the rows up to the checkpoint's update, so the log of an
//! interrupted-and-resumed run reads like an uninterrupted one.

use crate::io::{write_atomic, IoError};
use crate::task::TaskKind;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One update's metrics by name.
pub type Row = BTreeMap<String, f64>;

/// The CSV file name.
pub const CSV_FILE: &str = "metrics.csv";
/// The JSONL file name.
pub const JSONL_FILE: &str = "metrics.jsonl";

/// The column order for a task.
pub fn columns(task: TaskKind) -> Vec<String> {
    let mut c: Vec<String> = [
        "update",
        "global_step",
        "charts/episodic_return",
        "charts/episodic_length",
        "charts/success",
        "charts/spl",
        "charts/oracle_stop_success",
        "charts/stopped_wrong",
    ]
    .map(String::from)
    .to_vec();
    c.extend(
        task.objectives()
            .iter()
            .map(|o| format!("charts/sub_reward/{}", o.name())),
    );
    c.extend(
        [
            "charts/episodes",
            "charts/rollout_steps",
            "charts/learning_rate",
            "charts/SPS",
            "timing/rollout_s",
            "timing/update_s",
            "memory/rss_mib",
            "losses/value_loss",
            "losses/policy_loss",
            "losses/entropy",
            "losses/approx_kl",
            "losses/clipfrac",
            "losses/explained_variance",
            "losses/grad_norm",
            "losses/aux",
            "aux/ap_goal_in_view",
            "aux/ap_end_succeeds",
            "charts/actor_lr_scale",
            "imitation/teacher_forcing",
            "imitation/expert_share",
            "imitation/accuracy",
            "imitation/p_end_at_end",
            "imitation/p_end_elsewhere",
            "losses/imitation",
            "losses/advisor_imitation",
            "advisor/weight",
            "charts/curriculum_stage",
        ]
        .map(String::from),
    );
    c
}

/// The metric files of a run, and the rows written so far.
#[derive(Debug)]
pub struct MetricsLog {
    csv: PathBuf,
    jsonl: PathBuf,
    columns: Vec<String>,
    rows: Vec<Row>,
}

/// A row's CSV line. A non-finite value (the NaN of a statistic with no sample in an update)
/// is an empty cell, as a missing one is: the JSONL cannot hold it either, so the CSV a resume
/// rewrites from the JSONL is byte for byte the one the uninterrupted run wrote.
fn csv_line(columns: &[String], row: &Row) -> String {
    let cells: Vec<String> = columns
        .iter()
        .map(|c| {
            row.get(c)
                .filter(|v| v.is_finite())
                .map(f64::to_string)
                .unwrap_or_default()
        })
        .collect();
    format!("{}\n", cells.join(","))
}

fn json_line(row: &Row) -> String {
    let map: serde_json::Map<String, serde_json::Value> = row
        .iter()
        .filter_map(|(k, v)| serde_json::Number::from_f64(*v).map(|n| (k.clone(), n.into())))
        .collect();
    format!("{}\n", serde_json::Value::Object(map))
}

/// The rows of the run in `dir` (its `metrics.jsonl`).
///
/// # Errors
/// The file cannot be read, or a line is malformed (the error names it).
pub fn read_rows(dir: &Path) -> Result<Vec<Row>, IoError> {
    let jsonl = dir.join(JSONL_FILE);
    let text = std::fs::read_to_string(&jsonl).map_err(|error| IoError {
        path: jsonl.clone(),
        error,
    })?;
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            serde_json::from_str(line).map_err(|e| IoError {
                path: jsonl.clone(),
                error: std::io::Error::other(format!("line {}: {e}", i + 1)),
            })
        })
        .collect()
}

/// The rows of consecutive training phases (an imitation run, then the PPO run started from its
/// checkpoint) as one run: each later phase's `global_step` is shifted by the env steps of the
/// phases before it, so its curve continues where the previous one ends.
///
/// # Errors
/// As [`read_rows`], for any of the phases.
pub fn read_phases(dirs: &[&Path]) -> Result<Vec<Row>, IoError> {
    let mut all = Vec::new();
    let mut offset = 0.0;
    for dir in dirs {
        let mut rows = read_rows(dir)?;
        let mut last: f64 = 0.0;
        for row in &mut rows {
            if let Some(step) = row.get_mut("global_step") {
                last = last.max(*step);
                *step += offset;
            }
        }
        offset += last;
        all.append(&mut rows);
    }
    Ok(all)
}

impl MetricsLog {
    /// Starts the files in `dir` for a run with `columns`, keeping the rows of an earlier run
    /// up to update `keep_up_to` (resume), or none (`0`, a fresh run).
    ///
    /// # Errors
    /// The files cannot be read or written; an earlier JSONL line is malformed.
    pub fn open(dir: &Path, columns: Vec<String>, keep_up_to: u64) -> Result<MetricsLog, IoError> {
        let csv = dir.join(CSV_FILE);
        let jsonl = dir.join(JSONL_FILE);
        let mut rows = Vec::new();
        if keep_up_to > 0 {
            rows = read_rows(dir)?;
            rows.retain(|row| row.get("update").is_some_and(|&u| u <= keep_up_to as f64));
        }
        let mut csv_text = format!("{}\n", columns.join(","));
        let mut json_text = String::new();
        for r in &rows {
            csv_text.push_str(&csv_line(&columns, r));
            json_text.push_str(&json_line(r));
        }
        write_atomic(&csv, csv_text.as_bytes())?;
        write_atomic(&jsonl, json_text.as_bytes())?;
        Ok(MetricsLog {
            csv,
            jsonl,
            columns,
            rows,
        })
    }

    /// Appends one row to both files (flushed).
    ///
    /// # Errors
    /// A write fails.
    pub fn append(&mut self, row: Row) -> Result<(), IoError> {
        for (path, text) in [
            (&self.csv, csv_line(&self.columns, &row)),
            (&self.jsonl, json_line(&row)),
        ] {
            let err = |error| IoError {
                path: path.clone(),
                error,
            };
            let mut f = std::fs::OpenOptions::new()
                .append(true)
                .open(path)
                .map_err(err)?;
            f.write_all(text.as_bytes()).map_err(err)?;
        }
        self.rows.push(row);
        Ok(())
    }

    /// Every row so far (this run's and the kept earlier ones).
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_join_with_their_steps_shifted() {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        for (dir, steps) in [(&a, [512.0, 1024.0]), (&b, [256.0, 512.0])] {
            let mut log = MetricsLog::open(dir.path(), vec!["global_step".into()], 0).unwrap();
            for s in steps {
                log.append(Row::from([("global_step".to_string(), s)]))
                    .unwrap();
            }
        }
        let rows = read_phases(&[a.path(), b.path()]).unwrap();
        let steps: Vec<f64> = rows.iter().map(|r| r["global_step"]).collect();
        assert_eq!(steps, [512.0, 1024.0, 1280.0, 1536.0]);
        let missing = a.path().join("nothing");
        assert!(read_phases(&[a.path(), &missing]).is_err());
    }

    #[test]
    fn rows_go_to_both_files_and_resume_truncates() {
        let dir = tempfile::tempdir().unwrap();
        let cols = columns(TaskKind::FleeNav);
        assert!(cols.contains(&"charts/sub_reward/flee".to_string()));
        let mut log = MetricsLog::open(dir.path(), cols.clone(), 0).unwrap();
        for u in 1..=3 {
            let mut r = Row::new();
            r.insert("update".into(), u as f64);
            r.insert("losses/entropy".into(), 0.1 * u as f64);
            if u == 2 {
                r.insert("charts/episodic_return".into(), -1.5);
            }
            r.insert(
                "charts/episodic_length".into(),
                if u == 1 { f64::NAN } else { 3.0 },
            );
            log.append(r).unwrap();
        }
        let csv = std::fs::read_to_string(dir.path().join(CSV_FILE)).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(lines[0].starts_with("update,global_step,charts/episodic_return"));
        assert!(
            lines[1].starts_with("1,,,,"),
            "NaN is an empty cell: {}",
            lines[1]
        );
        assert!(lines[2].starts_with("2,,-1.5,3,"), "{}", lines[2]);
        // reopening with every row kept (a finished run resumed) rewrites the same bytes
        MetricsLog::open(dir.path(), cols.clone(), 3).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.path().join(CSV_FILE)).unwrap(),
            csv
        );
        let again = MetricsLog::open(dir.path(), cols, 2).unwrap();
        assert_eq!(again.rows().len(), 2);
        assert_eq!(again.rows()[1]["losses/entropy"], 0.2);
        let jsonl = std::fs::read_to_string(dir.path().join(JSONL_FILE)).unwrap();
        assert_eq!(jsonl.lines().count(), 2);
        let csv = std::fs::read_to_string(dir.path().join(CSV_FILE)).unwrap();
        assert_eq!(csv.lines().count(), 3);
    }
}
