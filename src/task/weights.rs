//! Objectives, reward-weight vectors and reward vectors, in the official weight order.
//!
//! ObjectNav: `[TE, PE, HE, S, OE]` = time efficiency, path efficiency, house exploration,
//! safety, object exploration. FleeNav: `[flee, TE, HE, S]` (the code's K = 4,
//! `docs/decisions.md#fleenav-objectives`); `docs/rewards.md#objective-order`.
//! `Weights` is a validated point on the simplex; `Weights::new` renormalises any non-negative
//! vector as the official code does (`ŵ = w / Σw`), `Weights::on_simplex` insists that the
//! entries already sum to 1.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// The two navigation tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskKind {
    /// Find an instance of a target category and call End next to it.
    ObjectNav,
    /// Get as far from the start as possible and call End.
    FleeNav,
}

impl TaskKind {
    /// The objectives of the task, in weight order.
    pub fn objectives(self) -> &'static [Objective] {
        match self {
            TaskKind::ObjectNav => &[
                Objective::TimeEfficiency,
                Objective::PathEfficiency,
                Objective::HouseExploration,
                Objective::Safety,
                Objective::ObjectExploration,
            ],
            TaskKind::FleeNav => &[
                Objective::Flee,
                Objective::TimeEfficiency,
                Objective::HouseExploration,
                Objective::Safety,
            ],
        }
    }

    /// Number of objectives K.
    pub fn k(self) -> usize {
        self.objectives().len()
    }

    /// Lower-case name (`objectnav`, `fleenav`).
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::ObjectNav => "objectnav",
            TaskKind::FleeNav => "fleenav",
        }
    }

    /// Parses `objectnav` / `fleenav`.
    pub fn parse(s: &str) -> Result<Self, WeightsError> {
        match s {
            "objectnav" => Ok(TaskKind::ObjectNav),
            "fleenav" => Ok(TaskKind::FleeNav),
            other => Err(WeightsError::UnknownTask(other.to_string())),
        }
    }

    /// Index of an objective in this task's weight order.
    pub fn index_of(self, objective: Objective) -> Option<usize> {
        self.objectives().iter().position(|&o| o == objective)
    }
}

/// One objective (sub-reward).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// −0.01 per step.
    TimeEfficiency,
    /// Best-so-far decrease of the distance to the nearest goal.
    PathEfficiency,
    /// +0.1 per newly visited reachable lattice point.
    HouseExploration,
    /// Reachability penalty in open areas plus the collision penalty.
    Safety,
    /// 4.0 · newly seen objects / objects in the house.
    ObjectExploration,
    /// FleeNav: moving away from the start.
    Flee,
}

impl Objective {
    /// Name used in records and tables (`time_efficiency`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Objective::TimeEfficiency => "time_efficiency",
            Objective::PathEfficiency => "path_efficiency",
            Objective::HouseExploration => "house_exploration",
            Objective::Safety => "safety",
            Objective::ObjectExploration => "object_exploration",
            Objective::Flee => "flee",
        }
    }

    /// The paper's abbreviation (`TE`, `PE`, `HE`, `S`, `OE`, `flee`).
    pub fn short(self) -> &'static str {
        match self {
            Objective::TimeEfficiency => "TE",
            Objective::PathEfficiency => "PE",
            Objective::HouseExploration => "HE",
            Objective::Safety => "S",
            Objective::ObjectExploration => "OE",
            Objective::Flee => "flee",
        }
    }

    /// Parses a name or abbreviation (case-insensitive).
    pub fn parse(s: &str) -> Option<Objective> {
        let l = s.to_ascii_lowercase();
        [
            Objective::TimeEfficiency,
            Objective::PathEfficiency,
            Objective::HouseExploration,
            Objective::Safety,
            Objective::ObjectExploration,
            Objective::Flee,
        ]
        .into_iter()
        .find(|o| o.name() == l || o.short().to_ascii_lowercase() == l)
    }
}

/// Why a weight vector was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WeightsError {
    /// Wrong number of entries for the task.
    #[error("weights for {task} need {expected} entries, got {got}")]
    Length {
        /// Task name.
        task: &'static str,
        /// Expected K.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// An entry is NaN or infinite.
    #[error("weight {index} is not a finite number ({value})")]
    NotFinite {
        /// Index of the entry.
        index: usize,
        /// The value.
        value: f64,
    },
    /// An entry is negative.
    #[error("weight {index} is negative ({value})")]
    Negative {
        /// Index of the entry.
        index: usize,
        /// The value.
        value: f64,
    },
    /// All entries are zero.
    #[error("weights are all zero")]
    AllZero,
    /// The entries do not sum to 1 (strict constructor).
    #[error("weights sum to {sum}, not 1 (off the simplex)")]
    OffSimplex {
        /// The sum.
        sum: f64,
    },
    /// Unknown task name.
    #[error("unknown task '{0}' (expected objectnav or fleenav)")]
    UnknownTask(String),
}

/// A reward-weight vector on the simplex, for one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    task: TaskKind,
    w: Vec<f64>,
}

impl Weights {
    /// Validates a non-negative vector and renormalises it to sum 1 (`ŵ = w / Σw`).
    ///
    /// # Errors
    /// Wrong length, NaN/infinite or negative entries, or all zeros.
    pub fn new(task: TaskKind, raw: &[f64]) -> Result<Self, WeightsError> {
        if raw.len() != task.k() {
            return Err(WeightsError::Length {
                task: task.name(),
                expected: task.k(),
                got: raw.len(),
            });
        }
        for (index, &value) in raw.iter().enumerate() {
            if !value.is_finite() {
                return Err(WeightsError::NotFinite { index, value });
            }
            if value < 0.0 {
                return Err(WeightsError::Negative { index, value });
            }
        }
        let sum: f64 = raw.iter().sum();
        if sum <= 0.0 {
            return Err(WeightsError::AllZero);
        }
        Ok(Weights {
            task,
            w: raw.iter().map(|v| v / sum).collect(),
        })
    }

    /// Like [`Weights::new`] but rejects vectors whose entries do not sum to 1 (± 1e-6).
    ///
    /// # Errors
    /// As [`Weights::new`], plus [`WeightsError::OffSimplex`].
    pub fn on_simplex(task: TaskKind, raw: &[f64]) -> Result<Self, WeightsError> {
        let w = Weights::new(task, raw)?;
        let sum: f64 = raw.iter().sum();
        if (sum - 1.0).abs() > 1e-6 {
            return Err(WeightsError::OffSimplex { sum });
        }
        Ok(w)
    }

    /// Uniform weights (1/K each).
    pub fn uniform(task: TaskKind) -> Self {
        let k = task.k();
        Weights {
            task,
            w: vec![1.0 / k as f64; k],
        }
    }

    /// "Prioritise objective i by factor m": weight m on i, 1 elsewhere, normalised.
    ///
    /// # Panics
    /// If `objective` is not an objective of `task` or `factor` is not positive and finite.
    pub fn prioritized(task: TaskKind, objective: Objective, factor: f64) -> Self {
        let i = task
            .index_of(objective)
            .expect("objective belongs to the task");
        assert!(
            factor.is_finite() && factor > 0.0,
            "factor must be positive"
        );
        let mut raw = vec![1.0; task.k()];
        raw[i] = factor;
        Weights::new(task, &raw).expect("valid by construction")
    }

    /// A Dirichlet(1, …, 1) sample: uniform on the simplex.
    pub fn dirichlet<R: Rng + ?Sized>(task: TaskKind, rng: &mut R) -> Self {
        Weights {
            task,
            w: crate::stats::dirichlet(&vec![1.0; task.k()], rng),
        }
    }

    /// The task these weights are for.
    pub fn task(&self) -> TaskKind {
        self.task
    }

    /// The normalised entries, in the task's objective order.
    pub fn as_slice(&self) -> &[f64] {
        &self.w
    }

    /// Index of the largest entry (the first one on ties).
    pub fn argmax(&self) -> usize {
        let mut best = 0;
        for (i, &v) in self.w.iter().enumerate() {
            if v > self.w[best] {
                best = i;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn new_renormalises_and_rejects_bad_input() {
        let w = Weights::new(TaskKind::ObjectNav, &[2.0, 1.0, 1.0, 0.0, 0.0]).unwrap();
        assert_eq!(w.as_slice(), &[0.5, 0.25, 0.25, 0.0, 0.0]);
        assert!(matches!(
            Weights::new(TaskKind::ObjectNav, &[1.0; 4]),
            Err(WeightsError::Length {
                expected: 5,
                got: 4,
                ..
            })
        ));
        assert!(matches!(
            Weights::new(TaskKind::FleeNav, &[1.0, f64::NAN, 1.0, 1.0]),
            Err(WeightsError::NotFinite { index: 1, .. })
        ));
        assert!(matches!(
            Weights::new(TaskKind::FleeNav, &[1.0, -1.0, 1.0, 1.0]),
            Err(WeightsError::Negative { index: 1, .. })
        ));
        assert_eq!(
            Weights::new(TaskKind::FleeNav, &[0.0; 4]),
            Err(WeightsError::AllZero)
        );
        assert!(matches!(
            Weights::on_simplex(TaskKind::FleeNav, &[0.5, 0.5, 0.5, 0.5]),
            Err(WeightsError::OffSimplex { .. })
        ));
    }

    #[test]
    fn prioritized_matches_the_paper_configurations() {
        let w = Weights::prioritized(TaskKind::ObjectNav, Objective::Safety, 10.0);
        assert!((w.as_slice()[3] - 10.0 / 14.0).abs() < 1e-12);
        assert!((w.as_slice()[0] - 1.0 / 14.0).abs() < 1e-12);
        assert_eq!(w.argmax(), 3);
        let f = Weights::prioritized(TaskKind::FleeNav, Objective::HouseExploration, 10.0);
        assert!((f.as_slice()[2] - 10.0 / 13.0).abs() < 1e-12);
    }

    #[test]
    fn dirichlet_is_seeded_and_on_the_simplex() {
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..100 {
            let wa = Weights::dirichlet(TaskKind::ObjectNav, &mut a);
            let wb = Weights::dirichlet(TaskKind::ObjectNav, &mut b);
            assert_eq!(wa, wb);
            let s: f64 = wa.as_slice().iter().sum();
            assert!((s - 1.0).abs() < 1e-12);
            assert!(wa.as_slice().iter().all(|&v| v > 0.0));
        }
    }
}
