//! The contract of anything that picks actions in a [`NavEnv`]: reference agents, trained
//! policies, people, and the experts an env can carry as training labels
//! ([`super::threaded::ThreadedVecEnv::with_expert`]). The agents themselves live in
//! `crate::agents`, above the env.

use super::nav::NavEnv;
use super::{EnvError, Obs};
use crate::task::Action;

/// Something that picks actions in a `NavEnv`.
pub trait Agent {
    /// Name used in records (`random`, `oracle`, `policy:<ckpt>`).
    fn name(&self) -> String;
    /// Called at each episode start with the episode's seed.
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
