//! Reward-weight inference: turning a person's feedback into a weight vector that prompts the
//! frozen, weight-conditioned policy (`docs/preferences.md`).
//!
//! Everything here is pure: a trajectory is summarised by its per-objective episode sums
//! `r(τ) ∈ R^K`, and rollouts come from a [`RolloutSource`] that the evaluation module implements
//! with real rollouts (tests use [`synthetic::LinearBehaviour`]). The roles follow
//! imitation's preference-comparison split, made small:
//!
//! * [`simulate`]: simulated users (ground truth `w*`, Bradley–Terry labels, group labels).
//! * [`pairwise`]: Bradley–Terry maximum likelihood on the truncated simplex
//!   (`docs/decisions.md#pairwise-domain`).
//! * [`group`]: group comparison with probabilistic rejection (Algorithm 1,
//!   `docs/decisions.md#group-comparison-constants`), Theorem 1.
//! * [`demo`]: demonstrations as comparisons against the policy's own rollouts
//!   (`docs/decisions.md#demonstration-estimator`).
//! * [`language`]: prompt templates, answer parser, an OpenAI-compatible client and an offline
//!   lexicon estimator.
//! * [`harness`]: the Table-3-style evaluation over simulated users (and the offline language
//!   estimator's rows).
//! * [`session`]: the questions of a pairwise or group session put to a [`session::Judge`] (a
//!   person or a simulated user), every answer logged at once and replayed on a rerun;
//!   [`labels`] is the labels file that logs them.
//!
//! Estimators work in a [`PrefSpace`]: all of a task's objectives, or FleeNav's three preference
//! objectives `[TE, HE, S]`, which `docs/decisions.md#fleenav-objectives` maps back onto the
//! policy's four weights.

pub mod demo;
pub mod group;
pub mod harness;
pub mod labels;
pub mod language;
pub mod pairwise;
pub mod session;
pub mod simplex;
pub mod simulate;
pub mod synthetic;

use serde::{Deserialize, Serialize};

use crate::task::{Objective, TaskKind, Weights, WeightsError};

/// An error reported by a [`RolloutSource`] (a simulator or policy failure); boxed so that any
/// implementation can pass its own error type through.
pub type RolloutError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Supplies trajectories of the frozen policy: given a weight vector and an episode index, the
/// per-objective episode sums `r(τ)` of the policy prompted with those weights in that episode.
///
/// The same episode index must mean the same episode (house, start, target), so that two
/// rollouts with one index form a paired comparison.
pub trait RolloutSource {
    /// Runs (or looks up) one episode and returns `r(τ)`, one entry per objective of
    /// `weights.task()`, in the task's weight order.
    ///
    /// # Errors
    /// Whatever the implementation cannot do (a failed simulation, a missing record).
    fn rollout(&mut self, weights: &Weights, episode: u64) -> Result<Vec<f64>, RolloutError>;

    /// Where the estimators' prompt weights come from: fresh Dirichlet(1) draws (the default)
    /// or a fixed [`PromptLibrary`] ([`WithLibrary`]).
    fn prompts(&self) -> Prompts<'_> {
        Prompts::Fresh
    }
}

/// Where prompt weights (the weights a trajectory shown to a person is rolled out with) come
/// from, in a preference space's coordinates.
#[derive(Debug, Clone, Copy)]
pub enum Prompts<'a> {
    /// A fresh Dirichlet(1) sample per draw.
    Fresh,
    /// A uniform choice from a fixed set of weight vectors.
    Library(&'a [Vec<f64>]),
}

impl Prompts<'_> {
    /// One prompt weight vector of `k` entries.
    ///
    /// # Panics
    /// A library of other-width (or no) vectors: a programmer error ([`PromptLibrary::new`]
    /// checks its input).
    pub fn draw<R: rand::Rng + ?Sized>(&self, k: usize, rng: &mut R) -> Vec<f64> {
        match self {
            Prompts::Fresh => simplex::uniform(k, rng),
            Prompts::Library(lib) => {
                let w = &lib[rng.random_range(0..lib.len())];
                assert_eq!(w.len(), k, "prompt library width");
                w.clone()
            }
        }
    }
}

/// A fixed set of prompt weights that every query draws from, so that all the simulated users
/// of an evaluation share one pool of policy rollouts: with `E` episodes and `J` library
/// weights at most `E·J` distinct rollouts are played (and cached) for pairwise queries,
/// demonstrations and calibration, however many users and queries there are. Pairwise queries
/// compare two library weights in one episode, demonstrations are compared with rollouts of
/// library weights, and group queries draw each group's `M` weights from the library members
/// inside the group — or fresh when a group holds none ([`group::GroupEstimator::draw_query`]).
/// Dirichlet(1) members leave the distribution of a pairwise query unchanged; the spiked
/// members ([`PromptLibrary::sample`]) give the slivers near the vertices, where group queries
/// end up for prioritised users, members of their own.
#[derive(Debug, Clone, PartialEq)]
pub struct PromptLibrary {
    weights: Vec<Vec<f64>>,
}

impl PromptLibrary {
    /// `j` Dirichlet(1) samples of `space` from `seed`, then for every objective the weights
    /// that prioritise it by each of [`SPIKED_FACTORS`] (`f` on it, 1 on the others,
    /// normalised).
    ///
    /// # Errors
    /// [`PrefsError::Empty`] for `j = 0`.
    pub fn sample(space: PrefSpace, j: usize, seed: u64) -> Result<PromptLibrary, PrefsError> {
        use rand::SeedableRng;
        if j == 0 {
            return Err(PrefsError::Empty {
                what: "prompt library weights",
            });
        }
        let mut rng =
            rand_chacha::ChaCha8Rng::seed_from_u64(crate::seeding::derive_parts(&[seed, 0x11b]));
        let k = space.k();
        let mut weights: Vec<Vec<f64>> = (0..j).map(|_| simplex::uniform(k, &mut rng)).collect();
        for i in 0..k {
            for f in SPIKED_FACTORS {
                let total = f + (k - 1) as f64;
                weights.push(
                    (0..k)
                        .map(|o| if o == i { f } else { 1.0 } / total)
                        .collect(),
                );
            }
        }
        PromptLibrary::new(weights)
    }

    /// A library of these vectors (all of one width).
    ///
    /// # Errors
    /// [`PrefsError::Empty`] without vectors, [`PrefsError::Dimension`] for mixed widths.
    pub fn new(weights: Vec<Vec<f64>>) -> Result<PromptLibrary, PrefsError> {
        let k = weights.first().map(Vec::len).ok_or(PrefsError::Empty {
            what: "prompt library weights",
        })?;
        if let Some(w) = weights.iter().find(|w| w.len() != k) {
            return Err(PrefsError::Dimension {
                what: "prompt library weights",
                expected: k,
                got: w.len(),
            });
        }
        Ok(PromptLibrary { weights })
    }

    /// The vectors.
    pub fn weights(&self) -> &[Vec<f64>] {
        &self.weights
    }
}

/// Priority factors of the spiked members of a sampled [`PromptLibrary`].
pub const SPIKED_FACTORS: [f64; 3] = [4.0, 10.0, 30.0];

/// A rollout source whose prompts come from a [`PromptLibrary`].
pub struct WithLibrary<'a> {
    /// The rollouts.
    pub source: &'a mut dyn RolloutSource,
    /// The prompt weights.
    pub library: &'a PromptLibrary,
}

impl RolloutSource for WithLibrary<'_> {
    fn rollout(&mut self, weights: &Weights, episode: u64) -> Result<Vec<f64>, RolloutError> {
        self.source.rollout(weights, episode)
    }

    fn prompts(&self) -> Prompts<'_> {
        Prompts::Library(self.library.weights())
    }
}

/// Which of two trajectories a person prefers, or neither (`docs/preferences.md#equal-answers`).
///
/// Stored as `"a"`, `"b"` or `"equal"` (the words answer logs have always used, so logs written
/// before [`Preferred::Equal`] existed read unchanged).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preferred {
    /// The first trajectory.
    A,
    /// The second trajectory.
    B,
    /// No preference: the two are equally good.
    Equal,
}

impl Preferred {
    /// The first trajectory's share of a win: 1 for [`Preferred::A`], 0 for [`Preferred::B`],
    /// ½ for [`Preferred::Equal`] (a tie is half a win each way). Both estimators read answers
    /// through it: Bradley–Terry as the soft label of its likelihood, Algorithm 1 as each
    /// group's score in a vote (`docs/preferences.md#equal-answers`).
    pub fn share_a(self) -> f64 {
        match self {
            Preferred::A => 1.0,
            Preferred::B => 0.0,
            Preferred::Equal => 0.5,
        }
    }
}

/// Answers pairwise questions: which of two trajectories (given by their sub-reward sums in the
/// estimator's space) is preferred, or neither. A simulated user implements it with
/// Bradley–Terry ([`simulate::SimulatedLabeler`]); a front end for people implements it by
/// asking.
pub trait Labeler {
    /// The person's choice between `a` and `b` ([`Preferred::Equal`] for no preference).
    ///
    /// # Errors
    /// [`PrefsError::Labeler`] when no answer can be obtained (for example, the person quit).
    fn prefer(&mut self, a: &[f64], b: &[f64]) -> Result<Preferred, PrefsError>;
}

/// The objectives a weight estimate is over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PrefSpace {
    /// All objectives of the task, in its weight order (K = 5 ObjectNav, K = 4 FleeNav).
    Task(TaskKind),
    /// FleeNav's three preference objectives `[TE, HE, S]` (the paper's tables and LLM prompt).
    /// The policy's weights are `[0.25, 0.75·w_TE, 0.75·w_HE, 0.75·w_S]`
    /// (`docs/decisions.md#fleenav-objectives`), so uniform maps to
    /// uniform.
    FleeNav3,
}

/// Flee weight of the mapping (`docs/decisions.md#fleenav-objectives`) from FleeNav's three
/// preference objectives to its four weights.
const FLEE3_FLEE_WEIGHT: f64 = 0.25;

impl PrefSpace {
    /// The task whose policy is prompted.
    pub fn task(self) -> TaskKind {
        match self {
            PrefSpace::Task(t) => t,
            PrefSpace::FleeNav3 => TaskKind::FleeNav,
        }
    }

    /// The objectives of the space, in order.
    pub fn objectives(self) -> &'static [Objective] {
        match self {
            PrefSpace::Task(t) => t.objectives(),
            PrefSpace::FleeNav3 => &[
                Objective::TimeEfficiency,
                Objective::HouseExploration,
                Objective::Safety,
            ],
        }
    }

    /// Dimension of the space.
    pub fn k(self) -> usize {
        self.objectives().len()
    }

    /// The space's part of a task reward vector `r(τ)` (all of it, or FleeNav's `[TE, HE, S]`).
    ///
    /// # Errors
    /// [`PrefsError::Dimension`] if `r` does not have one entry per objective of the task, and
    /// [`PrefsError::NotFinite`] if an entry is NaN or infinite.
    pub fn project(self, r: &[f64]) -> Result<Vec<f64>, PrefsError> {
        check_vector("rollout sub-rewards", r, self.task().k())?;
        Ok(match self {
            PrefSpace::Task(_) => r.to_vec(),
            PrefSpace::FleeNav3 => r[1..].to_vec(),
        })
    }

    /// The policy's weights for an estimate `w` in this space
    /// (`docs/decisions.md#fleenav-objectives` for [`PrefSpace::FleeNav3`]).
    ///
    /// # Errors
    /// As [`Weights::new`]: wrong length, negative, non-finite or all-zero entries.
    pub fn to_weights(self, w: &[f64]) -> Result<Weights, WeightsError> {
        match self {
            PrefSpace::Task(t) => Weights::new(t, w),
            PrefSpace::FleeNav3 => {
                // validate and normalise in three dimensions first
                if w.len() != 3 {
                    return Err(WeightsError::Length {
                        task: "fleenav (3 preference objectives)",
                        expected: 3,
                        got: w.len(),
                    });
                }
                let scaled: Vec<f64> = std::iter::once(0.0).chain(w.iter().copied()).collect();
                let inner = Weights::new(TaskKind::FleeNav, &scaled)?;
                let mut full = vec![FLEE3_FLEE_WEIGHT];
                full.extend(
                    inner.as_slice()[1..]
                        .iter()
                        .map(|v| (1.0 - FLEE3_FLEE_WEIGHT) * v),
                );
                Weights::new(TaskKind::FleeNav, &full)
            }
        }
    }

    /// A task weight vector seen in this space: itself, or FleeNav's `[TE, HE, S]` renormalised
    /// (the exact inverse of [`PrefSpace::to_weights`]).
    ///
    /// # Errors
    /// [`PrefsError::Dimension`] if `weights` is for another task, [`PrefsError::Weights`] if
    /// its `[TE, HE, S]` part is all zero.
    pub fn from_weights(self, weights: &Weights) -> Result<Vec<f64>, PrefsError> {
        if weights.task() != self.task() {
            return Err(PrefsError::Dimension {
                what: "weights",
                expected: self.task().k(),
                got: weights.task().k(),
            });
        }
        match self {
            PrefSpace::Task(_) => Ok(weights.as_slice().to_vec()),
            PrefSpace::FleeNav3 => {
                let part = &weights.as_slice()[1..];
                let sum: f64 = part.iter().sum();
                if sum <= 0.0 {
                    return Err(PrefsError::Weights(WeightsError::AllZero));
                }
                Ok(part.iter().map(|v| v / sum).collect())
            }
        }
    }
}

/// Why an inference step failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PrefsError {
    /// An estimator got no data.
    #[error("no {what} to fit")]
    Empty {
        /// What was missing.
        what: &'static str,
    },
    /// A vector has the wrong number of entries.
    #[error("{what} need {expected} entries, got {got}")]
    Dimension {
        /// What was wrong.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A vector contains NaN or infinity.
    #[error("{what} contain a non-finite value ({value})")]
    NotFinite {
        /// What was wrong.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A configuration value is out of range.
    #[error("invalid {field} = {value}: {reason}")]
    InvalidConfig {
        /// The field name.
        field: &'static str,
        /// The value.
        value: f64,
        /// What the field needs.
        reason: &'static str,
    },
    /// A weight vector could not be built.
    #[error(transparent)]
    Weights(#[from] WeightsError),
    /// The rollout source failed.
    #[error("rollout of episode {episode} failed: {source}")]
    Rollout {
        /// The episode index.
        episode: u64,
        /// The source's error.
        source: RolloutError,
    },
    /// The labeler could not answer.
    #[error("labeler failed: {0}")]
    Labeler(String),
    /// An answer could not be logged.
    #[error("could not log the answer: {0}")]
    Log(String),
    /// A logged answer was given about other trajectories than the query drawn now (the log
    /// belongs to another run or another version).
    #[error(
        "the logged answer to query {query}, pair {pair} was given about another episode or \
         other weights than this run draws; the labels belong to another run"
    )]
    Replay {
        /// Query index.
        query: usize,
        /// Pair index.
        pair: usize,
    },
    /// Rejection sampling of a group of weights ran out of draws (the group is a negligible part
    /// of the simplex).
    #[error("could not sample weights in the group after {draws} Dirichlet draws")]
    GroupSampling {
        /// Draws made.
        draws: usize,
    },
}

/// Checks length and finiteness of an input vector.
pub(crate) fn check_vector(what: &'static str, v: &[f64], k: usize) -> Result<(), PrefsError> {
    if v.len() != k {
        return Err(PrefsError::Dimension {
            what,
            expected: k,
            got: v.len(),
        });
    }
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(PrefsError::NotFinite { what, value }),
        None => Ok(()),
    }
}

/// Checks that a configuration value is positive and finite.
pub(crate) fn require_positive(field: &'static str, value: f64) -> Result<(), PrefsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PrefsError::InvalidConfig {
            field,
            value,
            reason: "must be positive and finite",
        })
    }
}

/// Rolls out `w` (a point of `space`) in `episode` and returns the space's part of `r(τ)`.
pub(crate) fn rollout_in_space(
    space: PrefSpace,
    source: &mut dyn RolloutSource,
    w: &[f64],
    episode: u64,
) -> Result<Vec<f64>, PrefsError> {
    let weights = space.to_weights(w)?;
    let r = source
        .rollout(&weights, episode)
        .map_err(|source| PrefsError::Rollout { episode, source })?;
    space.project(&r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fleenav3_maps_by_r6_and_back() {
        let s = PrefSpace::FleeNav3;
        let w = s.to_weights(&[1.0, 1.0, 1.0]).unwrap();
        for v in w.as_slice() {
            assert!((v - 0.25).abs() < 1e-12);
        }
        let w = s.to_weights(&[0.6, 0.2, 0.2]).unwrap();
        let expect = [0.25, 0.45, 0.15, 0.15];
        for (a, b) in w.as_slice().iter().zip(expect) {
            assert!((a - b).abs() < 1e-12);
        }
        let back = s.from_weights(&w).unwrap();
        for (a, b) in back.iter().zip([0.6, 0.2, 0.2]) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!(s.to_weights(&[0.5, 0.5]).is_err());
        assert!(s.to_weights(&[0.0, 0.0, 0.0]).is_err());
        let r = s.project(&[9.0, 1.0, 2.0, 3.0]).unwrap();
        assert_eq!(r, vec![1.0, 2.0, 3.0]);
        assert!(matches!(
            s.project(&[1.0, 2.0, 3.0]),
            Err(PrefsError::Dimension { expected: 4, .. })
        ));
        assert!(matches!(
            s.project(&[1.0, f64::NAN, 3.0, 4.0]),
            Err(PrefsError::NotFinite { .. })
        ));
    }
}
