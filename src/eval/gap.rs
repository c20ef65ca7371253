//! The gap between promptable methods and a Prioritized set of dedicated policies, one per
//! configuration (`docs/metrics.md#promptable-against-the-dedicated-set`): the ratio of their
//! hypervolumes over the per-configuration means, against the MORL report's reference point,
//! and, per prioritised configuration, where the promptable method's mean sub-reward of the
//! prioritised objective lies against the dedicated policy's interval.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::pareto::MorlReport;
use super::tables::{
    estimate_fields, estimate_header, interval_text, split_line, task_title, Column, Estimate, Row,
    Table, TableError,
};
use super::text::{csv_line, fixed, markdown_table, write_report};
use crate::task::{Objective, TaskKind};

/// Where a value lies against an interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Position {
    /// Below its low end.
    Below,
    /// Within it, ends included.
    Inside,
    /// Above its high end.
    Above,
}

impl Position {
    /// Where `value` lies against the interval of `e`.
    pub fn of(value: f64, e: Estimate) -> Position {
        if value < e.ci_low {
            Position::Below
        } else if value > e.ci_high {
            Position::Above
        } else {
            Position::Inside
        }
    }

    /// The word used in Markdown and CSV (`below`, `inside`, `above`).
    pub fn name(self) -> &'static str {
        match self {
            Position::Below => "below",
            Position::Inside => "inside",
            Position::Above => "above",
        }
    }
}

/// One prioritised configuration played by both methods.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConfigGap {
    /// Configuration name (of the promptable method's row).
    pub config: String,
    /// The prioritised objective.
    pub objective: Objective,
    /// Its factor.
    pub factor: f64,
    /// The promptable method's sub-reward of `objective` in this configuration.
    pub promptable: Estimate,
    /// The dedicated policy's.
    pub prioritized: Estimate,
    /// Where the promptable mean lies against the dedicated policy's interval.
    pub position: Position,
}

/// One method against the dedicated set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gap {
    /// The method.
    pub promptable: String,
    /// Hypervolume of its per-configuration mean points.
    pub promptable_hypervolume: f64,
    /// Hypervolume of the dedicated set's.
    pub prioritized_hypervolume: f64,
    /// `promptable_hypervolume / prioritized_hypervolume`.
    pub hypervolume_ratio: f64,
    /// Its prioritised configurations that the dedicated set has too (same objective and
    /// factor), in table order.
    pub configs: Vec<ConfigGap>,
}

/// Every other method of a table against its Prioritized set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GapReport {
    /// Version of the JSON layout.
    pub schema_version: u32,
    /// The task.
    pub task: TaskKind,
    /// The records' episode list, as [`Table::split`].
    pub split: String,
    /// The Prioritized set's method name.
    pub prioritized: String,
    /// Confidence level of the intervals.
    pub confidence: f64,
    /// Objectives of the hypervolume's coordinates, as [`MorlReport::objectives`].
    pub objectives: Vec<Objective>,
    /// The hypervolume reference point, [`MorlReport::reference`].
    pub reference: Vec<f64>,
    /// One entry per other method, by name.
    pub gaps: Vec<Gap>,
}

/// The prioritised rows of `method` that `prioritized`'s rows match (same objective and
/// factor), with where the method's mean lies.
fn config_gaps<'a>(table: &'a Table, method: &'a str, prioritized: &'a str) -> Vec<ConfigGap> {
    let rows = |m: &'a str| table.rows.iter().filter(move |r: &&Row| r.method == m);
    let sub_reward = |r: &Row, o: Objective| r.cell(Column::SubReward(o)).map(|c| c.raw);
    rows(method)
        .filter_map(|r| {
            let (objective, factor) = (r.prioritized?, r.factor?);
            let dedicated = rows(prioritized)
                .find(|d| d.prioritized == Some(objective) && d.factor == Some(factor))?;
            let (promptable, prioritized) =
                (sub_reward(r, objective)?, sub_reward(dedicated, objective)?);
            Some(ConfigGap {
                config: r.config.clone(),
                objective,
                factor,
                promptable,
                prioritized,
                position: Position::of(promptable.mean, prioritized),
            })
        })
        .collect()
}

/// Every method of `table` other than `prioritized` (the Prioritized set of dedicated
/// policies) against it, with the hypervolumes of `morl` (the MORL report of the same table);
/// `None` when the table has no method `prioritized` or no other method.
pub fn gap_report(table: &Table, morl: &MorlReport, prioritized: &str) -> Option<GapReport> {
    let hypervolume = |m: &str| {
        morl.per_config
            .iter()
            .find(|x| x.method == m)
            .map(|x| x.hypervolume)
    };
    let dedicated = hypervolume(prioritized)?;
    let gaps: Vec<Gap> = morl
        .per_config
        .iter()
        .filter(|m| m.method != prioritized)
        .map(|m| Gap {
            promptable: m.method.clone(),
            promptable_hypervolume: m.hypervolume,
            prioritized_hypervolume: dedicated,
            hypervolume_ratio: m.hypervolume / dedicated,
            configs: config_gaps(table, &m.method, prioritized),
        })
        .collect();
    (!gaps.is_empty()).then(|| GapReport {
        schema_version: 1,
        task: table.task,
        split: table.split.clone(),
        prioritized: prioritized.to_string(),
        confidence: table.bootstrap.confidence,
        objectives: morl.objectives.clone(),
        reference: morl.reference.clone(),
        gaps,
    })
}

impl GapReport {
    /// Markdown: per method, the hypervolume ratio and a table of its prioritised
    /// configurations against the dedicated policies' intervals.
    pub fn to_markdown(&self) -> String {
        let pct = fixed(self.confidence * 100.0, 0);
        let names: Vec<&str> = self.objectives.iter().map(|o| o.short()).collect();
        let reference: Vec<String> = self.reference.iter().map(|&v| fixed(v, 3)).collect();
        let mut out = format!(
            "# {} against {}\n\n{}Hypervolume ratio: the hypervolume of a method's \
             per-configuration mean points over that of {}'s, both against the MORL report's \
             reference point ({}; objectives {}). Per prioritised configuration both have: the \
             method's mean sub-reward of the prioritised objective [{pct} % interval] against \
             the dedicated policy's, and whether that mean lies below, inside or above the \
             dedicated policy's interval.\n",
            task_title(self.task),
            self.prioritized,
            split_line(&self.split),
            self.prioritized,
            reference.join(", "),
            names.join(", "),
        );
        let header = [
            "Configuration",
            "Objective",
            "Method",
            self.prioritized.as_str(),
            "Position",
        ]
        .map(String::from);
        for g in &self.gaps {
            out += &format!(
                "\n## {}\n\nHypervolume ratio: {} ({} / {}).\n\n",
                g.promptable,
                fixed(g.hypervolume_ratio, 4),
                fixed(g.promptable_hypervolume, 4),
                fixed(g.prioritized_hypervolume, 4),
            );
            let rows: Vec<Vec<String>> = g
                .configs
                .iter()
                .map(|c| {
                    vec![
                        c.config.clone(),
                        c.objective.short().to_string(),
                        interval_text(Some(c.promptable), 3),
                        interval_text(Some(c.prioritized), 3),
                        c.position.name().to_string(),
                    ]
                })
                .collect();
            out += &markdown_table(&header, &[false, false, true, true, false], &rows);
        }
        out
    }

    /// CSV: one line per (method, configuration), or one with the configuration fields empty
    /// for a method without one: `promptable`, `prioritized`, `promptable_hypervolume`,
    /// `prioritized_hypervolume`, `hypervolume_ratio`, `config`, `objective`, `factor`,
    /// `promptable_mean`, `promptable_ci_low`, `promptable_ci_high`, the same three for
    /// `prioritized`, `position` (`below`, `inside`, `above`), then `split`.
    pub fn to_csv(&self) -> String {
        let mut header: Vec<String> = [
            "promptable",
            "prioritized",
            "promptable_hypervolume",
            "prioritized_hypervolume",
            "hypervolume_ratio",
            "config",
            "objective",
            "factor",
        ]
        .map(String::from)
        .to_vec();
        header.extend(estimate_header("promptable"));
        header.extend(estimate_header("prioritized"));
        header.extend(["position", "split"].map(String::from));
        let mut out = csv_line(&header);
        for g in &self.gaps {
            let lead = [
                g.promptable.clone(),
                self.prioritized.clone(),
                g.promptable_hypervolume.to_string(),
                g.prioritized_hypervolume.to_string(),
                g.hypervolume_ratio.to_string(),
            ];
            let configs: Vec<Option<&ConfigGap>> = if g.configs.is_empty() {
                vec![None]
            } else {
                g.configs.iter().map(Some).collect()
            };
            for c in configs {
                let mut f = lead.to_vec();
                f.extend([
                    c.map_or(String::new(), |c| c.config.clone()),
                    c.map_or(String::new(), |c| c.objective.short().to_string()),
                    c.map_or(String::new(), |c| c.factor.to_string()),
                ]);
                f.extend(estimate_fields(c.map(|c| c.promptable)));
                f.extend(estimate_fields(c.map(|c| c.prioritized)));
                f.push(c.map_or(String::new(), |c| c.position.name().to_string()));
                f.push(self.split.clone());
                out += &csv_line(&f);
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::pareto::{morl_report, MorlOptions};
    use crate::eval::record::fixtures::objectnav;
    use crate::eval::record::EpisodeRecord;
    use crate::eval::tables::{aggregate, MethodMap, TableOptions};
    use crate::eval::text::json_text;
    use Objective::*;

    /// Two episodes per configuration; sub-rewards in weight order (TE, PE, HE, S, OE) with S
    /// −1 and OE 1 throughout; `spread` added to and taken from the prioritised objective in
    /// the two episodes (so its mean stays and a 2-episode interval spans ±spread).
    fn method(
        policy: &str,
        rows: &[(&str, Option<Objective>, [f64; 3], f64)],
    ) -> Vec<EpisodeRecord> {
        let mut recs = Vec::new();
        for &(config, o, [te, pe, he], spread) in rows {
            for (i, d) in [-spread, spread].into_iter().enumerate() {
                let mut sub = [te, pe, he, -1.0, 1.0];
                if let Some(o) = o {
                    let k = TaskKind::ObjectNav
                        .objectives()
                        .iter()
                        .position(|&x| x == o)
                        .unwrap();
                    sub[k] += d;
                }
                let r = objectnav(policy, config, &format!("e{i}"), 1.0, sub);
                recs.push(match o {
                    Some(o) => r.prioritized(o, 10.0),
                    None => r,
                });
            }
        }
        recs
    }

    /// Means (TE, PE, HE): promptable uniform (−2, 1, 2), TE x10 (−1.2, 1, 1), PE x10
    /// (−2.5, 1, 1), HE x10 (−2, 1, 4.2); dedicated uniform (−2, 1, 2), TE x10 (−0.5, 1, 1)
    /// with TE ± 0.5, PE x10 (−2.5, 0, 1) with PE ± 0.5, HE x10 (−2, 1, 4) with HE ± 0.5.
    fn records() -> Vec<EpisodeRecord> {
        let mut recs = method(
            "pb",
            &[
                ("uniform", None, [-2.0, 1.0, 2.0], 0.0),
                ("TE x10", Some(TimeEfficiency), [-1.2, 1.0, 1.0], 0.0),
                ("PE x10", Some(PathEfficiency), [-2.5, 1.0, 1.0], 0.0),
                ("HE x10", Some(HouseExploration), [-2.0, 1.0, 4.2], 0.0),
            ],
        );
        recs.extend(method(
            "baseline:set",
            &[
                ("uniform", None, [-2.0, 1.0, 2.0], 0.0),
                ("TE x10", Some(TimeEfficiency), [-0.5, 1.0, 1.0], 0.5),
                ("PE x10", Some(PathEfficiency), [-2.5, 0.0, 1.0], 0.5),
                ("HE x10", Some(HouseExploration), [-2.0, 1.0, 4.0], 0.5),
            ],
        ));
        recs
    }

    fn report() -> (Table, GapReport) {
        let recs = records();
        let methods: MethodMap = [
            ("pb", "Promptable Behaviors"),
            ("baseline:set", "Prioritized EmbCLIP"),
        ]
        .into_iter()
        .collect();
        let table = aggregate(&recs, &methods, &TableOptions::default()).unwrap();
        // S and OE are constant, and PE only falls below 1 in dominated points, so with this
        // reference the volumes are the (TE, HE) areas above (−3, 0)
        let options = MorlOptions {
            reference: Some(vec![-3.0, 0.0, 0.0, -2.0, 0.0]),
            ..Default::default()
        };
        let morl = morl_report(&table, &recs, &methods, &options).unwrap();
        let gap = gap_report(&table, &morl, "Prioritized EmbCLIP").unwrap();
        (table, gap)
    }

    #[test]
    fn hypervolume_ratio_and_positions_by_hand() {
        let (table, r) = report();
        assert_eq!(r.gaps.len(), 1);
        let g = &r.gaps[0];
        assert_eq!(g.promptable, "Promptable Behaviors");
        // shifted (TE, HE) fronts: promptable (1.8, 1) and (1, 4.2): 1.8 + 1 · 3.2 = 5;
        // dedicated (2.5, 1) and (1, 4): 2.5 + 1 · 3 = 5.5
        assert!((g.promptable_hypervolume - 5.0).abs() < 1e-12, "{g:?}");
        assert!((g.prioritized_hypervolume - 5.5).abs() < 1e-12, "{g:?}");
        assert!((g.hypervolume_ratio - 10.0 / 11.0).abs() < 1e-12, "{g:?}");
        let positions: Vec<(&str, Objective, Position)> = g
            .configs
            .iter()
            .map(|c| (c.config.as_str(), c.objective, c.position))
            .collect();
        // TE −1.2 under [−1, 0]; PE 1 over [−0.5, 0.5]; HE 4.2 within [3.5, 4.5]
        assert_eq!(
            positions,
            [
                ("TE x10", TimeEfficiency, Position::Below),
                ("PE x10", PathEfficiency, Position::Above),
                ("HE x10", HouseExploration, Position::Inside),
            ]
        );
        let te = &g.configs[0];
        assert_eq!((te.prioritized.ci_low, te.prioritized.ci_high), (-1.0, 0.0));
        assert_eq!(te.promptable.mean, -1.2);
        // no dedicated set of that name, or no other method: no report
        let morl = morl_report(
            &table,
            &records(),
            &MethodMap::new(),
            &MorlOptions::default(),
        )
        .unwrap();
        assert!(gap_report(&table, &morl, "nobody").is_none());
        assert_eq!(Position::of(1.0, te.prioritized), Position::Above);
        assert_eq!(Position::of(0.0, te.prioritized), Position::Inside);
    }

    #[test]
    fn gap_report_markdown_csv_and_json() {
        let (_, r) = report();
        let md = r.to_markdown();
        assert!(
            md.contains("# ObjectNav against Prioritized EmbCLIP"),
            "{md}"
        );
        assert!(
            md.contains("## Promptable Behaviors\n\nHypervolume ratio: 0.9091 (5.0000 / 5.5000)."),
            "{md}"
        );
        assert!(
            md.contains(
                "| TE x10 | TE | -1.200 [-1.200, -1.200] | -0.500 [-1.000, 0.000] | below |"
            ),
            "{md}"
        );
        let csv = r.to_csv();
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        assert_eq!(head.len(), 16);
        let lines: Vec<BTreeMapLine> = csv.lines().skip(1).map(|l| line(&head, l)).collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[1]["config"], "PE x10");
        assert_eq!(lines[1]["objective"], "PE");
        assert_eq!(lines[1]["position"], "above");
        assert_eq!(lines[1]["prioritized_ci_high"], "0.5");
        assert_eq!(lines[2]["split"], "val@1");
        let ratio: f64 = lines[0]["hypervolume_ratio"].parse().unwrap();
        assert!((ratio - 10.0 / 11.0).abs() < 1e-12);
        let json: serde_json::Value = serde_json::from_str(&json_text(&r)).unwrap();
        assert_eq!(json["gaps"][0]["configs"][2]["position"], "inside");
        assert_eq!(json["prioritized"], "Prioritized EmbCLIP");
        assert_eq!(json["reference"][0], -3.0);
    }

    type BTreeMapLine<'a> = std::collections::BTreeMap<&'a str, &'a str>;

    fn line<'a>(head: &[&'a str], l: &'a str) -> BTreeMapLine<'a> {
        head.iter().copied().zip(l.split(',')).collect()
    }
}
