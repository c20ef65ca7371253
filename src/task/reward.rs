//! The per-objective reward vector of one step (MO-Gymnasium's vector reward): pure task data,
//! produced by the task's terms ([`super::nav`]) and carried by the env's steps. Its
//! scalarisation is the env's (`env::scalarize`).

use serde::{Deserialize, Serialize};

/// Per-objective rewards of one step, in the task's objective order (unweighted).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardVec(pub Vec<f64>);

impl RewardVec {
    /// Element-wise sum (for episode totals).
    pub fn add(&mut self, other: &RewardVec) {
        if self.0.len() < other.0.len() {
            self.0.resize(other.0.len(), 0.0);
        }
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            *a += b;
        }
    }
}
