//! One rollout: `T` steps of every env with the current policy into `[T, N, …]` tensors, with
//! what both updates need (PPO's log-probabilities, values and rewards; imitation's expert
//! labels; the goal-perception labels). In the imitation phase the expert's action is carried
//! out instead of the student's with the teacher-forcing probability ([`super::imitation`]).
//!
//! No autoreset: when an episode ends the trainer picks the env's next episode from the
//! [`EpisodeSource`] and resets it. Truncated episodes are bootstrapped (`r += γ·V(final
//! obs)`), terminated ones are not.

use super::imitation::{act, aux_labels, label_index};
use super::interface::{EpisodeSource, TrainError};
use super::state::{begin_episode, Plan, Run, Slot};
use super::storage::{masked_log_softmax, Storage};
use crate::env::{scalarize, Action, Obs, RewardVec, VectorEnv};
use crate::policy::{
    sample_action, ActorCritic, PolicyInput, AUX_END_SUCCEEDS, AUX_LABELS, NUM_ACTIONS,
};
use crate::seeding;
use tch::Tensor;

/// One step's network input for a set of envs: the observed visual input and goals, the
/// weight-encoder input, the previous action and the episode-start flag.
pub(super) struct StepInput {
    pub(super) visual: Tensor,
    goal: Option<Tensor>,
    weights: Tensor,
    prev_action: Tensor,
    start: Tensor,
}

impl StepInput {
    fn of<E>(
        net: &ActorCritic,
        slots: &[&Slot<E>],
        obs: &[&Obs],
        first: &[bool],
        prev: &[i64],
    ) -> Result<StepInput, TrainError> {
        let d = net.device();
        let mirror: Vec<bool> = slots.iter().map(|s| s.draw.mirror).collect();
        let o = net.observe(obs, &mirror)?;
        let rows: Vec<&[f32]> = slots.iter().map(|s| s.draw.input.as_slice()).collect();
        let start: Vec<f32> = first.iter().map(|&f| f32::from(u8::from(f))).collect();
        Ok(StepInput {
            visual: o.visual,
            goal: o.goal,
            weights: net.weights_tensor(&rows)?,
            prev_action: Tensor::of_slice(prev).to_device(d),
            start: Tensor::of_slice(&start).to_device(d),
        })
    }

    /// The slots' current observations.
    pub(super) fn current<E>(
        net: &ActorCritic,
        slots: &[Slot<E>],
    ) -> Result<StepInput, TrainError> {
        let refs: Vec<&Slot<E>> = slots.iter().collect();
        let obs: Vec<&Obs> = slots.iter().map(|s| &s.obs).collect();
        let first: Vec<bool> = slots.iter().map(|s| s.actions.is_empty()).collect();
        let prev: Vec<i64> = slots.iter().map(Slot::prev_action).collect();
        StepInput::of(net, &refs, &obs, &first, &prev)
    }

    /// Runs the network one step (no gradients).
    pub(super) fn run(&self, net: &ActorCritic, hidden: &Tensor) -> crate::policy::PolicyOutput {
        let u = |x: &Tensor| x.unsqueeze(0);
        let goal = self.goal.as_ref().map(u);
        act(
            net,
            &PolicyInput {
                visual: &u(&self.visual),
                goal: goal.as_ref(),
                weights: &u(&self.weights),
                prev_action: &u(&self.prev_action),
                start: &u(&self.start),
            },
            hidden,
        )
    }
}

/// The value each advantage uses, `[N]`, from the critic's outputs `values` (`[N, C]`) for
/// the envs of `slots`: the scalar critic's output, or the vector critic's outputs scalarised
/// with each env's episode weights by the reward's own function ([`scalarize`]).
pub(super) fn scalar_values<E>(slots: &[&Slot<E>], values: &Tensor) -> Tensor {
    let c = values.size()[1];
    if c == 1 {
        return values.squeeze_dim(-1);
    }
    let flat: Vec<f32> = Vec::from(&values.to_device(tch::Device::Cpu).flatten(0, -1));
    let k = c as usize - 1;
    let v: Vec<f32> = flat
        .chunks(c as usize)
        .zip(slots)
        .map(|(parts, slot)| {
            let sub = RewardVec(parts[..k].iter().map(|&x| f64::from(x)).collect());
            scalarize(&slot.draw.weights, &sub, f64::from(parts[k])) as f32
        })
        .collect();
    Tensor::of_slice(&v).to_device(values.device())
}

/// An episode that ended during the update.
pub(super) struct Finished {
    pub(super) ret: f64,
    pub(super) len: u64,
    /// The episode's success metric: `Info::terms["success"]` on the last step where the env
    /// reports it (FleeNav: the normalised flee distance), else `Info::success` as 0 or 1.
    pub(super) success: f64,
    /// SPL when the env reports one (`Info::terms["spl"]` on the last step).
    pub(super) spl: Option<f64>,
    pub(super) sub: Vec<f64>,
    /// ObjectNav: End would have succeeded in some state (oracle-stop success), and End was
    /// called where it failed.
    pub(super) outcome: Option<(bool, bool)>,
}

/// What the rollout measured beside the episodes.
#[derive(Debug, Default)]
pub(super) struct RolloutStats {
    /// Steps with an expert label, steps where the expert's action was carried out, and
    /// labelled steps where the student's most likely action was the expert's.
    pub(super) labelled: usize,
    pub(super) expert_steps: usize,
    pub(super) agree: usize,
    /// The student's probability of End summed over labelled steps where the expert's action
    /// is End, and over the others, with the count of the first.
    pub(super) p_end_at_end: f64,
    pub(super) p_end_elsewhere: f64,
    pub(super) end_labels: usize,
    /// Per goal-perception head: the head's logits and the labels of every labelled step.
    pub(super) aux_scores: [(Vec<f64>, Vec<bool>); AUX_LABELS.len()],
}

/// A finished rollout.
pub(super) struct Rollout {
    pub(super) storage: Storage,
    pub(super) finished: Vec<Finished>,
    pub(super) stats: RolloutStats,
}

/// The teacher-forcing coin of step `t` of episode `index` of env `env`: uniform in [0, 1),
/// from its own seeded stream (so a resumed run flips the same coins).
fn teacher_coin(seed: u64, env: usize, index: u64, t: usize) -> f64 {
    let s = seeding::derive(
        seeding::derive(seed, "teacher", env as u64),
        "episode",
        index,
    );
    (seeding::derive(s, "step", t as u64) >> 11) as f64 / (1u64 << 53) as f64
}

/// With a stop head (`NetConfig::stop_rule`), the actions its rule allows each of the `n`
/// envs `[n, 6]` (1 allowed, 0 not) from the aux logits `aux` (`[n, 2]` flat): End alone where
/// "End would succeed" is at least the threshold; elsewhere every action but End
/// (`end_head`) or every action (`end_override`).
fn stop_head_mask(net: &ActorCritic, aux: Option<&[f32]>, n: usize) -> Option<Tensor> {
    let (rule, aux) = (net.config().stop_rule()?, aux?);
    let width = AUX_LABELS.len();
    let mut mask = vec![1f32; n * NUM_ACTIONS as usize];
    for (row, logits) in mask.chunks_mut(NUM_ACTIONS as usize).zip(aux.chunks(width)) {
        rule.apply_to_logit(row, f64::from(logits[AUX_END_SUCCEEDS as usize]));
    }
    Some(
        Tensor::of_slice(&mask)
            .view([n as i64, NUM_ACTIONS])
            .to_device(net.device()),
    )
}

/// Steps every env `num_steps` times from `input` (the envs' current observations, carried
/// across updates), carrying out the expert's action instead of the student's with
/// probability `teacher_forcing`, and returns the filled storage and the finished episodes.
#[allow(clippy::too_many_arguments)]
pub(super) fn collect<V, S>(
    venv: &mut V,
    source: &mut S,
    plan: &Plan,
    run: &mut Run<V::Episode>,
    net: &ActorCritic,
    input: &mut StepInput,
    num_steps: usize,
    teacher_forcing: f64,
) -> Result<Rollout, TrainError>
where
    V: VectorEnv,
    S: EpisodeSource<V::Episode>,
{
    let n = plan.cfg.num_envs;
    let device = net.device();
    let storage = Storage::new(num_steps, n, net, input.visual.kind(), &run.hidden);
    let mut finished = Vec::new();
    let mut stats = RolloutStats::default();
    for step in 0..num_steps as i64 {
        let x = &*input;
        storage.visual.get(step).copy_(&x.visual);
        if let (Some(g), Some(xg)) = (&storage.goal, &x.goal) {
            g.get(step).copy_(xg);
        }
        storage.weights.get(step).copy_(&x.weights);
        storage.prev_action.get(step).copy_(&x.prev_action);
        storage.start.get(step).copy_(&x.start);
        let out = x.run(net, &run.hidden);
        let aux: Option<Vec<f32>> = out.aux.as_ref().map(|a| Vec::from(&a.get(0)));
        // the stop head's rule on each env's actions (none without a stop head)
        let allowed = stop_head_mask(net, aux.as_deref(), n);
        if let (Some(m), Some(a)) = (&storage.action_mask, &allowed) {
            m.get(step).copy_(a);
        }
        let logp = masked_log_softmax(&out.logits.get(0), allowed.as_ref());
        let probs: Vec<f32> = Vec::from(&logp.exp());
        // labels of the states the observations show, and the actions carried out
        let mut expert = Vec::with_capacity(n);
        let mut labels = vec![0f32; n * AUX_LABELS.len()];
        let mut mask = vec![0f32; n];
        let mut picked = Vec::with_capacity(n);
        for (i, (p, slot)) in probs
            .chunks(NUM_ACTIONS as usize)
            .zip(&run.slots)
            .enumerate()
        {
            let student = sample_action(p, &mut run.action_rng) as i64;
            let label = label_index(slot.info.expert_action, slot.draw.mirror);
            expert.push(label);
            let mut chosen = student;
            if label >= 0 {
                stats.labelled += 1;
                let best = p
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map_or(0, |(k, _)| k as i64);
                stats.agree += usize::from(best == label);
                let p_end = f64::from(p[Action::End.index()]);
                if label == Action::End.index() as i64 {
                    stats.end_labels += 1;
                    stats.p_end_at_end += p_end;
                } else {
                    stats.p_end_elsewhere += p_end;
                }
                let t = slot.actions.len();
                if teacher_forcing > 0.0
                    && teacher_coin(plan.cfg.seed, i, slot.index, t) < teacher_forcing
                {
                    chosen = label;
                    stats.expert_steps += 1;
                }
            }
            if let Some(l) = aux_labels(
                &slot.info,
                plan.cfg.end_label_radius(),
                plan.cfg.end_label_flee(),
            ) {
                labels[i * l.len()..(i + 1) * l.len()].copy_from_slice(&l);
                mask[i] = 1.0;
                if let Some(a) = &aux {
                    for (h, (scores, truth)) in stats.aux_scores.iter_mut().enumerate() {
                        scores.push(f64::from(a[i * l.len() + h]));
                        truth.push(l[h] > 0.5);
                    }
                }
            }
            picked.push(chosen);
        }
        let a = Tensor::of_slice(&picked).to_device(device);
        storage.actions.get(step).copy_(&a);
        storage
            .logprobs
            .get(step)
            .copy_(&logp.gather(1, &a.unsqueeze(1), false).squeeze_dim(1));
        let slot_refs: Vec<&Slot<V::Episode>> = run.slots.iter().collect();
        storage
            .values
            .get(step)
            .copy_(&scalar_values(&slot_refs, &out.values.get(0)));
        if let Some(parts) = &storage.value_parts {
            parts.get(step).copy_(&out.values.get(0));
        }
        storage
            .expert
            .get(step)
            .copy_(&Tensor::of_slice(&expert).to_device(device));
        storage.aux.get(step).copy_(
            &Tensor::of_slice(&labels)
                .view([n as i64, AUX_LABELS.len() as i64])
                .to_device(device),
        );
        storage
            .aux_mask
            .get(step)
            .copy_(&Tensor::of_slice(&mask).to_device(device));
        let env_actions: Vec<Action> = picked
            .iter()
            .zip(&run.slots)
            .map(|(&p, s)| {
                let a = Action::ALL[p as usize];
                if s.draw.mirror {
                    a.mirrored()
                } else {
                    a
                }
            })
            .collect();
        let steps = venv.step(&env_actions)?;
        run.global_step += n as u64;
        let mut rewards: Vec<f32> = steps.iter().map(|s| s.reward as f32).collect();
        // the vector critic's components: the sub-rewards, then the success reward
        let width = net.config().value_width() as usize;
        let mut reward_parts: Vec<f32> = Vec::new();
        if width > 1 {
            for s in &steps {
                reward_parts.extend(s.sub_rewards.0.iter().map(|&r| r as f32));
                reward_parts.push(s.success_reward as f32);
            }
        }
        let ended: Vec<f32> = steps
            .iter()
            .map(|s| f32::from(u8::from(s.terminated || s.truncated)))
            .collect();
        // bootstrap truncated episodes with the value of their final observation
        let cut: Vec<usize> = (0..n)
            .filter(|&i| steps[i].truncated && !steps[i].terminated)
            .collect();
        if !cut.is_empty() {
            let slots: Vec<&Slot<V::Episode>> = cut.iter().map(|&i| &run.slots[i]).collect();
            let obs: Vec<&Obs> = cut.iter().map(|&i| &steps[i].obs).collect();
            let prev: Vec<i64> = cut.iter().map(|&i| picked[i]).collect();
            let finals = StepInput::of(net, &slots, &obs, &vec![false; cut.len()], &prev)?;
            let rows = Tensor::of_slice(&cut.iter().map(|&i| i as i64).collect::<Vec<_>>())
                .to_device(device);
            let values = finals
                .run(net, &out.hidden.index_select(0, &rows))
                .values
                .get(0);
            let v: Vec<f32> = Vec::from(&scalar_values(&slots, &values));
            let parts: Vec<f32> = Vec::from(&values.flatten(0, -1));
            let gamma = plan.cfg.gamma as f32;
            for (j, &i) in cut.iter().enumerate() {
                rewards[i] += gamma * v[j];
                if width > 1 {
                    for c in 0..width {
                        reward_parts[i * width + c] += gamma * parts[j * width + c];
                    }
                }
            }
        }
        storage.rewards.get(step).copy_(&Tensor::of_slice(&rewards));
        if let Some(parts) = &storage.reward_parts {
            parts.get(step).copy_(
                &Tensor::of_slice(&reward_parts)
                    .view([n as i64, width as i64])
                    .to_device(device),
            );
        }
        storage.ended.get(step).copy_(&Tensor::of_slice(&ended));
        run.hidden = out.hidden;
        for (i, s) in steps.into_iter().enumerate() {
            let slot = &mut run.slots[i];
            slot.stats.add(&s);
            slot.actions.push(env_actions[i]);
            if s.terminated || s.truncated {
                finished.push(Finished {
                    ret: slot.stats.ret,
                    len: slot.stats.len,
                    success: s
                        .info
                        .terms
                        .get("success")
                        .copied()
                        .unwrap_or(f64::from(u8::from(s.info.success))),
                    spl: s.info.terms.get("spl").copied(),
                    sub: slot.stats.sub.0.clone(),
                    outcome: s
                        .info
                        .goal
                        .map(|_| (slot.stats.goal_reached, s.terminated && !s.info.success)),
                });
                let next = slot.index + 1;
                run.slots[i] = begin_episode(venv, source, plan, i, next)?;
            } else {
                slot.obs = s.obs;
                slot.info = s.info;
            }
        }
        *input = StepInput::current(net, &run.slots)?;
    }
    Ok(Rollout {
        storage,
        finished,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn teacher_coins_are_uniform_and_reproducible() {
        let coins: Vec<f64> = (0..4000).map(|t| teacher_coin(7, 3, 11, t)).collect();
        assert!(coins.iter().all(|c| (0.0..1.0).contains(c)));
        let below = coins.iter().filter(|&&c| c < 0.3).count();
        assert!((1000..1400).contains(&below), "{below} of 4000 below 0.3");
        assert_eq!(teacher_coin(7, 3, 11, 5), coins[5]);
        assert_ne!(teacher_coin(7, 4, 11, 5), coins[5]);
        assert_ne!(teacher_coin(7, 3, 12, 5), coins[5]);
    }
}
