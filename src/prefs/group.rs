//! Group trajectory comparison with probabilistic rejection (supplement Algorithm 1,
//! `docs/preferences.md#group-comparison`, constants of
//! `docs/decisions.md#group-comparison-constants`), plus an active query design and the
//! Theorem 1 calculator.
//!
//! Query `n` is a pair of hyperplanes with a margin: `G1 = {w ∈ Δ : a·w > b1}`,
//! `G2 = {w ∈ Δ : a·w < b2}`, `b1 − b2 = 0.5` after scaling `a` ([`MARGIN`]). `M` weights are
//! drawn uniformly from each group (rejection sampling from Dirichlet(1)), rolled out in `M`
//! shared episodes, and the person labels the `M` pairs. G1 is preferred when it wins at least
//! `⌈α·M⌉` pairs (α = 2/3), G2 likewise, and otherwise the query is rejected
//! ([`group_preference`]); an Equal answer is half a win for each group
//! (`docs/preferences.md#equal-answers`), so a query whose pairs all tie is rejected. A preference removes the loser's volume: "G1 ≻ G2" adds `a·w ≥ b2`,
//! "G2 ≻ G1" adds `a·w ≤ b1`.
//! The estimate maximises `Σ_n ln σ(±c (a_n·w − (b1+b2)/2))`, `c = 2.8`, over the simplex and all
//! constraints: at least 10⁵ Dirichlet candidates plus the feasible pool are scored, the best
//! feasible one is kept and refined by projected gradient ascent that only accepts feasible
//! steps.
//!
//! Hyperplanes have directions `e_i − e_j` (`docs/decisions.md#group-comparison-constants`). The
//! feasible set is tracked by a pool of points uniform in it ([`FeasibleSet`]: Dirichlet draws
//! filtered by the constraints, replenished by hit-and-run), and group boundaries are quantiles
//! of the pool's projections `w_i − w_j`, so each group holds at least 10 % of the feasible
//! volume:
//! * [`Selection::Random`] (the paper): a random ordered pair `(i, j)`, `b2` at the `q_lo`
//!   quantile and `b1` at the `q_hi` quantile, `q_lo ~ U(0.1, 0.4)`, `q_hi ~ U(0.6, 0.9)`.
//! * [`Selection::Active`] (ours): `q ~ U(0.1, 0.4)` and boundaries at the `q` and `1 − q`
//!   quantiles, so either answer removes the same share `q` of the feasible volume (an even
//!   split); among all pairs it takes the one whose groups are furthest apart in weight space,
//!   i.e. where the feasible set is widest, so the two groups' behaviours differ most and the
//!   answer is most reliable for the same volume removed.
//!
//! If a preference contradicts earlier ones so that no feasible point is left, the constraint is
//! not added, a [`GroupWarning::Infeasible`] is recorded, and the estimate is the likelihood
//! maximum under the remaining constraints (the contradicting answer stays in the likelihood).

use rand::seq::SliceRandom;
use rand::Rng;
use serde::{Deserialize, Serialize};

mod polytope;

pub use polytope::{Constraint, FeasibleSet};

use super::session::{ask, AnswerLog, Judge, LabelerJudge, MemoryLog};
use super::simplex::{dot, log_sigmoid, max_abs_diff, project_truncated, sigmoid, uniform};
use super::{
    check_vector, require_positive, Labeler, PrefSpace, Preferred, PrefsError, Prompts,
    RolloutSource,
};

/// `b1 − b2` after scaling `a` (`docs/decisions.md#group-comparison-constants`).
pub const MARGIN: f64 = 0.5;
/// The likelihood's slope `c = 1.4 / (b1 − b2)` (supplement A.2).
pub const DEFAULT_C: f64 = 2.8;
/// The group-preference threshold α of the analysis.
pub const DEFAULT_ALPHA: f64 = 2.0 / 3.0;
/// Smallest share of the feasible pool a group may hold.
pub const MIN_GROUP_FRACTION: f64 = 0.1;

/// Theorem 1's sufficient group size: with
/// `M ≥ (−ln δ − 1/2) / (α(1 + 0.25c) − 1 − (1−α) ln(1−α))`,
/// `P(G2 ≻ G1 | w* ∈ G1) ≤ δ`. For α = 2/3, δ = 0.05, c = 2.8 it is 4.99609.
///
/// Returns NaN unless `0 < α < 1` and `0 < δ < 1`, and +∞ when the denominator is not positive
/// (no group size suffices for that α and c).
pub fn min_group_size(alpha: f64, delta: f64, c: f64) -> f64 {
    if !(alpha > 0.0 && alpha < 1.0 && delta > 0.0 && delta < 1.0 && c.is_finite()) {
        return f64::NAN;
    }
    let denom = alpha * (1.0 + 0.25 * c) - 1.0 - (1.0 - alpha) * (1.0 - alpha).ln();
    if denom <= 0.0 {
        return f64::INFINITY;
    }
    (-delta.ln() - 0.5) / denom
}

/// Which group the person prefers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GroupLabel {
    /// `G1 = {a·w > b1}` won.
    G1,
    /// `G2 = {a·w < b2}` won.
    G2,
}

impl GroupLabel {
    /// +1 for G1, −1 for G2 (the sign of the answer's likelihood margin).
    fn sign(self) -> f64 {
        match self {
            GroupLabel::G1 => 1.0,
            GroupLabel::G2 => -1.0,
        }
    }
}

/// The two groups of one query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hyperplane {
    a: Vec<f64>,
    b1: f64,
    b2: f64,
}

impl Hyperplane {
    /// Groups `G2 = {u·w < lo}` and `G1 = {u·w > hi}`, scaled so that `b1 − b2 =` [`MARGIN`]:
    /// `a = s·u`, `b1 = s·hi`, `b2 = s·lo` with `s = 0.5 / (hi − lo)`.
    ///
    /// # Errors
    /// [`PrefsError::InvalidConfig`] unless `lo < hi` (both finite), [`PrefsError::NotFinite`]
    /// for a non-finite direction.
    pub fn from_split(u: &[f64], lo: f64, hi: f64) -> Result<Self, PrefsError> {
        check_vector("hyperplane direction", u, u.len())?;
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(PrefsError::InvalidConfig {
                field: "hyperplane split",
                value: hi - lo,
                reason: "needs finite lo < hi",
            });
        }
        let s = MARGIN / (hi - lo);
        let h = Hyperplane {
            a: u.iter().map(|x| s * x).collect(),
            b1: s * hi,
            b2: s * lo,
        };
        if !(h.b1.is_finite() && h.b2.is_finite() && h.a.iter().all(|x| x.is_finite())) {
            return Err(PrefsError::InvalidConfig {
                field: "hyperplane split",
                value: hi - lo,
                reason: "the scaled hyperplane overflows; widen the split",
            });
        }
        Ok(h)
    }

    /// The (scaled) normal `a`.
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// Lower edge of G1.
    pub fn b1(&self) -> f64 {
        self.b1
    }

    /// Upper edge of G2.
    pub fn b2(&self) -> f64 {
        self.b2
    }

    /// True if `w ∈ G1` (`a·w > b1`).
    pub fn in_g1(&self, w: &[f64]) -> bool {
        dot(&self.a, w) > self.b1
    }

    /// True if `w ∈ G2` (`a·w < b2`).
    pub fn in_g2(&self, w: &[f64]) -> bool {
        dot(&self.a, w) < self.b2
    }

    /// True if `w` lies in `group`.
    pub fn in_group(&self, group: GroupLabel, w: &[f64]) -> bool {
        match group {
            GroupLabel::G1 => self.in_g1(w),
            GroupLabel::G2 => self.in_g2(w),
        }
    }

    /// The constraint a preference adds: G1 preferred keeps `a·w ≥ b2`, G2 preferred keeps
    /// `a·w ≤ b1`.
    pub fn constraint(&self, label: GroupLabel) -> Constraint {
        match label {
            GroupLabel::G1 => Constraint {
                normal: self.a.clone(),
                offset: self.b2,
            },
            GroupLabel::G2 => Constraint {
                normal: self.a.iter().map(|x| -x).collect(),
                offset: -self.b1,
            },
        }
    }

    /// Signed margin `±c (a·w − (b1+b2)/2)` whose logistic is the answer's likelihood.
    fn signed_margin(&self, label: GroupLabel, c: f64, w: &[f64]) -> f64 {
        label.sign() * c * (dot(&self.a, w) - 0.5 * (self.b1 + self.b2))
    }
}

/// Wins of each group in one query and the resulting preference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GroupVote {
    /// Pairs won by G1's trajectory.
    pub g1_wins: usize,
    /// Pairs won by G2's trajectory.
    pub g2_wins: usize,
    /// Pairs answered Equal, half a win for each group (absent in records written before
    /// Equal answers counted).
    #[serde(default)]
    pub ties: usize,
    /// The preferred group, `None` if the query is rejected.
    pub label: Option<GroupLabel>,
}

/// Wins a group needs out of `m` pairs: `⌈α·m⌉`, and always more than half, so the two groups
/// cannot both qualify.
pub fn win_threshold(m: usize, alpha: f64) -> usize {
    let by_alpha = (alpha * m as f64 - 1e-9).ceil().max(0.0) as usize;
    by_alpha.max(m / 2 + 1)
}

/// Algorithm 1's group preference from each group's score out of `m` pairs (its wins plus half
/// the ties, [`Preferred::share_a`]): G1 if it reaches [`win_threshold`], G2 if G2 does,
/// otherwise rejected (`None`). The threshold exceeds `m/2`, so the two cannot both qualify
/// and groups that tie are rejected.
pub fn group_preference(g1_score: f64, g2_score: f64, m: usize, alpha: f64) -> Option<GroupLabel> {
    let t = win_threshold(m, alpha) as f64;
    if g1_score >= t {
        Some(GroupLabel::G1)
    } else if g2_score >= t {
        Some(GroupLabel::G2)
    } else {
        None
    }
}

impl GroupVote {
    /// The vote of a query's pair answers (G1's trajectory first) under threshold `alpha`.
    pub fn new(answers: &[Preferred], alpha: f64) -> Self {
        let count = |p: Preferred| answers.iter().filter(|&&a| a == p).count();
        let m = answers.len();
        // halves and wholes: the sum is exact
        let g1_score: f64 = answers.iter().map(|a| a.share_a()).sum();
        GroupVote {
            g1_wins: count(Preferred::A),
            g2_wins: count(Preferred::B),
            ties: count(Preferred::Equal),
            label: group_preference(g1_score, m as f64 - g1_score, m, alpha),
        }
    }
}

/// How the next hyperplane is chosen (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Selection {
    /// A random objective pair and random quantile boundaries (the paper,
    /// `docs/decisions.md#group-comparison-constants`).
    Random,
    /// An even split along the pair where the feasible set is widest.
    Active,
}

/// The query design over the sampled set: which hyperplane splits it next.
impl FeasibleSet {
    /// The next query's hyperplane (module docs for the two rules).
    ///
    /// # Errors
    /// [`PrefsError::InvalidConfig`] if the feasible set has no spread along any pair `e_i − e_j`.
    pub fn select<R: Rng + ?Sized>(
        &self,
        selection: Selection,
        rng: &mut R,
    ) -> Result<Hyperplane, PrefsError> {
        let k = self.dim();
        let mut pairs: Vec<(usize, usize)> = (0..k)
            .flat_map(|i| (0..k).filter(move |&j| j != i).map(move |j| (i, j)))
            .collect();
        let split = |i: usize, j: usize, q_lo: f64, q_hi: f64| {
            let mut p: Vec<f64> = self.pool().iter().map(|w| w[i] - w[j]).collect();
            (quantile(&mut p, q_lo), quantile(&mut p, q_hi))
        };
        let chosen = match selection {
            Selection::Random => {
                pairs.shuffle(rng);
                let q_lo = rng.random_range(MIN_GROUP_FRACTION..0.4);
                let q_hi = rng.random_range(0.6..1.0 - MIN_GROUP_FRACTION);
                pairs
                    .iter()
                    .map(|&(i, j)| (i, j, split(i, j, q_lo, q_hi)))
                    .find(|(_, _, (lo, hi))| hi - lo > MIN_SPREAD)
            }
            Selection::Active => {
                let q = rng.random_range(MIN_GROUP_FRACTION..0.4);
                pairs
                    .iter()
                    .filter(|(i, j)| i < j)
                    .map(|&(i, j)| (i, j, split(i, j, q, 1.0 - q)))
                    .filter(|(_, _, (lo, hi))| hi - lo > MIN_SPREAD)
                    .max_by(|x, y| (x.2 .1 - x.2 .0).total_cmp(&(y.2 .1 - y.2 .0)))
            }
        };
        let (i, j, (lo, hi)) = chosen.ok_or(PrefsError::InvalidConfig {
            field: "feasible set",
            value: 0.0,
            reason: "no spread along any objective pair",
        })?;
        let mut u = vec![0.0; k];
        u[i] = 1.0;
        u[j] = -1.0;
        Hyperplane::from_split(&u, lo, hi)
    }
}

/// Smallest quantile gap accepted for a hyperplane (a flatter direction is skipped).
const MIN_SPREAD: f64 = 1e-6;

/// Nearest-rank quantile (the order statistic at `round(q·(n−1))`), by selection in `O(n)`;
/// reorders `data`.
fn quantile(data: &mut [f64], q: f64) -> f64 {
    let rank = (q * (data.len() - 1) as f64).round() as usize;
    *data.select_nth_unstable_by(rank, f64::total_cmp).1
}

/// Something noteworthy that did not stop the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GroupWarning {
    /// The answer to this query contradicted the earlier ones (no feasible point left): its
    /// constraint was dropped and the estimate uses the likelihood without it.
    Infeasible {
        /// Index of the query.
        query: usize,
    },
}

/// Settings of a group-comparison run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroupConfig {
    /// Trajectories per group `M` (Table 3: 2 or 5).
    pub m: usize,
    /// Queries `N`.
    pub n_queries: usize,
    /// Group-preference threshold α (default 2/3).
    pub alpha: f64,
    /// Likelihood slope `c` (default 2.8).
    pub c: f64,
    /// Hyperplane rule (default random, the paper's).
    pub selection: Selection,
    /// Points tracking the feasible set (default 4000).
    pub pool_size: usize,
    /// Dirichlet candidates of the final maximisation (default 10⁵,
    /// `docs/decisions.md#group-comparison-constants`).
    pub candidates: usize,
    /// Projected-gradient refinement iterations (default 200).
    pub refine_iters: usize,
    /// Dirichlet draws allowed per group sample before giving up (default 10⁶).
    pub max_group_draws: usize,
}

impl GroupConfig {
    /// Defaults for `m` trajectories per group and `n_queries` queries.
    pub fn new(m: usize, n_queries: usize) -> Self {
        GroupConfig {
            m,
            n_queries,
            alpha: DEFAULT_ALPHA,
            c: DEFAULT_C,
            selection: Selection::Random,
            pool_size: 4000,
            candidates: 100_000,
            refine_iters: 200,
            max_group_draws: 1_000_000,
        }
    }
}

/// What happened in one query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QueryRecord {
    /// The two groups.
    pub hyperplane: Hyperplane,
    /// The pair wins and the preference.
    pub vote: GroupVote,
    /// Whether the preference's constraint was added.
    pub constrained: bool,
}

/// The estimate and the record of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupOutcome {
    /// `ŵ` in the run's space.
    pub weights: Vec<f64>,
    /// Log-likelihood of the answered queries at `ŵ`.
    pub log_likelihood: f64,
    /// Candidates that satisfied every constraint.
    pub feasible_candidates: usize,
    /// Per-query records.
    pub queries: Vec<QueryRecord>,
    /// The constraints in force at the end.
    pub constraints: Vec<Constraint>,
    /// Warnings such as infeasible answers.
    pub warnings: Vec<GroupWarning>,
}

/// One query of Algorithm 1: the two groups and the weights drawn from each.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupQuery {
    /// The two groups.
    pub hyperplane: Hyperplane,
    /// `M` weights in G1.
    pub g1: Vec<Vec<f64>>,
    /// `M` weights in G2.
    pub g2: Vec<Vec<f64>>,
}

/// Algorithm 1 as a state machine: ask [`GroupEstimator::next_query`], record the vote, and
/// finally [`GroupEstimator::estimate`]. [`run`] drives it with rollouts; a front end for people
/// (or a replay of recorded answers) can drive it directly.
#[derive(Debug, Clone)]
pub struct GroupEstimator {
    cfg: GroupConfig,
    feasible: FeasibleSet,
    answered: Vec<(Hyperplane, GroupLabel)>,
    queries: Vec<QueryRecord>,
    warnings: Vec<GroupWarning>,
}

impl GroupEstimator {
    /// A fresh estimator over the `k`-simplex.
    ///
    /// # Errors
    /// [`PrefsError::InvalidConfig`] for `k < 2`, `m = 0`, `α ∉ [1/2, 1]` or a non-positive `c`.
    pub fn new<R: Rng + ?Sized>(
        k: usize,
        cfg: GroupConfig,
        rng: &mut R,
    ) -> Result<Self, PrefsError> {
        let bad = |field, value: f64, reason| {
            Err(PrefsError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        if k < 2 {
            return bad("k", k as f64, "needs at least two objectives");
        }
        if cfg.m == 0 {
            return bad("m", 0.0, "needs at least one trajectory per group");
        }
        if !(0.5..=1.0).contains(&cfg.alpha) {
            return bad("alpha", cfg.alpha, "must lie in [1/2, 1]");
        }
        require_positive("c", cfg.c)?;
        Ok(GroupEstimator {
            feasible: FeasibleSet::new(k, cfg.pool_size, rng),
            cfg,
            answered: Vec::new(),
            queries: Vec::new(),
            warnings: Vec::new(),
        })
    }

    /// The feasible set so far.
    pub fn feasible(&self) -> &FeasibleSet {
        &self.feasible
    }

    /// Warnings so far.
    pub fn warnings(&self) -> &[GroupWarning] {
        &self.warnings
    }

    /// The next hyperplane, by the configured [`Selection`].
    ///
    /// # Errors
    /// As [`FeasibleSet::select`].
    pub fn next_query<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<Hyperplane, PrefsError> {
        self.feasible.select(self.cfg.selection, rng)
    }

    /// The next query: its hyperplane and `M` prompt weights drawn uniformly from each group
    /// (G1's, then G2's). With a [`Prompts::Library`] a group's weights are library members
    /// inside it; a group that holds none (a sliver of the simplex far from every member, as
    /// late queries near a vertex can be) is drawn fresh instead, so every prompt lies in its
    /// group.
    ///
    /// # Errors
    /// As [`FeasibleSet::select`] and [`sample_group`].
    pub fn draw_query<R: Rng + ?Sized>(
        &self,
        prompts: Prompts<'_>,
        rng: &mut R,
    ) -> Result<GroupQuery, PrefsError> {
        let (m, draws) = (self.cfg.m, self.cfg.max_group_draws);
        let hyperplane = self.next_query(rng)?;
        let mut group = |g: GroupLabel| {
            let source = match prompts {
                Prompts::Library(lib) if !lib.iter().any(|w| hyperplane.in_group(g, w)) => {
                    Prompts::Fresh
                }
                p => p,
            };
            sample_group(&hyperplane, g, m, source, draws, rng)
        };
        let g1 = group(GroupLabel::G1)?;
        let g2 = group(GroupLabel::G2)?;
        Ok(GroupQuery { hyperplane, g1, g2 })
    }

    /// The configuration.
    pub fn config(&self) -> &GroupConfig {
        &self.cfg
    }

    /// Records a query's vote: a preference enters the likelihood and, unless it empties the
    /// feasible set (then a [`GroupWarning::Infeasible`] is recorded), adds its constraint.
    /// Returns whether the constraint was added.
    ///
    /// # Errors
    /// [`PrefsError::Dimension`] if the hyperplane is for another number of objectives.
    pub fn record<R: Rng + ?Sized>(
        &mut self,
        hyperplane: Hyperplane,
        vote: GroupVote,
        rng: &mut R,
    ) -> Result<bool, PrefsError> {
        if hyperplane.a().len() != self.feasible.dim() {
            return Err(PrefsError::Dimension {
                what: "hyperplane normals",
                expected: self.feasible.dim(),
                got: hyperplane.a().len(),
            });
        }
        let query = self.queries.len();
        let constrained = match vote.label {
            None => false,
            Some(label) => {
                self.answered.push((hyperplane.clone(), label));
                let added = self.feasible.try_add(hyperplane.constraint(label), rng);
                if !added {
                    self.warnings.push(GroupWarning::Infeasible { query });
                }
                added
            }
        };
        self.queries.push(QueryRecord {
            hyperplane,
            vote,
            constrained,
        });
        Ok(constrained)
    }

    fn log_likelihood(&self, w: &[f64]) -> f64 {
        self.answered
            .iter()
            .map(|(h, l)| log_sigmoid(h.signed_margin(*l, self.cfg.c, w)))
            .sum()
    }

    fn gradient(&self, w: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; w.len()];
        for (h, l) in &self.answered {
            let coef = l.sign() * self.cfg.c * sigmoid(-h.signed_margin(*l, self.cfg.c, w));
            g.iter_mut()
                .zip(h.a())
                .for_each(|(gi, ai)| *gi += coef * ai);
        }
        g
    }

    /// The constrained maximum-likelihood estimate (module docs). With no answered query the
    /// likelihood is flat and the estimate is the mean of the feasible pool.
    pub fn estimate<R: Rng + ?Sized>(&self, rng: &mut R) -> GroupOutcome {
        let pool = self.feasible.pool();
        let (mut best, feasible_candidates) = if self.answered.is_empty() {
            let k = self.feasible.dim();
            let mean: Vec<f64> = (0..k)
                .map(|i| pool.iter().map(|w| w[i]).sum::<f64>() / pool.len() as f64)
                .collect();
            (project_truncated(&mean, 0.0), pool.len())
        } else {
            let mut count = 0;
            let mut best: Option<(f64, Vec<f64>)> = None;
            let fresh = (0..self.cfg.candidates).map(|_| uniform(self.feasible.dim(), rng));
            for w in fresh.chain(pool.iter().cloned()) {
                if !self.feasible.contains(&w) {
                    continue;
                }
                count += 1;
                let ll = self.log_likelihood(&w);
                if best.as_ref().is_none_or(|(b, _)| ll > *b) {
                    best = Some((ll, w));
                }
            }
            // the pool is feasible and non-empty, so a best point exists
            (
                best.map(|(_, w)| w).unwrap_or_else(|| pool[0].clone()),
                count,
            )
        };
        self.refine(&mut best);
        GroupOutcome {
            log_likelihood: self.log_likelihood(&best),
            weights: best,
            feasible_candidates,
            queries: self.queries.clone(),
            constraints: self.feasible.constraints().to_vec(),
            warnings: self.warnings.clone(),
        }
    }

    /// Projected gradient ascent from a feasible `w` that only takes feasible, non-worsening
    /// steps: step `1/L` with `L = c² Σ‖a_n‖² / 4`, halved up to 30 times when the projected
    /// point leaves the constraints; stops when no weight moves by more than 1e-10.
    fn refine(&self, w: &mut Vec<f64>) {
        let lipschitz: f64 = self
            .answered
            .iter()
            .map(|(h, _)| dot(h.a(), h.a()))
            .sum::<f64>()
            * self.cfg.c
            * self.cfg.c
            / 4.0;
        if lipschitz == 0.0 {
            return;
        }
        let mut current = self.log_likelihood(w);
        for _ in 0..self.cfg.refine_iters {
            let g = self.gradient(w);
            let mut step = 1.0 / lipschitz;
            let mut accepted = None;
            for _ in 0..30 {
                let v: Vec<f64> = w.iter().zip(&g).map(|(x, y)| x + step * y).collect();
                if v.iter().any(|x| !x.is_finite()) {
                    step *= 0.5;
                    continue;
                }
                let next = project_truncated(&v, 0.0);
                if self.feasible.contains(&next) {
                    let ll = self.log_likelihood(&next);
                    if ll >= current {
                        accepted = Some((next, ll));
                        break;
                    }
                }
                step *= 0.5;
            }
            let Some((next, ll)) = accepted else { break };
            let moved = max_abs_diff(w, &next);
            *w = next;
            current = ll;
            if moved <= 1e-10 {
                break;
            }
        }
    }
}

/// Draws `m` weights uniformly from one group by rejection from Dirichlet(1).
///
/// # Errors
/// [`PrefsError::GroupSampling`] after `max_draws` draws without filling the group.
pub fn sample_group<R: Rng + ?Sized>(
    hyperplane: &Hyperplane,
    group: GroupLabel,
    m: usize,
    prompts: Prompts<'_>,
    max_draws: usize,
    rng: &mut R,
) -> Result<Vec<Vec<f64>>, PrefsError> {
    let k = hyperplane.a().len();
    let mut out = Vec::with_capacity(m);
    let mut draws = 0;
    while out.len() < m {
        if draws >= max_draws {
            return Err(PrefsError::GroupSampling { draws });
        }
        draws += 1;
        let w = prompts.draw(k, rng);
        if hyperplane.in_group(group, &w) {
            out.push(w);
        }
    }
    Ok(out)
}

/// Runs Algorithm 1 against a rollout source and a labeler: `n_queries` queries, pair `j` of
/// query `n` in episode `first_episode + n·M + j`, then the constrained estimate
/// ([`run_session`] with the labeler as judge and nothing logged).
///
/// # Errors
/// Configuration, rollout, labeler and group-sampling errors.
pub fn run<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    labeler: &mut dyn Labeler,
    cfg: GroupConfig,
    first_episode: u64,
    rng: &mut R,
) -> Result<GroupOutcome, PrefsError> {
    let mut judge = LabelerJudge(labeler);
    let mut log = MemoryLog::default();
    run_session(space, source, &mut judge, &mut log, cfg, first_episode, rng)
}

/// A group-comparison session (Algorithm 1): per query the estimator's hyperplane and `M` weights from
/// each group, pair `j` of query `n` in episode `first_episode + n·M + j`, the vote of the
/// answers, then the constrained estimate. A contradictory vote is kept in the outcome's
/// warnings ([`GroupWarning::Infeasible`]).
///
/// # Errors
/// Configuration, rollout, judge, log, replay and group-sampling errors.
pub fn run_session<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    judge: &mut dyn Judge,
    log: &mut dyn AnswerLog,
    cfg: GroupConfig,
    first_episode: u64,
    rng: &mut R,
) -> Result<GroupOutcome, PrefsError> {
    let mut est = GroupEstimator::new(space.k(), cfg, rng)?;
    for n in 0..cfg.n_queries {
        let q = est.draw_query(source.prompts(), rng)?;
        let mut answers = Vec::with_capacity(cfg.m);
        for (j, (w1, w2)) in q.g1.iter().zip(&q.g2).enumerate() {
            let episode = first_episode + (n * cfg.m + j) as u64;
            let at = (n, j, cfg.m, cfg.n_queries);
            answers.push(ask(space, source, judge, log, at, episode, w1, w2)?.0);
        }
        let vote = GroupVote::new(&answers, cfg.alpha);
        est.record(q.hyperplane, vote, rng)?;
    }
    Ok(est.estimate(rng))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::session::tests::{user, Scripted};
    use crate::prefs::session::Answer;
    use crate::prefs::simplex::{on_truncated_simplex, unique_argmax};
    use crate::prefs::simulate::{calibrate, LabelMode, SimulatedLabeler, SimulatedUser};
    use crate::prefs::synthetic::LinearBehaviour;
    use crate::prefs::{RolloutError, RolloutSource};
    use crate::seeding::derive_parts;
    use crate::task::TaskKind;
    use crate::task::Weights;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const OBJ: PrefSpace = PrefSpace::Task(TaskKind::ObjectNav);

    #[test]
    fn theorem_1_bound() {
        let m = min_group_size(2.0 / 3.0, 0.05, 2.8);
        assert!((m - 4.99609).abs() < 1e-4, "{m}");
        // a stricter δ needs bigger groups, a larger c smaller ones
        assert!(min_group_size(2.0 / 3.0, 0.01, 2.8) > m);
        assert!(min_group_size(2.0 / 3.0, 0.05, 4.0) < m);
        assert!(min_group_size(0.0, 0.05, 2.8).is_nan());
        assert!(min_group_size(2.0 / 3.0, 1.5, 2.8).is_nan());
        assert_eq!(min_group_size(0.5, 0.05, 0.0), f64::INFINITY);
    }

    #[test]
    fn thresholds_follow_r12() {
        assert_eq!(win_threshold(2, 2.0 / 3.0), 2);
        assert_eq!(win_threshold(3, 2.0 / 3.0), 2);
        assert_eq!(win_threshold(5, 2.0 / 3.0), 4);
        assert_eq!(win_threshold(4, 0.5), 3);
        assert_eq!(
            group_preference(4.0, 1.0, 5, 2.0 / 3.0),
            Some(GroupLabel::G1)
        );
        assert_eq!(
            group_preference(1.0, 4.0, 5, 2.0 / 3.0),
            Some(GroupLabel::G2)
        );
        assert_eq!(group_preference(3.0, 2.0, 5, 2.0 / 3.0), None);
        assert_eq!(group_preference(1.0, 1.0, 2, 2.0 / 3.0), None);
        use Preferred::{Equal as E, A, B};
        let vote = |answers: &[Preferred]| GroupVote::new(answers, 2.0 / 3.0);
        assert_eq!(vote(&[B, B, A, B, B]).label, Some(GroupLabel::G2));
        // a tie is half a win for each group: it can complete a lead but never make one
        let v = vote(&[A, A, A, E, E]);
        assert_eq!((v.g1_wins, v.g2_wins, v.ties), (3, 0, 2));
        assert_eq!(v.label, Some(GroupLabel::G1));
        assert_eq!(vote(&[A, A, A, E, B]).label, None);
        assert_eq!(vote(&[B, E, B, B, E]).label, Some(GroupLabel::G2));
        // tied groups are rejected, whatever the mix
        for tied in [
            &[E, E, E, E, E][..],
            &[A, B, E, E, E],
            &[A, A, B, B, E],
            &[E, E],
        ] {
            assert_eq!(vote(tied).label, None, "{tied:?}");
        }
    }

    #[test]
    fn hyperplane_margin_and_constraints() {
        let h = Hyperplane::from_split(&[1.0, -1.0, 0.0], -0.1, 0.15).unwrap();
        assert!((h.b1() - h.b2() - MARGIN).abs() < 1e-12);
        let w = [0.5, 0.2, 0.3];
        assert!(h.in_g1(&w) && !h.in_g2(&w));
        let v = [0.2, 0.5, 0.3];
        assert!(h.in_g2(&v));
        assert!(h.constraint(GroupLabel::G1).satisfied(&w));
        assert!(!h.constraint(GroupLabel::G1).satisfied(&v));
        assert!(h.constraint(GroupLabel::G2).satisfied(&v));
        assert!(!h.constraint(GroupLabel::G2).satisfied(&w));
        assert!(Hyperplane::from_split(&[1.0, -1.0], 0.2, 0.2).is_err());
        assert!(Hyperplane::from_split(&[1.0, -1.0], 0.0, 1e-320).is_err());
    }

    #[test]
    fn groups_hold_at_least_a_tenth_of_the_pool() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let fs = FeasibleSet::new(5, 4000, &mut rng);
        for sel in [Selection::Random, Selection::Active] {
            for _ in 0..20 {
                let h = fs.select(sel, &mut rng).unwrap();
                let n = fs.pool().len() as f64;
                let g1 = fs.pool().iter().filter(|w| h.in_g1(w)).count() as f64 / n;
                let g2 = fs.pool().iter().filter(|w| h.in_g2(w)).count() as f64 / n;
                assert!(g1 >= 0.095 && g2 >= 0.095, "{sel:?}: {g1} {g2}");
                if sel == Selection::Active {
                    assert!((g1 - g2).abs() < 0.01, "active splits evenly: {g1} {g2}");
                }
            }
        }
    }

    #[test]
    fn contradictory_answers_are_reported_and_dropped() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut est = GroupEstimator::new(3, GroupConfig::new(2, 2), &mut rng).unwrap();
        let yes = GroupVote::new(&[Preferred::A; 2], DEFAULT_ALPHA);
        // w0 − w1 ≥ 0.6, then w1 − w0 ≥ 0.6: impossible together
        let h1 = Hyperplane::from_split(&[1.0, -1.0, 0.0], 0.6, 0.7).unwrap();
        let h2 = Hyperplane::from_split(&[-1.0, 1.0, 0.0], 0.6, 0.7).unwrap();
        assert!(est.record(h1, yes, &mut rng).unwrap());
        assert!(!est.record(h2, yes, &mut rng).unwrap());
        let wrong = Hyperplane::from_split(&[1.0, -1.0], 0.0, 0.1).unwrap();
        assert!(est.record(wrong, yes, &mut rng).is_err());
        assert_eq!(est.warnings(), &[GroupWarning::Infeasible { query: 1 }]);
        let out = est.estimate(&mut rng);
        assert_eq!(out.constraints.len(), 1);
        assert!(out.weights[0] - out.weights[1] >= 0.6 - 1e-12);
        assert!(out.queries[1].vote.label.is_some() && !out.queries[1].constrained);
    }

    /// A random sequence of votes on random hyperplanes: the pool and the estimate always
    /// satisfy every constraint in force and stay on the simplex.
    fn random_run(seed: u64, k: usize, steps: usize) -> (GroupEstimator, GroupOutcome) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cfg = GroupConfig {
            pool_size: 300,
            candidates: 2000,
            ..GroupConfig::new(3, steps)
        };
        let mut est = GroupEstimator::new(k, cfg, &mut rng).unwrap();
        for s in 0..steps {
            // alternate designed and arbitrary (possibly contradictory) hyperplanes
            let h = if s % 2 == 0 {
                est.next_query(&mut rng).unwrap()
            } else {
                let u: Vec<f64> = (0..k).map(|_| rng.random_range(-1.0..1.0)).collect();
                let lo = rng.random_range(-0.5..0.5);
                Hyperplane::from_split(&u, lo, lo + rng.random_range(0.01..0.5)).unwrap()
            };
            let label = if rng.random::<bool>() {
                GroupLabel::G1
            } else {
                GroupLabel::G2
            };
            let vote = GroupVote {
                g1_wins: 0,
                g2_wins: 0,
                ties: 0,
                label: Some(label),
            };
            est.record(h, vote, &mut rng).unwrap();
        }
        let out = est.estimate(&mut rng);
        (est, out)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn constraint_handling_never_leaves_the_feasible_set(seed in any::<u64>(), k in 2usize..6, steps in 1usize..12) {
            let (est, out) = random_run(seed, k, steps);
            for w in est.feasible().pool() {
                prop_assert!(on_truncated_simplex(w, 0.0));
                prop_assert!(est.feasible().constraints().iter().all(|c| c.satisfied(w)));
            }
            prop_assert!(est.feasible().contains(&out.weights), "{:?}", out.weights);
        }
    }

    /// Top-1 accuracy of group comparison on the synthetic source over `users` prioritised
    /// (10×) users cycling over the objectives; user `u` has the same seeds and episodes under
    /// both selections.
    fn accuracy(selection: Selection, mode: LabelMode, m: usize, n: usize, users: usize) -> f64 {
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 5);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let scale = calibrate(OBJ, &mut source, 400, 1 << 40, &mut rng).unwrap();
        let objs = TaskKind::ObjectNav.objectives();
        let mut hits = 0;
        for u in 0..users as u64 {
            let user = SimulatedUser::prioritized(OBJ, objs[u as usize % objs.len()], 10.0)
                .unwrap()
                .with_scale(scale.std().to_vec())
                .unwrap()
                .with_mode(mode);
            let mut labeler =
                SimulatedLabeler::new(&user, ChaCha8Rng::seed_from_u64(derive_parts(&[u, 1])));
            let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[u, 2]));
            let cfg = GroupConfig {
                selection,
                candidates: 20_000,
                pool_size: 2000,
                ..GroupConfig::new(m, n)
            };
            let out = run(OBJ, &mut source, &mut labeler, cfg, u * 1000, &mut rng).unwrap();
            if unique_argmax(&out.weights) == Some(user.top_objective()) {
                hits += 1;
            }
        }
        hits as f64 / users as f64
    }

    /// Group comparison with M = 5, N = 10 over 100 users: random reaches `floor`, active is
    /// at least as good on the same seeds and episodes.
    fn check_m5_n10(mode: LabelMode, floor: f64) {
        let random = accuracy(Selection::Random, mode, 5, 10, 100);
        let active = accuracy(Selection::Active, mode, 5, 10, 100);
        eprintln!("group M=5 N=10, {mode:?} labels, 100 users: top-1 random {random:.2}, active {active:.2}");
        assert!(random >= floor, "{mode:?}: random {random}");
        assert!(
            active >= random,
            "{mode:?}: active {active} < random {random}"
        );
    }

    #[test]
    fn group_m5_n10_deterministic_users() {
        check_m5_n10(LabelMode::Deterministic, 0.9);
    }

    #[test]
    fn group_m5_n10_bradley_terry_users() {
        check_m5_n10(LabelMode::Sampled, 0.7);
    }

    #[test]
    fn same_seed_same_outcome() {
        let (_, a) = random_run(77, 4, 6);
        let (_, b) = random_run(77, 4, 6);
        assert_eq!(a, b);
    }

    #[test]
    fn a_resumed_group_session_equals_the_uninterrupted_one() {
        let u = user();
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 6);
        let cfg = GroupConfig {
            candidates: 3000,
            pool_size: 400,
            ..GroupConfig::new(2, 4)
        };
        let mut lab = SimulatedLabeler::new(&u, ChaCha8Rng::seed_from_u64(2));
        let mut full = MemoryLog::default();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut judge = LabelerJudge(&mut lab);
        let a = run_session(OBJ, &mut source, &mut judge, &mut full, cfg, 0, &mut rng).unwrap();
        let answers: Vec<Answer> = full.0.values().map(|l| l.answer).collect();
        assert_eq!(answers.len(), 8);
        let mut log = MemoryLog::default();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut judge = Scripted(answers[..5].to_vec(), 0);
        assert!(run_session(OBJ, &mut source, &mut judge, &mut log, cfg, 0, &mut rng).is_err());
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut judge = Scripted(answers[5..].to_vec(), 0);
        let b = run_session(OBJ, &mut source, &mut judge, &mut log, cfg, 0, &mut rng).unwrap();
        assert_eq!(judge.1, 3);
        assert_eq!(a, b);
    }

    #[test]
    fn equal_answers_are_half_a_win_for_each_group() {
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // M = 3: one A and two ties give G1 a score of 2 = ⌈2/3·3⌉
        let cfg = GroupConfig {
            candidates: 2000,
            pool_size: 300,
            ..GroupConfig::new(3, 1)
        };
        let script = vec![Answer::Equal, Answer::A, Answer::Equal];
        let out = run_session(
            OBJ,
            &mut source,
            &mut Scripted(script, 0),
            &mut MemoryLog::default(),
            cfg,
            0,
            &mut rng,
        )
        .unwrap();
        let vote = out.queries[0].vote;
        assert_eq!((vote.g1_wins, vote.g2_wins, vote.ties), (1, 0, 2));
        assert_eq!(vote.label, Some(GroupLabel::G1));
        // a record written before ties were counted still reads
        let old: GroupVote =
            serde_json::from_str(r#"{"g1_wins":2,"g2_wins":0,"label":"g1"}"#).unwrap();
        assert_eq!(old.ties, 0);
    }

    /// A policy that ignores its prompt: both trajectories of a pair are the same.
    struct Deaf;

    impl RolloutSource for Deaf {
        fn rollout(&mut self, weights: &Weights, episode: u64) -> Result<Vec<f64>, RolloutError> {
            let e = episode as f64;
            Ok((0..weights.task().k()).map(|i| e - i as f64).collect())
        }
    }

    #[test]
    fn a_session_of_ties_keeps_the_prior_estimate_instead_of_following_g1() {
        let cfg = GroupConfig {
            candidates: 2000,
            pool_size: 2000,
            ..GroupConfig::new(5, 4)
        };
        let session = |judge: &mut dyn Judge| {
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            let mut log = MemoryLog::default();
            run_session(OBJ, &mut Deaf, judge, &mut log, cfg, 0, &mut rng).unwrap()
        };
        let u = user();
        let mut lab = SimulatedLabeler::new(&u, ChaCha8Rng::seed_from_u64(1));
        let out = session(&mut LabelerJudge(&mut lab));
        for q in &out.queries {
            assert_eq!((q.vote.ties, q.vote.label, q.constrained), (5, None, false));
        }
        assert!(out.constraints.is_empty());
        // the estimate is the one before any answer: the mean of the uniform pool
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let prior = GroupEstimator::new(OBJ.k(), cfg, &mut rng)
            .unwrap()
            .estimate(&mut rng);
        assert_eq!(out.weights, prior.weights);
        assert!(
            out.weights.iter().all(|w| (w - 0.2).abs() < 0.02),
            "{:?}",
            out.weights
        );
        // the old rule (a tie goes to the first trajectory) hands every query to G1
        let old = session(&mut Scripted(vec![Answer::A; 20], 0));
        assert!(old
            .queries
            .iter()
            .all(|q| q.vote.label == Some(GroupLabel::G1)));
        assert!(!old.constraints.is_empty());
    }
}
