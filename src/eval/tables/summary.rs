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
    /// Safety per step over configurations.
    pub safety_per_step: MeanStd,
    /// Collisions per step over configurations.
    pub collisions_per_step: MeanStd,
    /// ObjectNav: the give-up share over configurations (`None` as for
    /// `oracle_stop_success`).
    pub give_up: Option<MeanStd>,
    /// The method's prompt counts ([`Table::prompt_counts`]), factors ascending.
    pub prompt_counts: Vec<PromptCount>,
}

impl SummaryRow {
    /// The summary of one method's rows.
    pub(super) fn of(
        method: &str,
        rows: &[&Row],
        second: Column,
        counts: &[PromptCount],
    ) -> SummaryRow {
        let stat = |col: Column| {
            let v: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.cell(col).map(|c| c.raw.mean))
                .collect();
            MeanStd::of(&v)
        };
        let per_step = |pick: fn(&Row) -> Estimate| {
            MeanStd::of(&rows.iter().map(|r| pick(r).mean).collect::<Vec<f64>>())
        };
        // over the method's configurations, if every one has the breakdown
        let failure_stat = |pick: &dyn Fn(&Failures) -> Option<Estimate>| {
            rows.iter()
                .map(|r| r.failures.as_ref().and_then(pick).map(|e| e.mean))
                .collect::<Option<Vec<f64>>>()
                .map(|v| MeanStd::of(&v))
        };
        SummaryRow {
            method: method.to_string(),
            configs: rows.len(),
            success: stat(Column::Success),
            second: stat(second),
            oracle_stop_success: failure_stat(&|f| Some(f.oracle_stop_success)),
            stopped_wrong: failure_stat(&|f| f.share(FailureMode::StoppedWrong)),
            safety_per_step: per_step(|r| r.safety_per_step),
            collisions_per_step: per_step(|r| r.collisions_per_step),
            give_up: failure_stat(&|f| Some(f.give_up)),
            prompt_counts: counts
                .iter()
                .filter(|c| c.method == method)
                .cloned()
                .collect(),
        }
    }

    /// The method's prompt count at `factor`, if it has one.
    fn prompt_count(&self, factor: f64) -> Option<&PromptCount> {
        self.prompt_counts.iter().find(|c| c.factor == factor)
    }
}

/// The Table-4-style summary (encoder ablation): per method, mean ± std over its
/// configurations of the per-configuration mean Success and SPL (FleeNav: PLOPL); ObjectNav
/// also the oracle-stop success, the stopped-wrong and the give-up shares; then safety and
/// collisions per step, and the method's prompt counts.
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
    /// adds `| Oracle-stop Success | Stopped wrong | Gave up |` (`–` where the records lack
    /// the failure flags); then `| Safety per step | Collisions per step |` and, for each of
    /// the task's [`standard_factors`], `×f best or tied` (`n of K`, `–` without prompts).
    pub fn to_markdown(&self) -> String {
        let failures = has_failures(self.task);
        let factors = standard_factors(self.task);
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
                GIVE_UP_HEADER.to_string(),
            ]);
        }
        header.extend(PER_STEP_HEADERS.map(String::from));
        header.extend(factors.map(|f| format!("×{f} best or tied")));
        let pm = |m: Option<MeanStd>, d: usize| {
            m.map_or("–".into(), |m| {
                format!("{} ± {}", fixed(m.mean, d), fixed(m.std, d))
            })
        };
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| {
                let mut cells = vec![
                    r.method.clone(),
                    r.configs.to_string(),
                    pm(Some(r.success), 3),
                    pm(Some(r.second), 3),
                ];
                if failures {
                    cells.extend(
                        [r.oracle_stop_success, r.stopped_wrong, r.give_up].map(|m| pm(m, 3)),
                    );
                }
                cells.extend([r.safety_per_step, r.collisions_per_step].map(|m| pm(Some(m), 4)));
                cells.extend(factors.map(|f| {
                    r.prompt_count(f).map_or("–".into(), |c| {
                        format!("{} of {}", c.best_or_tied, c.configs)
                    })
                }));
                cells
            })
            .collect();
        let right: Vec<bool> = (0..header.len()).map(|i| i >= 1).collect();
        format!(
            "# {} summary\n\n{}Mean ± population std over configurations of the \
             per-configuration means. ×f best or tied: of the method's configurations \
             prioritising one objective by f, those best on that objective's sub-reward among \
             the method's configurations or within the interval of the best (see the \
             table's prompt table).\n\n",
            task_title(self.task),
            split_line(&self.split)
        ) + &markdown_table(&header, &right, &rows)
    }

    /// CSV: `method,configs,success_mean,success_std,<spl|plopl>_mean,<spl|plopl>_std`;
    /// ObjectNav adds `oracle_stop_success_mean,oracle_stop_success_std,stopped_wrong_mean,
    /// stopped_wrong_std` (empty where the records lack the failure flags); then
    /// `safety_per_step_mean,safety_per_step_std,collisions_per_step_mean,
    /// collisions_per_step_std`, ObjectNav `give_up_mean,give_up_std`, and for each of the
    /// task's [`standard_factors`] f `prompt_xf_best_or_tied,prompt_xf_configs` (empty without
    /// prompts); then `split`.
    pub fn to_csv(&self) -> String {
        let failures = has_failures(self.task);
        let factors = standard_factors(self.task);
        let mut keys = vec!["success", self.second.key()];
        if failures {
            keys.extend([ORACLE_KEY, mode_key(FailureMode::StoppedWrong)]);
        }
        let mut added: Vec<&str> = PER_STEP_KEYS.to_vec();
        if failures {
            added.push(GIVE_UP_KEY);
        }
        let mut header = vec!["method".to_string(), "configs".to_string()];
        header.extend(
            keys.iter()
                .chain(&added)
                .flat_map(|k| [format!("{k}_mean"), format!("{k}_std")]),
        );
        header.extend(factors.iter().flat_map(|f| {
            [
                format!("prompt_x{f}_best_or_tied"),
                format!("prompt_x{f}_configs"),
            ]
        }));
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
            f.extend(fields(Some(r.safety_per_step)));
            f.extend(fields(Some(r.collisions_per_step)));
            if failures {
                f.extend(fields(r.give_up));
            }
            for factor in factors {
                f.extend(
                    r.prompt_count(factor)
                        .map_or([String::new(), String::new()], |c| {
                            [c.best_or_tied.to_string(), c.configs.to_string()]
                        }),
                );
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
        Ok(write_report(
            dir,
            stem,
            self,
            &self.to_markdown(),
            &self.to_csv(),
        )?)
    }
}
