//! The contract of anything that picks actions in a [`NavEnv`]: reference agents, trained
//! policies, people, and the experts an env can carry as training labels
//! ([`super::threaded::ThreadedVecEnv::with_expert`]), and [`play`], which runs one episode
//! with one. The agents themselves live in `crate::agents`, above the env.

use super::nav::NavEnv;
use super::{Env, EnvError, Obs};
use crate::task::episode::Episode;
use crate::task::{Action, Weights};

/// Something that picks actions in a `NavEnv`.
pub trait Agent {
    /// Name used in records (`random`, `oracle`, `policy:<ckpt>`).
    fn name(&self) -> String;
    /// Called at each episode start with the episode's seed; it must clear every trace of
    /// earlier episodes, since an evaluation worker plays many episodes with one agent.
    fn reset(&mut self, seed: u64);
    /// The next action given the latest observation (the env is mutable only for privileged
    /// queries such as visibility; its weights are `env.weights()`).
    ///
    /// # Errors
    /// A failing env query.
    fn act(&mut self, env: &mut NavEnv, obs: &Obs) -> Result<Action, EnvError>;
    /// Why the agent ended the episode on its own before reaching its aim (an expert that
    /// finds no path on), if it did; recorded with the episode.
    fn gave_up(&self) -> Option<String> {
        None
    }
}

/// Plays `episode` to its end with `agent` under `weights`: the env is reset with `seed`, the
/// agent too, and the agent acts until the episode terminates or is truncated. Returns the
/// sum of the scalar rewards; the env keeps the episode's metrics, trajectory and actions for
/// the caller to read.
///
/// # Errors
/// The env rejects the weights or the episode, or fails while stepping; the agent fails.
pub fn play(
    env: &mut NavEnv,
    agent: &mut dyn Agent,
    weights: &Weights,
    episode: &Episode,
    seed: u64,
) -> Result<f64, EnvError> {
    env.set_weights(weights.clone())?;
    let (mut obs, _) = env.reset(episode, seed)?;
    agent.reset(seed);
    let mut total = 0.0;
    loop {
        let a = agent.act(env, &obs)?;
        let s = env.step(a)?;
        total += s.reward;
        obs = s.obs;
        if s.terminated || s.truncated {
            return Ok(total);
        }
    }
}
