//! Pairwise trajectory comparison: Bradley–Terry maximum likelihood on the truncated simplex
//! (`docs/preferences.md#pairwise-comparison`).
//!
//! Each comparison holds two trajectories' sub-reward sums and the preferred one. The vectors
//! are first z-scored per objective over the pool of all trajectories in the data set
//! (`docs/decisions.md#pairwise-domain`: without it the raw scales of safety and exploration
//! dominate); the [`Standardizer`] is part of the result. The model is
//! `P(a ≻ b | w) = σ(w·(z_a − z_b) / T)` and the estimate
//! `ŵ = argmax Σ_n ln P(y_n | w)` over `{w : w_i ≥ lb, Σ w = 1}` with `lb = 0.05` by default
//! (`docs/decisions.md#pairwise-domain`; it reproduces Table 3's constant peak 0.800 = 1 − 4·0.05,
//! the vertex the nearly linear likelihood is driven to). An answer enters as the soft label
//! `y = 1, 0` or `½` ([`Preferred::share_a`]): its term is `y ln σ(w·Δz/T) + (1 − y) ln σ(−w·Δz/T)`,
//! so an Equal answer is half a win each way, largest where `w·Δz = 0`
//! (`docs/preferences.md#equal-answers`). The objective stays concave with the same curvature
//! bound.
//!
//! Solvers (the mean log-likelihood is concave, so both reach the maximum):
//! * [`Solver::ProjectedGradient`]: `w ← Π(w + η ∇L)`, with Π the exact Euclidean projection
//!   ([`super::simplex::project_truncated`]) and the fixed step `η = 1/L`,
//!   `L = Σ_n ‖x_n‖² / (4 N T²)`, an upper bound of the gradient's Lipschitz constant, so every
//!   step increases the likelihood.
//! * [`Solver::MirrorDescent`]: exponentiated gradient on `u` with `w = lb + (1 − K·lb)·u`,
//!   `u ← u ⊙ exp(η ∇_u L) / Z`, step `η = 1/L∞`, `L∞ = (1 − K·lb)² Σ_n ‖x_n‖∞² / (4 N T²)`
//!   (the smoothness constant for the ℓ1 geometry).
//!
//! Both start from the centre `1/K` and stop when no weight moves by more than `tol` in one
//! iteration, or after `max_iters` (then `converged` is false).

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::session::{ask, AnswerLog, Judge, LabelerJudge, MemoryLog};
use super::simplex::{
    check_lower_bound, dot, log_sigmoid, max_abs_diff, project_truncated, sigmoid,
};
use super::{
    check_vector, require_positive, Labeler, PrefSpace, Preferred, PrefsError, RolloutSource,
};

/// One answered query: two trajectories' sub-reward sums and the preferred one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// `r(τ_a)` in the estimator's space.
    pub a: Vec<f64>,
    /// `r(τ_b)` in the estimator's space.
    pub b: Vec<f64>,
    /// The person's choice ([`Preferred::Equal`]: no preference).
    pub preferred: Preferred,
}

/// One likelihood term: `x = (z_a − z_b)/T` and the soft label `y` (the first trajectory's share
/// of a win); its log-likelihood is `y ln σ(w·x) + (1 − y) ln σ(−w·x)`.
struct Term {
    x: Vec<f64>,
    y: f64,
}

/// Per-objective z-scoring `z = (r − mean) / std`, fitted on a pool of rollouts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    mean: Vec<f64>,
    std: Vec<f64>,
}

impl Standardizer {
    /// Fits means and population standard deviations over `pool`. An objective that is
    /// constant over the pool (std below `1e-12`) is centred but not scaled (std recorded as 1).
    ///
    /// # Errors
    /// [`PrefsError::Empty`] for an empty pool, [`PrefsError::Dimension`] /
    /// [`PrefsError::NotFinite`] for malformed vectors.
    pub fn fit<'a, I>(pool: I) -> Result<Self, PrefsError>
    where
        I: IntoIterator<Item = &'a [f64]>,
    {
        let pool: Vec<&[f64]> = pool.into_iter().collect();
        let first = pool.first().ok_or(PrefsError::Empty {
            what: "rollouts in the pool",
        })?;
        let k = first.len();
        for r in &pool {
            check_vector("pool sub-rewards", r, k)?;
        }
        let n = pool.len() as f64;
        let mean: Vec<f64> = (0..k)
            .map(|i| pool.iter().map(|r| r[i]).sum::<f64>() / n)
            .collect();
        let std = (0..k)
            .map(|i| {
                let var = pool.iter().map(|r| (r[i] - mean[i]).powi(2)).sum::<f64>() / n;
                let s = var.sqrt();
                if s < 1e-12 {
                    1.0
                } else {
                    s
                }
            })
            .collect();
        Ok(Standardizer { mean, std })
    }

    /// `(r − mean) / std`.
    ///
    /// # Panics
    /// If `r` has another length than the pool's vectors (programmer error).
    pub fn apply(&self, r: &[f64]) -> Vec<f64> {
        assert_eq!(r.len(), self.mean.len(), "standardizer dimension");
        r.iter()
            .zip(self.mean.iter().zip(&self.std))
            .map(|(x, (m, s))| (x - m) / s)
            .collect()
    }

    /// Per-objective means of the pool.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Per-objective standard deviations of the pool (1 for constant objectives).
    pub fn std(&self) -> &[f64] {
        &self.std
    }
}

/// The optimiser for the constrained likelihood.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// Projected gradient ascent with the exact truncated-simplex projection.
    ProjectedGradient,
    /// Mirror descent with the entropy mirror map (exponentiated gradient).
    MirrorDescent,
}

/// Settings of the Bradley–Terry fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairwiseConfig {
    /// Per-component lower bound `lb` of the weights (default 0.05,
    /// `docs/decisions.md#pairwise-domain`); needs `K·lb ≤ 1`.
    pub lower_bound: f64,
    /// Model temperature `T` (default 1): `P = σ(w·Δz / T)`.
    pub temperature: f64,
    /// Optimiser (default projected gradient).
    pub solver: Solver,
    /// Iteration cap (default 5000).
    pub max_iters: usize,
    /// Stop when no weight moves by more than this in one iteration (default 1e-10).
    pub tol: f64,
    /// Step size; `None` (default) uses the safe `1/L` of the module docs.
    pub step: Option<f64>,
}

impl Default for PairwiseConfig {
    fn default() -> Self {
        PairwiseConfig {
            lower_bound: 0.05,
            temperature: 1.0,
            solver: Solver::ProjectedGradient,
            max_iters: 5000,
            tol: 1e-10,
            step: None,
        }
    }
}

/// The fitted weights and how they were obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairwiseFit {
    /// `ŵ` in the comparisons' space (on the truncated simplex).
    pub weights: Vec<f64>,
    /// The z-scoring applied to every trajectory before fitting.
    pub standardizer: Standardizer,
    /// Mean log-likelihood at `ŵ`.
    pub log_likelihood: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Whether the stopping tolerance was reached before `max_iters`.
    pub converged: bool,
    /// The step size used.
    pub step: f64,
}

/// Fits Bradley–Terry weights to answered comparisons (module docs for the method).
///
/// # Errors
/// [`PrefsError::Empty`] without comparisons, [`PrefsError::Dimension`] /
/// [`PrefsError::NotFinite`] for malformed vectors, [`PrefsError::InvalidConfig`] for a bad
/// lower bound, temperature, step or tolerance.
pub fn fit(comparisons: &[Comparison], cfg: &PairwiseConfig) -> Result<PairwiseFit, PrefsError> {
    let first = comparisons.first().ok_or(PrefsError::Empty {
        what: "comparisons",
    })?;
    let k = first.a.len();
    for c in comparisons {
        check_vector("compared sub-rewards", &c.a, k)?;
        check_vector("compared sub-rewards", &c.b, k)?;
    }
    check_config(cfg, k)?;
    let standardizer = Standardizer::fit(
        comparisons
            .iter()
            .flat_map(|c| [c.a.as_slice(), c.b.as_slice()]),
    )?;
    let terms: Vec<Term> = comparisons
        .iter()
        .map(|c| {
            let (za, zb) = (standardizer.apply(&c.a), standardizer.apply(&c.b));
            Term {
                x: za
                    .iter()
                    .zip(&zb)
                    .map(|(p, q)| (p - q) / cfg.temperature)
                    .collect(),
                y: c.preferred.share_a(),
            }
        })
        .collect();
    // finite inputs can still overflow while standardising (|r| near f64::MAX)
    if let Some(&value) = terms.iter().flat_map(|t| &t.x).find(|v| !v.is_finite()) {
        return Err(PrefsError::NotFinite {
            what: "standardised sub-reward differences",
            value,
        });
    }
    let (weights, iterations, converged, step) = match cfg.solver {
        Solver::ProjectedGradient => projected_gradient(&terms, k, cfg),
        Solver::MirrorDescent => mirror_descent(&terms, k, cfg),
    };
    Ok(PairwiseFit {
        log_likelihood: mean_log_likelihood(&terms, &weights),
        weights,
        standardizer,
        iterations,
        converged,
        step,
    })
}

/// Asks `labeler` about `n` fresh pairs: per query two Dirichlet(1) weight vectors of `space`
/// (our reading, `docs/preferences.md#pairwise-comparison`), rolled out in the same episode
/// `first_episode + query` ([`run_session`] with the labeler as judge and nothing logged).
///
/// # Errors
/// Rollout, labeler and dimension errors.
pub fn collect<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    labeler: &mut dyn Labeler,
    n: usize,
    first_episode: u64,
    rng: &mut R,
) -> Result<Vec<Comparison>, PrefsError> {
    let mut judge = LabelerJudge(labeler);
    let mut log = MemoryLog::default();
    run_session(space, source, &mut judge, &mut log, n, first_episode, rng)
}

/// A pairwise-comparison session: `n` queries, each two Dirichlet(1) weight vectors of `space` drawn from
/// `rng` and rolled out in episode `first_episode + query`. Returns every answered comparison,
/// Equal answers included (they are ties in [`fit`]).
///
/// # Errors
/// Rollout, judge, log and replay errors.
pub fn run_session<R: Rng + ?Sized>(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    judge: &mut dyn Judge,
    log: &mut dyn AnswerLog,
    n: usize,
    first_episode: u64,
    rng: &mut R,
) -> Result<Vec<Comparison>, PrefsError> {
    let mut out = Vec::with_capacity(n);
    for q in 0..n {
        let prompts = source.prompts();
        let (wa, wb) = (prompts.draw(space.k(), rng), prompts.draw(space.k(), rng));
        let episode = first_episode + q as u64;
        let at = (q, 0, 1, n);
        let (preferred, a, b) = ask(space, source, judge, log, at, episode, &wa, &wb)?;
        out.push(Comparison { a, b, preferred });
    }
    Ok(out)
}

fn check_config(cfg: &PairwiseConfig, k: usize) -> Result<(), PrefsError> {
    check_lower_bound(cfg.lower_bound, k)?;
    require_positive("temperature", cfg.temperature)?;
    require_positive("tol", cfg.tol)?;
    if let Some(s) = cfg.step {
        require_positive("step", s)?;
    }
    Ok(())
}

/// Mean of `y_n ln σ(w·x_n) + (1 − y_n) ln σ(−w·x_n)`.
fn mean_log_likelihood(terms: &[Term], w: &[f64]) -> f64 {
    terms
        .iter()
        .map(|t| {
            let u = dot(w, &t.x);
            t.y * log_sigmoid(u) + (1.0 - t.y) * log_sigmoid(-u)
        })
        .sum::<f64>()
        / terms.len() as f64
}

/// Gradient of the mean log-likelihood: mean of `(y_n σ(−u_n) − (1 − y_n) σ(u_n)) x_n` with
/// `u_n = w·x_n` (that is `(y_n − σ(u_n)) x_n`, written so that a certain answer's coefficient
/// is one logistic, without cancellation).
fn gradient(terms: &[Term], w: &[f64]) -> Vec<f64> {
    let mut g = vec![0.0; w.len()];
    for t in terms {
        let u = dot(w, &t.x);
        let c = t.y * sigmoid(-u) - (1.0 - t.y) * sigmoid(u);
        g.iter_mut().zip(&t.x).for_each(|(gi, xi)| *gi += c * xi);
    }
    let n = terms.len() as f64;
    g.iter_mut().for_each(|gi| *gi /= n);
    g
}

fn projected_gradient(
    terms: &[Term],
    k: usize,
    cfg: &PairwiseConfig,
) -> (Vec<f64>, usize, bool, f64) {
    let lipschitz = terms.iter().map(|t| dot(&t.x, &t.x)).sum::<f64>() / (4.0 * terms.len() as f64);
    let mut w = vec![1.0 / k as f64; k];
    if lipschitz == 0.0 {
        // every pair identical after standardising: the likelihood is flat
        return (w, 0, true, 0.0);
    }
    let step = cfg.step.unwrap_or(1.0 / lipschitz);
    for it in 1..=cfg.max_iters {
        let g = gradient(terms, &w);
        let v: Vec<f64> = w.iter().zip(&g).map(|(wi, gi)| wi + step * gi).collect();
        let next = project_truncated(&v, cfg.lower_bound);
        let done = max_abs_diff(&next, &w) <= cfg.tol;
        w = next;
        if done {
            return (w, it, true, step);
        }
    }
    (w, cfg.max_iters, false, step)
}

fn mirror_descent(terms: &[Term], k: usize, cfg: &PairwiseConfig) -> (Vec<f64>, usize, bool, f64) {
    let lb = cfg.lower_bound;
    let span = 1.0 - k as f64 * lb;
    let to_w = |u: &[f64]| -> Vec<f64> { u.iter().map(|ui| lb + span * ui).collect() };
    let mut u = vec![1.0 / k as f64; k];
    let sup2 = terms
        .iter()
        .map(|t| t.x.iter().fold(0.0f64, |m, v| m.max(v.abs())).powi(2))
        .sum::<f64>()
        / terms.len() as f64;
    let smooth = span * span * sup2 / 4.0;
    if smooth <= 0.0 {
        // a single feasible point, or a flat likelihood
        return (to_w(&u), 0, true, 0.0);
    }
    let step = cfg.step.unwrap_or(1.0 / smooth);
    let mut w = to_w(&u);
    for it in 1..=cfg.max_iters {
        let g = gradient(terms, &w);
        // exponentiate relative to the largest exponent for stability
        let expo: Vec<f64> = u
            .iter()
            .zip(&g)
            .map(|(ui, gi)| ui.ln() + step * span * gi)
            .collect();
        let top = expo.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut next: Vec<f64> = expo.iter().map(|e| (e - top).exp()).collect();
        let z: f64 = next.iter().sum();
        next.iter_mut().for_each(|v| *v /= z);
        let next_w = project_truncated(&to_w(&next), lb);
        let done = max_abs_diff(&next_w, &w) <= cfg.tol;
        u = next;
        w = next_w;
        if done {
            return (w, it, true, step);
        }
    }
    (w, cfg.max_iters, false, step)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::session::tests::{user, Scripted};
    use crate::prefs::session::Answer;
    use crate::prefs::simplex::{on_truncated_simplex, unique_argmax};
    use crate::prefs::simulate::{calibrate, LabelMode, SimulatedLabeler, SimulatedUser};
    use crate::prefs::synthetic::LinearBehaviour;
    use crate::task::{Objective, TaskKind};
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const OBJ: PrefSpace = PrefSpace::Task(TaskKind::ObjectNav);

    fn l1(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
    }

    /// Comparisons from a prioritised user on the synthetic source, with the user's units set
    /// to the source's population spread so `w*` is in the estimator's standardised units.
    fn synthetic_comparisons(
        objective: Objective,
        n: usize,
        seed: u64,
    ) -> (SimulatedUser, Vec<Comparison>) {
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let scale = calibrate(OBJ, &mut source, 400, 1_000_000, &mut rng).unwrap();
        let user = SimulatedUser::prioritized(OBJ, objective, 10.0)
            .unwrap()
            .with_scale(scale.std().to_vec())
            .unwrap();
        let mut labeler = SimulatedLabeler::new(&user, ChaCha8Rng::seed_from_u64(seed + 1));
        let data = collect(OBJ, &mut source, &mut labeler, n, 0, &mut rng).unwrap();
        (user, data)
    }

    #[test]
    fn recovers_prioritized_weights_from_500_comparisons() {
        // stated tolerance: top-1 right and L1 < 0.4 for every objective, mean L1 < 0.3
        let mut total = 0.0;
        for (i, &objective) in TaskKind::ObjectNav.objectives().iter().enumerate() {
            let (user, data) = synthetic_comparisons(objective, 500, 100 + i as u64);
            for solver in [Solver::ProjectedGradient, Solver::MirrorDescent] {
                let cfg = PairwiseConfig {
                    solver,
                    ..PairwiseConfig::default()
                };
                let fit = fit(&data, &cfg).unwrap();
                assert!(fit.converged, "{solver:?} did not converge");
                assert!(on_truncated_simplex(&fit.weights, 0.05));
                assert_eq!(unique_argmax(&fit.weights), Some(i), "{:?}", fit.weights);
                let err = l1(&fit.weights, user.w_star());
                assert!(
                    err < 0.4,
                    "{objective:?} {solver:?}: L1 {err} {:?}",
                    fit.weights
                );
                total += err / 10.0;
            }
        }
        assert!(total < 0.3, "mean L1 {total}");
    }

    #[test]
    fn solvers_agree_on_the_maximum() {
        let (_, data) = synthetic_comparisons(Objective::HouseExploration, 200, 7);
        let pg = fit(&data, &PairwiseConfig::default()).unwrap();
        let md = fit(
            &data,
            &PairwiseConfig {
                solver: Solver::MirrorDescent,
                ..PairwiseConfig::default()
            },
        )
        .unwrap();
        assert!(
            l1(&pg.weights, &md.weights) < 1e-4,
            "{:?} {:?}",
            pg.weights,
            md.weights
        );
        assert!((pg.log_likelihood - md.log_likelihood).abs() < 1e-9);
    }

    #[test]
    fn separable_data_goes_to_the_truncated_vertex() {
        // only the first objective differs within a pair, and the larger one always wins:
        // the likelihood grows without bound along e_0, so ŵ is the vertex 0.8 / 0.05
        let data: Vec<Comparison> = (0..40)
            .map(|i| {
                let x = (i % 7) as f64 - 3.0;
                let rest = [x, -2.0 * x, 0.5 * i as f64, x * x];
                let mut a = vec![x + 1.0 + (i % 3) as f64];
                a.extend(rest);
                let mut b = vec![x];
                b.extend(rest);
                Comparison {
                    a,
                    b,
                    preferred: Preferred::A,
                }
            })
            .collect();
        let f = fit(&data, &PairwiseConfig::default()).unwrap();
        assert!((f.weights[0] - 0.8).abs() < 1e-6, "{:?}", f.weights);
    }

    #[test]
    fn standardizer_z_scores_and_handles_constant_objectives() {
        let pool = [vec![1.0, 5.0], vec![3.0, 5.0]];
        let s = Standardizer::fit(pool.iter().map(|v| v.as_slice())).unwrap();
        assert_eq!(s.mean(), &[2.0, 5.0]);
        assert_eq!(s.std(), &[1.0, 1.0]);
        assert_eq!(s.apply(&[3.0, 6.0]), vec![1.0, 1.0]);
        assert!(Standardizer::fit(std::iter::empty()).is_err());
    }

    #[test]
    fn rejects_bad_input() {
        let c = Comparison {
            a: vec![1.0; 5],
            b: vec![0.0; 5],
            preferred: Preferred::A,
        };
        assert!(matches!(
            fit(&[], &PairwiseConfig::default()),
            Err(PrefsError::Empty { .. })
        ));
        let bad_len = Comparison {
            b: vec![0.0; 4],
            ..c.clone()
        };
        assert!(matches!(
            fit(&[bad_len], &PairwiseConfig::default()),
            Err(PrefsError::Dimension { .. })
        ));
        let nan = Comparison {
            b: vec![f64::NAN; 5],
            ..c.clone()
        };
        // finite but overflowing: the pool mean is infinite
        let big = Comparison {
            a: vec![f64::MAX; 5],
            b: vec![f64::MAX; 5],
            ..c.clone()
        };
        let small = Comparison {
            a: vec![-f64::MAX; 5],
            b: vec![-f64::MAX; 5],
            ..c.clone()
        };
        assert!(matches!(
            fit(&[big, small], &PairwiseConfig::default()),
            Err(PrefsError::NotFinite { .. })
        ));
        assert!(matches!(
            fit(&[nan], &PairwiseConfig::default()),
            Err(PrefsError::NotFinite { .. })
        ));
        let lb = PairwiseConfig {
            lower_bound: 0.3,
            ..PairwiseConfig::default()
        };
        assert!(matches!(
            fit(std::slice::from_ref(&c), &lb),
            Err(PrefsError::InvalidConfig { .. })
        ));
        let t = PairwiseConfig {
            temperature: 0.0,
            ..PairwiseConfig::default()
        };
        assert!(fit(&[c], &t).is_err());
    }

    #[test]
    fn same_seed_same_fit() {
        let (_, a) = synthetic_comparisons(Objective::Safety, 100, 3);
        let (_, b) = synthetic_comparisons(Objective::Safety, 100, 3);
        assert_eq!(a, b);
        let cfg = PairwiseConfig::default();
        assert_eq!(fit(&a, &cfg).unwrap(), fit(&b, &cfg).unwrap());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn fits_stay_on_the_truncated_simplex(
            raw in prop::collection::vec((prop::collection::vec(-50f64..50.0, 4), prop::collection::vec(-50f64..50.0, 4), 0usize..3), 1..30),
            lb in 0.0f64..0.25,
            md in any::<bool>(),
        ) {
            let data: Vec<Comparison> = raw
                .into_iter()
                .map(|(a, b, i)| Comparison { a, b, preferred: [Preferred::A, Preferred::B, Preferred::Equal][i] })
                .collect();
            let cfg = PairwiseConfig {
                lower_bound: lb,
                solver: if md { Solver::MirrorDescent } else { Solver::ProjectedGradient },
                max_iters: 300,
                ..PairwiseConfig::default()
            };
            let f = fit(&data, &cfg).unwrap();
            prop_assert!(on_truncated_simplex(&f.weights, lb), "{:?}", f.weights);
        }
    }

    #[test]
    fn an_interrupted_pairwise_session_resumes_to_the_same_answers() {
        let u = user();
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 4);
        // the uninterrupted session
        let mut lab = SimulatedLabeler::new(&u, ChaCha8Rng::seed_from_u64(1));
        let mut full = MemoryLog::default();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let all = run_session(
            OBJ,
            &mut source,
            &mut LabelerJudge(&mut lab),
            &mut full,
            6,
            0,
            &mut rng,
        )
        .unwrap();
        assert_eq!(all.len(), 6);
        let answers: Vec<Answer> = full.0.values().map(|l| l.answer).collect();
        // a person who answers three questions and quits: three labels are logged
        let mut log = MemoryLog::default();
        let mut judge = Scripted(answers[..3].to_vec(), 0);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let err = run_session(OBJ, &mut source, &mut judge, &mut log, 6, 0, &mut rng).unwrap_err();
        assert!(matches!(err, PrefsError::Labeler(_)), "{err}");
        assert_eq!(log.0.len(), 3);
        // the rerun asks only the other three
        let mut judge = Scripted(answers[3..].to_vec(), 0);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let again = run_session(OBJ, &mut source, &mut judge, &mut log, 6, 0, &mut rng).unwrap();
        assert_eq!(judge.1, 3);
        assert_eq!(again, all);
        assert_eq!(log, full);
        // another seed draws other queries: the log is refused, not silently reused
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let err = run_session(OBJ, &mut source, &mut judge, &mut log, 6, 0, &mut rng).unwrap_err();
        assert!(
            matches!(err, PrefsError::Replay { query: 0, pair: 0 }),
            "{err}"
        );
    }

    #[test]
    fn equal_answers_stay_in_the_comparisons() {
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let script = vec![Answer::Equal, Answer::A, Answer::Equal];
        let got = run_session(
            OBJ,
            &mut source,
            &mut Scripted(script.clone(), 0),
            &mut MemoryLog::default(),
            3,
            0,
            &mut rng,
        )
        .unwrap();
        let answers: Vec<Preferred> = got.iter().map(|c| c.preferred).collect();
        assert_eq!(answers, script);
    }

    /// Pairs in which each trajectory is better by `gap` on one objective of a pair `(i, j)`,
    /// for every ordered pair of objectives: the data set is symmetric under any permutation of
    /// the objectives.
    fn symmetric_pairs(gap: f64) -> Vec<(Vec<f64>, Vec<f64>)> {
        let k = OBJ.k();
        let mut out = Vec::new();
        for i in 0..k {
            for j in (0..k).filter(|&j| j != i) {
                let mut a = vec![1.0; k];
                let mut b = vec![1.0; k];
                a[i] += gap;
                b[j] += gap;
                out.push((a, b));
            }
        }
        out
    }

    #[test]
    fn equal_answers_between_symmetric_pairs_keep_the_uniform_estimate() {
        let data: Vec<Comparison> = symmetric_pairs(2.0)
            .into_iter()
            .map(|(a, b)| Comparison {
                a,
                b,
                preferred: Preferred::Equal,
            })
            .collect();
        for solver in [Solver::ProjectedGradient, Solver::MirrorDescent] {
            let cfg = PairwiseConfig {
                solver,
                ..PairwiseConfig::default()
            };
            let f = fit(&data, &cfg).unwrap();
            assert!(f.converged);
            for w in &f.weights {
                assert!((w - 0.2).abs() < 1e-12, "{solver:?}: {:?}", f.weights);
            }
            // a tie's likelihood at w·Δ = 0 is ln σ(0) = −ln 2
            assert!((f.log_likelihood + std::f64::consts::LN_2).abs() < 1e-12);
        }
    }

    #[test]
    fn ties_of_a_deterministic_user_do_not_pull_towards_the_first_trajectory() {
        // the first trajectory is always better on TE and the second as much better on HE (S is
        // the same), so the pool is symmetric in TE and HE; a user who weighs them alike ties
        let u = SimulatedUser::new(PrefSpace::FleeNav3, vec![1.0 / 3.0; 3])
            .unwrap()
            .with_mode(LabelMode::Deterministic);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let data: Vec<Comparison> = [0.5, 1.0, 2.5, 4.0, 7.25]
            .iter()
            .map(|&gap| {
                let (a, b) = (vec![1.0 + gap, 1.0, -3.0], vec![1.0, 1.0 + gap, -3.0]);
                let preferred = u.label(&a, &b, &mut rng).unwrap();
                Comparison { a, b, preferred }
            })
            .collect();
        assert!(data.iter().all(|c| c.preferred == Preferred::Equal));
        let f = fit(&data, &PairwiseConfig::default()).unwrap();
        for w in &f.weights {
            assert!((w - 1.0 / 3.0).abs() < 1e-12, "{:?}", f.weights);
        }
        // the old rule (a tie goes to the first trajectory) drives ŵ to TE's vertex
        let biased: Vec<Comparison> = data
            .into_iter()
            .map(|c| Comparison {
                preferred: Preferred::A,
                ..c
            })
            .collect();
        let f = fit(&biased, &PairwiseConfig::default()).unwrap();
        assert!((f.weights[0] - 0.9).abs() < 1e-6, "{:?}", f.weights);
    }
}
