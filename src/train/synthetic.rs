//! A tiny weight-conditioned env behind the [`Env`] trait, to prove that the weights reach the
//! policy and that PPO is correct.
//!
//! [`WeightBandit`] is a short-horizon contextual bandit over the ObjectNav weight order
//! (K = 5). Action `k < 5` pays the unit reward vector `e_k` (one unit of objective `k`),
//! `LookDown` (5) pays nothing, so the scalar reward of action `k` is `ŵ_k` and the best
//! action is the objective with the largest weight: it differs between weight vectors, and a
//! policy that ignores the weights can only be right for some of them.
//!
//! The frame is small and left–right asymmetric (bright left half, dark right half), so a
//! mirrored episode is visible to the policy: under mirroring the trainer swaps RotateLeft
//! (objective 1) and RotateRight (objective 2), and the policy must answer the flipped frame
//! with the swapped action. The target category is the episode's `goal` (unused by the reward).
//! An episode lasts `horizon` steps and then terminates (or, built with
//! [`WeightBandit::truncating`], is truncated: a time limit, which PPO bootstraps);
//! `success` means every action taken was optimal.
//!
//! Built [`WeightBandit::with_labels`], it also reports what the navigation envs report for
//! imitation: the optimal action as the expert's ([`Info::expert_action`]), and a goal sight
//! ([`Info::goal`]) that the weights decide (in view when objective 0 or 1 has the largest
//! weight; End would succeed when objective 2 has), for the goal-perception heads to learn.

use crate::env::{scalarize, Action, Env, EnvError, Info, Obs, RewardVec, Step};
use crate::task::{TaskKind, Weights};
use serde::{Deserialize, Serialize};

/// One episode: just the goal shown in the observation.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BanditEpisode {
    /// Target category (0–15) put in [`Obs::target`].
    pub goal: usize,
}

/// The bandit.
#[derive(Debug, Clone)]
pub struct WeightBandit {
    size: usize,
    horizon: usize,
    truncate: bool,
    labels: bool,
    weights: Weights,
    goal: usize,
    t: usize,
    all_optimal: bool,
    running: bool,
}

impl WeightBandit {
    /// A bandit with `size × size` frames and episodes of `horizon` steps.
    ///
    /// # Panics
    /// If `size < 2` or `horizon == 0`.
    pub fn new(size: usize, horizon: usize) -> WeightBandit {
        assert!(size >= 2 && horizon > 0, "size ≥ 2 and horizon ≥ 1");
        WeightBandit {
            size,
            horizon,
            truncate: false,
            labels: false,
            weights: Weights::uniform(TaskKind::ObjectNav),
            goal: 0,
            t: 0,
            all_optimal: true,
            running: false,
        }
    }

    /// The same bandit, but its episodes end by truncation instead of termination.
    pub fn truncating(self) -> WeightBandit {
        WeightBandit {
            truncate: true,
            ..self
        }
    }

    /// The same bandit, reporting an expert's action and a goal sight (see the module doc).
    pub fn with_labels(self) -> WeightBandit {
        WeightBandit {
            labels: true,
            ..self
        }
    }

    /// The labels of the current state into `info` (when built with them).
    fn label(&self, info: &mut Info) {
        if self.labels {
            let best = self.weights.argmax();
            info.expert_action = self.running.then(|| WeightBandit::optimal(&self.weights));
            info.goal = Some(crate::env::GoalSight {
                pixels: u32::from(best <= 1),
                end_distance_m: (best == 2).then_some(0.5),
            });
        }
    }

    /// The frame: left half 200, right half 40 (all channels).
    pub fn frame(&self) -> Obs {
        let s = self.size;
        let mut rgb = Vec::with_capacity(s * s * 3);
        for _ in 0..s {
            for x in 0..s {
                let v = if x < s / 2 { 200 } else { 40 };
                rgb.extend_from_slice(&[v, v, v]);
            }
        }
        Obs {
            depth: Vec::new(),
            rgb,
            width: s,
            height: s,
            target: Some(self.goal),
        }
    }

    /// The unweighted reward vector of an action.
    pub fn reward_of(action: Action) -> RewardVec {
        let mut r = vec![0.0; TaskKind::ObjectNav.k()];
        if let Some(slot) = r.get_mut(action.index()) {
            *slot = 1.0;
        }
        RewardVec(r)
    }

    /// The best action for `weights` (the first of the largest weights).
    pub fn optimal(weights: &Weights) -> Action {
        Action::ALL[weights.argmax()]
    }
}

impl Env for WeightBandit {
    type Episode = BanditEpisode;

    fn task(&self) -> TaskKind {
        TaskKind::ObjectNav
    }

    fn set_weights(&mut self, weights: Weights) -> Result<(), EnvError> {
        if weights.task() != TaskKind::ObjectNav {
            return Err(EnvError::WrongTask {
                expected: TaskKind::ObjectNav.name(),
                got: weights.task().name(),
            });
        }
        self.weights = weights;
        Ok(())
    }

    fn reset(&mut self, episode: &BanditEpisode, _seed: u64) -> Result<(Obs, Info), EnvError> {
        if episode.goal >= 16 {
            return Err(EnvError::BadEpisode {
                episode: format!("{episode:?}"),
                why: "goal must be in 0..16".into(),
            });
        }
        self.goal = episode.goal;
        self.t = 0;
        self.all_optimal = true;
        self.running = true;
        let mut info = Info {
            weights: self.weights.as_slice().to_vec(),
            ..Info::default()
        };
        self.label(&mut info);
        Ok((self.frame(), info))
    }

    fn step(&mut self, action: Action) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::NeedsReset);
        }
        self.t += 1;
        self.all_optimal &= action == WeightBandit::optimal(&self.weights);
        let sub_rewards = WeightBandit::reward_of(action);
        let reward = scalarize(&self.weights, &sub_rewards, 0.0);
        let over = self.t >= self.horizon;
        self.running = !over;
        let mut info = Info {
            weights: self.weights.as_slice().to_vec(),
            action_success: true,
            success: over && self.all_optimal,
            ..Info::default()
        };
        for (o, r) in TaskKind::ObjectNav.objectives().iter().zip(&sub_rewards.0) {
            info.terms.insert(o.name().to_string(), *r);
        }
        info.terms.insert("reward".into(), reward);
        self.label(&mut info);
        Ok(Step {
            obs: self.frame(),
            sub_rewards,
            success_reward: 0.0,
            reward,
            terminated: over && !self.truncate,
            truncated: over && self.truncate,
            info,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_action_follows_the_weights() {
        let mut env = WeightBandit::new(8, 2);
        let w = Weights::new(TaskKind::ObjectNav, &[0.1, 0.6, 0.1, 0.1, 0.1]).unwrap();
        env.set_weights(w.clone()).unwrap();
        assert!(matches!(env.step(Action::End), Err(EnvError::NeedsReset)));
        let (obs, _) = env.reset(&BanditEpisode { goal: 4 }, 0).unwrap();
        assert_eq!(obs.target, Some(4));
        assert_eq!((obs.rgb[0], obs.rgb[8 * 3 - 1]), (200, 40));
        let s = env.step(Action::RotateLeft).unwrap();
        assert!((s.reward - 0.6).abs() < 1e-12);
        assert!(!s.terminated);
        let s = env.step(Action::LookDown).unwrap();
        assert_eq!(s.reward, 0.0);
        assert!(s.terminated && !s.info.success);
        assert_eq!(WeightBandit::optimal(&w), Action::RotateLeft);
        env.reset(&BanditEpisode { goal: 0 }, 0).unwrap();
        env.step(Action::RotateLeft).unwrap();
        assert!(env.step(Action::RotateLeft).unwrap().info.success);
        assert!(env.reset(&BanditEpisode { goal: 16 }, 0).is_err());
        assert!(env
            .set_weights(Weights::uniform(TaskKind::FleeNav))
            .is_err());
        let mut cut = WeightBandit::new(4, 1).truncating();
        cut.reset(&BanditEpisode { goal: 0 }, 0).unwrap();
        let s = cut.step(Action::End).unwrap();
        assert!(s.truncated && !s.terminated);
    }
}
