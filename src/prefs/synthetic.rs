//! A synthetic [`RolloutSource`]: a linear behaviour model of a weight-conditioned policy, for
//! tests and for exercising the estimators without a simulator.
//!
//! `r_k(w, e) = u_k · (c_k + (G w)_k + η_{e,k} + ε_k)`: the policy's behaviour shifts linearly
//! with its weights through the gain matrix `G` (diagonal = the objective's own weight helps it;
//! off-diagonal = the paper's conflicts, e.g. exploring costs time and path efficiency),
//! `η_e ~ N(0, σ_e²)` is shared by every rollout of episode `e` (house difficulty, so paired
//! rollouts differ only through behaviour), `ε ~ N(0, σ²)` is rollout noise, `c` an offset and `u`
//! per-objective units (to exercise standardisation). Noise is a pure function of
//! (seed, episode, weights), so the source is deterministic.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{PrefsError, RolloutError, RolloutSource};
use crate::seeding::derive_parts;
use crate::task::{TaskKind, Weights};

/// Stream tags for [`derive_parts`].
const EPISODE_STREAM: u64 = 1;
const NOISE_STREAM: u64 = 2;

/// The linear behaviour model of the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearBehaviour {
    task: TaskKind,
    gain: Vec<Vec<f64>>,
    offset: Vec<f64>,
    unit: Vec<f64>,
    episode_std: f64,
    noise_std: f64,
    seed: u64,
}

impl LinearBehaviour {
    /// The default model for a task: gain 3 on the diagonal, conflicts of −0.5 to −1 between
    /// time/path efficiency and exploration and between safety and path efficiency, a small
    /// synergy between house and object exploration; `σ_e = 0.5`, `σ = 0.3`; units and offsets
    /// loosely after the supplement's sub-reward magnitudes.
    pub fn new(task: TaskKind, seed: u64) -> Self {
        let (gain, offset, unit) = match task {
            // rows and columns [TE, PE, HE, S, OE]
            TaskKind::ObjectNav => (
                vec![
                    vec![3.0, 0.5, -1.0, 0.0, -0.5],
                    vec![0.5, 3.0, -1.0, -0.5, 0.0],
                    vec![-1.0, -1.0, 3.0, 0.0, 0.5],
                    vec![0.0, -0.5, 0.0, 3.0, 0.0],
                    vec![-0.5, 0.0, 0.5, 0.0, 3.0],
                ],
                vec![-3.6, 2.9, 3.3, -8.0, 3.5],
                vec![0.5, 0.4, 1.0, 0.2, 0.6],
            ),
            // rows and columns [flee, TE, HE, S]
            TaskKind::FleeNav => (
                vec![
                    vec![3.0, 0.5, -0.5, -0.5],
                    vec![0.5, 3.0, -1.0, -0.5],
                    vec![-0.5, -1.0, 3.0, 0.0],
                    vec![-0.5, -0.5, 0.0, 3.0],
                ],
                vec![6.0, -2.0, 3.0, -4.0],
                vec![1.0, 0.5, 1.0, 0.3],
            ),
        };
        LinearBehaviour {
            task,
            gain,
            offset,
            unit,
            episode_std: 0.5,
            noise_std: 0.3,
            seed,
        }
    }

    /// Sets the episode and rollout noise standard deviations.
    ///
    /// # Errors
    /// [`PrefsError::InvalidConfig`] unless both are finite and non-negative.
    pub fn with_noise(mut self, episode_std: f64, noise_std: f64) -> Result<Self, PrefsError> {
        for (field, v) in [("episode_std", episode_std), ("noise_std", noise_std)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PrefsError::InvalidConfig {
                    field,
                    value: v,
                    reason: "must be finite and non-negative",
                });
            }
        }
        self.episode_std = episode_std;
        self.noise_std = noise_std;
        Ok(self)
    }

    fn normals(seed: u64, k: usize) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..k).map(|_| StandardNormal.sample(&mut rng)).collect()
    }
}

impl RolloutSource for LinearBehaviour {
    fn rollout(&mut self, weights: &Weights, episode: u64) -> Result<Vec<f64>, RolloutError> {
        if weights.task() != self.task {
            return Err(format!(
                "synthetic source is for {}, got {} weights",
                self.task.name(),
                weights.task().name()
            )
            .into());
        }
        let w = weights.as_slice();
        let k = w.len();
        let eta = Self::normals(derive_parts(&[self.seed, EPISODE_STREAM, episode]), k);
        let mut parts = vec![self.seed, NOISE_STREAM, episode];
        parts.extend(w.iter().map(|x| x.to_bits()));
        let eps = Self::normals(derive_parts(&parts), k);
        Ok((0..k)
            .map(|i| {
                let behaviour: f64 = self.gain[i].iter().zip(w).map(|(g, x)| g * x).sum();
                self.unit[i]
                    * (self.offset[i]
                        + behaviour
                        + self.episode_std * eta[i]
                        + self.noise_std * eps[i])
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::Objective;

    #[test]
    fn behaviour_follows_the_weights() {
        let mut s = LinearBehaviour::new(TaskKind::ObjectNav, 1)
            .with_noise(0.0, 0.0)
            .unwrap();
        let safe = Weights::prioritized(TaskKind::ObjectNav, Objective::Safety, 10.0);
        let fast = Weights::prioritized(TaskKind::ObjectNav, Objective::TimeEfficiency, 10.0);
        let rs = s.rollout(&safe, 0).unwrap();
        let rf = s.rollout(&fast, 0).unwrap();
        assert!(rs[3] > rf[3], "safety-prompted policy is safer");
        assert!(rf[0] > rs[0], "time-prompted policy is faster");
    }

    #[test]
    fn episodes_are_paired_and_rollouts_deterministic() {
        let mut s = LinearBehaviour::new(TaskKind::FleeNav, 4);
        let w = Weights::uniform(TaskKind::FleeNav);
        let a = s.rollout(&w, 3).unwrap();
        assert_eq!(a, s.rollout(&w, 3).unwrap());
        assert_ne!(a, s.rollout(&w, 4).unwrap());
        // without rollout noise, two weight vectors in one episode differ only by behaviour
        let mut q = LinearBehaviour::new(TaskKind::FleeNav, 4)
            .with_noise(0.5, 0.0)
            .unwrap();
        let v = Weights::prioritized(TaskKind::FleeNav, Objective::Flee, 4.0);
        let d3: Vec<f64> = q
            .rollout(&w, 3)
            .unwrap()
            .iter()
            .zip(q.rollout(&v, 3).unwrap())
            .map(|(x, y)| x - y)
            .collect();
        let d9: Vec<f64> = q
            .rollout(&w, 9)
            .unwrap()
            .iter()
            .zip(q.rollout(&v, 9).unwrap())
            .map(|(x, y)| x - y)
            .collect();
        for (x, y) in d3.iter().zip(&d9) {
            assert!((x - y).abs() < 1e-12);
        }
        assert!(s
            .rollout(&Weights::uniform(TaskKind::ObjectNav), 0)
            .is_err());
        assert!(LinearBehaviour::new(TaskKind::FleeNav, 0)
            .with_noise(-1.0, 0.0)
            .is_err());
    }
}
