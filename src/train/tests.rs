//! End-to-end trainer tests on the synthetic bandit: PPO learns the weight-dependent optimum
//! (and a weight-blind policy cannot), mirroring swaps the right actions, truncation is
//! bootstrapped, a resumed run equals an uninterrupted one bit for bit, a failed save leaves
//! the previous checkpoint intact, and configs are checked field by field.
//!
//! Test runs use a tiny network and a higher learning rate than the paper's so they learn
//! within seconds on one thread.

use super::ppo::gae;
use super::synthetic::{BanditEpisode, WeightBandit};
use super::*;
use crate::env::{Env, Obs, SyncVectorEnv};
use crate::policy::checkpoint_dir::CheckpointDir;
use crate::policy::{
    weight_input, ActorCritic, ConvLayer, CriticKind, EncoderKind, NetConfig, PolicyOutput, Preset,
    TrunkConfig, CLIP_NORMALISATION,
};
use crate::task::{TaskKind, Weights};
use crate::train::imitation::{BcConfig, CriticWarmup, ImitationConfig};
use std::path::Path;
use tch::{Device, Kind, Tensor};

/// A small network for 8×8 bandit frames.
fn tiny_net(encoder: EncoderKind) -> NetConfig {
    let mut c = NetConfig::preset(Preset::Custom, TaskKind::ObjectNav, encoder);
    c.image_size = 8;
    c.trunk = TrunkConfig::Cnn {
        layers: vec![ConvLayer {
            out_channels: 8,
            kernel: 3,
            stride: 2,
        }],
        normalisation: CLIP_NORMALISATION,
    };
    c.compressor_hidden = 16;
    c.compressor_out = 8;
    c.goal_embedding = 8;
    c.combiner_hidden = 16;
    c.combiner_out = 4;
    c.gru_hidden = 32;
    c
}

/// A quick PPO config: 16 envs × 8 steps per update, one thread.
fn quick(total_steps: u64, lr: f64) -> PpoConfig {
    PpoConfig {
        seed: 3,
        total_steps,
        num_envs: 16,
        rollout_lengths: vec![8],
        stage_boundaries: vec![],
        learning_rate: lr,
        threads: 1,
        checkpoint_interval: 1000,
        ..PpoConfig::default()
    }
}

/// Episodes whose goal depends on the env and the index.
fn episodes(env: usize, index: u64, _seed: u64) -> BanditEpisode {
    BanditEpisode {
        goal: (env + index as usize) % 16,
    }
}

/// How [`train_bandits`] treats an existing checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Resume {
    /// A fresh run.
    No,
    /// Resume, replaying the envs' current episodes.
    Replay,
    /// Resume, restarting the envs' current episodes.
    Restart,
}

/// Trains on bandits with horizon `horizon(i)` for env `i`; the hook stops after `stop_at`.
fn train_bandits(
    cfg: &PpoConfig,
    net: &NetConfig,
    dir: &Path,
    envs: Vec<WeightBandit>,
    resume: Resume,
    stop_at: Option<u64>,
) -> Result<TrainSummary, TrainError> {
    tch::set_num_threads(1);
    let mut venv = SyncVectorEnv::new(envs);
    let opts = TrainOptions {
        out_dir: dir.to_path_buf(),
        resume: resume != Resume::No,
        restart_episodes: resume == Resume::Restart,
    };
    let mut hook = |r: &UpdateReport| {
        if stop_at == Some(r.update) {
            Flow::Stop
        } else {
            Flow::Continue
        }
    };
    train(cfg, net, &mut venv, &mut episodes, &opts, &mut hook)
}

fn bandits(n: usize, horizon: usize) -> Vec<WeightBandit> {
    (0..n).map(|_| WeightBandit::new(8, horizon)).collect()
}

/// The network's output on a fresh bandit frame, plain or mirrored, for weights `w`.
fn on_frame(net: &ActorCritic, w: &Weights, mirror: bool) -> PolicyOutput {
    let mut b = WeightBandit::new(8, 1);
    let frame: Obs = b.reset(&BanditEpisode { goal: 3 }, 0).unwrap().0;
    let o = net.observe(&[&frame], &[mirror]).unwrap();
    let x = weight_input(net.config(), w);
    net.first_step(&o, &[&x], &[1.0])
}

/// The policy's probability of choosing, on a plain or mirrored frame, the action that
/// reaches the env as the optimum for `w`.
fn p_optimal(net: &ActorCritic, w: &Weights, mirror: bool) -> f64 {
    let best = WeightBandit::optimal(w);
    let wanted = if mirror { best.mirrored() } else { best };
    let p: Vec<f32> = Vec::from(&on_frame(net, w, mirror).logits.softmax(-1, Kind::Float));
    f64::from(p[wanted.index()])
}

/// [`p_optimal`] unmirrored, averaged over the five peaked weight vectors.
fn mean_p_optimal(net: &ActorCritic) -> f64 {
    (0..5)
        .map(|k| p_optimal(net, &peaked(k), false))
        .sum::<f64>()
        / 5.0
}

fn peaked(k: usize) -> Weights {
    let mut w = [0.05; 5];
    w[k] = 0.8;
    Weights::new(TaskKind::ObjectNav, &w).unwrap()
}

/// Asserts that two checkpoints hold bit-identical parameters.
fn assert_same_parameters(a: &Path, b: &Path) {
    let (x, y) = (
        ActorCritic::load(a, Device::Cpu).unwrap(),
        ActorCritic::load(b, Device::Cpu).unwrap(),
    );
    let (vx, vy) = (x.var_store().variables(), y.var_store().variables());
    assert_eq!(vx.len(), vy.len());
    for (name, t) in &vx {
        assert!(t.equal(&vy[name]), "{name} differs between {a:?} and {b:?}");
    }
}

/// The metrics rows of a run without the timing and memory columns.
fn metrics_without_sps(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join(metrics::JSONL_FILE)).unwrap();
    text.lines()
        .map(|l| {
            let mut row: metrics::Row = serde_json::from_str(l).unwrap();
            row.remove("charts/SPS");
            row.retain(|k, _| !k.starts_with("timing/") && !k.starts_with("memory/"));
            serde_json::to_string(&row).unwrap()
        })
        .collect()
}

#[test]
fn defaults_are_the_official_hyperparameters() {
    let c = PpoConfig::load(None, &[]).unwrap();
    assert_eq!(c, PpoConfig::default());
    assert_eq!(
        (c.learning_rate, c.gamma, c.gae_lambda, c.clip_coef),
        (3e-4, 0.99, 0.95, 0.1)
    );
    assert_eq!(
        (c.update_epochs, c.num_minibatches, c.vf_coef, c.ent_coef),
        (4, 1, 0.5, 0.01)
    );
    assert_eq!((c.max_grad_norm, c.num_envs), (0.5, 45));
    assert!(c.clip_vloss && c.norm_adv && c.mirror && c.fixed_weights.is_none());
    assert_eq!(c.sizes_at(0).num_steps, 32);
    assert_eq!(c.sizes_at(9_999_999).num_steps, 32);
    assert_eq!(c.sizes_at(10_000_000).num_steps, 64);
    assert_eq!(c.sizes_at(20_000_000).batch_size, 128 * 45);
    let small = PpoConfig {
        total_steps: 100,
        num_envs: 2,
        num_minibatches: 2,
        rollout_lengths: vec![10, 20],
        stage_boundaries: vec![40],
        ..PpoConfig::default()
    };
    // updates end at 20, 40 (the stage switches), 80, 120
    assert_eq!(small.num_updates(), 4);
    assert_eq!(small.sizes_at(40).minibatch_size, 20);
}

#[test]
fn config_files_and_overrides_are_checked_by_field() {
    let c = PpoConfig::from_toml(
        "num_envs = 8\nent_coef = 0.02\n",
        "run.toml",
        &["seed=7", "fixed_weights=[1, 1, 2, 0, 0]", "device=cpu"],
    )
    .unwrap();
    assert_eq!((c.num_envs, c.ent_coef, c.seed), (8, 0.02, 7));
    assert_eq!(c.fixed_weights, Some(vec![1.0, 1.0, 2.0, 0.0, 0.0]));
    let err = |toml: &str, overrides: &[&str]| {
        PpoConfig::from_toml(toml, "run.toml", overrides)
            .unwrap_err()
            .to_string()
    };
    let e = err("num_envz = 8\n", &[]);
    assert!(e.contains("run.toml") && e.contains("num_envz"), "{e}");
    let e = err("", &["gama=0.5"]);
    assert!(e.contains("gama"), "{e}");
    assert!(err("gamma = 1.5\n", &[]).starts_with("gamma = 1.5"));
    assert!(err("", &["num_minibatches=7"]).starts_with("num_minibatches = 7"));
    assert!(err("", &["stage_boundaries=[5]"]).starts_with("stage_boundaries = [5]"));
    assert!(err("", &["fixed_weights=[1, -1]"]).starts_with("fixed_weights"));
    assert!(err("", &["gamma"]).contains("'gamma'"));
    assert!(err("", &["device=tpu"]).starts_with("device = tpu"));
    let e = err("learning_rate = \"fast\"\n", &[]);
    assert!(e.contains("run.toml") && e.contains("invalid type"), "{e}");
}

#[test]
fn gae_matches_a_hand_computation() {
    // one env, three steps, the episode ends after step 1; γ = 0.5, λ = 0.5
    let r = Tensor::of_slice(&[1.0f32, 2.0, 3.0]).view([3, 1]);
    let v = Tensor::of_slice(&[0.5f32, 1.0, 1.5]).view([3, 1]);
    let ended = Tensor::of_slice(&[0.0f32, 1.0, 0.0]).view([3, 1]);
    let next = Tensor::of_slice(&[2.0f32]);
    let (adv, ret) = gae(&r, &v, &ended, &next, 0.5, 0.5);
    // t=2: δ = 3 + 0.5·2 − 1.5 = 2.5, A = 2.5
    // t=1: δ = 2 − 1 = 1 (the episode ended), A = 1
    // t=0: δ = 1 + 0.5·1 − 0.5 = 1, A = 1 + 0.25·1 = 1.25
    assert_eq!(Vec::<f32>::from(&adv), vec![1.25, 1.0, 2.5]);
    assert_eq!(Vec::<f32>::from(&ret), vec![1.75, 2.0, 4.0]);
}

#[test]
fn ppo_learns_the_weight_dependent_optimum_and_a_blind_policy_cannot() {
    let dir = tempfile::tempdir().unwrap();
    // libtorch's float rounding differs between CPUs (BLAS kernels), and so does a short run's
    // outcome: with 20 480 steps an Intel Xeon VM had not yet learned one of the three weight
    // vectors that an AMD EPYC VM had learned; with twice the budget the Xeon learns all three
    let cfg = PpoConfig {
        mirror: false,
        ..quick(40_960, 1e-2)
    };
    let mut optimal = Vec::new();
    let mut success = Vec::new();
    for encoder in [EncoderKind::Codebook, EncoderKind::None] {
        let out = dir.path().join(encoder.name());
        let summary = train_bandits(
            &cfg,
            &tiny_net(encoder),
            &out,
            bandits(16, 2),
            Resume::No,
            None,
        )
        .unwrap();
        let net = ActorCritic::load(&summary.checkpoint, Device::Cpu).unwrap();
        optimal.push([0, 2, 4].map(|k| p_optimal(&net, &peaked(k), false)));
        success.push(late_success(&out));
    }
    // the optimum for three very different weight vectors, and the Dirichlet-weighted tasks
    assert!(
        optimal[0].iter().all(|&p| p > 0.9),
        "codebook: {:?}",
        optimal[0]
    );
    assert!(success[0] > 0.75, "codebook success {}", success[0]);
    // weight-blind: one answer for all weights, right only when the weights agree with it
    assert!(
        optimal[1].iter().filter(|&&p| p > 0.9).count() <= 1,
        "none: {:?}",
        optimal[1]
    );
    assert!(success[1] < 0.4, "none success {}", success[1]);
}

/// Mean `charts/success` over the last 20 updates of a run.
fn late_success(dir: &Path) -> f64 {
    let text = std::fs::read_to_string(dir.join(metrics::JSONL_FILE)).unwrap();
    let rows: Vec<metrics::Row> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let late = &rows[rows.len() - 20..];
    late.iter().map(|r| r["charts/success"]).sum::<f64>() / late.len() as f64
}

#[test]
fn mirrored_episodes_get_the_swapped_rotation() {
    // always RotateLeft is best; on mirrored (flipped) frames the policy must say RotateRight
    let dir = tempfile::tempdir().unwrap();
    let cfg = PpoConfig {
        fixed_weights: Some(vec![0.05, 0.8, 0.05, 0.05, 0.05]),
        ..quick(6_144, 3e-3)
    };
    let net_cfg = tiny_net(EncoderKind::Codebook);
    let summary =
        train_bandits(&cfg, &net_cfg, dir.path(), bandits(16, 2), Resume::No, None).unwrap();
    let net = ActorCritic::load(&summary.checkpoint, Device::Cpu).unwrap();
    let w = peaked(1);
    let (plain, mirrored) = (p_optimal(&net, &w, false), p_optimal(&net, &w, true));
    assert!(
        plain > 0.9 && mirrored > 0.9,
        "plain {plain}, mirrored {mirrored}"
    );
}

/// 16 one-step bandits whose episodes terminate, or are truncated when `truncate`.
fn envs_of(truncate: bool) -> Vec<WeightBandit> {
    (0..16)
        .map(|_| {
            let b = WeightBandit::new(8, 1);
            if truncate {
                b.truncating()
            } else {
                b
            }
        })
        .collect()
}

#[test]
fn truncated_episodes_are_bootstrapped_and_terminated_ones_are_not() {
    // one-step episodes paying 0.8 for MoveAhead: V = 0.8 if they terminate, and
    // V = 0.8 / (1 − γ) = 1.6 with γ = 0.5 if they are cut by a time limit
    let dir = tempfile::tempdir().unwrap();
    let cfg = PpoConfig {
        gamma: 0.5,
        mirror: false,
        fixed_weights: Some(vec![0.8, 0.05, 0.05, 0.05, 0.05]),
        ..quick(6_144, 3e-3)
    };
    let net_cfg = tiny_net(EncoderKind::None);
    let mut values = Vec::new();
    let vector = NetConfig {
        critic: CriticKind::Vector,
        ..net_cfg.clone()
    };
    for truncate in [false, true] {
        let out = dir.path().join(if truncate { "cut" } else { "end" });
        let summary =
            train_bandits(&cfg, &net_cfg, &out, envs_of(truncate), Resume::No, None).unwrap();
        let net = ActorCritic::load(&summary.checkpoint, Device::Cpu).unwrap();
        values.push(
            on_frame(&net, &peaked(0), false)
                .values
                .double_value(&[0, 0, 0]),
        );
        // the vector critic on the same episodes: one unit of objective 0 a step, so its own
        // return is 1 (terminated) or 1 / (1 − γ) = 2 (cut), every other component's 0 (the
        // bandit pays no success reward); the policy learns the optimum from the scalarised
        // advantage
        let out = dir
            .path()
            .join(if truncate { "cut-vector" } else { "end-vector" });
        let summary =
            train_bandits(&cfg, &vector, &out, envs_of(truncate), Resume::No, None).unwrap();
        let net = ActorCritic::load(&summary.checkpoint, Device::Cpu).unwrap();
        let parts: Vec<f64> = Vec::<f32>::from(&on_frame(&net, &peaked(0), false).values)
            .into_iter()
            .map(f64::from)
            .collect();
        let own = if truncate { 2.0 } else { 1.0 };
        assert_eq!(parts.len(), 6);
        assert!((parts[0] - own).abs() < 0.1, "vector critic {parts:?}");
        assert!(parts[1..].iter().all(|v| v.abs() < 0.05), "{parts:?}");
        let p = p_optimal(&net, &peaked(0), false);
        assert!(p > 0.9, "vector critic: P(optimal) {p}");
    }
    assert!(
        (values[0] - 0.8).abs() < 0.05,
        "terminated: V = {}",
        values[0]
    );
    assert!(
        (values[1] - 1.6).abs() < 0.1,
        "truncated: V = {}",
        values[1]
    );
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    // horizons 2, 3, 4 so envs are mid-episode, at different points, at update boundaries;
    // two minibatches so the shuffling stream is exercised too
    let envs = || {
        (0..4)
            .map(|i| WeightBandit::new(8, 2 + i % 3))
            .collect::<Vec<_>>()
    };
    let cfg = PpoConfig {
        num_envs: 4,
        num_minibatches: 2,
        rollout_lengths: vec![5, 7],
        stage_boundaries: vec![40],
        checkpoint_interval: 2,
        ..quick(120, 3e-3)
    };
    let net_cfg = tiny_net(EncoderKind::Codebook);
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let whole = train_bandits(&cfg, &net_cfg, &a, envs(), Resume::No, None).unwrap();
    assert_eq!((whole.updates, whole.global_step), (5, 124));
    // b stops after update 3; its update-3 checkpoint is then lost, as if killed before it
    let part = train_bandits(&cfg, &net_cfg, &b, envs(), Resume::No, Some(3)).unwrap();
    assert!(part.stopped);
    std::fs::remove_dir_all(&part.checkpoint).unwrap();
    let ckpts = CheckpointDir::of_run(&b);
    assert_eq!(ckpts.latest().unwrap().unwrap().0, 2);
    // a fresh run refuses the directory; resume continues from update 2
    let e = train_bandits(&cfg, &net_cfg, &b, envs(), Resume::No, None).unwrap_err();
    assert!(matches!(e, TrainError::ExistingRun(_)), "{e}");
    let rest = train_bandits(&cfg, &net_cfg, &b, envs(), Resume::Replay, None).unwrap();
    assert_eq!((rest.updates, rest.global_step), (5, 124));
    assert_same_parameters(&whole.checkpoint, &rest.checkpoint);
    assert_eq!(metrics_without_sps(&a), metrics_without_sps(&b));
    let state = |p: &Path| std::fs::read_to_string(p.join("trainer.json")).unwrap();
    assert_eq!(state(&whole.checkpoint), state(&rest.checkpoint));
}

#[test]
fn a_checkpoint_the_replay_cannot_reproduce_resumes_with_restarted_episodes() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = PpoConfig {
        num_envs: 4,
        checkpoint_interval: 2,
        ..quick(160, 3e-3)
    };
    let net_cfg = tiny_net(EncoderKind::Codebook);
    let envs = || bandits(4, 3);
    let part = train_bandits(&cfg, &net_cfg, dir.path(), envs(), Resume::No, Some(2)).unwrap();
    // as if the simulator had changed: no recorded frame matches what the envs now produce
    let state_file = part.checkpoint.join("trainer.json");
    let mut state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&state_file).unwrap()).unwrap();
    let envs_state = state["envs"].as_array_mut().unwrap();
    assert_eq!(envs_state.len(), 4);
    for e in envs_state.iter_mut() {
        e["obs_fnv1a"] = "0000000000000000".into();
    }
    std::fs::write(&state_file, serde_json::to_string(&state).unwrap()).unwrap();
    let e = train_bandits(&cfg, &net_cfg, dir.path(), envs(), Resume::Replay, None).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("replays to another frame") && msg.contains("--restart-episodes"),
        "{msg}"
    );
    let done = train_bandits(&cfg, &net_cfg, dir.path(), envs(), Resume::Restart, None).unwrap();
    assert_eq!((done.updates, done.global_step), (5, 160));
    // the restarted run continued from the checkpoint's parameters, not from scratch
    let fresh = tempfile::tempdir().unwrap();
    let scratch = train_bandits(&cfg, &net_cfg, fresh.path(), envs(), Resume::No, None).unwrap();
    let load = |p: &Path| ActorCritic::load(p, Device::Cpu).unwrap();
    let (a, b) = (load(&done.checkpoint), load(&scratch.checkpoint));
    let (va, vb) = (a.var_store().variables(), b.var_store().variables());
    assert!(va.iter().any(|(n, t)| !t.equal(&vb[n])));
}

#[test]
fn resuming_checks_both_configs_by_field() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = quick(256, 3e-3);
    let net_cfg = tiny_net(EncoderKind::Codebook);
    train_bandits(&cfg, &net_cfg, dir.path(), bandits(16, 2), Resume::No, None).unwrap();
    let other_net = tiny_net(EncoderKind::Lookup);
    let e = train_bandits(
        &cfg,
        &other_net,
        dir.path(),
        bandits(16, 2),
        Resume::Replay,
        None,
    )
    .unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("encoder: checkpoint \"codebook\", network \"lookup\""),
        "{e}"
    );
    let other = PpoConfig {
        gamma: 0.9,
        ..cfg.clone()
    };
    let e = train_bandits(
        &other,
        &net_cfg,
        dir.path(),
        bandits(16, 2),
        Resume::Replay,
        None,
    )
    .unwrap_err();
    let e = e.to_string();
    assert!(e.contains("gamma: checkpoint 0.99, config 0.9"), "{e}");
    // a run in one action mode never resumes in the other, nor under the other physics
    let kinematic = PpoConfig {
        action_mode: Some(crate::task::action::Mode::Kinematic),
        ..cfg.clone()
    };
    let fast = PpoConfig {
        physics: Some(crate::mjcf::Physics::Fast),
        ..cfg.clone()
    };
    // nor with another prompt mixture
    let mixed = PpoConfig {
        prompts: Some(PromptMix {
            dirichlet: 0.5,
            uniform: 0.5,
            ..PromptMix::default()
        }),
        ..cfg.clone()
    };
    for (other, field) in [
        (&kinematic, "action_mode"),
        (&fast, "physics"),
        (&mixed, "prompts"),
    ] {
        let e = train_bandits(
            other,
            &net_cfg,
            dir.path(),
            bandits(16, 2),
            Resume::Replay,
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(field), "{e}");
    }
    // nor with the other critic
    let vector = NetConfig {
        critic: CriticKind::Vector,
        ..net_cfg.clone()
    };
    let e = train_bandits(
        &cfg,
        &vector,
        dir.path(),
        bandits(16, 2),
        Resume::Replay,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("critic"), "{e}");
    // envs that do not reproduce the recorded frames are caught
    let wide = (0..16).map(|_| WeightBandit::new(16, 2)).collect();
    let e = train_bandits(&cfg, &net_cfg, dir.path(), wide, Resume::Replay, None).unwrap_err();
    assert!(e.to_string().contains("replays to another frame"), "{e}");
    // more steps is fine
    let longer = PpoConfig {
        total_steps: 512,
        ..cfg
    };
    let s = train_bandits(
        &longer,
        &net_cfg,
        dir.path(),
        bandits(16, 2),
        Resume::Replay,
        None,
    )
    .unwrap();
    assert_eq!(s.updates, 4);
}

/// The largest absolute difference between two checkpoints' parameters.
fn max_parameter_difference(a: &Path, b: &Path) -> f64 {
    let load = |p: &Path| ActorCritic::load(p, Device::Cpu).unwrap();
    let (x, y) = (load(a), load(b));
    let (vx, vy) = (x.var_store().variables(), y.var_store().variables());
    assert_eq!(vx.len(), vy.len());
    vx.iter()
        .map(|(name, t)| (t - &vy[name]).abs().max().double_value(&[]))
        .fold(0.0, f64::max)
}

#[test]
fn fine_tuning_starts_from_the_source_parameters_and_checks_the_network() {
    let dir = tempfile::tempdir().unwrap();
    let net_cfg = tiny_net(EncoderKind::None);
    let fixed = |w: &Weights| Some(w.as_slice().to_vec());
    let source_cfg = PpoConfig {
        fixed_weights: fixed(&peaked(0)),
        ..quick(256, 3e-3)
    };
    let src = dir.path().join("source");
    let source = train_bandits(
        &source_cfg,
        &net_cfg,
        &src,
        bandits(16, 2),
        Resume::No,
        None,
    )
    .unwrap()
    .checkpoint;
    // one update at a vanishing learning rate: the fine-tuned run holds the source's
    // parameters (to 1e-9), where a fresh run with the same seed does not
    let tuned_cfg = |init: Option<&Path>| PpoConfig {
        fixed_weights: fixed(&peaked(3)),
        init_from: init.map(Path::to_path_buf),
        seed: 11,
        ..quick(128, 1e-12)
    };
    let run = |name: &str, cfg: &PpoConfig, net: &NetConfig| {
        train_bandits(
            cfg,
            net,
            &dir.path().join(name),
            bandits(16, 2),
            Resume::No,
            None,
        )
    };
    let tuned = run("tuned", &tuned_cfg(Some(&source)), &net_cfg).unwrap();
    assert!(max_parameter_difference(&source, &tuned.checkpoint) < 1e-9);
    let fresh = run("fresh", &tuned_cfg(None), &net_cfg).unwrap();
    assert!(max_parameter_difference(&source, &fresh.checkpoint) > 1e-3);
    // the source is recorded in the run's config
    let toml_text = std::fs::read_to_string(dir.path().join("tuned/config.toml")).unwrap();
    let recorded: PpoConfig = toml::from_str(&toml_text).unwrap();
    assert_eq!(recorded.init_from.as_deref(), Some(source.as_path()));
    // a source with another network is refused, naming the field
    let other = NetConfig {
        gru_hidden: 16,
        ..net_cfg.clone()
    };
    let e = run("other", &tuned_cfg(Some(&source)), &other).unwrap_err();
    assert!(e.to_string().contains("gru_hidden"), "{e}");
    // a fine-tune with the other critic is refused, naming it, unless it starts its critic
    // afresh: then every other parameter is the source's and the critic is not
    let vector = NetConfig {
        critic: CriticKind::Vector,
        ..net_cfg.clone()
    };
    let e = run("vector", &tuned_cfg(Some(&source)), &vector).unwrap_err();
    assert!(e.to_string().contains("critic"), "{e}");
    let fresh_critic = PpoConfig {
        reinit_critic: true,
        ..tuned_cfg(Some(&source))
    };
    let tuned = run("vector", &fresh_critic, &vector).unwrap();
    let (a, b) = (
        ActorCritic::load(&source, Device::Cpu).unwrap(),
        ActorCritic::load(&tuned.checkpoint, Device::Cpu).unwrap(),
    );
    let (va, vb) = (a.var_store().variables(), b.var_store().variables());
    for (name, t) in &vb {
        if name.starts_with("critic.") {
            assert_ne!(t.size(), va[name].size(), "{name}");
        } else {
            let d = (t - &va[name]).abs().max().double_value(&[]);
            assert!(d < 1e-9, "{name} moved by {d}");
        }
    }
    // and starting a critic afresh needs a source
    let e = PpoConfig {
        reinit_critic: true,
        ..tuned_cfg(None)
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("reinit_critic"), "{e}");
}

#[test]
fn a_failed_save_leaves_the_previous_checkpoint_intact() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = PpoConfig {
        checkpoint_interval: 2,
        ..quick(256, 3e-3)
    };
    let net_cfg = tiny_net(EncoderKind::Codebook);
    let first =
        train_bandits(&cfg, &net_cfg, dir.path(), bandits(16, 2), Resume::No, None).unwrap();
    let ckpts = CheckpointDir::of_run(dir.path());
    let before: Vec<(String, Vec<u8>)> = ["model.ot", "trainer.json", "trainer.ot", "network.json"]
        .iter()
        .map(|f| {
            (
                f.to_string(),
                std::fs::read(first.checkpoint.join(f)).unwrap(),
            )
        })
        .collect();
    // block the rename of the update-4 checkpoint: its files are written, then the save fails
    let blocker = ckpts.root().join("update-0000000004");
    std::fs::write(&blocker, b"in the way").unwrap();
    let longer = PpoConfig {
        total_steps: 512,
        ..cfg
    };
    let e = train_bandits(
        &longer,
        &net_cfg,
        dir.path(),
        bandits(16, 2),
        Resume::Replay,
        None,
    )
    .unwrap_err();
    assert!(e.to_string().contains("already exists"), "{e}");
    assert!(ckpts
        .root()
        .join(".update-0000000004.tmp/trainer.ot")
        .exists());
    let (update, latest) = ckpts.latest().unwrap().unwrap();
    assert_eq!((update, &latest), (2, &first.checkpoint));
    for (f, bytes) in &before {
        assert_eq!(
            &std::fs::read(latest.join(f)).unwrap(),
            bytes,
            "{f} changed"
        );
    }
    // once the way is clear, the run resumes from the intact checkpoint
    std::fs::remove_file(&blocker).unwrap();
    let s = train_bandits(
        &longer,
        &net_cfg,
        dir.path(),
        bandits(16, 2),
        Resume::Replay,
        None,
    )
    .unwrap();
    assert_eq!(s.updates, 4);
    assert!(!ckpts.root().join(".update-0000000004.tmp").exists());
    assert!(dir.path().join("curves.png").exists());
}

#[cfg(feature = "mujoco")]
#[test]
fn a_frozen_pretrained_trunk_is_not_changed_by_ppo_updates() {
    tch::set_num_threads(1);
    let dir = tempfile::tempdir().unwrap();
    let enc_cfg = crate::pretrain::PretrainConfig {
        layers: crate::pretrain::parse_layers("8k3s2").unwrap(),
        ..crate::pretrain::PretrainConfig::default()
    };
    let encoder = crate::pretrain::EncoderNet::new(&enc_cfg, 2, 3);
    let path = dir.path().join("trunk.pt");
    encoder.trace_trunk(8).unwrap().save(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut net_cfg = tiny_net(EncoderKind::Codebook);
    net_cfg.trunk = TrunkConfig::Pretrained {
        path: path.clone(),
        channels: 8,
        grid: 4,
        normalisation: CLIP_NORMALISATION,
        file_fnv1a: None,
        detector: None,
    };
    let frame: Obs = WeightBandit::new(8, 1)
        .reset(&BanditEpisode { goal: 3 }, 0)
        .unwrap()
        .0;
    let image = crate::policy::trunk::prepare_images(&[&frame], &[false], 8, Device::Cpu).unwrap();
    let expected = tch::no_grad(|| encoder.features(&image));
    let out = dir.path().join("run");
    let summary = train_bandits(
        &quick(512, 1e-2),
        &net_cfg,
        &out,
        bandits(16, 2),
        Resume::No,
        None,
    )
    .unwrap();
    assert_eq!(summary.updates, 4);
    let trained = ActorCritic::load(&summary.checkpoint, Device::Cpu).unwrap();
    let names: Vec<String> = trained.var_store().variables().into_keys().collect();
    assert!(
        names.iter().all(|n| !n.starts_with("trunk")),
        "no trunk parameter reaches the optimiser: {names:?}"
    );
    let after = trained.observe(&[&frame], &[false]).unwrap().visual;
    let diff = (&after - &expected).abs().max().double_value(&[]);
    assert!(diff < 1e-6, "the trunk's features moved by {diff}");
    assert_eq!(std::fs::read(&path).unwrap(), bytes, "trunk file untouched");
}

/// Bandits that report the optimal action as the expert's and a weight-decided goal sight.
fn labelled_bandits(n: usize, horizon: usize) -> Vec<WeightBandit> {
    (0..n)
        .map(|_| WeightBandit::new(8, horizon).with_labels())
        .collect()
}

/// A quick imitation config: β = 1 for `forced` steps, then annealed to 0 over `anneal`.
fn quick_imitation(total_steps: u64, forced: u64, anneal: u64) -> PpoConfig {
    PpoConfig {
        imitation: Some(ImitationConfig {
            teacher_forcing_steps: forced,
            anneal_steps: anneal,
            ..ImitationConfig::default()
        }),
        ..quick(total_steps, 1e-2)
    }
}

/// Trains a fresh run of `cfg` into `out` on 16 labelled bandits of horizon 2 and loads its
/// final checkpoint.
fn train_labelled(cfg: &PpoConfig, net_cfg: &NetConfig, out: &Path) -> ActorCritic {
    let s = train_bandits(cfg, net_cfg, out, labelled_bandits(16, 2), Resume::No, None).unwrap();
    ActorCritic::load(&s.checkpoint, Device::Cpu).unwrap()
}

/// Every metrics row of a run.
fn rows(dir: &Path) -> Vec<metrics::Row> {
    metrics::read_rows(dir).unwrap()
}

#[test]
fn imitation_learns_the_experts_weight_dependent_choice_and_the_goal_heads() {
    let dir = tempfile::tempdir().unwrap();
    let mut net_cfg = tiny_net(EncoderKind::Codebook);
    net_cfg.aux_heads = true;
    let cfg = PpoConfig {
        mirror: false,
        ..quick_imitation(5_120, 1_024, 2_048)
    };
    let out = dir.path().join("il");
    let net = train_labelled(&cfg, &net_cfg, &out);
    let p = [0, 2, 4].map(|k| p_optimal(&net, &peaked(k), false));
    assert!(p.iter().all(|&x| x > 0.9), "imitation: {p:?}");
    let r = rows(&out);
    // teacher forcing: every labelled step is the expert's at first, none at the end
    let (first, last) = (&r[0], &r[r.len() - 1]);
    assert_eq!(first["imitation/teacher_forcing"], 1.0);
    assert_eq!(first["imitation/expert_share"], 1.0);
    assert_eq!(first["charts/success"], 1.0, "the expert is optimal");
    assert_eq!(last["imitation/teacher_forcing"], 0.0);
    assert_eq!(last["imitation/expert_share"], 0.0);
    // so the late successes are the student's own
    assert!(last["charts/success"] > 0.7, "{last:?}");
    assert!(last["imitation/accuracy"] > 0.85, "{last:?}");
    // the goal-perception heads learned the weight-decided labels
    assert!(last["aux/ap_goal_in_view"] > 0.9, "{last:?}");
    assert!(last["aux/ap_end_succeeds"] > 0.9, "{last:?}");
}

#[test]
fn imitation_needs_an_expert_and_resumes_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let net_cfg = tiny_net(EncoderKind::Codebook);
    let mut cfg = PpoConfig {
        num_envs: 4,
        checkpoint_interval: 2,
        ..quick_imitation(160, 40, 80)
    };
    // three rollouts aggregated: the checkpoint must carry the kept ones
    if let Some(il) = &mut cfg.imitation {
        il.aggregate = 3;
    }
    // no labels: a clear error, not a silent run
    let e = train_bandits(
        &cfg,
        &net_cfg,
        &dir.path().join("x"),
        bandits(4, 3),
        Resume::No,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("expert"), "{e}");
    // horizons 2, 3, 4: envs mid-episode at the update boundaries; the teacher's coins and the
    // expert's labels must come back on resume
    let envs = || {
        (0..4)
            .map(|i| WeightBandit::new(8, 2 + i % 3).with_labels())
            .collect::<Vec<_>>()
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let whole = train_bandits(&cfg, &net_cfg, &a, envs(), Resume::No, None).unwrap();
    let part = train_bandits(&cfg, &net_cfg, &b, envs(), Resume::No, Some(3)).unwrap();
    std::fs::remove_dir_all(&part.checkpoint).unwrap();
    let rest = train_bandits(&cfg, &net_cfg, &b, envs(), Resume::Replay, None).unwrap();
    assert_eq!(rest.global_step, whole.global_step);
    assert_same_parameters(&whole.checkpoint, &rest.checkpoint);
    assert_eq!(metrics_without_sps(&a), metrics_without_sps(&b));
}

#[test]
fn a_run_resumed_with_another_phase_expert_or_head_weight_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let net_cfg = tiny_net(EncoderKind::Codebook);
    let cfg = PpoConfig {
        num_envs: 4,
        ..quick_imitation(64, 16, 16)
    };
    train_bandits(
        &cfg,
        &net_cfg,
        dir.path(),
        labelled_bandits(4, 2),
        Resume::No,
        None,
    )
    .unwrap();
    let more = |c: PpoConfig| PpoConfig {
        total_steps: 128,
        ..c
    };
    let refused = |c: PpoConfig, field: &str| {
        let e = train_bandits(
            &more(c),
            &net_cfg,
            dir.path(),
            labelled_bandits(4, 2),
            Resume::Replay,
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("config differs") && e.contains(field),
            "{field}: {e}"
        );
    };
    // the PPO phase on an imitation checkpoint
    refused(
        PpoConfig {
            imitation: None,
            ..cfg.clone()
        },
        "imitation",
    );
    let mut other_expert = cfg.clone();
    if let Some(il) = &mut other_expert.imitation {
        il.expert.sight_m = 1.0;
    }
    refused(other_expert, "sight_m");
    refused(
        PpoConfig {
            aux_coef: Some(0.5),
            ..cfg.clone()
        },
        "aux_coef",
    );
    refused(
        PpoConfig {
            end_label_radius_m: Some(0.8),
            ..cfg.clone()
        },
        "end_label_radius_m",
    );
    // and the same config resumes
    let s = train_bandits(
        &more(cfg),
        &net_cfg,
        dir.path(),
        labelled_bandits(4, 2),
        Resume::Replay,
        None,
    )
    .unwrap();
    assert_eq!(s.global_step, 128);
}

#[test]
fn the_critic_warms_up_alone_before_the_actor_learns() {
    let dir = tempfile::tempdir().unwrap();
    let net_cfg = tiny_net(EncoderKind::Codebook);
    // a starting point: a short imitation run
    let il = train_bandits(
        &PpoConfig {
            num_envs: 4,
            ..quick_imitation(64, 64, 0)
        },
        &net_cfg,
        &dir.path().join("il"),
        labelled_bandits(4, 2),
        Resume::No,
        None,
    )
    .unwrap();
    let warm = PpoConfig {
        num_envs: 4,
        init_from: Some(il.checkpoint.clone()),
        critic_warmup: Some(CriticWarmup {
            critic_only_steps: 64,
            ramp_steps: 64,
        }),
        checkpoint_interval: 1,
        ..quick(64, 1e-2)
    };
    let out = dir.path().join("ppo");
    let s = train_bandits(&warm, &net_cfg, &out, bandits(4, 2), Resume::No, None).unwrap();
    let (a, b) = (
        ActorCritic::load(&il.checkpoint, Device::Cpu).unwrap(),
        ActorCritic::load(&s.checkpoint, Device::Cpu).unwrap(),
    );
    let (va, vb) = (a.var_store().variables(), b.var_store().variables());
    for (name, t) in &va {
        let same = t.equal(&vb[name]);
        if name.starts_with("critic.") {
            assert!(!same, "{name} should have learned");
        } else {
            assert!(same, "{name} moved during the critic-only steps");
        }
    }
    let r = rows(&out);
    assert!(r.iter().all(|x| x["charts/actor_lr_scale"] == 0.0));
    // after the critic-only steps the actor's rate rises: 1/64 of the way after one update
    let ramp = PpoConfig {
        total_steps: 128,
        ..warm
    };
    train_bandits(&ramp, &net_cfg, &out, bandits(4, 2), Resume::Replay, None).unwrap();
    let r = rows(&out);
    let scales: Vec<f64> = r.iter().map(|x| x["charts/actor_lr_scale"]).collect();
    assert_eq!(scales[2], 1.0 / 64.0);
    assert!(scales.windows(2).all(|w| w[0] <= w[1]), "{scales:?}");
}

#[test]
fn a_stop_head_decides_end_in_the_rollouts_and_ppo_stays_finite() {
    let dir = tempfile::tempdir().unwrap();
    // End (action 3) is the optimum when objective 3 has the largest weight
    let cfg = PpoConfig {
        fixed_weights: Some(peaked(3).as_slice().to_vec()),
        ..quick(2_048, 3e-3)
    };
    let with_head = |p: Option<f32>, two_ways: bool| {
        let mut n = tiny_net(EncoderKind::None);
        n.aux_heads = true;
        if two_ways {
            n.end_override = p;
        } else {
            n.end_head = p;
        }
        n
    };
    let run = |name: &str, p: Option<f32>, two_ways: bool| {
        let out = dir.path().join(name);
        let net = with_head(p, two_ways);
        train_bandits(&cfg, &net, &out, bandits(16, 2), Resume::No, None).unwrap();
        rows(&out)
    };
    // without the rule PPO learns to play End
    let free = run("free", None, false);
    assert!(free[free.len() - 1]["charts/success"] > 0.7);
    // an override that never fires leaves the actor's own End: PPO learns it as before
    let actor_ends = run("override-closed", Some(0.999_999), true);
    assert!(actor_ends[actor_ends.len() - 1]["charts/success"] > 0.7);
    // a head that never reaches 0.999999 rules End out: never a success
    let closed = run("closed", Some(0.999_999), false);
    // a head always above 1e-6 plays End at every step, with or without the actor's own End:
    // always a success
    let open = run("open", Some(1e-6), false);
    let override_open = run("override-open", Some(1e-6), true);
    for r in &closed {
        assert_eq!(r["charts/success"], 0.0, "{r:?}");
        assert!(r["losses/entropy"].is_finite() && r["losses/policy_loss"].is_finite());
    }
    for r in open.iter().chain(&override_open) {
        assert_eq!(r["charts/success"], 1.0, "{r:?}");
        // only End is allowed: nothing for the policy gradient, and no entropy
        assert!(r["losses/entropy"].abs() < 1e-6, "{r:?}");
    }
}

#[test]
fn the_stop_head_is_checked_on_resume_free_in_a_fine_tune_and_refused_in_imitation() {
    let dir = tempfile::tempdir().unwrap();
    let mut plain = tiny_net(EncoderKind::Codebook);
    plain.aux_heads = true;
    let headed = NetConfig {
        end_head: Some(0.5),
        ..plain.clone()
    };
    let cfg = quick(128, 3e-3);
    let src = dir.path().join("src");
    let source = train_bandits(&cfg, &plain, &src, bandits(16, 2), Resume::No, None).unwrap();
    // a fine-tune may add the stop head to a network trained without it
    let tuned = PpoConfig {
        init_from: Some(source.checkpoint.clone()),
        ..cfg.clone()
    };
    let out = dir.path().join("tuned");
    train_bandits(&tuned, &headed, &out, bandits(16, 2), Resume::No, None).unwrap();
    let saved = ActorCritic::load(
        &CheckpointDir::of_run(&out).latest().unwrap().unwrap().1,
        Device::Cpu,
    )
    .unwrap();
    assert_eq!(saved.config().end_head, Some(0.5));
    // but resuming it without (or with another threshold) is refused, naming the field
    let more = PpoConfig {
        total_steps: 256,
        ..tuned
    };
    for other in [
        plain.clone(),
        NetConfig {
            end_head: Some(0.7),
            ..plain.clone()
        },
        // the same threshold with the actor's own End kept is another rule
        NetConfig {
            end_override: Some(0.5),
            ..plain.clone()
        },
    ] {
        let e = train_bandits(&more, &other, &out, bandits(16, 2), Resume::Replay, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("end_head"), "{e}");
    }
    train_bandits(&more, &headed, &out, bandits(16, 2), Resume::Replay, None).unwrap();
    // imitation learns End from the expert: a stop head there is refused
    let e = train_bandits(
        &PpoConfig {
            num_envs: 16,
            ..quick_imitation(128, 64, 0)
        },
        &headed,
        &dir.path().join("il"),
        labelled_bandits(16, 2),
        Resume::No,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("end_head"), "{e}");
}

#[test]
fn ppo_with_the_experts_labels_learns_faster_logs_them_and_needs_an_expert() {
    let dir = tempfile::tempdir().unwrap();
    let net_cfg = tiny_net(EncoderKind::Codebook);
    let plain = PpoConfig {
        mirror: false,
        ..quick(2048, 1e-2)
    };
    let with_bc = PpoConfig {
        bc: Some(BcConfig {
            coef: 1.0,
            ..BcConfig::default()
        }),
        ..plain.clone()
    };
    let run = |cfg: &PpoConfig, name: &str| {
        let out = dir.path().join(name);
        let net = train_labelled(cfg, &net_cfg, &out);
        (mean_p_optimal(&net), rows(&out))
    };
    let (p_plain, rows_plain) = run(&plain, "plain");
    let (p_bc, rows_bc) = run(&with_bc, "bc");
    // the labels are the optimal actions: on the same budget and seed, the cross-entropy
    // pulls the policy toward them well beyond what PPO's reward alone has done
    assert!(
        p_bc > p_plain + 0.2,
        "with labels {p_bc}, without {p_plain}"
    );
    let last = &rows_bc[rows_bc.len() - 1];
    assert!(
        last["losses/imitation"] < rows_bc[0]["losses/imitation"],
        "{last:?}"
    );
    assert!(last["imitation/accuracy"] > 0.0, "{last:?}");
    assert!(!rows_plain[0].contains_key("losses/imitation"));
    // envs without an expert: refused, naming the table
    let e = train_bandits(
        &with_bc,
        &net_cfg,
        &dir.path().join("x"),
        bandits(16, 2),
        Resume::No,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("bc needs") && e.contains("expert"), "{e}");
}

#[test]
fn the_experts_labels_stay_finite_where_a_stop_head_rules_out_their_end() {
    let dir = tempfile::tempdir().unwrap();
    // the expert's action is End (action 3) when objective 3 weighs most, and a head that
    // never reaches 0.999999 rules End out of every rollout step
    let cfg = PpoConfig {
        fixed_weights: Some(peaked(3).as_slice().to_vec()),
        bc: Some(BcConfig {
            coef: 1.0,
            ..BcConfig::default()
        }),
        ..quick(512, 1e-2)
    };
    let mut net = tiny_net(EncoderKind::None);
    net.aux_heads = true;
    net.end_head = Some(0.999_999);
    let out = dir.path().join("bc-closed");
    train_bandits(&cfg, &net, &out, labelled_bandits(16, 2), Resume::No, None).unwrap();
    let r = rows(&out);
    for x in &r {
        assert_eq!(x["charts/success"], 0.0, "{x:?}");
        // the cross-entropy is the actor's own, unmasked: a masked End would cost about 1e9
        assert!(x["losses/imitation"] < 10.0, "{x:?}");
        assert!(x["losses/policy_loss"].is_finite(), "{x:?}");
    }
    // and the labels still teach the actor End
    assert!(r[r.len() - 1]["losses/imitation"] < r[0]["losses/imitation"]);
}

#[test]
fn advisor_trains_its_auxiliary_actor_in_both_phases_and_weighs_ppo_by_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut net_cfg = tiny_net(EncoderKind::Codebook);
    net_cfg.advisor_head = true;
    // imitation: the auxiliary actor learns beside the actor
    let il = PpoConfig {
        mirror: false,
        ..quick_imitation(4_096, 1_024, 2_048)
    };
    let il_out = dir.path().join("il");
    train_labelled(&il, &net_cfg, &il_out);
    let r = rows(&il_out);
    let (first, last) = (&r[0], &r[r.len() - 1]);
    assert!(
        last["losses/advisor_imitation"] < 0.7 * first["losses/advisor_imitation"],
        "{first:?} → {last:?}"
    );
    assert!(!last.contains_key("advisor/weight"), "{last:?}");
    // PPO from scratch with ADVISOR's weighting: the labels are the bandits' optimal
    // actions and the state shows the weights, so the auxiliary actor learns to imitate
    // everywhere and the imitation weights rise toward 1
    let ppo = PpoConfig {
        mirror: false,
        bc: Some(BcConfig {
            coef: 1.0,
            advisor_alpha: Some(1.0),
            ..BcConfig::default()
        }),
        ..quick(2_048, 1e-2)
    };
    let out = dir.path().join("ppo");
    let net = train_labelled(&ppo, &net_cfg, &out);
    let r = rows(&out);
    let (first, last) = (&r[0], &r[r.len() - 1]);
    for x in [first, last] {
        assert!((0.0..=1.0).contains(&x["advisor/weight"]), "{x:?}");
    }
    assert!(
        last["advisor/weight"] > first["advisor/weight"] + 0.2,
        "{first:?} → {last:?}"
    );
    assert!(last["losses/advisor_imitation"] < first["losses/advisor_imitation"]);
    let p = mean_p_optimal(&net);
    assert!(
        p > 0.5,
        "the actor's probability of the optimal action: {p}"
    );
    // the weighting needs the auxiliary actor
    let e = train_bandits(
        &ppo,
        &tiny_net(EncoderKind::Codebook),
        &dir.path().join("none"),
        labelled_bandits(16, 2),
        Resume::No,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("bc.advisor_alpha") && e.contains("--advisor"),
        "{e}"
    );
}

#[test]
fn the_bc_table_is_checked_and_belongs_to_ppo() {
    let ok = PpoConfig::from_toml("[bc]\ncoef = 0.3\n", "t", &[]).unwrap();
    assert_eq!(ok.bc.map(|b| b.coef), Some(0.3));
    let set = PpoConfig::from_toml("", "t", &["bc.coef=0.2"]).unwrap();
    assert_eq!(set.bc.map(|b| b.coef), Some(0.2));
    let bad = |text: &str, field: &str| {
        let e = PpoConfig::from_toml(text, "t", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{field}: {e}");
    };
    bad("[bc]\ncoef = -1.0\n", "bc.coef");
    bad("[bc]\ncoef = nan\n", "bc.coef");
    bad("[bc.expert]\nsight_m = 0.0\n", "bc.expert.sight_m");
    bad(
        "[imitation.expert]\nflee_scan_turns = 25\n",
        "imitation.expert.flee_scan_turns",
    );
    let scan = PpoConfig::from_toml("", "t", &["imitation.expert.flee_scan_turns=12"]).unwrap();
    assert_eq!(scan.imitation.map(|il| il.expert.flee_scan_turns), Some(12));
    bad("[bc]\nadvisor_alpha = 0.0\n", "bc.advisor_alpha");
    bad("[bc]\nadvisor_alpha = inf\n", "bc.advisor_alpha");
    let advisor = PpoConfig::from_toml("", "t", &["bc.advisor_alpha=10"]).unwrap();
    assert_eq!(advisor.bc.and_then(|b| b.advisor_alpha), Some(10.0));
    bad("[bc]\n[imitation]\n", "bc");
    bad("[bc]\nweight = 1.0\n", "weight");
}

#[test]
fn a_finished_run_resumed_with_nothing_to_train_keeps_its_config_file() {
    let dir = tempfile::tempdir().unwrap();
    let net_cfg = tiny_net(EncoderKind::Codebook);
    let cfg = PpoConfig {
        num_envs: 4,
        ..quick(64, 1e-2)
    };
    let go = |c: &PpoConfig, resume| {
        train_bandits(c, &net_cfg, dir.path(), bandits(4, 2), resume, None).unwrap()
    };
    let config = || std::fs::read_to_string(dir.path().join("config.toml")).unwrap();
    go(&cfg, Resume::No);
    let before = config();
    let again = PpoConfig {
        threads: 2,
        ..cfg.clone()
    };
    assert_eq!(go(&again, Resume::Replay).global_step, 64);
    assert_eq!(config(), before);
    // with steps left, the file follows the resumed config
    let more = PpoConfig {
        total_steps: 96,
        ..again
    };
    go(&more, Resume::Replay);
    let after = config();
    assert!(
        after.contains("threads = 2") && after.contains("total_steps = 96"),
        "{after}"
    );
}
