//! The Table-4-style summary: each method's mean and spread over its configurations.

use super::*;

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
    pub(super) fn of(values: &[f64]) -> MeanStd {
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
