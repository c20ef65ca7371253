//! The Gymnasium/MO-Gymnasium-like environment contract: `reset` → observation, `step` →
//! vector reward (one entry per objective, in the task's weight order), a separate success
//! reward, `terminated` / `truncated` kept apart (PPO bootstraps on truncation), and `info`.
//! Scalarisation `r = Σ ŵ_k r_k + success_reward` lives in exactly one function, [`scalarize`].

#[cfg(feature = "mujoco")]
mod agent;
#[cfg(feature = "mujoco")]
pub mod bank;
#[cfg(feature = "mujoco")]
pub mod nav;
#[cfg(feature = "mujoco")]
pub mod threaded;

use crate::task::{TaskKind, Weights};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[cfg(feature = "mujoco")]
pub use agent::{play, Agent};

/// The discrete action type shared by every env (the official six, in index order).
pub use crate::task::action::Action;
/// Per-objective rewards of one step (the task's, carried by [`Step::sub_rewards`]).
pub use crate::task::RewardVec;

/// The scalar reward `Σ_{k: ŵ_k > 0} ŵ_k r_k + success_reward` (official code: zero-weight
/// objectives are skipped; `Weights` are already normalised).
///
/// # Panics
/// If the lengths differ (a programming error: envs build `RewardVec`s for their own task).
pub fn scalarize(weights: &Weights, r: &RewardVec, success_reward: f64) -> f64 {
    let w = weights.as_slice();
    assert_eq!(
        w.len(),
        r.0.len(),
        "weights and reward vector lengths differ"
    );
    w.iter()
        .zip(&r.0)
        .filter(|(wk, _)| **wk > 0.0)
        .map(|(wk, rk)| wk * rk)
        .sum::<f64>()
        + success_reward
}

/// An observation.
#[derive(Debug, Clone, PartialEq)]
pub struct Obs {
    /// RGB frame, row-major `(height × width × 3) u8`, top row first.
    pub rgb: Vec<u8>,
    /// Depth in metres, row-major `height × width`, from the same render, where the env
    /// observes depth (`EnvConfig::depth`); empty otherwise.
    pub depth: Vec<f32>,
    /// Frame width (pixels).
    pub width: usize,
    /// Frame height (pixels).
    pub height: usize,
    /// ObjectNav target category index (0–15, the official order); `None` for FleeNav.
    pub target: Option<usize>,
}

/// Extra per-step information: every term, the weights, and what the action did.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Info {
    /// Named numbers: each sub-reward (`time_efficiency`, …), the safety parts
    /// (`safety_reachability`, `safety_collision`), `reward` (the scalar), diagnostics, and
    /// on an episode's last step its `success` (FleeNav: normalised, as in eval), `spl` and
    /// `spl_geodesic`.
    pub terms: BTreeMap<String, f64>,
    /// The normalised weights used for the scalar reward.
    pub weights: Vec<f64>,
    /// The robot touched a non-floor geom during the action.
    pub collided: bool,
    /// The action reached its target (false for a blocked move).
    pub action_success: bool,
    /// MuJoCo warned (bad accelerations); the episode is truncated.
    pub sim_warning: bool,
    /// The episode ended successfully (ObjectNav: End with the target visible).
    pub success: bool,
    /// ObjectNav: what the camera shows of the goal in the state reached (ground truth, for
    /// failure analysis and as training targets; never part of the observation).
    pub goal: Option<GoalSight>,
    /// FleeNav: what End would score in the state reached, the normalised flee distance
    /// (ground truth, a training target like `goal`; never part of the observation).
    pub flee_fraction: Option<f64>,
    /// The action an expert attached to the env (see `threaded::ThreadedVecEnv::with_expert`)
    /// takes in the state reached; `None` without an expert, after the episode ended, or where
    /// the expert gave up.
    pub expert_action: Option<Action>,
}

/// What the robot's camera shows of an ObjectNav episode's goal instances in one state,
/// from the segmentation render (ground truth).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GoalSight {
    /// Pixels of the frame showing a goal instance, at any distance.
    pub pixels: u32,
    /// Where End would succeed: the x–y distance from the robot to the closest point of the
    /// nearest goal instance that makes it succeed (`None` where End would fail). A training
    /// target can ask for a margin inside the success radius with it
    /// (`PpoConfig::end_label_radius_m`).
    pub end_distance_m: Option<f64>,
}

impl GoalSight {
    /// End here would succeed: a goal instance has a pixel and lies within 1 m
    /// (`docs/decisions.md#visibility`).
    pub fn end_succeeds(&self) -> bool {
        self.end_distance_m.is_some()
    }

    /// A goal instance is in view (at least one pixel, at any distance).
    pub fn in_view(&self) -> bool {
        self.pixels > 0
    }
}

/// The result of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Observation after the step.
    pub obs: Obs,
    /// Unweighted sub-rewards in the task's objective order.
    pub sub_rewards: RewardVec,
    /// The success reward (+10 on a successful End), never weighted.
    pub success_reward: f64,
    /// The scalar reward, [`scalarize`] of the above with the episode's weights.
    pub reward: f64,
    /// The MDP reached a terminal state (End).
    pub terminated: bool,
    /// The episode was cut (step limit, simulator warning).
    pub truncated: bool,
    /// Everything else.
    pub info: Info,
}

/// Why a step or reset could not be done.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// `step` was called after the episode ended, or before `reset`.
    #[error("step called on an environment that needs reset")]
    NeedsReset,
    /// The episode cannot be used (missing house, unreachable start, unknown category).
    #[error("episode {episode}: {why}")]
    BadEpisode {
        /// Episode id.
        episode: String,
        /// What is wrong.
        why: String,
    },
    /// Weights for the wrong task.
    #[error("weights are for {got}, this env runs {expected}")]
    WrongTask {
        /// The env's task.
        expected: &'static str,
        /// The weights' task.
        got: &'static str,
    },
    /// Rendering failed.
    #[error("rendering failed: {0}")]
    Render(String),
    /// The agent could not choose an action (a person stopped, input ended).
    #[error("no action: {0}")]
    Agent(String),
}

/// The environment contract every env (the navigation envs, and synthetic test envs) follows.
pub trait Env {
    /// The episode description this env resets to.
    type Episode;

    /// The task (fixes K and the objective order).
    fn task(&self) -> TaskKind;

    /// Sets the weights used for the scalar reward from the next step on (and fed to a
    /// weight-conditioned policy by the caller).
    ///
    /// # Errors
    /// Weights for another task.
    fn set_weights(&mut self, weights: Weights) -> Result<(), EnvError>;

    /// Starts `episode`; `seed` seeds the env's own randomness (if any).
    ///
    /// # Errors
    /// An unusable episode.
    fn reset(&mut self, episode: &Self::Episode, seed: u64) -> Result<(Obs, Info), EnvError>;

    /// Carries out one action.
    ///
    /// # Errors
    /// Called before `reset` or after the episode ended; a rendering failure.
    fn step(&mut self, action: Action) -> Result<Step, EnvError>;
}

/// N environments stepped together. Autoreset mode: **none** — when `step` reports an env's
/// episode ended (`terminated || truncated`), the caller resets that env with `reset` (and so
/// picks its next episode and weights) before the next `step`.
pub trait VectorEnv {
    /// The episode description.
    type Episode;

    /// Number of environments.
    fn num_envs(&self) -> usize;

    /// The task.
    fn task(&self) -> TaskKind;

    /// Resets env `i` to `episode` with `weights`: the first observation and its info.
    ///
    /// # Errors
    /// As [`Env::set_weights`] and [`Env::reset`].
    fn reset(
        &mut self,
        i: usize,
        episode: &Self::Episode,
        weights: Weights,
        seed: u64,
    ) -> Result<(Obs, Info), EnvError>;

    /// Steps every env with its action (`actions.len() == num_envs()`).
    ///
    /// # Errors
    /// As [`Env::step`], for the first env that fails.
    fn step(&mut self, actions: &[Action]) -> Result<Vec<Step>, EnvError>;
}

/// A [`VectorEnv`] stepping its envs one after another on the calling thread (for tests and
/// cheap envs; the navigation envs have a threaded one).
#[derive(Debug)]
pub struct SyncVectorEnv<E: Env> {
    envs: Vec<E>,
}

impl<E: Env> SyncVectorEnv<E> {
    /// Wraps `envs` (at least one).
    ///
    /// # Panics
    /// If `envs` is empty.
    pub fn new(envs: Vec<E>) -> Self {
        assert!(!envs.is_empty(), "a vector env needs at least one env");
        SyncVectorEnv { envs }
    }
}

impl<E: Env> VectorEnv for SyncVectorEnv<E> {
    type Episode = E::Episode;

    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    fn task(&self) -> TaskKind {
        self.envs[0].task()
    }

    fn reset(
        &mut self,
        i: usize,
        episode: &E::Episode,
        weights: Weights,
        seed: u64,
    ) -> Result<(Obs, Info), EnvError> {
        let env = &mut self.envs[i];
        env.set_weights(weights)?;
        env.reset(episode, seed)
    }

    fn step(&mut self, actions: &[Action]) -> Result<Vec<Step>, EnvError> {
        assert_eq!(actions.len(), self.envs.len(), "one action per env");
        self.envs
            .iter_mut()
            .zip(actions)
            .map(|(e, &a)| e.step(a))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_reward_is_weights_dot_terms_plus_success_exactly() {
        let w = Weights::new(TaskKind::ObjectNav, &[1.0, 1.0, 2.0, 0.0, 0.0]).unwrap();
        let r = RewardVec(vec![-0.01, 0.2, 0.1, -0.5, 0.4]);
        let expect = 0.25 * -0.01 + 0.25 * 0.2 + 0.5 * 0.1 + 10.0;
        assert_eq!(scalarize(&w, &r, 10.0), expect);
        let mut total = RewardVec::default();
        total.add(&r);
        total.add(&r);
        assert_eq!(total.0[1], 0.4);
    }
}
