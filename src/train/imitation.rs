//! The imitation phase and the hand-over to PPO, after AllenAct's ObjectNav DAgger recipe and
//! PIRLNav (`docs/policy-and-training.md#imitation-and-goal-heads`).
//!
//! * **DAgger.** The env carries an expert whose action in every state reached is its label
//!   ([`crate::env::Info::expert_action`]). At each step the expert's action is the one
//!   carried out with the teacher-forcing probability β, else the student's own sample, so the
//!   student learns on the states it visits itself. β is 1 for
//!   [`ImitationConfig::teacher_forcing_steps`], then falls linearly to 0 over
//!   [`ImitationConfig::anneal_steps`]. Each step's coin comes from a stream seeded by (run
//!   seed, env, episode, step), so a resumed run flips the same coins.
//! * **Losses.** Cross-entropy of the student's action distribution to the expert's action at
//!   every labelled step, in the policy's (mirrored) frame; the critic learns too, on the
//!   rollout's GAE returns ([`ImitationConfig::value_coef`]), so that PPO starts with a useful
//!   one; and the goal-perception heads (`aux_loss`).
//! * **Aggregation.** Each update trains on the newest rollout and the
//!   [`ImitationConfig::aggregate`] − 1 before it (DAgger's aggregated data, bounded), so every
//!   env step feeds many more gradient steps than PPO's four epochs over one rollout.
//! * **Goal perception.** Networks with `aux_heads` predict from the GRU state whether a goal
//!   instance is in view and whether End would succeed, trained with binary cross-entropy from
//!   the env's segmentation labels ([`crate::env::Info::goal`]) in both phases
//!   ([`super::PpoConfig::aux_coef`]). The labels are targets only, never inputs.
//! * **Critic warm-up** ([`CriticWarmup`], PIRLNav): PPO fine-tuning from an imitation
//!   checkpoint first trains the critic alone (the other parameters frozen), then raises the
//!   other parameters' learning rate linearly from 0, so that the cloned policy does not
//!   collapse under a critic that has never seen its returns.

use super::adam::Adam;
use super::storage::Storage;
use crate::policy::{ActorCritic, PolicyInput, PolicyOutput, AUX_LABELS, NUM_ACTIONS};
use serde::{Deserialize, Serialize};
use tch::{Kind, Tensor};

/// Settings of the imitation phase (TOML table `[imitation]`; unknown fields are errors).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImitationConfig {
    /// Env steps (all envs, from the run's start) in which the expert acts at every step.
    pub teacher_forcing_steps: u64,
    /// Env steps after those over which the teacher-forcing probability falls linearly to 0.
    pub anneal_steps: u64,
    /// Passes over the replay per update.
    pub epochs: usize,
    /// Rollouts kept for training, the newest included (DAgger trains on the data it has
    /// aggregated; 1: the newest rollout alone). Kept in checkpoints, features as half floats.
    pub aggregate: usize,
    /// Weight of the critic's loss on the rollout's returns.
    pub value_coef: f64,
    /// The expert (the map-aware explorer).
    pub expert: crate::task::expert::ExplorerConfig,
}

impl Default for ImitationConfig {
    fn default() -> Self {
        ImitationConfig {
            teacher_forcing_steps: 100_000,
            anneal_steps: 300_000,
            epochs: 4,
            aggregate: 1,
            value_coef: 0.5,
            expert: crate::task::expert::ExplorerConfig::default(),
        }
    }
}

impl ImitationConfig {
    /// The teacher-forcing probability β of the update that starts at `global_step`.
    pub fn teacher_forcing(&self, global_step: u64) -> f64 {
        if global_step < self.teacher_forcing_steps {
            return 1.0;
        }
        if self.anneal_steps == 0 {
            return 0.0;
        }
        let into = (global_step - self.teacher_forcing_steps) as f64;
        (1.0 - into / self.anneal_steps as f64).max(0.0)
    }
}

/// The expert's labels kept as an auxiliary loss in PPO (TOML table `[bc]`; AllenAct's
/// "DD-PPO + BC" mixture): the env carries the expert as in the imitation phase, the student
/// alone acts, and every PPO minibatch adds `coef` × the cross-entropy of the student's action
/// distribution to the expert's action at the labelled steps. Where the expert sees what the
/// student cannot (the FleeNav expert knows the furthest point), the loss pulls toward
/// behaviour the student may not reproduce; PPO's own gradient weighs against it.
///
/// With `advisor_alpha` the weighting is ADVISOR's (Weihs et al., NeurIPS 2021) instead: the
/// network's auxiliary actor (`NetConfig::advisor_head`) learns to imitate the expert alone,
/// and at each labelled step `w = exp(−α · CE_aux)` (its cross-entropy to the expert's action,
/// no gradient) weighs imitation against PPO there. Each minibatch's loss is then
/// `mean((1 − w) · surrogate) + coef · mean(w · CE) + CE_aux` plus the value and entropy terms
/// as usual: where the student's own observations let it imitate, it imitates; where they do
/// not (the imitation gap), PPO's reward decides.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BcConfig {
    /// Weight of the cross-entropy in PPO's loss.
    pub coef: f64,
    /// The expert (the map-aware explorer, or FleeNav's flee expert).
    pub expert: crate::task::expert::ExplorerConfig,
    /// ADVISOR's α (> 0): how fast a step's imitation weight falls as the auxiliary actor's
    /// cross-entropy to the expert grows. Needs a network with `advisor_head`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub advisor_alpha: Option<f64>,
}

impl Default for BcConfig {
    fn default() -> Self {
        BcConfig {
            coef: 0.1,
            expert: crate::task::expert::ExplorerConfig::default(),
            advisor_alpha: None,
        }
    }
}

/// The mean cross-entropy of `logp` (`[T, B, A]` log-probabilities) to the expert's actions
/// `expert` (`[T, B]`, −1 where there is no label) over the labelled steps.
pub(super) fn expert_cross_entropy(logp: &Tensor, expert: &Tensor) -> Tensor {
    let (nll, labelled) = expert_nll(logp, expert);
    let count = f64::from(labelled.sum(Kind::Float)).max(1.0);
    nll.sum(Kind::Float) / count
}

/// `[T, B]` negative log-probabilities of the expert's actions under `logp` (0 where there is
/// no label), and `[T, B]` 1 where there is one.
fn expert_nll(logp: &Tensor, expert: &Tensor) -> (Tensor, Tensor) {
    let labelled = expert.ge(0).to_kind(Kind::Float);
    let target = expert.clamp_min(0).unsqueeze(-1);
    let nll = -logp.gather(2, &target, false).squeeze_dim(-1);
    (nll * &labelled, labelled)
}

/// ADVISOR's terms for one minibatch ([`BcConfig::advisor_alpha`]), from the student's
/// log-probabilities `logp` and the auxiliary actor's logits `advisor`, both `[T, B, 6]`.
pub(super) struct Advisor {
    /// `[T, B]` imitation weights `w` (no gradient; 0 where there is no label).
    pub(super) weight: Tensor,
    /// `mean(w · CE)` over the minibatch's steps: the student's weighted imitation loss.
    pub(super) imitation: Tensor,
    /// The auxiliary actor's cross-entropy to the expert over the labelled steps.
    pub(super) aux_imitation: Tensor,
    /// How many steps have a label (at least 1).
    labelled: f64,
}

impl Advisor {
    pub(super) fn new(alpha: f64, logp: &Tensor, advisor: &Tensor, expert: &Tensor) -> Advisor {
        let (aux_nll, labelled) = expert_nll(&advisor.log_softmax(-1, Kind::Float), expert);
        let weight = tch::no_grad(|| (&aux_nll * -alpha).exp() * &labelled);
        let count = f64::from(labelled.sum(Kind::Float)).max(1.0);
        let (nll, _) = expert_nll(logp, expert);
        Advisor {
            imitation: (&weight * nll).mean(Kind::Float),
            aux_imitation: aux_nll.sum(Kind::Float) / count,
            weight,
            labelled: count,
        }
    }

    /// The mean weight over the labelled steps (a metric).
    pub(super) fn mean_weight(&self) -> f64 {
        f64::from(self.weight.sum(Kind::Float)) / self.labelled
    }
}

/// PIRLNav's critic warm-up at the start of PPO (TOML table `[critic_warmup]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriticWarmup {
    /// Env steps (from the run's start) in which only the critic learns.
    pub critic_only_steps: u64,
    /// Env steps after those over which the other parameters' learning rate rises linearly
    /// from 0 to the full rate.
    pub ramp_steps: u64,
}

impl CriticWarmup {
    /// The factor on the learning rate of every parameter but the critic's, for the update
    /// that starts at `global_step`: 0 while the critic learns alone, then rising to 1.
    pub fn actor_scale(&self, global_step: u64) -> f64 {
        if global_step < self.critic_only_steps {
            return 0.0;
        }
        if self.ramp_steps == 0 {
            return 1.0;
        }
        let into = (global_step - self.critic_only_steps + 1) as f64;
        (into / self.ramp_steps as f64).min(1.0)
    }
}

/// Whether a `VarStore` variable belongs to the critic head.
pub(super) fn is_critic(name: &str) -> bool {
    name.starts_with("critic.")
}

/// The goal-perception loss: mean binary cross-entropy of the aux logits to the env's labels
/// over the steps that have labels (`None` without heads or labels).
pub(super) fn aux_loss(out: &PolicyOutput, labels: &Tensor, mask: &Tensor) -> Option<Tensor> {
    let logits = out.aux.as_ref()?;
    let n = f64::from(mask.sum(Kind::Float));
    if n == 0.0 {
        return None;
    }
    let per =
        logits.binary_cross_entropy_with_logits::<Tensor>(labels, None, None, tch::Reduction::None);
    let per_step = per.mean_dim(&[-1i64][..], false, Kind::Float);
    Some((per_step * mask).sum(Kind::Float) / n)
}

/// What one imitation update measured (last minibatch).
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct ImitationLosses {
    pub(super) imitation: f64,
    pub(super) value: f64,
    pub(super) aux: Option<f64>,
    /// The auxiliary actor's cross-entropy, with `advisor_head`.
    pub(super) advisor: Option<f64>,
    pub(super) grad_norm: f64,
}

/// The imitation epochs over the aggregated rollouts (the newest and up to
/// [`ImitationConfig::aggregate`] − 1 before it): each epoch visits every kept rollout once,
/// in an order drawn from `rng`, with one gradient step per minibatch of envs — cross-entropy
/// to the expert's labels, the critic on the returns each keeps in `rewards`, and the
/// goal-perception heads.
#[allow(clippy::too_many_arguments)]
pub(super) fn imitation_update(
    il: &ImitationConfig,
    aux_coef: f64,
    max_grad_norm: f64,
    minibatch_envs: usize,
    net: &ActorCritic,
    opt: &mut Adam,
    aggregated: &std::collections::VecDeque<Storage>,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> ImitationLosses {
    use rand::seq::SliceRandom;
    let mut last = ImitationLosses::default();
    let mut visits: Vec<usize> = (0..aggregated.len()).collect();
    for _ in 0..il.epochs {
        visits.shuffle(rng);
        for &k in &visits {
            let storage = &aggregated[k];
            let order: Vec<i64> = (0..storage.actions.size()[1]).collect();
            for envs in order.chunks(minibatch_envs) {
                last = imitation_step(il, aux_coef, max_grad_norm, net, opt, storage, envs);
            }
        }
    }
    last
}

/// One imitation gradient step on the envs `envs` of `storage`.
fn imitation_step(
    il: &ImitationConfig,
    aux_coef: f64,
    max_grad_norm: f64,
    net: &ActorCritic,
    opt: &mut Adam,
    storage: &Storage,
    envs: &[i64],
) -> ImitationLosses {
    let pick = storage.picker(envs);
    let input = storage.input(&pick);
    let out = net.forward(&input.as_input(), &pick(&storage.hidden0, 0));
    let logp = out.logits.log_softmax(-1, Kind::Float);
    let imitation = expert_cross_entropy(&logp, &pick(&storage.expert, 1));
    // the critic on the kept returns: the scalar one, or each component's (summed over them)
    let value: Tensor = match &storage.reward_parts {
        Some(parts) => {
            0.5 * (&out.values - pick(parts, 1))
                .square()
                .sum_dim_intlist(&[-1i64][..], false, Kind::Float)
                .mean(Kind::Float)
        }
        None => {
            0.5 * (out.values.squeeze_dim(-1) - pick(&storage.rewards, 1))
                .square()
                .mean(Kind::Float)
        }
    };
    let mut loss: Tensor = &imitation + &value * il.value_coef;
    let aux = aux_loss(&out, &pick(&storage.aux, 1), &pick(&storage.aux_mask, 1));
    if let Some(a) = &aux {
        loss += a * aux_coef;
    }
    // ADVISOR's auxiliary actor imitates in this phase as the student does
    let advisor = out
        .advisor
        .as_ref()
        .map(|a| expert_cross_entropy(&a.log_softmax(-1, Kind::Float), &pick(&storage.expert, 1)));
    if let Some(a) = &advisor {
        loss += a;
    }
    opt.zero_grad();
    loss.backward();
    let grad_norm = opt.clip_grad_norm(max_grad_norm);
    opt.step();
    ImitationLosses {
        imitation: imitation.double_value(&[]),
        value: value.double_value(&[]),
        aux: aux.map(|a| a.double_value(&[])),
        advisor: advisor.map(|a| a.double_value(&[])),
        grad_norm,
    }
}

/// `[T, B]` expert labels in the policy's frame (−1 where there is none), checked in range.
pub(super) fn label_index(a: Option<crate::env::Action>, mirror: bool) -> i64 {
    a.map_or(-1, |a| {
        let p = if mirror { a.mirrored() } else { a };
        debug_assert!((p.index() as i64) < NUM_ACTIONS);
        p.index() as i64
    })
}

/// The goal-perception labels of one state in [`AUX_LABELS`] order, `None` where the env
/// reports no goal sight (FleeNav, synthetic envs). "End would succeed" holds where it does
/// with a goal instance within `end_radius_m` ([`super::PpoConfig::end_label_radius`]).
pub(super) fn aux_labels(
    info: &crate::env::Info,
    end_radius_m: f64,
    flee_end: f64,
) -> Option<[f32; AUX_LABELS.len()]> {
    let end = |yes: bool| f32::from(u8::from(yes));
    match (info.goal, info.flee_fraction) {
        (Some(g), _) => Some([
            end(g.in_view()),
            end(g.end_distance_m.is_some_and(|d| d <= end_radius_m)),
        ]),
        // FleeNav: no goal to see; End "succeeds" where it scores at least `flee_end`
        (None, Some(f)) => Some([0.0, end(f >= flee_end)]),
        (None, None) => None,
    }
}

/// Runs `input` through `net` without gradients (rollout steps).
pub(super) fn act(net: &ActorCritic, input: &PolicyInput, hidden: &Tensor) -> PolicyOutput {
    tch::no_grad(|| net.forward(input, hidden))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advisor_weights_are_the_auxiliary_actors_probability_of_the_label_to_the_alpha() {
        tch::set_num_threads(1);
        // three steps: the auxiliary actor gives the expert's action 1/6 (uniform), then 4/9
        // (logit ln 4 against five zeros), and the third step has no label
        let f = |v: &[f32]| Tensor::of_slice(v).view([1, 3, NUM_ACTIONS]);
        let mut aux = vec![0f32; 18];
        aux[6] = 4f32.ln();
        let expert = Tensor::of_slice(&[2i64, 0, -1]).view([1, 3]);
        let student = f(&[0.0; 18]).log_softmax(-1, Kind::Float);
        let aux = f(&aux).set_requires_grad(true);
        let a = Advisor::new(2.0, &student, &aux, &expert);
        let w: Vec<f32> = Vec::from(&a.weight.flatten(0, -1));
        let (w0, w1) = ((1.0f64 / 6.0).powi(2), (4.0f64 / 9.0).powi(2));
        for (got, want) in w.iter().zip([w0, w1, 0.0]) {
            assert!((f64::from(*got) - want).abs() < 1e-6, "{w:?}");
        }
        let ln6 = 6f64.ln();
        let close = |t: &Tensor, want: f64| (t.double_value(&[]) - want).abs() < 1e-6;
        // the student is uniform: each labelled step's cross-entropy is ln 6
        assert!(close(&a.imitation, (w0 + w1) * ln6 / 3.0));
        assert!(close(&a.aux_imitation, (ln6 + (9f64 / 4.0).ln()) / 2.0));
        assert!((a.mean_weight() - (w0 + w1) / 2.0).abs() < 1e-6);
        // no gradient flows through the weights; the auxiliary actor's loss trains it
        assert!(!a.weight.requires_grad());
        assert!(a.aux_imitation.requires_grad());
    }

    #[test]
    fn teacher_forcing_holds_then_anneals_to_zero() {
        let il = ImitationConfig {
            teacher_forcing_steps: 100,
            anneal_steps: 200,
            ..ImitationConfig::default()
        };
        assert_eq!(il.teacher_forcing(0), 1.0);
        assert_eq!(il.teacher_forcing(99), 1.0);
        assert_eq!(il.teacher_forcing(100), 1.0);
        assert!((il.teacher_forcing(200) - 0.5).abs() < 1e-12);
        assert_eq!(il.teacher_forcing(300), 0.0);
        assert_eq!(il.teacher_forcing(10_000), 0.0);
        let abrupt = ImitationConfig {
            anneal_steps: 0,
            ..il
        };
        assert_eq!(abrupt.teacher_forcing(100), 0.0);
    }

    #[test]
    fn the_critic_warms_up_alone_then_hands_over_linearly() {
        let w = CriticWarmup {
            critic_only_steps: 50,
            ramp_steps: 100,
        };
        assert_eq!(w.actor_scale(0), 0.0);
        assert_eq!(w.actor_scale(49), 0.0);
        assert!((w.actor_scale(50) - 0.01).abs() < 1e-12);
        assert!((w.actor_scale(99) - 0.5).abs() < 1e-12);
        assert_eq!(w.actor_scale(149), 1.0);
        assert_eq!(w.actor_scale(5000), 1.0);
        assert!(is_critic("critic.weight") && !is_critic("actor.weight"));
    }

    #[test]
    fn labels_follow_the_mirror_and_the_goal_sight() {
        use crate::env::{Action, GoalSight, Info};
        assert_eq!(label_index(Some(Action::RotateLeft), true), 2);
        assert_eq!(label_index(Some(Action::RotateLeft), false), 1);
        assert_eq!(label_index(Some(Action::End), true), 3);
        assert_eq!(label_index(None, false), -1);
        let mut info = Info::default();
        assert_eq!(aux_labels(&info, 1.0, 0.8), None);
        info.goal = Some(GoalSight {
            pixels: 7,
            end_distance_m: None,
        });
        assert_eq!(aux_labels(&info, 1.0, 0.8), Some([1.0, 0.0]));
        // End would succeed 0.9 m from the goal: a positive at the success radius, a
        // negative under a 0.8 m margin
        info.goal = Some(GoalSight {
            pixels: 7,
            end_distance_m: Some(0.9),
        });
        assert_eq!(aux_labels(&info, 1.0, 0.8), Some([1.0, 1.0]));
        assert_eq!(aux_labels(&info, 0.8, 0.8), Some([1.0, 0.0]));
        // FleeNav: never a goal in view; End "succeeds" from the threshold's share of the
        // furthest distance on
        let flee = |f: f64| Info {
            flee_fraction: Some(f),
            ..Info::default()
        };
        assert_eq!(aux_labels(&flee(0.79), 1.0, 0.8), Some([0.0, 0.0]));
        assert_eq!(aux_labels(&flee(0.8), 1.0, 0.8), Some([0.0, 1.0]));
        assert_eq!(aux_labels(&flee(0.95), 1.0, 0.9), Some([0.0, 1.0]));
    }
}
