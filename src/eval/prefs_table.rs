//! The Table-3 layout of preference-inference results (supplement Table 3,
//! `docs/preferences.md#table-3-metrics`): one row per
//! (method, N, M) with Acc, peak, cosine and L1, each a mean over simulated users with its 95 %
//! bootstrap interval, as Markdown, CSV and JSON, plus flat JSON rows for scripts. Every format
//! names the episode list the policy's rollouts were played on (`val@1`, `custom:…`), as the
//! benchmark's other tables do.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::tables::split_line;
use super::text::{csv_line, fixed, json_text, markdown_table, write_files};
use crate::io::IoError;
use crate::prefs::harness::Row;
use crate::stats::Estimate;

/// One row with plain numbers: `acc`, `peak`, `cosine`, `l1` are the means; `*_lo`, `*_hi` the
/// interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlatRow {
    /// Method name (`pairwise`, `group_random`, `group_active`, `demo`, `language_offline`).
    pub method: String,
    /// Queries N.
    pub n: usize,
    /// Trajectories per group M.
    pub m: usize,
    /// Top-1 accuracy.
    pub acc: f64,
    /// Lower end of its interval.
    pub acc_lo: f64,
    /// Upper end.
    pub acc_hi: f64,
    /// Mean largest weight.
    pub peak: f64,
    /// Lower end.
    pub peak_lo: f64,
    /// Upper end.
    pub peak_hi: f64,
    /// Mean cosine similarity.
    pub cosine: f64,
    /// Lower end.
    pub cosine_lo: f64,
    /// Upper end.
    pub cosine_hi: f64,
    /// Mean L1 error.
    pub l1: f64,
    /// Lower end.
    pub l1_lo: f64,
    /// Upper end.
    pub l1_hi: f64,
    /// The episode list of the rollouts (`val@1`, `custom:…`).
    pub split: String,
}

impl FlatRow {
    fn new(r: &Row, split: &str) -> Self {
        FlatRow {
            method: r.method.clone(),
            n: r.n,
            m: r.m,
            acc: r.acc.mean,
            acc_lo: r.acc.ci_low,
            acc_hi: r.acc.ci_high,
            peak: r.peak.mean,
            peak_lo: r.peak.ci_low,
            peak_hi: r.peak.ci_high,
            cosine: r.cosine.mean,
            cosine_lo: r.cosine.ci_low,
            cosine_hi: r.cosine.ci_high,
            l1: r.l1.mean,
            l1_lo: r.l1.ci_low,
            l1_hi: r.l1.ci_high,
            split: split.to_string(),
        }
    }
}

/// Rows as flat JSON (an array, pretty-printed), each naming `split`.
pub fn json_rows(rows: &[Row], split: &str) -> String {
    let flat: Vec<FlatRow> = rows.iter().map(|r| FlatRow::new(r, split)).collect();
    json_text(&flat)
}

fn cell(i: &Estimate) -> String {
    format!(
        "{} [{}, {}]",
        fixed(i.mean, 3),
        fixed(i.ci_low, 3),
        fixed(i.ci_high, 3)
    )
}

const HEADER: [&str; 7] = ["method", "N", "M", "Acc", "peak", "cosine", "L1"];

/// The Markdown table: a line naming `split`, then mean and `[lo, hi]` per cell.
pub fn markdown(rows: &[Row], split: &str) -> String {
    let header: Vec<String> = HEADER.iter().map(|s| s.to_string()).collect();
    let right = [false, true, true, true, true, true, true];
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.method.clone(),
                r.n.to_string(),
                r.m.to_string(),
                cell(&r.acc),
                cell(&r.peak),
                cell(&r.cosine),
                cell(&r.l1),
            ]
        })
        .collect();
    split_line(split) + &markdown_table(&header, &right, &cells)
}

/// The CSV table: one column per mean and interval end, and last the split.
pub fn csv(rows: &[Row], split: &str) -> String {
    let mut out = csv_line(
        &[
            "method",
            "n",
            "m",
            "acc",
            "acc_lo",
            "acc_hi",
            "peak",
            "peak_lo",
            "peak_hi",
            "cosine",
            "cosine_lo",
            "cosine_hi",
            "l1",
            "l1_lo",
            "l1_hi",
            "split",
        ]
        .map(String::from),
    );
    for r in rows {
        let mut f = vec![r.method.clone(), r.n.to_string(), r.m.to_string()];
        for i in [&r.acc, &r.peak, &r.cosine, &r.l1] {
            f.extend([i.mean, i.ci_low, i.ci_high].map(|v| fixed(v, 4)));
        }
        f.push(split.to_string());
        out += &csv_line(&f);
    }
    out
}

/// Writes `<stem>.md`, `<stem>.csv` and `<stem>.json` (flat rows) into `dir`, each naming
/// `split`.
///
/// # Errors
/// A file cannot be written.
pub fn write(rows: &[Row], split: &str, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, IoError> {
    write_files(
        dir,
        stem,
        &[
            ("md", &markdown(rows, split)),
            ("csv", &csv(rows, split)),
            ("json", &json_rows(rows, split)),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> Row {
        let i = |mean: f64| Estimate {
            mean,
            ci_low: mean - 0.1,
            ci_high: mean + 0.1,
        };
        Row {
            method: "group_active".into(),
            n: 10,
            m: 5,
            acc: i(0.9),
            peak: i(0.6),
            cosine: i(0.95),
            l1: i(0.3),
        }
    }

    #[test]
    fn the_three_formats_hold_the_same_row_and_name_the_split() {
        let rows = [row()];
        let md = markdown(&rows, "val@1");
        assert!(
            md.starts_with("Episodes: `val@1`.\n\n| method | N | M | Acc | peak | cosine | L1 |"),
            "{md}"
        );
        assert!(
            md.contains("| group_active | 10 | 5 | 0.900 [0.800, 1.000] |"),
            "{md}"
        );
        let c = csv(&rows, "val@1");
        assert_eq!(c.lines().count(), 2);
        assert!(c.lines().next().unwrap().ends_with(",l1_hi,split"));
        let line = c.lines().nth(1).unwrap();
        assert!(line.starts_with("group_active,10,5,0.9000,0.8000,1.0000"));
        assert!(line.ends_with(",val@1"), "{line}");
        let v: serde_json::Value = serde_json::from_str(&json_rows(&rows, "val@1")).unwrap();
        let r = &v[0];
        for key in ["method", "n", "m", "acc", "peak", "cosine", "l1"] {
            assert!(r.get(key).is_some(), "{key}");
        }
        assert_eq!(r["acc"].as_f64(), Some(0.9));
        assert_eq!(r["split"], "val@1");
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(
            write(&rows, "val@1", dir.path(), "table3").unwrap().len(),
            3
        );
        assert!(dir.path().join("table3.md").exists());
    }
}
