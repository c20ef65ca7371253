//! <https://docs.cleanrl.dev/rl-algorithms/ppo/> — PPO with a recurrent, weight-conditioned
//! policy over any [`VectorEnv`], following cleanrl's `ppo_atari_lstm.py` step by step and the
//! official Promptable Behaviors / AllenAct settings (`docs/policy-and-training.md#ppo`).
//!
//! * One reward-weight vector per episode: Dirichlet(1) (integer levels 0–9 for the lookup
//!   encoder), or a draw from [`PpoConfig::prompts`]' mixture, from a stream seeded by (run
//!   seed, env, episode index), fed to the policy at every step and stored in the rollout
//!   buffer; or [`PpoConfig::fixed_weights`].
//! * Mirroring (p = 0.5 per episode): the policy sees left–right flipped frames and its
//!   RotateLeft/RotateRight are swapped before they reach the env.
//! * Rollouts (`train::rollout`): no autoreset; truncated episodes are bootstrapped.
//! * Two phases, one run each: PPO (below), or with [`PpoConfig::imitation`] DAgger on the
//!   env's expert ([`super::imitation`]); PPO fine-tuning from an imitation run starts from
//!   its parameters (`init_from`), optionally with PIRLNav's critic warm-up. A network with
//!   goal-perception heads learns them in both phases. The phase's settings are part of the
//!   config, so a run resumed with another phase, expert or head weight is refused naming
//!   the field. With [`PpoConfig::bc`], PPO keeps the expert's labels as an auxiliary
//!   cross-entropy loss (the student alone acts), weighed step by step by ADVISOR's
//!   auxiliary actor when `bc.advisor_alpha` is set ([`super::BcConfig`]).
//! * PPO's losses: clipped surrogate, clipped value loss (coef 0.5), entropy bonus (0.01); Adam
//!   3e-4; global grad-norm clip 0.5; advantage normalisation; 4 epochs × 1 minibatch;
//!   staged rollout lengths 32 / 64 / 128 switching at 10 M and 20 M env steps.
//! * Checkpoints ([`crate::policy::checkpoint_dir`]) hold everything needed to continue bit-identically:
//!   parameters, Adam's state, RNG states, counters, the GRU state and each env's current
//!   episode with its actions so far. Resuming re-runs those actions on freshly reset envs
//!   (they must be deterministic given episode, seed and actions) and checks every frame
//!   against its recorded hash.

use super::adam::{Adam, AdamConfig};
use super::config::{PpoConfig, Sizes};
use super::config_error::ConfigError;
use super::imitation::{
    aux_loss, expert_cross_entropy, imitation_update, is_critic, Advisor, ImitationLosses,
};
use super::interface::{EpisodeSource, Flow, TrainError, TrainOptions, TrainSummary, UpdateReport};
use super::metrics::{columns, MetricsLog, Row};
use super::plot::training_curves;
use super::rollout::{collect, scalar_values, Finished, Rollout, StepInput};
use super::state::{Plan, Run};
use super::storage::masked_log_softmax;
use crate::env::VectorEnv;
use crate::io::IoError;
use crate::policy::checkpoint::write_json;
use crate::policy::checkpoint_dir::CheckpointDir;
use crate::policy::{ActorCritic, NetConfig, AUX_LABELS};
use crate::seeding;
use crate::task::TaskKind;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::time::Instant;
use tch::{Kind, Tensor};

// ---------------------------------------------------------------------------------------------
// Algorithm pieces
// ---------------------------------------------------------------------------------------------

/// Generalised advantage estimation over `[T, N]` rollouts; `ended[t]` = the episode ended
/// after step `t` (rewards of truncated steps already include the bootstrap).
/// Returns `(advantages, returns)`.
pub(crate) fn gae(
    rewards: &Tensor,
    values: &Tensor,
    ended: &Tensor,
    next_value: &Tensor,
    gamma: f64,
    lambda: f64,
) -> (Tensor, Tensor) {
    let t = rewards.size()[0];
    let advantages = rewards.zeros_like();
    let mut last = next_value.zeros_like();
    for s in (0..t).rev() {
        let next_values = if s == t - 1 {
            next_value.shallow_clone()
        } else {
            values.get(s + 1)
        };
        let nonterminal = 1.0 - ended.get(s);
        let delta = rewards.get(s) + gamma * next_values * &nonterminal - values.get(s);
        last = delta + gamma * lambda * nonterminal * last;
        advantages.get(s).copy_(&last);
    }
    let returns = &advantages + values;
    (advantages, returns)
}

/// `1 − Var(y − ŷ) / Var(y)` (NaN when `Var(y)` is 0), population variances.
fn explained_variance(pred: &Tensor, target: &Tensor) -> f64 {
    let var_y = target.var(false).double_value(&[]);
    if var_y == 0.0 {
        f64::NAN
    } else {
        1.0 - (target - pred).var(false).double_value(&[]) / var_y
    }
}

/// Losses of one minibatch.
#[derive(Debug, Default, Clone, Copy)]
struct LossStats {
    value: f64,
    policy: f64,
    entropy: f64,
    approx_kl: f64,
    grad_norm: f64,
    clipfrac: f64,
    aux: Option<f64>,
    /// The cross-entropy to the expert's labels ([`PpoConfig::bc`]).
    bc: Option<f64>,
    /// With ADVISOR's weighting: the mean imitation weight over the labelled steps and the
    /// auxiliary actor's cross-entropy.
    advisor: Option<(f64, f64)>,
}

/// PPO's epochs over one rollout. `actor_scale` is the critic warm-up's factor on the
/// learning rate of every parameter but the critic's (1 without a warm-up, 0 while the critic
/// learns alone, when only the value loss is optimised).
#[allow(clippy::too_many_arguments)]
fn ppo_update(
    cfg: &PpoConfig,
    sizes: Sizes,
    net: &ActorCritic,
    opt: &mut Adam,
    rollout: &Rollout,
    (advantages, returns, return_parts): (&Tensor, &Tensor, Option<&Tensor>),
    minibatch_rng: &mut ChaCha8Rng,
    actor_scale: f64,
) -> LossStats {
    let storage = &rollout.storage;
    let n = cfg.num_envs as i64;
    let mut last = LossStats::default();
    let mut clipfracs = Vec::new();
    let mut order: Vec<i64> = (0..n).collect();
    'epochs: for _epoch in 0..cfg.update_epochs {
        if cfg.num_minibatches > 1 {
            order.shuffle(minibatch_rng);
        }
        for envs in order.chunks(sizes.minibatch_envs) {
            let pick = storage.picker(envs);
            let input = storage.input(&pick);
            let out = net.forward(&input.as_input(), &pick(&storage.hidden0, 0));
            let mask = storage.action_mask.as_ref().map(|m| pick(m, 1));
            let logp_all = masked_log_softmax(&out.logits, mask.as_ref());
            let newlogprob = logp_all
                .gather(2, &pick(&storage.actions, 1).unsqueeze(-1), false)
                .squeeze_dim(-1);
            let entropy =
                -(logp_all.exp() * &logp_all).sum_dim_intlist(&[-1i64][..], false, Kind::Float);
            let logratio = newlogprob - pick(&storage.logprobs, 1);
            let ratio = logratio.exp();
            tch::no_grad(|| {
                last.approx_kl = ((&ratio - 1.0) - &logratio)
                    .mean(Kind::Float)
                    .double_value(&[]);
                clipfracs.push(
                    (&ratio - 1.0)
                        .abs()
                        .gt(cfg.clip_coef)
                        .to_kind(Kind::Float)
                        .mean(Kind::Float)
                        .double_value(&[]),
                );
            });
            let mut mb_adv = pick(advantages, 1);
            if cfg.norm_adv {
                mb_adv = (&mb_adv - mb_adv.mean(Kind::Float)) / (mb_adv.std(true) + 1e-8);
            }
            // ADVISOR's weights, from the auxiliary actor (on the actor's own distribution, as
            // `bc` below)
            let mb_expert = pick(&storage.expert, 1);
            let advisor = match (cfg.bc.and_then(|bc| bc.advisor_alpha), &out.advisor) {
                (Some(alpha), Some(aux_logits)) => Some(Advisor::new(
                    alpha,
                    &out.logits.log_softmax(-1, Kind::Float),
                    aux_logits,
                    &mb_expert,
                )),
                _ => None,
            };
            // policy loss, each step's share (1 − w) under ADVISOR
            let pg_loss1 = -&mb_adv * &ratio;
            let pg_loss2 = -&mb_adv * ratio.clamp(1.0 - cfg.clip_coef, 1.0 + cfg.clip_coef);
            let pg_steps = pg_loss1.maximum(&pg_loss2);
            let pg_loss = match &advisor {
                Some(a) => (pg_steps * (a.weight.ones_like() - &a.weight)).mean(Kind::Float),
                None => pg_steps.mean(Kind::Float),
            };
            // value loss: the scalar critic on the scalar return; the vector critic on each
            // component's own return, summed over the components
            let (newvalue, mb_returns, mb_values) = match (return_parts, &storage.value_parts) {
                (Some(r), Some(v)) => (out.values.shallow_clone(), pick(r, 1), pick(v, 1)),
                _ => (
                    out.values.squeeze_dim(-1),
                    pick(returns, 1),
                    pick(&storage.values, 1),
                ),
            };
            let v_loss_unclipped = (&newvalue - &mb_returns).square();
            let per_step = if cfg.clip_vloss {
                let v_clipped =
                    &mb_values + (&newvalue - &mb_values).clamp(-cfg.clip_coef, cfg.clip_coef);
                let v_loss_clipped = (v_clipped - &mb_returns).square();
                v_loss_unclipped.maximum(&v_loss_clipped)
            } else {
                v_loss_unclipped
            };
            let v_loss: Tensor = if return_parts.is_some() {
                0.5 * per_step
                    .sum_dim_intlist(&[-1i64][..], false, Kind::Float)
                    .mean(Kind::Float)
            } else {
                0.5 * per_step.mean(Kind::Float)
            };
            let entropy_loss = entropy.mean(Kind::Float);
            let aux = aux_loss(&out, &pick(&storage.aux, 1), &pick(&storage.aux_mask, 1));
            // on the actor's own distribution, before a stop head's mask (which may rule out
            // the expert's End and would make its log-probability −∞)
            let bc = cfg.bc.map(|bc| {
                let ce = match &advisor {
                    Some(a) => a.imitation.shallow_clone(),
                    None => {
                        expert_cross_entropy(&out.logits.log_softmax(-1, Kind::Float), &mb_expert)
                    }
                };
                (bc.coef, ce)
            });
            let loss: Tensor = if actor_scale == 0.0 {
                &v_loss * cfg.vf_coef
            } else {
                let mut l = &pg_loss - &entropy_loss * cfg.ent_coef + &v_loss * cfg.vf_coef;
                if let Some(a) = &aux {
                    l += a * cfg.aux_weight();
                }
                if let Some((coef, ce)) = &bc {
                    l += ce * *coef;
                }
                if let Some(a) = &advisor {
                    l += &a.aux_imitation;
                }
                l
            };
            opt.zero_grad();
            loss.backward();
            let scale = |name: &str| {
                if is_critic(name) {
                    1.0
                } else {
                    actor_scale
                }
            };
            if actor_scale == 0.0 {
                opt.zero_grad_where(|name| !is_critic(name));
            }
            last.grad_norm = opt.clip_grad_norm(cfg.max_grad_norm);
            opt.step_scaled(scale);
            last.value = v_loss.double_value(&[]);
            last.policy = pg_loss.double_value(&[]);
            last.entropy = entropy_loss.double_value(&[]);
            last.aux = aux.map(|a| a.double_value(&[]));
            last.bc = bc.map(|(_, ce)| ce.double_value(&[]));
            last.advisor = advisor
                .as_ref()
                .map(|a| (a.mean_weight(), a.aux_imitation.double_value(&[])));
        }
        if cfg.target_kl.is_some_and(|kl| last.approx_kl > kl) {
            break 'epochs;
        }
    }
    last.clipfrac = clipfracs.iter().sum::<f64>() / clipfracs.len().max(1) as f64;
    last
}

/// What one update did, for its metrics row.
struct UpdateLog<'a> {
    sizes: Sizes,
    rollout: &'a Rollout,
    returns: &'a Tensor,
    rollout_s: f64,
    update_s: f64,
    /// The teacher-forcing probability (imitation) or the critic warm-up's actor scale (PPO).
    schedule: f64,
    /// The curriculum's stage, with a `[curriculum]`.
    stage: Option<usize>,
    ppo: Option<LossStats>,
    imitation: Option<ImitationLosses>,
}

/// The metrics row of an update ([`super::metrics`] names the columns).
fn metrics_row(
    cfg: &PpoConfig,
    task: TaskKind,
    run_update: u64,
    global_step: u64,
    sps: f64,
    u: &UpdateLog,
) -> Row {
    let mut row = Row::new();
    let mut put = |k: &str, v: f64| {
        row.insert(k.to_string(), v);
    };
    put("update", run_update as f64);
    put("global_step", global_step as f64);
    let finished = &u.rollout.finished;
    put("charts/episodes", finished.len() as f64);
    if !finished.is_empty() {
        let m = finished.len() as f64;
        let share =
            |f: &dyn Fn(&Finished) -> bool| finished.iter().filter(|x| f(x)).count() as f64 / m;
        put(
            "charts/episodic_return",
            finished.iter().map(|f| f.ret).sum::<f64>() / m,
        );
        put(
            "charts/episodic_length",
            finished.iter().map(|f| f.len as f64).sum::<f64>() / m,
        );
        put(
            "charts/success",
            finished.iter().map(|f| f.success).sum::<f64>() / m,
        );
        let spl: Vec<f64> = finished.iter().filter_map(|f| f.spl).collect();
        if !spl.is_empty() {
            put("charts/spl", spl.iter().sum::<f64>() / spl.len() as f64);
        }
        if finished.iter().all(|f| f.outcome.is_some()) {
            put(
                "charts/oracle_stop_success",
                share(&|f| f.outcome.is_some_and(|o| o.0)),
            );
            put(
                "charts/stopped_wrong",
                share(&|f| f.outcome.is_some_and(|o| o.1)),
            );
        }
        for (k, o) in task.objectives().iter().enumerate() {
            let total: f64 = finished
                .iter()
                .map(|f| f.sub.get(k).copied().unwrap_or(0.0))
                .sum();
            put(&format!("charts/sub_reward/{}", o.name()), total / m);
        }
    }
    put("charts/rollout_steps", u.sizes.num_steps as f64);
    if let Some(stage) = u.stage {
        put("charts/curriculum_stage", stage as f64);
    }
    put("charts/learning_rate", cfg.learning_rate);
    put("charts/SPS", sps.floor());
    put("timing/rollout_s", u.rollout_s);
    put("timing/update_s", u.update_s);
    if let Some(m) = crate::io::resident_mib() {
        put("memory/rss_mib", (m * 10.0).round() / 10.0);
    }
    let storage = &u.rollout.storage;
    put(
        "losses/explained_variance",
        explained_variance(&storage.values.flatten(0, -1), &u.returns.flatten(0, -1)),
    );
    let stats = &u.rollout.stats;
    for (name, (scores, truth)) in AUX_LABELS.iter().zip(&stats.aux_scores) {
        if !scores.is_empty() {
            let ap = crate::stats::average_precision(scores, truth);
            put(&format!("aux/ap_{name}"), ap.unwrap_or(f64::NAN));
        }
    }
    if let Some(l) = &u.ppo {
        put("losses/value_loss", l.value);
        put("losses/policy_loss", l.policy);
        put("losses/entropy", l.entropy);
        put("losses/approx_kl", l.approx_kl);
        put("losses/clipfrac", l.clipfrac);
        put("losses/grad_norm", l.grad_norm);
        if let Some(a) = l.aux {
            put("losses/aux", a);
        }
        if let Some(ce) = l.bc {
            put("losses/imitation", ce);
            put(
                "imitation/accuracy",
                stats.agree as f64 / stats.labelled.max(1) as f64,
            );
        }
        if let Some((weight, ce)) = l.advisor {
            put("advisor/weight", weight);
            put("losses/advisor_imitation", ce);
        }
        if cfg.critic_warmup.is_some() {
            put("charts/actor_lr_scale", u.schedule);
        }
    }
    if let Some(l) = &u.imitation {
        put("imitation/teacher_forcing", u.schedule);
        let labelled = stats.labelled.max(1) as f64;
        put(
            "imitation/expert_share",
            stats.expert_steps as f64 / labelled,
        );
        put("imitation/accuracy", stats.agree as f64 / labelled);
        if stats.end_labels > 0 {
            put(
                "imitation/p_end_at_end",
                stats.p_end_at_end / stats.end_labels as f64,
            );
        }
        let others = (stats.labelled - stats.end_labels).max(1) as f64;
        put("imitation/p_end_elsewhere", stats.p_end_elsewhere / others);
        put("losses/imitation", l.imitation);
        put("losses/value_loss", l.value);
        put("losses/grad_norm", l.grad_norm);
        if let Some(a) = l.aux {
            put("losses/aux", a);
        }
        if let Some(a) = l.advisor {
            put("losses/advisor_imitation", a);
        }
    }
    row
}

// ---------------------------------------------------------------------------------------------
// The trainer
// ---------------------------------------------------------------------------------------------

/// Trains a `net`-shaped policy on `venv`, episodes from `source`, writing into
/// `opts.out_dir`: PPO, or (with [`PpoConfig::imitation`]) imitation of the env's expert.
/// `hook` sees every update's metrics and may stop the run.
///
/// # Errors
/// A bad config; envs that do not fit it (count, task, no expert for imitation); env,
/// episode-source, network or file failures; on resume, a checkpoint from another config or a
/// replay that does not reproduce the recorded frames.
pub fn train<V, S>(
    cfg: &PpoConfig,
    net_cfg: &NetConfig,
    venv: &mut V,
    source: &mut S,
    opts: &TrainOptions,
    hook: &mut dyn FnMut(&UpdateReport) -> Flow,
) -> Result<TrainSummary, TrainError>
where
    V: VectorEnv,
    V::Episode: Serialize + DeserializeOwned,
    S: EpisodeSource<V::Episode>,
{
    cfg.validate()?;
    if cfg.imitation.is_some() && net_cfg.stop_rule().is_some() {
        let field = if net_cfg.end_head.is_some() {
            "end_head"
        } else {
            "end_override"
        };
        return Err(TrainError::Setup(format!(
            "{field}: the stop head decides End in PPO rollouts; imitation learns End from \
             the expert, so train it without one and set it in the PPO fine-tune"
        )));
    }
    if let Some(alpha) = cfg.bc.and_then(|bc| bc.advisor_alpha) {
        if !net_cfg.advisor_head {
            return Err(ConfigError::OutOfRange {
                field: "bc.advisor_alpha",
                value: alpha.to_string(),
                why: "ADVISOR weighs each step by the network's auxiliary actor, and this \
                      network has none (train both phases with `--advisor`)"
                    .into(),
            }
            .into());
        }
    }
    if let Some(p) = &cfg.prompts {
        if net_cfg.encoder == crate::policy::EncoderKind::Lookup {
            return Err(ConfigError::OutOfRange {
                field: "prompts",
                value: format!("{p:?}"),
                why: "the lookup encoder trains on integer levels drawn i.i.d., not on a \
                      prompt mixture"
                    .into(),
            }
            .into());
        }
    }
    if cfg.curriculum.is_some() && source.at_step(0).is_none() {
        return Err(TrainError::Setup(
            "curriculum: the episode source has no stages (build it with Pool::staged)".into(),
        ));
    }
    tch::set_num_threads(cfg.thread_count() as i32);
    let device = cfg.device()?;
    let mut net = ActorCritic::new(net_cfg, device, seeding::derive(cfg.seed, "init", 0))?;
    let mut opt = Adam::new(
        net.var_store(),
        AdamConfig {
            lr: cfg.learning_rate,
            beta1: cfg.adam_beta1,
            beta2: cfg.adam_beta2,
            eps: cfg.adam_eps,
        },
    );
    let fixed = cfg.fixed_weights(net_cfg.task)?;
    // the config as built (a pretrained trunk's file hash filled in); loading keeps it
    let built = net.config().clone();
    let plan = Plan {
        cfg,
        net: &built,
        fixed: fixed.as_ref(),
    };
    check_envs(venv, cfg, net_cfg)?;
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(|error| IoError {
        path: out.clone(),
        error,
    })?;
    let ckpts = CheckpointDir::of_run(out);
    let mut run = start_or_resume(venv, source, &plan, (&mut net, &mut opt), &ckpts, opts)?;
    // a finished run resumed with nothing left to train keeps its files as they are (a
    // runtime setting such as `threads` would otherwise rewrite its config)
    if run.global_step < cfg.total_steps {
        let toml_text =
            toml::to_string(cfg).map_err(|e| TrainError::Setup(format!("config to TOML: {e}")))?;
        crate::io::write_atomic(&out.join("config.toml"), toml_text.as_bytes())?;
        write_json(&out.join("network.json"), net.config())?;
    }
    let mut log = MetricsLog::open(out, columns(net_cfg.task), run.update)?;
    let num_updates = cfg.num_updates();
    let (start_time, start_step) = (Instant::now(), run.global_step);
    let mut last_checkpoint = None;
    let mut stopped = false;

    // the network input of the envs' current observations (carried across updates)
    let mut input = StepInput::current(&net, &run.slots)?;
    while run.global_step < cfg.total_steps {
        let sizes = cfg.sizes_at(run.global_step);
        let schedule = match (&cfg.imitation, &cfg.critic_warmup) {
            (Some(il), _) => il.teacher_forcing(run.global_step),
            (None, Some(w)) => w.actor_scale(run.global_step),
            (None, None) => 1.0,
        };
        let teacher_forcing = if cfg.imitation.is_some() {
            schedule
        } else {
            0.0
        };
        let stage = source.at_step(run.global_step);
        let rollout_start = Instant::now();
        let rollout = collect(
            venv,
            source,
            &plan,
            &mut run,
            &net,
            &mut input,
            sizes.num_steps,
            teacher_forcing,
        )?;
        if (cfg.imitation.is_some() || cfg.bc.is_some()) && rollout.stats.labelled == 0 {
            let what = if cfg.bc.is_some() { "bc" } else { "imitation" };
            return Err(TrainError::Setup(format!(
                "{what} needs envs that report an expert's action (Info::expert_action); \
                 none did in a whole rollout"
            )));
        }
        let rollout_s = rollout_start.elapsed().as_secs_f64();
        let update_start = Instant::now();
        let next_values = input.run(&net, &run.hidden).values.get(0);
        let slot_refs: Vec<_> = run.slots.iter().collect();
        let next_value = scalar_values(&slot_refs, &next_values);
        let s = &rollout.storage;
        let (advantages, returns) = gae(
            &s.rewards,
            &s.values,
            &s.ended,
            &next_value,
            cfg.gamma,
            cfg.gae_lambda,
        );
        // the vector critic: each component's return, its own target (the advantage is the
        // scalarised one above: GAE is linear in the rewards and the values)
        let return_parts = match (&s.reward_parts, &s.value_parts) {
            (Some(r), Some(v)) => Some(
                gae(
                    r,
                    v,
                    &s.ended.unsqueeze(-1),
                    &next_values,
                    cfg.gamma,
                    cfg.gae_lambda,
                )
                .1,
            ),
            _ => None,
        };
        let (ppo, imitation) = match &cfg.imitation {
            Some(il) => {
                run.aggregated.push_back(
                    rollout
                        .storage
                        .aggregated_copy(&returns, return_parts.as_ref()),
                );
                while run.aggregated.len() > il.aggregate {
                    run.aggregated.pop_front();
                }
                let losses = imitation_update(
                    il,
                    cfg.aux_weight(),
                    cfg.max_grad_norm,
                    sizes.minibatch_envs,
                    &net,
                    &mut opt,
                    &run.aggregated,
                    &mut run.minibatch_rng,
                );
                (None, Some(losses))
            }
            None => (
                Some(ppo_update(
                    cfg,
                    sizes,
                    &net,
                    &mut opt,
                    &rollout,
                    (&advantages, &returns, return_parts.as_ref()),
                    &mut run.minibatch_rng,
                    schedule,
                )),
                None,
            ),
        };
        run.update += 1;
        let elapsed = start_time.elapsed().as_secs_f64().max(1e-9);
        let sps = (run.global_step - start_step) as f64 / elapsed;
        let row = metrics_row(
            cfg,
            net_cfg.task,
            run.update,
            run.global_step,
            sps,
            &UpdateLog {
                sizes,
                rollout: &rollout,
                returns: &returns,
                rollout_s,
                update_s: update_start.elapsed().as_secs_f64(),
                schedule,
                stage,
                ppo,
                imitation,
            },
        );
        let flow = hook(&UpdateReport {
            update: run.update,
            num_updates,
            global_step: run.global_step,
            metrics: &row,
        });
        log.append(row)?;
        stopped = flow == Flow::Stop;
        let done = run.global_step >= cfg.total_steps;
        if run.update % cfg.checkpoint_interval == 0 || done || stopped {
            last_checkpoint = Some(run.save_checkpoint(&ckpts, cfg, &net, &opt, source.state())?);
        }
        if stopped {
            break;
        }
    }
    let checkpoint = match last_checkpoint {
        Some(p) => p,
        // resumed at or past total_steps: the newest checkpoint is current
        None => ckpts
            .latest()?
            .map(|(_, p)| p)
            .ok_or_else(|| TrainError::Setup("no checkpoint was written".into()))?,
    };
    let plot = out.join("curves.png");
    training_curves(log.rows(), &plot)?;
    Ok(TrainSummary {
        updates: run.update,
        global_step: run.global_step,
        checkpoint,
        plot,
        stopped,
    })
}

/// Checks that the envs fit the config and the network (count, task).
fn check_envs<V: VectorEnv>(
    venv: &V,
    cfg: &PpoConfig,
    net_cfg: &NetConfig,
) -> Result<(), TrainError> {
    if venv.num_envs() != cfg.num_envs {
        return Err(TrainError::Setup(format!(
            "the vector env has {} envs, num_envs is {}",
            venv.num_envs(),
            cfg.num_envs
        )));
    }
    if venv.task() != net_cfg.task {
        return Err(TrainError::Setup(format!(
            "the envs run {}, the network is for {}",
            venv.task().name(),
            net_cfg.task.name()
        )));
    }
    Ok(())
}

/// A fresh run (from `init_from`'s parameters when set), or the one `ckpts` holds.
fn start_or_resume<V, S>(
    venv: &mut V,
    source: &mut S,
    plan: &Plan,
    (net, opt): (&mut ActorCritic, &mut Adam),
    ckpts: &CheckpointDir,
    opts: &TrainOptions,
) -> Result<Run<V::Episode>, TrainError>
where
    V: VectorEnv,
    V::Episode: DeserializeOwned,
    S: EpisodeSource<V::Episode>,
{
    match (opts.resume, ckpts.latest()?) {
        (false, Some(_)) => Err(TrainError::ExistingRun(opts.out_dir.clone())),
        (true, None) => Err(TrainError::Resume {
            dir: opts.out_dir.clone(),
            why: "no checkpoint".into(),
        }),
        (true, Some((_, path))) => {
            Run::resume(&path, venv, source, plan, (net, opt), opts.restart_episodes)
        }
        (false, None) => {
            if let Some(from) = &plan.cfg.init_from {
                if plan.cfg.reinit_critic {
                    net.load_parameters_but_critic(from)?;
                } else {
                    net.load_parameters(from)?;
                }
            }
            Run::start(venv, source, plan, net)
        }
    }
}
