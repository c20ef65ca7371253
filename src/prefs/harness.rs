//! A Table-3-style evaluation of the trajectory-based estimators (supplement Table 3,
//! `docs/preferences.md#table-3-metrics`, `docs/decisions.md#table-3-columns`),
//! pure apart from the [`RolloutSource`] it is given.
//!
//! For every simulated user and setting it runs pairwise comparison (N ∈ {10, 20, 50, 100, 200,
//! 500}), group comparison (M = 2 with N ∈ {5, 10, 25}; M = 5 with N ∈ {2, 4, 10}; random and
//! active hyperplanes) and the demonstration estimator, and reports per (method, N, M), with a
//! 95 % percentile-bootstrap interval over users:
//! * `acc`: top-1 match, the estimate's unique largest weight is the ground truth's (ties fail);
//! * `peak`: the estimate's largest weight;
//! * `cosine`: cosine similarity with `w*`; `l1`: `‖ŵ − w*‖₁`.
//!
//! [`language_rows`] adds the offline language estimator on the paper's six test instructions
//! (ground truth: the in-context rule's vector for the intended objective, 0.6 on it and the
//! rest shared; `n = m = 1`, the interval is over the instructions).
//!
//! Random and active group runs of a user share episodes and seeds. The demonstration is an
//! idealised demonstrator, the policy itself prompted with `w*` in the episode (a stand-in for
//! the scripted demonstrator), compared with `J` rollouts of Dirichlet(1) weights; its row has
//! `n = 1` and `m = J`. Pairwise rows have `m = 1`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::group::{self, GroupConfig, Selection};
use super::pairwise::{self, PairwiseConfig};
use super::simplex::{dot, unique_argmax};
use super::simulate::{SimulatedLabeler, SimulatedUser};
use super::{demo, language, rollout_in_space, PrefSpace, PrefsError, RolloutSource};
use crate::seeding::derive_parts;
use crate::stats::{bootstrap, Estimate};
use crate::task::TaskKind;

/// What to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HarnessConfig {
    /// Pairwise query counts N (default 10, 20, 50, 100, 200, 500).
    pub pairwise_ns: Vec<usize>,
    /// Group settings `(M, [N…])` (default `(2, [5, 10, 25])`, `(5, [2, 4, 10])`).
    pub group_settings: Vec<(usize, Vec<usize>)>,
    /// Hyperplane rules to run (default random and active).
    pub selections: Vec<Selection>,
    /// Policy rollouts J the demonstration is compared with; `None` skips demonstrations
    /// (default 16).
    pub demo_rollouts: Option<usize>,
    /// Bradley–Terry settings for pairwise and demonstrations.
    pub pairwise: PairwiseConfig,
    /// Dirichlet candidates of the group estimate (default 10⁵).
    pub group_candidates: usize,
    /// Feasible-set pool size of group comparison (default 4000).
    pub group_pool_size: usize,
    /// Bootstrap resamples (default 1000).
    pub bootstrap: usize,
    /// Run seed.
    pub seed: u64,
}

impl Default for HarnessConfig {
    fn default() -> Self {
        HarnessConfig {
            pairwise_ns: vec![10, 20, 50, 100, 200, 500],
            group_settings: vec![(2, vec![5, 10, 25]), (5, vec![2, 4, 10])],
            selections: vec![Selection::Random, Selection::Active],
            demo_rollouts: Some(16),
            pairwise: PairwiseConfig::default(),
            group_candidates: 100_000,
            group_pool_size: 4000,
            bootstrap: 1000,
            seed: 0,
        }
    }
}

/// One table row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// `pairwise`, `group_random`, `group_active` or `demo`.
    pub method: String,
    /// Queries N.
    pub n: usize,
    /// Trajectories per group M (1 for pairwise, J for demonstrations).
    pub m: usize,
    /// Top-1 accuracy.
    pub acc: Estimate,
    /// Mean largest weight.
    pub peak: Estimate,
    /// Mean cosine similarity to `w*`.
    pub cosine: Estimate,
    /// Mean L1 error.
    pub l1: Estimate,
}

/// Per-user metrics of one estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// 1 if the unique top objectives agree, else 0.
    pub acc: f64,
    /// Largest weight of the estimate.
    pub peak: f64,
    /// Cosine similarity.
    pub cosine: f64,
    /// L1 distance.
    pub l1: f64,
}

/// Scores an estimate against the ground truth (vectors of one space).
///
/// # Panics
/// If the lengths differ (programmer error).
pub fn score(estimate: &[f64], truth: &[f64]) -> Score {
    assert_eq!(estimate.len(), truth.len(), "score dimension");
    let top = unique_argmax(truth);
    let acc = f64::from(top.is_some() && unique_argmax(estimate) == top);
    let peak = estimate.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let norms = dot(estimate, estimate).sqrt() * dot(truth, truth).sqrt();
    let cosine = if norms > 0.0 {
        dot(estimate, truth) / norms
    } else {
        0.0
    };
    let l1 = estimate.iter().zip(truth).map(|(a, b)| (a - b).abs()).sum();
    Score {
        acc,
        peak,
        cosine,
        l1,
    }
}

/// The row of `method` (N = `n`, M = `m`): each metric's mean over the users' `scores` with its
/// 95 % percentile-bootstrap interval (`resamples` resamples of the users, drawn jointly for the
/// four metrics: [`crate::stats::bootstrap`], as Table 1's).
fn scored_row<R: Rng + ?Sized>(
    method: String,
    (n, m): (usize, usize),
    scores: &[Score],
    resamples: usize,
    rng: &mut R,
) -> Row {
    let metrics: [fn(&Score) -> f64; 4] = [|s| s.acc, |s| s.peak, |s| s.cosine, |s| s.l1];
    let columns: Vec<Vec<f64>> = metrics
        .iter()
        .map(|f| scores.iter().map(f).collect())
        .collect();
    let [acc, peak, cosine, l1]: [Estimate; 4] = bootstrap(&columns, resamples, 0.95, rng)
        .try_into()
        .expect("one estimate per metric");
    Row {
        method,
        n,
        m,
        acc,
        peak,
        cosine,
        l1,
    }
}

/// One estimator setting of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Setting {
    Pairwise {
        n: usize,
    },
    Group {
        m: usize,
        n: usize,
        selection: Selection,
    },
    Demo {
        j: usize,
    },
}

impl Setting {
    fn method(self) -> &'static str {
        match self {
            Setting::Pairwise { .. } => "pairwise",
            Setting::Group {
                selection: Selection::Random,
                ..
            } => "group_random",
            Setting::Group {
                selection: Selection::Active,
                ..
            } => "group_active",
            Setting::Demo { .. } => "demo",
        }
    }

    fn n_m(self) -> (usize, usize) {
        match self {
            Setting::Pairwise { n } => (n, 1),
            Setting::Group { m, n, .. } => (n, m),
            Setting::Demo { j } => (1, j),
        }
    }

    /// Episodes one run needs.
    fn episodes(self) -> u64 {
        match self {
            Setting::Pairwise { n } => n as u64,
            Setting::Group { m, n, .. } => (m * n) as u64,
            Setting::Demo { .. } => 1,
        }
    }

    /// Identifies the run's episodes and seeds; shared by random and active group runs.
    fn key(self) -> [u64; 3] {
        match self {
            Setting::Pairwise { n } => [1, n as u64, 1],
            Setting::Group { m, n, .. } => [2, n as u64, m as u64],
            Setting::Demo { j } => [3, 1, j as u64],
        }
    }
}

fn settings(cfg: &HarnessConfig) -> Vec<Setting> {
    let mut out: Vec<Setting> = cfg
        .pairwise_ns
        .iter()
        .map(|&n| Setting::Pairwise { n })
        .collect();
    for (m, ns) in &cfg.group_settings {
        for &selection in &cfg.selections {
            out.extend(ns.iter().map(|&n| Setting::Group {
                m: *m,
                n,
                selection,
            }));
        }
    }
    out.extend(cfg.demo_rollouts.map(|j| Setting::Demo { j }));
    out
}

/// Runs one estimator for one user and returns its estimate in the user's space.
fn estimate(
    setting: Setting,
    user: &SimulatedUser,
    source: &mut dyn RolloutSource,
    cfg: &HarnessConfig,
    first_episode: u64,
    seed: u64,
) -> Result<Vec<f64>, PrefsError> {
    let space: PrefSpace = user.space();
    let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[seed, 1]));
    let mut labeler =
        SimulatedLabeler::new(user, ChaCha8Rng::seed_from_u64(derive_parts(&[seed, 2])));
    match setting {
        Setting::Pairwise { n } => {
            let data = pairwise::collect(space, source, &mut labeler, n, first_episode, &mut rng)?;
            Ok(pairwise::fit(&data, &cfg.pairwise)?.weights)
        }
        Setting::Group { m, n, selection } => {
            let gcfg = GroupConfig {
                selection,
                candidates: cfg.group_candidates,
                pool_size: cfg.group_pool_size,
                ..GroupConfig::new(m, n)
            };
            let out = group::run(space, source, &mut labeler, gcfg, first_episode, &mut rng)?;
            Ok(out.weights)
        }
        Setting::Demo { j } => {
            let shown = rollout_in_space(space, source, user.w_star(), first_episode)?;
            Ok(demo::estimate(
                space,
                source,
                &shown,
                first_episode,
                j,
                &cfg.pairwise,
                &mut rng,
            )?
            .weights)
        }
    }
}

/// Runs every configured estimator for every user and aggregates the rows.
///
/// Run `s` of user `u` uses the episodes from `(u·S + s)·B` on, where `S` counts the distinct
/// settings and `B` the most episodes a setting needs, so episodes never overlap between runs.
///
/// # Errors
/// [`PrefsError::Empty`] without users, [`PrefsError::InvalidConfig`] if users live in
/// different spaces, and any estimator's error.
pub fn run(
    source: &mut dyn RolloutSource,
    users: &[SimulatedUser],
    cfg: &HarnessConfig,
) -> Result<Vec<Row>, PrefsError> {
    let first = users.first().ok_or(PrefsError::Empty { what: "users" })?;
    if users.iter().any(|u| u.space() != first.space()) {
        return Err(PrefsError::InvalidConfig {
            field: "users",
            value: users.len() as f64,
            reason: "all users must share one space",
        });
    }
    let settings = settings(cfg);
    let mut keys: Vec<[u64; 3]> = settings.iter().map(|s| s.key()).collect();
    keys.sort_unstable();
    keys.dedup();
    let block = settings.iter().map(|s| s.episodes()).max().unwrap_or(1);
    let mut rows = Vec::with_capacity(settings.len());
    for (r, &setting) in settings.iter().enumerate() {
        let slot = keys.binary_search(&setting.key()).unwrap_or(0) as u64;
        let mut scores = Vec::with_capacity(users.len());
        for (u, user) in users.iter().enumerate() {
            let u = u as u64;
            let key = setting.key();
            let seed = derive_parts(&[cfg.seed, u, key[0], key[1], key[2]]);
            let first_episode = (u * keys.len() as u64 + slot) * block;
            let w = estimate(setting, user, source, cfg, first_episode, seed)?;
            scores.push(score(&w, user.w_star()));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[cfg.seed, 99, r as u64]));
        rows.push(scored_row(
            setting.method().to_string(),
            setting.n_m(),
            &scores,
            cfg.bootstrap,
            &mut rng,
        ));
    }
    Ok(rows)
}

/// The offline language estimator's row on `task`'s six test instructions: `acc` counts an
/// instruction when the estimate's unique top objective is the intended one; `cosine` and `l1`
/// compare with the in-context rule's vector for that objective
/// ([`super::language::spiked_from_scores`] of its indicator).
pub fn language_rows(task: TaskKind, bootstrap_resamples: usize, seed: u64) -> Vec<Row> {
    let space = language::language_space(task);
    let scores: Vec<Score> = language::test_instructions(task)
        .iter()
        .map(|t| {
            let indicator: Vec<f64> = space
                .objectives()
                .iter()
                .map(|&o| f64::from(o == t.intended))
                .collect();
            let truth = language::spiked_from_scores(&indicator);
            let weights = language::offline_weights(task, t.text);
            // the estimator's weights come from its own space, so this cannot fail
            let estimate = space
                .from_weights(&weights)
                .unwrap_or_else(|_| truth.clone());
            score(&estimate, &truth)
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(derive_parts(&[seed, 98]));
    vec![scored_row(
        "language_offline".into(),
        (1, 1),
        &scores,
        bootstrap_resamples,
        &mut rng,
    )]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::simulate::{calibrate, LabelMode};
    use crate::prefs::synthetic::LinearBehaviour;
    use crate::task::TaskKind;

    const OBJ: PrefSpace = PrefSpace::Task(TaskKind::ObjectNav);

    /// `n` prioritised (10×) users cycling over the objectives, in the source's calibrated
    /// units, answering deterministically (the T → 0 limit).
    fn users(source: &mut LinearBehaviour, n: usize) -> Vec<SimulatedUser> {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let scale = calibrate(OBJ, source, 400, 1 << 40, &mut rng).unwrap();
        let objs = TaskKind::ObjectNav.objectives();
        (0..n)
            .map(|i| {
                SimulatedUser::prioritized(OBJ, objs[i % objs.len()], 10.0)
                    .unwrap()
                    .with_scale(scale.std().to_vec())
                    .unwrap()
                    .with_mode(LabelMode::Deterministic)
            })
            .collect()
    }

    fn quick_config() -> HarnessConfig {
        HarnessConfig {
            group_candidates: 10_000,
            group_pool_size: 1000,
            bootstrap: 500,
            ..HarnessConfig::default()
        }
    }

    fn row<'a>(rows: &'a [Row], method: &str, n: usize, m: usize) -> &'a Row {
        rows.iter()
            .find(|r| r.method == method && r.n == n && r.m == m)
            .unwrap_or_else(|| panic!("no row {method} {n} {m}"))
    }

    /// The synthetic Table 3 (printed with `--nocapture`).
    #[test]
    fn synthetic_table_3() {
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 21);
        let users = users(&mut source, 30);
        let rows = run(&mut source, &users, &quick_config()).unwrap();
        assert_eq!(rows.len(), 6 + 2 * 6 + 1);
        for r in &rows {
            eprintln!(
                "{:>13} N={:<3} M={:<2} acc {:.3} [{:.3}, {:.3}]  peak {:.3}  cos {:.3}  L1 {:.3}",
                r.method,
                r.n,
                r.m,
                r.acc.mean,
                r.acc.ci_low,
                r.acc.ci_high,
                r.peak.mean,
                r.cosine.mean,
                r.l1.mean
            );
            for i in [r.acc, r.peak, r.cosine, r.l1] {
                assert!(
                    i.ci_low <= i.mean + 1e-12 && i.mean <= i.ci_high + 1e-12,
                    "{r:?}"
                );
            }
        }
        // pairwise is data-hungry but accurate with 500 comparisons
        assert!(row(&rows, "pairwise", 500, 1).acc.mean >= 0.9);
        assert!(row(&rows, "pairwise", 500, 1).l1.mean < row(&rows, "pairwise", 10, 1).l1.mean);
        // group comparison reaches similar accuracy with 100 trajectories
        assert!(row(&rows, "group_random", 10, 5).acc.mean >= 0.8);
        assert!(row(&rows, "group_active", 10, 5).acc.mean >= 0.8);
        assert!(row(&rows, "demo", 1, 16).acc.mean >= 0.8);
        // rows serialise with the documented keys
        let json = serde_json::to_value(&rows[0]).unwrap();
        for key in ["method", "n", "m", "acc", "peak", "cosine", "l1"] {
            assert!(json.get(key).is_some(), "{key}");
        }
    }

    /// Records every (weights, episode) a harness asks for.
    struct Recording<'a> {
        inner: &'a mut LinearBehaviour,
        asked: std::collections::BTreeSet<(Vec<u64>, u64)>,
    }

    impl RolloutSource for Recording<'_> {
        fn rollout(
            &mut self,
            weights: &crate::task::Weights,
            episode: u64,
        ) -> Result<Vec<f64>, super::super::RolloutError> {
            let bits = weights.as_slice().iter().map(|w| w.to_bits()).collect();
            self.asked.insert((bits, episode % 24));
            self.inner.rollout(weights, episode)
        }
    }

    #[test]
    fn with_a_prompt_library_every_query_reuses_the_library_rollouts() {
        use super::super::{PromptLibrary, WithLibrary};
        let mut behaviour = LinearBehaviour::new(TaskKind::ObjectNav, 21);
        let users = users(&mut behaviour, 20);
        let library = PromptLibrary::sample(OBJ, 16, 5).unwrap();
        let mut recording = Recording {
            inner: &mut behaviour,
            asked: Default::default(),
        };
        let cfg = HarnessConfig {
            pairwise_ns: vec![200],
            group_settings: vec![(5, vec![10])],
            demo_rollouts: None,
            ..quick_config()
        };
        let mut source = WithLibrary {
            source: &mut recording,
            library: &library,
        };
        let rows = run(&mut source, &users, &cfg).unwrap();
        // 20 users × (200 pairs + 2 × 50 group pairs) = 6000 comparisons; the prompts come
        // from the 31 library weights (16 Dirichlet, 15 spiked) in (episode mod 24)
        let allowed: std::collections::BTreeSet<Vec<u64>> = library
            .weights()
            .iter()
            .map(|w| {
                let w = OBJ.to_weights(w).unwrap();
                w.as_slice().iter().map(|x| x.to_bits()).collect()
            })
            .collect();
        let outside = recording
            .asked
            .iter()
            .filter(|(w, _)| !allowed.contains(w))
            .count();
        let inside = recording.asked.len() - outside;
        assert!(inside <= (16 + 15) * 24, "{inside}");
        // only group prompts for slivers without a library member are fresh: a few per run
        assert!(outside <= 20 * 50 / 4, "{outside} fresh prompts");
        eprintln!("{inside} library rollouts, {outside} fresh");
        // and the estimators still recover the prioritised objective
        assert!(row(&rows, "pairwise", 200, 1).acc.mean >= 0.85, "{rows:?}");
        assert!(
            row(&rows, "group_random", 10, 5).acc.mean >= 0.8,
            "{rows:?}"
        );
        assert!(
            row(&rows, "group_active", 10, 5).acc.mean >= 0.8,
            "{rows:?}"
        );
    }

    #[test]
    fn same_seed_same_table() {
        let cfg = HarnessConfig {
            pairwise_ns: vec![20],
            group_settings: vec![(2, vec![3])],
            group_candidates: 2000,
            group_pool_size: 500,
            bootstrap: 100,
            ..HarnessConfig::default()
        };
        let mut a = LinearBehaviour::new(TaskKind::ObjectNav, 3);
        let mut b = LinearBehaviour::new(TaskKind::ObjectNav, 3);
        let ua = users(&mut a, 5);
        let ub = users(&mut b, 5);
        assert_eq!(
            run(&mut a, &ua, &cfg).unwrap(),
            run(&mut b, &ub, &cfg).unwrap()
        );
    }

    #[test]
    fn the_offline_language_row_scores_the_six_instructions() {
        for task in [TaskKind::ObjectNav, TaskKind::FleeNav] {
            let rows = language_rows(task, 200, 1);
            assert_eq!(rows.len(), 1);
            let r = &rows[0];
            assert_eq!((r.method.as_str(), r.n, r.m), ("language_offline", 1, 1));
            // the offline lexicon picks the intended objective of every test instruction
            assert_eq!(r.acc.mean, 1.0, "{task:?}: {r:?}");
            assert!(r.peak.mean >= 0.4 && r.peak.mean <= 0.6 + 1e-12, "{r:?}");
            assert!(r.cosine.mean > 0.8, "{r:?}");
            assert_eq!(language_rows(task, 200, 1), rows);
        }
    }

    #[test]
    fn metrics() {
        let s = score(&[0.6, 0.2, 0.2], &[0.8, 0.1, 0.1]);
        assert_eq!(s.acc, 1.0);
        assert!((s.peak - 0.6).abs() < 1e-12);
        assert!((s.l1 - 0.4).abs() < 1e-12);
        assert!(s.cosine > 0.95 && s.cosine <= 1.0);
        // a tie at the top fails
        assert_eq!(score(&[0.4, 0.4, 0.2], &[0.8, 0.1, 0.1]).acc, 0.0);
    }

    #[test]
    fn rejects_empty_and_mixed_users() {
        let mut source = LinearBehaviour::new(TaskKind::ObjectNav, 0);
        assert!(matches!(
            run(&mut source, &[], &HarnessConfig::default()),
            Err(PrefsError::Empty { .. })
        ));
        let a = SimulatedUser::new(OBJ, vec![0.2; 5]).unwrap();
        let b = SimulatedUser::new(PrefSpace::FleeNav3, vec![0.5, 0.25, 0.25]).unwrap();
        assert!(run(&mut source, &[a, b], &HarnessConfig::default()).is_err());
    }
}
