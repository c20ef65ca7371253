//! The prompt table: whether prompting a method with "prioritise objective k" makes it best on
//! sub-reward k among its configurations (`docs/metrics.md#prompt-table`).
//!
//! Comparisons between two configurations of one method are paired over the episodes both
//! played: `eval` plays every configuration of an episode with the same seed, so the pairs are
//! common-random-number comparisons.

use super::*;

/// Paired wins, ties and losses of one configuration against another on one sub-reward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct WinTieLoss {
    /// Episodes whose sum is higher by more than [`WinTieLoss::TIE`].
    pub wins: usize,
    /// Episodes whose sums are equal within [`WinTieLoss::TIE`].
    pub ties: usize,
    /// Episodes whose sum is lower by more than [`WinTieLoss::TIE`].
    pub losses: usize,
}

impl WinTieLoss {
    /// Two per-episode sums within this of each other tie.
    pub const TIE: f64 = 1e-9;

    /// The count of paired differences (this configuration minus the other).
    pub fn of(differences: &[f64]) -> WinTieLoss {
        differences.iter().fold(WinTieLoss::default(), |mut c, &d| {
            if d > Self::TIE {
                c.wins += 1;
            } else if d < -Self::TIE {
                c.losses += 1;
            } else {
                c.ties += 1;
            }
            c
        })
    }
}

/// How a prioritised configuration does on its own objective k among its method's
/// configurations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Prompt {
    /// Rank (1 = best) of the row's mean sub-reward k among the method's configurations:
    /// 1 + the number of them with a strictly higher mean (ties share a rank).
    pub rank: usize,
    /// Number of the method's configurations ranked.
    pub configs: usize,
    /// The configuration with the best mean sub-reward k among the others (the first in row
    /// order on ties).
    pub best_other: String,
    /// Episodes played by both this configuration and `best_other`.
    pub pairs: usize,
    /// Mean paired difference (this row minus `best_other`) of the per-episode sums of
    /// sub-reward k, with its percentile-bootstrap interval over the pairs.
    pub difference: Estimate,
    /// Whether the row is the best (rank 1) or the difference's interval reaches 0.
    pub best_or_tied: bool,
    /// Paired wins, ties and losses against the uniform configuration on sub-reward k.
    pub vs_uniform: WinTieLoss,
}

/// For one method and factor: how many of the method's configurations of that factor are best
/// or tied on their own objective ([`Prompt::best_or_tied`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PromptCount {
    /// Method name.
    pub method: String,
    /// The prioritisation factor.
    pub factor: f64,
    /// Configurations best or tied on their own objective.
    pub best_or_tied: usize,
    /// Configurations of this factor with a prompt.
    pub configs: usize,
}

/// Per-episode differences `a − b` of sub-reward `objective` over the episodes both played,
/// in `a`'s (episode-id) order.
pub(super) fn paired(a: &[&EpisodeRecord], b: &[&EpisodeRecord], objective: Objective) -> Vec<f64> {
    let column = Column::SubReward(objective);
    let other: BTreeMap<&str, f64> = b
        .iter()
        .filter_map(|r| Some((r.episode_id.as_str(), column.value(r)?)))
        .collect();
    a.iter()
        .filter_map(|r| Some(column.value(r)? - other.get(r.episode_id.as_str())?))
        .collect()
}

/// The prompt of row `i`, prioritising `objective`, among the method's rows `own` (`uniform`
/// one of them).
fn prompt_of(
    rows: &[Row],
    own: &[usize],
    i: usize,
    objective: Objective,
    uniform: usize,
    groups: &Groups,
    opts: &TableOptions,
) -> Prompt {
    let column = Column::SubReward(objective);
    let mean = |j: usize| rows[j].cell(column).map_or(f64::NAN, |c| c.raw.mean);
    let others: Vec<usize> = own.iter().copied().filter(|&j| j != i).collect();
    let rank = 1 + others.iter().filter(|&&j| mean(j) > mean(i)).count();
    let best = others
        .iter()
        .copied()
        .reduce(|b, j| if mean(j) > mean(b) { j } else { b })
        .expect("a method with a prompt has a uniform row besides");
    let recs = |j: usize| &groups[&(rows[j].method.clone(), rows[j].config.clone())];
    let differences = paired(recs(i), recs(best), objective);
    let (method, config) = (&rows[i].method, &rows[i].config);
    let mut rng = crate::seeding::rng(opts.seed, &format!("eval/prompt/{method}/{config}"), 0);
    let difference = bootstrap(
        std::slice::from_ref(&differences),
        opts.resamples,
        opts.confidence,
        &mut rng,
    )[0];
    Prompt {
        rank,
        configs: own.len(),
        best_other: rows[best].config.clone(),
        pairs: differences.len(),
        difference,
        best_or_tied: rank == 1 || difference.ci_high >= 0.0,
        vs_uniform: WinTieLoss::of(&paired(recs(i), recs(uniform), objective)),
    }
}

/// Fills the prompt of every prioritised row of a method with a uniform row and returns the
/// counts per method and factor (methods by name, factors ascending).
pub(super) fn fill(rows: &mut [Row], groups: &Groups, opts: &TableOptions) -> Vec<PromptCount> {
    let mut by_method: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, r) in rows.iter().enumerate() {
        by_method.entry(r.method.clone()).or_default().push(i);
    }
    let mut prompts = Vec::new();
    for own in by_method.values() {
        let Some(&uniform) = own.iter().find(|&&j| rows[j].is_uniform()) else {
            continue;
        };
        for &i in own {
            if let (Some(objective), Some(_)) = (rows[i].prioritized, rows[i].factor) {
                let p = prompt_of(rows, own, i, objective, uniform, groups, opts);
                prompts.push((i, p));
            }
        }
    }
    for (i, p) in prompts {
        rows[i].prompt = Some(p);
    }
    let mut counts: Vec<PromptCount> = Vec::new();
    for own in by_method.values() {
        let mut factors: Vec<f64> = own.iter().filter_map(|&j| prompted(&rows[j])).collect();
        factors.sort_by(f64::total_cmp);
        factors.dedup();
        counts.extend(factors.into_iter().map(|factor| {
            let of: Vec<&Prompt> = own
                .iter()
                .filter(|&&j| prompted(&rows[j]) == Some(factor))
                .filter_map(|&j| rows[j].prompt.as_ref())
                .collect();
            PromptCount {
                method: rows[own[0]].method.clone(),
                factor,
                best_or_tied: of.iter().filter(|p| p.best_or_tied).count(),
                configs: of.len(),
            }
        }));
    }
    counts
}

/// The factor of a row with a prompt.
fn prompted(row: &Row) -> Option<f64> {
    row.prompt.as_ref().and(row.factor)
}

/// CSV fields of a row's prompt, in order.
pub(super) const PROMPT_KEYS: [&str; 11] = [
    "prompt_rank",
    "prompt_configs",
    "prompt_best_other",
    "prompt_pairs",
    "prompt_difference_mean",
    "prompt_difference_ci_low",
    "prompt_difference_ci_high",
    "prompt_best_or_tied",
    "prompt_wins",
    "prompt_ties",
    "prompt_losses",
];

/// The CSV fields under [`PROMPT_KEYS`], empty for none.
pub(super) fn prompt_fields(p: Option<&Prompt>) -> Vec<String> {
    let Some(p) = p else {
        return vec![String::new(); PROMPT_KEYS.len()];
    };
    let mut f = vec![
        p.rank.to_string(),
        p.configs.to_string(),
        p.best_other.clone(),
        p.pairs.to_string(),
    ];
    f.extend(estimate_fields(Some(p.difference)));
    f.push(p.best_or_tied.to_string());
    let w = p.vs_uniform;
    f.extend([w.wins, w.ties, w.losses].map(|n| n.to_string()));
    f
}

/// `×f best or tied on its own objective: n of K`.
pub(super) fn count_line(c: &PromptCount) -> String {
    format!(
        "×{} best or tied on its own objective: {} of {}",
        c.factor, c.best_or_tied, c.configs
    )
}

impl Table {
    /// The prompt-table section of the Markdown report (empty without prompts).
    pub(super) fn prompt_markdown(&self, pct: &str) -> String {
        let shown: Vec<(&Row, &Prompt)> = self
            .rows
            .iter()
            .filter_map(|r| Some((r, r.prompt.as_ref()?)))
            .collect();
        if shown.is_empty() {
            return String::new();
        }
        let mut header: Vec<String> = LEAD.map(String::from).to_vec();
        header.extend(
            [
                "Rank on own objective",
                "Best other",
                "Difference",
                "Best or tied",
                "Against uniform (W / T / L)",
            ]
            .map(String::from),
        );
        // numbers right, the names of the best other and the yes / no left
        let right: Vec<bool> = (0..header.len())
            .map(|i| i >= 3 && i != 5 && i != 7)
            .collect();
        let rows: Vec<Vec<String>> = shown
            .iter()
            .map(|(r, p)| {
                let mut cells = lead_cells(r);
                cells.extend([
                    format!("{} of {}", p.rank, p.configs),
                    p.best_other.clone(),
                    interval_text(Some(p.difference), 3),
                    if p.best_or_tied { "yes" } else { "no" }.into(),
                    format!(
                        "{} / {} / {}",
                        p.vs_uniform.wins, p.vs_uniform.ties, p.vs_uniform.losses
                    ),
                ]);
                cells
            })
            .collect();
        let mut out = format!(
            "\n## Prompt table\n\nPer prioritised configuration of a method that also has \
             uniform weights, on its own objective's sub-reward: its rank among the method's \
             configurations (1 = best); the best other configuration; the mean paired \
             difference (this one minus the best other, over the episodes both played) \
             [{pct} % interval]; best or tied: rank 1 or the interval reaches 0; paired wins, \
             ties and losses against uniform (tie within {:e}). Every configuration plays an \
             episode with the same seed, so the pairs share their random numbers.\n\n",
            WinTieLoss::TIE
        );
        out += &markdown_table(&header, &right, &rows);
        out += "\n";
        for c in &self.prompt_counts {
            out += &format!("- {}: {}\n", c.method, count_line(c));
        }
        out
    }
}
