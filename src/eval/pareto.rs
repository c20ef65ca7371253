//! Pareto fronts and multi-objective RL metrics over sub-reward vectors (maximisation).
//!
//! - [`non_dominated`]: indices of the front, any dimension.
//! - [`hypervolume`]: exact, with an explicit reference point: a sweep in 2-D and the WFG
//!   recursion (While, Bradstreet and Barone 2012: exclusive volumes of limit sets) above, fast
//!   for a few hundred points in 5-D.
//! - [`expected_utility`]: EUM as in morl-baselines: the mean over weight samples of the best
//!   `w · r` over the points.
//! - [`sparsity`]: as in morl-baselines: per objective, sort the front's values and add the
//!   squared gaps between neighbours; sum over objectives and divide by (points − 1).
//! - Points from records: per (method, configuration) means ([`config_mean_points`], via a
//!   [`Table`]) or one per episode ([`episode_points`]); [`morl_report`] puts it together with
//!   a stated reference point.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::configs::dirichlet_sweep;
use super::record::{EpisodeRecord, RecordKey};
use super::tables::{split_line, task_title, Column, MethodMap, Table};
use super::text::{fixed, json_text, markdown_table, write_files};
use crate::task::{Objective, TaskKind};

/// Why a metric could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ParetoError {
    /// Points (or weights, or the reference) of different dimensions.
    #[error("dimension mismatch: expected {expected}, got {got}")]
    Dimension {
        /// The first point's dimension.
        expected: usize,
        /// The offending length.
        got: usize,
    },
    /// A NaN or infinite coordinate.
    #[error("coordinate {index} is not finite ({value})")]
    NotFinite {
        /// Index of the coordinate.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Zero-dimensional points, or no weights for the expected utility.
    #[error("{0}")]
    Empty(&'static str),
    /// A record lacks a sub-reward.
    #[error("record (policy '{}', config '{}', episode '{}') has no sub-reward '{objective}'", key.0, key.1, key.2)]
    MissingSubReward {
        /// The record.
        key: RecordKey,
        /// The objective name.
        objective: &'static str,
    },
    /// A report file could not be written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

/// Checks that every vector has length `d` and finite entries.
fn check(vectors: &[Vec<f64>], d: usize) -> Result<(), ParetoError> {
    for v in vectors {
        if v.len() != d {
            return Err(ParetoError::Dimension {
                expected: d,
                got: v.len(),
            });
        }
        if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(ParetoError::NotFinite { index, value });
        }
    }
    Ok(())
}

/// Whether `a` dominates `b` (maximisation): no worse anywhere, better somewhere.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x >= y) && a.iter().zip(b).any(|(x, y)| x > y)
}

/// Indices (ascending) of the non-dominated points; of equal points only the first is kept.
pub fn non_dominated(points: &[Vec<f64>]) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            points
                .iter()
                .enumerate()
                .all(|(j, q)| !(dominates(q, &points[i]) || (j < i && q == &points[i])))
        })
        .collect()
}

/// The non-dominated points themselves (see [`non_dominated`]).
pub fn front(points: &[Vec<f64>]) -> Vec<Vec<f64>> {
    non_dominated(points)
        .into_iter()
        .map(|i| points[i].clone())
        .collect()
}

/// Exact hypervolume dominated by `points` and bounded below by `reference` (maximisation).
/// Points that do not exceed the reference in every coordinate add nothing.
///
/// # Errors
/// Points of another dimension than the reference, non-finite coordinates, or a
/// zero-dimensional reference.
pub fn hypervolume(points: &[Vec<f64>], reference: &[f64]) -> Result<f64, ParetoError> {
    let d = reference.len();
    if d == 0 {
        return Err(ParetoError::Empty("zero-dimensional reference point"));
    }
    check(points, d)?;
    check(&[reference.to_vec()], d)?;
    // shift so the reference is the origin; keep the points that span a box
    let shifted: Vec<Vec<f64>> = points
        .iter()
        .map(|p| p.iter().zip(reference).map(|(x, r)| x - r).collect())
        .filter(|p: &Vec<f64>| p.iter().all(|&x| x > 0.0))
        .collect();
    Ok(wfg(front(&shifted)))
}

/// Volume of the union of the boxes `[0, p]` of positive, mutually non-dominated points.
fn wfg(mut pts: Vec<Vec<f64>>) -> f64 {
    let Some(d) = pts.first().map(Vec::len) else {
        return 0.0;
    };
    match d {
        1 => pts.iter().map(|p| p[0]).fold(0.0, f64::max),
        2 => {
            // sweep from the largest x: each point adds the strip above the best y so far
            pts.sort_by(|a, b| b[0].total_cmp(&a[0]));
            let mut top = 0.0;
            let mut area = 0.0;
            for p in &pts {
                if p[1] > top {
                    area += p[0] * (p[1] - top);
                    top = p[1];
                }
            }
            area
        }
        _ => {
            // sorting by the last objective keeps the limit sets small
            pts.sort_by(|a, b| b[d - 1].total_cmp(&a[d - 1]));
            (0..pts.len())
                .map(|k| {
                    let inclusive: f64 = pts[k].iter().product();
                    let limit: Vec<Vec<f64>> = pts[k + 1..]
                        .iter()
                        .map(|q| q.iter().zip(&pts[k]).map(|(a, b)| a.min(*b)).collect())
                        .collect();
                    inclusive - wfg(front(&limit))
                })
                .sum()
        }
    }
}

/// Expected utility (EUM): the mean over `weights` of `max_p w · p`.
///
/// # Errors
/// No points or no weights, mismatched dimensions, or non-finite values.
pub fn expected_utility(points: &[Vec<f64>], weights: &[Vec<f64>]) -> Result<f64, ParetoError> {
    let d = points
        .first()
        .ok_or(ParetoError::Empty("expected utility of no points"))?
        .len();
    if weights.is_empty() {
        return Err(ParetoError::Empty("expected utility needs weights"));
    }
    check(points, d)?;
    check(weights, d)?;
    let best = |w: &Vec<f64>| {
        points
            .iter()
            .map(|p| p.iter().zip(w).map(|(a, b)| a * b).sum::<f64>())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    Ok(weights.iter().map(best).sum::<f64>() / weights.len() as f64)
}

/// Sparsity of a front (morl-baselines): `Σ_objectives Σ_i (s_{i+1} − s_i)² / (n − 1)` with
/// `s` the sorted values of that objective; 0 for fewer than two points. Pass the front, not
/// all points.
///
/// # Errors
/// Mismatched dimensions or non-finite values.
pub fn sparsity(front: &[Vec<f64>]) -> Result<f64, ParetoError> {
    let Some(d) = front.first().map(Vec::len) else {
        return Ok(0.0);
    };
    check(front, d)?;
    if front.len() < 2 {
        return Ok(0.0);
    }
    let mut total = 0.0;
    for k in 0..d {
        let mut v: Vec<f64> = front.iter().map(|p| p[k]).collect();
        v.sort_by(f64::total_cmp);
        total += v.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>();
    }
    Ok(total / (front.len() - 1) as f64)
}

/// One point: a sub-reward vector labelled by where it came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// Method name.
    pub method: String,
    /// Configuration name.
    pub config: String,
    /// The episode, for per-episode points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub episode_id: Option<String>,
    /// Values of the chosen objectives, in the order asked for.
    pub values: Vec<f64>,
}

/// One point per table row: the row's mean sub-rewards of `objectives`.
pub fn config_mean_points(table: &Table, objectives: &[Objective]) -> Vec<Point> {
    table
        .rows
        .iter()
        .map(|r| Point {
            method: r.method.clone(),
            config: r.config.clone(),
            episode_id: None,
            values: objectives
                .iter()
                .filter_map(|&o| r.cell(Column::SubReward(o)).map(|c| c.raw.mean))
                .collect(),
        })
        .collect()
}

/// One point per record: its sub-rewards of `objectives`.
///
/// # Errors
/// A record lacks one of the sub-rewards.
pub fn episode_points(
    records: &[EpisodeRecord],
    methods: &MethodMap,
    objectives: &[Objective],
) -> Result<Vec<Point>, ParetoError> {
    records
        .iter()
        .map(|r| {
            let values = objectives
                .iter()
                .map(|o| {
                    r.sub_rewards
                        .get(o.name())
                        .copied()
                        .ok_or(ParetoError::MissingSubReward {
                            key: r.key(),
                            objective: o.name(),
                        })
                })
                .collect::<Result<Vec<f64>, _>>()?;
            Ok(Point {
                method: methods.method(&r.policy).to_string(),
                config: r.config.clone(),
                episode_id: Some(r.episode_id.clone()),
                values,
            })
        })
        .collect()
}

/// A reference point below all `points`: per coordinate, the minimum minus `margin` times
/// the range (or minus `margin` where the range is 0).
///
/// # Errors
/// No points, mismatched dimensions, or non-finite values.
pub fn reference_below(points: &[Vec<f64>], margin: f64) -> Result<Vec<f64>, ParetoError> {
    let d = points
        .first()
        .ok_or(ParetoError::Empty("reference point of no points"))?
        .len();
    check(points, d)?;
    Ok((0..d)
        .map(|k| {
            let lo = points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
            let hi = points
                .iter()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max);
            let span = if hi > lo { hi - lo } else { 1.0 };
            lo - margin * span
        })
        .collect())
}

/// Settings of [`morl_report`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MorlOptions {
    /// Number of Dirichlet(1) weight samples for the expected utility (default 100).
    pub eum_samples: usize,
    /// Seed of those samples (default 0).
    pub seed: u64,
    /// The hypervolume reference point in the task's objective order; `None` (default) takes
    /// [`reference_below`] the per-episode points with a margin of 0.1.
    pub reference: Option<Vec<f64>>,
}

impl Default for MorlOptions {
    fn default() -> Self {
        MorlOptions {
            eum_samples: 100,
            seed: 0,
            reference: None,
        }
    }
}

/// MORL metrics of one method's points.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MorlMetrics {
    /// Method name.
    pub method: String,
    /// Number of points.
    pub points: usize,
    /// Number of non-dominated points.
    pub front_size: usize,
    /// Hypervolume against the report's reference point.
    pub hypervolume: f64,
    /// Expected utility over the report's weight samples.
    pub expected_utility: f64,
    /// Sparsity of the front.
    pub sparsity: f64,
}

/// MORL metrics of every method over all sub-rewards of the task (weight order), on
/// per-configuration means and on per-episode points.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MorlReport {
    /// Version of the JSON layout.
    pub schema_version: u32,
    /// The task.
    pub task: TaskKind,
    /// The records' episode list, as [`Table::split`].
    pub split: String,
    /// Objectives, in order of the coordinates.
    pub objectives: Vec<Objective>,
    /// The hypervolume reference point.
    pub reference: Vec<f64>,
    /// Settings used.
    pub options: MorlOptions,
    /// Metrics of the per-configuration mean points, by method.
    pub per_config: Vec<MorlMetrics>,
    /// Metrics of the per-episode points, by method.
    pub per_episode: Vec<MorlMetrics>,
}

fn metrics_by_method(
    points: &[Point],
    reference: &[f64],
    weights: &[Vec<f64>],
) -> Result<Vec<MorlMetrics>, ParetoError> {
    let mut methods: Vec<&str> = points.iter().map(|p| p.method.as_str()).collect();
    methods.sort_unstable();
    methods.dedup();
    methods
        .into_iter()
        .map(|m| {
            let values: Vec<Vec<f64>> = points
                .iter()
                .filter(|p| p.method == m)
                .map(|p| p.values.clone())
                .collect();
            let f = front(&values);
            Ok(MorlMetrics {
                method: m.to_string(),
                points: values.len(),
                front_size: f.len(),
                hypervolume: hypervolume(&f, reference)?,
                expected_utility: expected_utility(&values, weights)?,
                sparsity: sparsity(&f)?,
            })
        })
        .collect()
}

/// Computes the MORL metrics of every method of `table` (built from `records` with the same
/// `methods`).
///
/// # Errors
/// No records, a record without a sub-reward, a reference point of the wrong length, or
/// zero weight samples.
pub fn morl_report(
    table: &Table,
    records: &[EpisodeRecord],
    methods: &MethodMap,
    options: &MorlOptions,
) -> Result<MorlReport, ParetoError> {
    let task = table.task;
    let objectives = task.objectives().to_vec();
    let episodes = episode_points(records, methods, &objectives)?;
    let episode_values: Vec<Vec<f64>> = episodes.iter().map(|p| p.values.clone()).collect();
    let reference = match &options.reference {
        Some(r) => r.clone(),
        None => reference_below(&episode_values, 0.1)?,
    };
    let weights: Vec<Vec<f64>> = dirichlet_sweep(task, options.eum_samples, options.seed)
        .into_iter()
        .map(|c| c.weights.as_slice().to_vec())
        .collect();
    let configs = config_mean_points(table, &objectives);
    Ok(MorlReport {
        schema_version: 1,
        task,
        split: table.split.clone(),
        per_config: metrics_by_method(&configs, &reference, &weights)?,
        per_episode: metrics_by_method(&episodes, &reference, &weights)?,
        objectives,
        reference,
        options: options.clone(),
    })
}

impl MorlReport {
    /// Markdown: the reference point and settings, then one table per point kind.
    pub fn to_markdown(&self) -> String {
        let names: Vec<&str> = self.objectives.iter().map(|o| o.short()).collect();
        let reference: Vec<String> = self.reference.iter().map(|&v| fixed(v, 3)).collect();
        let mut out = format!(
            "# {} MORL metrics\n\n{}Objectives ({}), sub-reward sums, maximised. Hypervolume \
             reference point ({}). Expected utility over {} Dirichlet(1) weight samples \
             (seed {}). Sparsity of each method's front.\n",
            task_title(self.task),
            split_line(&self.split),
            names.join(", "),
            reference.join(", "),
            self.options.eum_samples,
            self.options.seed,
        );
        let header = [
            "Method",
            "Points",
            "Front",
            "Hypervolume",
            "EUM",
            "Sparsity",
        ]
        .map(String::from);
        for (title, metrics) in [
            ("Per-configuration means", &self.per_config),
            ("Per-episode points", &self.per_episode),
        ] {
            let rows: Vec<Vec<String>> = metrics
                .iter()
                .map(|m| {
                    vec![
                        m.method.clone(),
                        m.points.to_string(),
                        m.front_size.to_string(),
                        fixed(m.hypervolume, 4),
                        fixed(m.expected_utility, 4),
                        fixed(m.sparsity, 4),
                    ]
                })
                .collect();
            out += &format!("\n## {title}\n\n");
            out += &markdown_table(&header, &[false, true, true, true, true, true], &rows);
        }
        out
    }

    /// Writes `<stem>.md` and `<stem>.json` into `dir` and returns their paths.
    ///
    /// # Errors
    /// A file cannot be written.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, ParetoError> {
        Ok(write_files(
            dir,
            stem,
            &[("md", &self.to_markdown()), ("json", &json_text(self))],
        )?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::record::fixtures::objectnav;
    use crate::eval::tables::{aggregate, TableOptions};
    use rand::Rng;

    fn pts(v: &[&[f64]]) -> Vec<Vec<f64>> {
        v.iter().map(|p| p.to_vec()).collect()
    }

    /// Inclusion–exclusion over all subsets: exact and independent of WFG (small n only).
    fn brute_hv(points: &[Vec<f64>], r: &[f64]) -> f64 {
        let n = points.len();
        let mut total = 0.0;
        for mask in 1u32..(1 << n) {
            let mut corner: Vec<f64> = vec![f64::INFINITY; r.len()];
            for (i, p) in points.iter().enumerate() {
                if mask & (1 << i) != 0 {
                    for (c, &x) in corner.iter_mut().zip(p) {
                        *c = c.min(x);
                    }
                }
            }
            let vol: f64 = corner
                .iter()
                .zip(r)
                .map(|(c, r)| (c - r).max(0.0))
                .product();
            total += if mask.count_ones() % 2 == 1 {
                vol
            } else {
                -vol
            };
        }
        total
    }

    #[test]
    fn front_extraction_keeps_the_non_dominated() {
        let p = pts(&[
            &[1.0, 3.0],
            &[2.0, 2.0],
            &[1.0, 1.0],
            &[3.0, 1.0],
            &[2.0, 2.0],
            &[0.5, 3.0],
        ]);
        // (1,1) is dominated by (2,2); the second (2,2) is a repeat; (0.5,3) by (1,3)
        assert_eq!(non_dominated(&p), vec![0, 1, 3]);
        let p3 = pts(&[
            &[1.0, 0.0, 0.0],
            &[0.0, 1.0, 0.0],
            &[0.0, 0.0, 1.0],
            &[0.0, 0.0, 0.5],
        ]);
        assert_eq!(non_dominated(&p3), vec![0, 1, 2]);
        assert!(dominates(&[1.0, 1.0], &[1.0, 0.0]) && !dominates(&[1.0, 1.0], &[1.0, 1.0]));
    }

    #[test]
    fn hypervolume_by_hand_2d_and_3d() {
        let staircase = pts(&[&[1.0, 3.0], &[2.0, 2.0], &[3.0, 1.0]]);
        assert_eq!(hypervolume(&staircase, &[0.0, 0.0]).unwrap(), 6.0);
        // with reference (1, 1) only (2, 2) spans a box (1 × 1); (1, 3) and (3, 1) lie on
        // the reference lines and add nothing
        assert_eq!(hypervolume(&staircase, &[1.0, 1.0]).unwrap(), 1.0);
        // a dominated point and points below the reference change nothing
        let mut more = staircase.clone();
        more.extend(pts(&[&[1.5, 1.5], &[-1.0, 9.0]]));
        assert_eq!(hypervolume(&more, &[0.0, 0.0]).unwrap(), 6.0);
        // 3-D: three boxes of volume 6, pairwise overlaps of volume 2, common part 1:
        // 18 − 6 + 1 = 13
        let three = pts(&[&[1.0, 2.0, 3.0], &[2.0, 3.0, 1.0], &[3.0, 1.0, 2.0]]);
        assert_eq!(hypervolume(&three, &[0.0, 0.0, 0.0]).unwrap(), 13.0);
        // one box, shifted reference
        assert_eq!(
            hypervolume(&pts(&[&[2.0, 3.0, 4.0]]), &[1.0, 1.0, 1.0]).unwrap(),
            6.0
        );
        assert_eq!(hypervolume(&[], &[0.0, 0.0]).unwrap(), 0.0);
        assert!(matches!(
            hypervolume(&staircase, &[0.0, 0.0, 0.0]),
            Err(ParetoError::Dimension {
                expected: 3,
                got: 2
            })
        ));
        assert!(hypervolume(&pts(&[&[f64::NAN, 1.0]]), &[0.0, 0.0]).is_err());
    }

    #[test]
    fn wfg_matches_inclusion_exclusion_on_random_sets() {
        let mut rng = crate::seeding::rng(1, "test/hv", 0);
        for d in 3..=5 {
            for _ in 0..20 {
                let n = rng.random_range(1..=9);
                let p: Vec<Vec<f64>> = (0..n)
                    .map(|_| (0..d).map(|_| rng.random_range(0.0..1.0)).collect())
                    .collect();
                let r = vec![0.1; d];
                let (a, b) = (hypervolume(&p, &r).unwrap(), brute_hv(&p, &r));
                assert!((a - b).abs() < 1e-12, "d={d} n={n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn hypervolume_of_200_points_in_5d_completes() {
        // points on the positive unit sphere: all mutually non-dominated, the hard case
        let mut rng = crate::seeding::rng(2, "test/hv", 0);
        let p: Vec<Vec<f64>> = (0..200)
            .map(|_| {
                let v: Vec<f64> = (0..5).map(|_| rng.random_range(0.01..1.0)).collect();
                let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                v.iter().map(|x| x / norm).collect()
            })
            .collect();
        let hv = hypervolume(&p, &[0.0; 5]).unwrap();
        // inside the positive orthant of the unit ball (π²/60 ≈ 0.164), above the best box
        let best_box = p
            .iter()
            .map(|q| q.iter().product::<f64>())
            .fold(0.0, f64::max);
        assert!(
            hv > best_box && hv < std::f64::consts::PI.powi(2) / 60.0,
            "{hv}"
        );
    }

    #[test]
    fn expected_utility_and_sparsity_by_hand() {
        let p = pts(&[&[1.0, 3.0], &[3.0, 1.0]]);
        let w = pts(&[&[1.0, 0.0], &[0.0, 1.0], &[0.5, 0.5]]);
        // maxima 3, 3 and 2
        assert!((expected_utility(&p, &w).unwrap() - 8.0 / 3.0).abs() < 1e-12);
        assert!(expected_utility(&p, &[]).is_err());
        assert!(expected_utility(&p, &pts(&[&[1.0]])).is_err());
        // gaps 1, 1 per objective: (1 + 1 + 1 + 1) / (3 − 1) = 2
        let f = pts(&[&[1.0, 3.0], &[2.0, 2.0], &[3.0, 1.0]]);
        assert_eq!(sparsity(&f).unwrap(), 2.0);
        // uneven: x 0, 1, 3 → 1 + 4; y 3, 2, 0 → 1 + 4; 10 / 2 = 5
        assert_eq!(
            sparsity(&pts(&[&[0.0, 3.0], &[1.0, 2.0], &[3.0, 0.0]])).unwrap(),
            5.0
        );
        assert_eq!(sparsity(&pts(&[&[1.0, 1.0]])).unwrap(), 0.0);
        assert_eq!(reference_below(&f, 0.1).unwrap(), vec![0.8, 0.8]);
    }

    #[test]
    fn report_over_records() {
        // two configurations of one method; per-config means (TE, PE, HE, S, OE):
        // uniform (-1, 1, 1, -1, 1) and HE x10 (-2, 1, 3, -1, 1)
        let mut recs = Vec::new();
        for (config, te, he) in [("uniform", -1.0, 1.0), ("HE x10", -2.0, 3.0)] {
            for (i, d) in [-0.5, 0.5].iter().enumerate() {
                let r = objectnav(
                    "pb",
                    config,
                    &format!("e{i}"),
                    1.0,
                    [te + d, 1.0, he - d, -1.0, 1.0],
                );
                recs.push(if config == "uniform" {
                    r
                } else {
                    r.prioritized(Objective::HouseExploration, 10.0)
                });
            }
        }
        let methods = MethodMap::new();
        let table = aggregate(
            &recs,
            &methods,
            &TableOptions {
                resamples: 10,
                ..Default::default()
            },
        )
        .unwrap();
        let means = config_mean_points(
            &table,
            &[Objective::TimeEfficiency, Objective::HouseExploration],
        );
        let values: Vec<Vec<f64>> = means.iter().map(|p| p.values.clone()).collect();
        assert_eq!(values, pts(&[&[-1.0, 1.0], &[-2.0, 3.0]]));
        let report = morl_report(&table, &recs, &methods, &MorlOptions::default()).unwrap();
        assert_eq!(report.per_config[0].points, 2);
        assert_eq!(report.per_config[0].front_size, 2);
        assert_eq!(report.per_episode[0].points, 4);
        // the reference sits below every episode point: TE min -2.5, range 2 → -2.7
        assert!((report.reference[0] + 2.7).abs() < 1e-12);
        // a stated reference (weight order TE, PE, HE, S, OE): shifted points (2, 1, 1, 1, 1)
        // and (1, 1, 3, 1, 1), boxes of volume 2 and 3 sharing a unit box: 2 + 3 − 1 = 4
        let stated = Some(vec![-3.0, 0.0, 0.0, -2.0, 0.0]);
        let r2 = morl_report(
            &table,
            &recs,
            &methods,
            &MorlOptions {
                reference: stated,
                ..Default::default()
            },
        )
        .unwrap();
        assert!((r2.per_config[0].hypervolume - 4.0).abs() < 1e-12);
        assert!(r2
            .to_markdown()
            .contains("reference point (-3.000, 0.000, 0.000, -2.000, 0.000)"));
    }
}
