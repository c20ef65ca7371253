//! The rollout buffer: `[T, N, …]` tensors of one rollout, preallocated per update, with what
//! both updates read back (network inputs, PPO's log-probabilities, values and rewards,
//! imitation's expert labels, the goal-perception labels) and its checkpointed form.

use crate::policy::{ActorCritic, PolicyInput, AUX_LABELS};
use tch::{Kind, Tensor};

/// The rollout buffer: `[T, N, …]` tensors, preallocated per update.
pub(super) struct Storage {
    pub(super) visual: Tensor,
    pub(super) goal: Option<Tensor>,
    pub(super) weights: Tensor,
    pub(super) prev_action: Tensor,
    pub(super) start: Tensor,
    /// The action carried out, in the policy's frame.
    pub(super) actions: Tensor,
    /// The student's log-probability of `actions`.
    pub(super) logprobs: Tensor,
    pub(super) rewards: Tensor,
    pub(super) ended: Tensor,
    pub(super) values: Tensor,
    /// The expert's action in the policy's frame, −1 where there is none.
    pub(super) expert: Tensor,
    /// Goal-perception labels `[T, N, 2]` and where they exist `[T, N]`.
    pub(super) aux: Tensor,
    pub(super) aux_mask: Tensor,
    /// GRU state before the first step.
    pub(super) hidden0: Tensor,
    /// With a stop head (`NetConfig::end_head`): the actions the rule allowed `[T, N, 6]` (1
    /// allowed, 0 not), so that PPO's update scores the distribution the actions came from.
    pub(super) action_mask: Option<Tensor>,
    /// With the vector critic: each reward component `[T, N, K + 1]` (the sub-rewards, then
    /// the success reward; truncated steps bootstrapped per component), beside the scalar
    /// `rewards`. An aggregated copy keeps each component's return here instead.
    pub(super) reward_parts: Option<Tensor>,
    /// With the vector critic: the critic's outputs `[T, N, K + 1]`, whose scalarisation is
    /// `values`.
    pub(super) value_parts: Option<Tensor>,
}

/// The fields of a [`Storage`] by name, in one fixed order (checkpointing aggregated
/// rollouts); the optional `goal` and `action_mask` follow them when present.
const FIELDS: [&str; 14] = [
    "visual",
    "weights",
    "prev_action",
    "start",
    "actions",
    "logprobs",
    "rewards",
    "ended",
    "values",
    "expert",
    "aux",
    "aux_mask",
    "hidden0",
    "goal",
];

impl Storage {
    /// The tensors by name (`prefix.field`), to put into a checkpoint.
    pub(super) fn named(&self, prefix: &str) -> Vec<(String, Tensor)> {
        let all = [
            &self.visual,
            &self.weights,
            &self.prev_action,
            &self.start,
            &self.actions,
            &self.logprobs,
            &self.rewards,
            &self.ended,
            &self.values,
            &self.expert,
            &self.aux,
            &self.aux_mask,
            &self.hidden0,
        ];
        let mut out: Vec<(String, Tensor)> = FIELDS
            .iter()
            .zip(all)
            .map(|(f, t)| (format!("{prefix}.{f}"), t.shallow_clone()))
            .collect();
        if let Some(g) = &self.goal {
            out.push((format!("{prefix}.goal"), g.shallow_clone()));
        }
        for (name, t) in [
            ("action_mask", &self.action_mask),
            ("reward_parts", &self.reward_parts),
            ("value_parts", &self.value_parts),
        ] {
            if let Some(t) = t {
                out.push((format!("{prefix}.{name}"), t.shallow_clone()));
            }
        }
        out
    }

    /// Rebuilds a storage from [`Storage::named`] output; `None` if a field is missing.
    pub(super) fn from_named(
        named: &std::collections::BTreeMap<String, Tensor>,
        prefix: &str,
    ) -> Option<Storage> {
        let get = |f: &str| {
            named
                .get(&format!("{prefix}.{f}"))
                .map(Tensor::shallow_clone)
        };
        Some(Storage {
            visual: get("visual")?,
            goal: get("goal"),
            weights: get("weights")?,
            prev_action: get("prev_action")?,
            start: get("start")?,
            actions: get("actions")?,
            logprobs: get("logprobs")?,
            rewards: get("rewards")?,
            ended: get("ended")?,
            values: get("values")?,
            expert: get("expert")?,
            aux: get("aux")?,
            aux_mask: get("aux_mask")?,
            hidden0: get("hidden0")?,
            action_mask: get("action_mask"),
            reward_parts: get("reward_parts"),
            value_parts: get("value_parts"),
        })
    }

    /// What imitation keeps of this rollout: its visual input as half floats (frozen
    /// features; every update, the newest rollout's included, trains on these, so the
    /// checkpointed rollouts resume exactly), and the critic's targets in place of the
    /// rewards (`returns`, and with the vector critic each component's, `return_parts`).
    pub(super) fn aggregated_copy(
        &self,
        returns: &Tensor,
        return_parts: Option<&Tensor>,
    ) -> Storage {
        let c = Tensor::shallow_clone;
        Storage {
            visual: if self.visual.kind() == Kind::Float {
                self.visual.to_kind(Kind::Half)
            } else {
                c(&self.visual)
            },
            goal: self.goal.as_ref().map(c),
            weights: c(&self.weights),
            prev_action: c(&self.prev_action),
            start: c(&self.start),
            actions: c(&self.actions),
            logprobs: c(&self.logprobs),
            rewards: c(returns),
            ended: c(&self.ended),
            values: c(&self.values),
            expert: c(&self.expert),
            aux: c(&self.aux),
            aux_mask: c(&self.aux_mask),
            hidden0: c(&self.hidden0),
            action_mask: self.action_mask.as_ref().map(c),
            reward_parts: return_parts.map(c),
            value_parts: self.value_parts.as_ref().map(c),
        }
    }

    pub(super) fn new(
        t: usize,
        n: usize,
        net: &ActorCritic,
        visual_kind: Kind,
        hidden: &Tensor,
    ) -> Storage {
        let d = net.device();
        let (t, n) = (t as i64, n as i64);
        let mut vshape = vec![t, n];
        vshape.extend(net.stored_visual_shape());
        let f = |k| Tensor::zeros(&[t, n], (k, d));
        let width = net.config().value_width();
        let parts = || (width > 1).then(|| Tensor::zeros(&[t, n, width], (Kind::Float, d)));
        Storage {
            visual: Tensor::zeros(&vshape, (visual_kind, d)),
            goal: net.config().has_goal().then(|| f(Kind::Int64)),
            weights: Tensor::zeros(&[t, n, net.config().k() as i64], (Kind::Float, d)),
            prev_action: f(Kind::Int64),
            start: f(Kind::Float),
            actions: f(Kind::Int64),
            logprobs: f(Kind::Float),
            rewards: f(Kind::Float),
            ended: f(Kind::Float),
            values: f(Kind::Float),
            expert: Tensor::full(&[t, n], -1, (Kind::Int64, d)),
            aux: Tensor::zeros(&[t, n, AUX_LABELS.len() as i64], (Kind::Float, d)),
            aux_mask: f(Kind::Float),
            hidden0: hidden.copy(),
            action_mask: net
                .config()
                .stop_rule()
                .map(|_| Tensor::ones(&[t, n, crate::policy::NUM_ACTIONS], (Kind::Float, d))),
            reward_parts: parts(),
            value_parts: parts(),
        }
    }

    /// A selector of the envs `envs` along a tensor's env dimension (no copy when `envs` is
    /// every env in order).
    pub(super) fn picker(&self, envs: &[i64]) -> impl Fn(&Tensor, i64) -> Tensor {
        let n = self.actions.size()[1];
        let all = envs.len() as i64 == n && envs.iter().enumerate().all(|(i, &e)| e == i as i64);
        let idx = (!all).then(|| Tensor::of_slice(envs).to_device(self.actions.device()));
        move |x: &Tensor, dim: i64| match &idx {
            Some(i) => x.index_select(dim, i),
            None => x.shallow_clone(),
        }
    }

    /// The stored network input of the envs `pick` selects (half-float features as floats).
    pub(super) fn input(&self, pick: &impl Fn(&Tensor, i64) -> Tensor) -> OwnedInput {
        let visual = pick(&self.visual, 1);
        OwnedInput {
            visual: if visual.kind() == Kind::Half {
                visual.to_kind(Kind::Float)
            } else {
                visual
            },
            goal: self.goal.as_ref().map(|g| pick(g, 1)),
            weights: pick(&self.weights, 1),
            prev_action: pick(&self.prev_action, 1),
            start: pick(&self.start, 1),
        }
    }
}

/// A network input that owns its tensors (see [`OwnedInput::as_input`]).
pub(super) struct OwnedInput {
    visual: Tensor,
    goal: Option<Tensor>,
    weights: Tensor,
    prev_action: Tensor,
    start: Tensor,
}

impl OwnedInput {
    /// The borrowed form the network takes.
    pub(super) fn as_input(&self) -> PolicyInput<'_> {
        PolicyInput {
            visual: &self.visual,
            goal: self.goal.as_ref(),
            weights: &self.weights,
            prev_action: &self.prev_action,
            start: &self.start,
        }
    }
}

/// Log-probabilities of the actions from `logits` `[…, 6]`, with the actions `mask` (same
/// shape, 0 = not allowed) rules out given none of the mass (a large negative logit, so that
/// entropies stay finite).
pub(super) fn masked_log_softmax(logits: &Tensor, mask: Option<&Tensor>) -> Tensor {
    match mask {
        Some(m) => logits
            .masked_fill(&m.eq(0.0), -1e9)
            .log_softmax(-1, Kind::Float),
        None => logits.log_softmax(-1, Kind::Float),
    }
}
