//! A table as Markdown, CSV and JSON.

use super::*;

pub(super) fn prioritized_label(row: &Row) -> String {
    match (row.prioritized, row.factor) {
        (Some(o), Some(f)) => format!("{} ×{f}", o.short()),
        _ => "–".into(),
    }
}

/// The Markdown headers of a row's identity.
pub(super) const LEAD: [&str; 4] = ["Method", "Configuration", "Prioritized", "Episodes"];

/// A row's identity cells, under [`LEAD`].
pub(super) fn lead_cells(row: &Row) -> Vec<String> {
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
    /// the normalisation ranges under it; then safety and collisions per step; ObjectNav
    /// tables have the oracle-stop success after Success and a failure breakdown (with the
    /// give-up share); last the prompt table, when a method has one.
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
        out += &self.per_step_markdown(&pct);
        if failures {
            out += &self.failures_markdown(&pct);
        }
        out += &self.prompt_markdown(&pct);
        out
    }

    /// The per-step section of the Markdown report: safety and collisions per step.
    pub(super) fn per_step_markdown(&self, pct: &str) -> String {
        let mut header: Vec<String> = LEAD.map(String::from).to_vec();
        header.extend(PER_STEP_HEADERS.map(String::from));
        let right: Vec<bool> = (0..header.len()).map(|i| i >= 3).collect();
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| {
                let mut cells = lead_cells(r);
                cells.extend(r.per_step().map(|e| interval_text(Some(e), 4)));
                cells
            })
            .collect();
        format!(
            "\n## Safety and collisions per step\n\nOver each row's episodes: the sum of the \
             safety sub-reward over the sum of the episode lengths, and the sum of the \
             collisions over the sum of the episode lengths (ratios of means) [{pct} % \
             interval, from the resamples above].\n\n"
        ) + &markdown_table(&header, &right, &rows)
    }

    /// The failure-breakdown section of the Markdown report.
    pub(super) fn failures_markdown(&self, pct: &str) -> String {
        let mut header: Vec<String> = LEAD.map(String::from).to_vec();
        header.extend(FailureMode::ALL.iter().map(|&m| mode_header(m)));
        header.push(GIVE_UP_HEADER.into());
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
                cells.push(interval_text(r.failures.as_ref().map(|f| f.give_up), 3));
                cells
            })
            .collect();
        format!(
            "\n## Failure breakdown\n\nShare of each row's episodes in each category [{pct} % \
             interval, from the resamples above]; the five shares sum to 1. Success: End with \
             the success condition holding. Never saw a goal / Saw, never reached / Reached, \
             did not stop: cut without End (step limit or simulator warning) with no goal pixel \
             ever in view / a goal seen but the success condition never holding / the success \
             condition holding at some state. Stopped wrong: End away from the goal. {GIVE_UP_HEADER} \
             (not a sixth category, a part of Stopped wrong): End away from the goal with no \
             goal instance ever seen. Rows whose records predate the failure flags show \
             –.\n\n"
        ) + &markdown_table(&header, &right, &rows)
    }

    pub(super) fn sub_reward_headers(&self) -> Vec<&'static str> {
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
    /// failure flags. Then every table has `safety_per_step` and `collisions_per_step` (the
    /// same three fields each); ObjectNav tables `give_up` (the same three, empty as the
    /// shares); and every table the row's prompt (empty without one): `prompt_rank`,
    /// `prompt_configs`, `prompt_best_other`, `prompt_pairs`, `prompt_difference_mean`,
    /// `prompt_difference_ci_low`, `prompt_difference_ci_high`, `prompt_best_or_tied`,
    /// `prompt_wins`, `prompt_ties`, `prompt_losses`. The last field is the table's `split`.
    /// Numbers in shortest round-trip form.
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
        header.extend(PER_STEP_KEYS.iter().flat_map(|k| estimate_header(k)));
        if failures {
            header.extend(estimate_header(GIVE_UP_KEY));
        }
        header.extend(PROMPT_KEYS.map(String::from));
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
            f.extend(
                r.per_step()
                    .into_iter()
                    .flat_map(|e| estimate_fields(Some(e))),
            );
            if failures {
                f.extend(estimate_fields(r.failures.as_ref().map(|x| x.give_up)));
            }
            f.extend(prompt_fields(r.prompt.as_ref()));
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
        Ok(write_report(
            dir,
            stem,
            self,
            &self.to_markdown(),
            &self.to_csv(),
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
        Summary {
            schema_version: 1,
            task: self.task,
            split: self.split.clone(),
            second,
            rows: by_method
                .into_iter()
                .map(|(method, rows)| SummaryRow::of(method, &rows, second, &self.prompt_counts))
                .collect(),
        }
    }
}
