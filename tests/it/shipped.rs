//! The shipped models the main job evaluates: the promptable policy, and the Prioritized
//! EmbCLIP set with one finished, weight-free checkpoint per configuration of `eval --configs
//! all` (uniform, each objective ×4 and ×10), trained on that configuration's weights with the
//! promptable policy's two-phase recipe (`uniform` on the promptable policy's budget and
//! network, each prioritised policy fine-tuned from `uniform`'s checkpoint); the promptable
//! FleeNav policy, PPO fine-tuned from its committed imitation phase; and the FleeNav set, the
//! same way from its own imitation phase.

use promptnav::agents::PolicyAgent;
use promptnav::eval::configs::all;
use promptnav::policy::{ActorCritic, EncoderKind, NetConfig};
use promptnav::task::{TaskKind, Weights};
use promptnav::train::PpoConfig;
use std::path::{Path, PathBuf};

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models")
}

fn config(run: &Path) -> PpoConfig {
    toml::from_str(&std::fs::read_to_string(run.join("config.toml")).unwrap()).unwrap()
}

/// The run's newest checkpoint, checked to have reached the run's budget.
fn finished_checkpoint(run: &Path, cfg: &PpoConfig) -> PathBuf {
    let ckpt = PolicyAgent::checkpoint_dir(run);
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ckpt.join("trainer.json")).unwrap()).unwrap();
    let step = state["global_step"].as_u64().unwrap();
    assert!(step >= cfg.total_steps, "{run:?} stopped at {step} steps");
    ckpt
}

/// Where the promptable policy's stop-rule fine-tune branches off its first phase: its source,
/// `runs/issue13-stophead/source`, is the PPO run with goal heads (`runs/issue13-ppo-heads`) at
/// update 5325, a model-only copy that does not record its step
/// (`runs/issue13-stophead/README.md`).
const BRANCH_STEP: u64 = 2_726_400;

/// The network fields a baseline shares with the promptable policy: everything but the weight
/// encoder.
fn same_network_but_the_encoder(baseline: &NetConfig, promptable: &NetConfig, name: &str) {
    let strip = |c: &NetConfig| {
        let mut v = serde_json::to_value(c).unwrap();
        v.as_object_mut().unwrap().remove("encoder");
        v
    };
    assert_eq!(strip(baseline), strip(promptable), "{name}");
}

/// Checks a Prioritized EmbCLIP set: one finished, weight-free checkpoint per configuration of
/// `eval --configs all` for `task`, trained on that configuration's weights, with the promptable
/// policy's network but for the weight encoder. `uniform` is trained on the promptable policy's
/// budget and critic warm-up, fine-tuned from `uniform_from` (its first phase); every other
/// policy is fine-tuned from `uniform`'s checkpoint.
fn check_set(set: &Path, task: TaskKind, promptable_dir: &Path, uniform_from: &Path) {
    let promptable = config(promptable_dir);
    let net = ActorCritic::load(
        &finished_checkpoint(promptable_dir, &promptable),
        tch::Device::Cpu,
    )
    .unwrap();
    assert_eq!(net.config().task, task);
    assert_eq!(net.config().encoder, EncoderKind::Codebook);
    let promptable_net = net.config().clone();
    let uniform_dir = set.join("uniform");
    let uniform_ckpt = finished_checkpoint(&uniform_dir, &config(&uniform_dir));
    let configs = all(task);
    assert!(
        configs.len() >= 7,
        "{task:?}: {} configurations",
        configs.len()
    );
    for c in configs {
        let dir = set.join(&c.name);
        let cfg = config(&dir);
        let ckpt = finished_checkpoint(&dir, &cfg);
        let trained = Weights::new(task, cfg.fixed_weights.as_ref().unwrap()).unwrap();
        for (a, b) in trained.as_slice().iter().zip(c.weights.as_slice()) {
            assert!((a - b).abs() < 1e-12, "{}: trained on {trained:?}", c.name);
        }
        assert!(cfg.imitation.is_none(), "{}: PPO", c.name);
        let net = ActorCritic::load(&ckpt, tch::Device::Cpu).unwrap();
        assert_eq!(net.config().encoder, EncoderKind::None, "{}", c.name);
        same_network_but_the_encoder(net.config(), &promptable_net, &c.name);
        assert_eq!(
            cfg.end_label_radius_m, promptable.end_label_radius_m,
            "{}",
            c.name
        );
        match (c.name.as_str(), &cfg.init_from) {
            ("uniform", Some(from)) => {
                assert!(uniform_from.ends_with(from), "uniform: {from:?}");
                assert_eq!(cfg.total_steps, promptable.total_steps);
                assert_eq!(cfg.critic_warmup, promptable.critic_warmup);
            }
            ("uniform", None) => panic!("uniform has no first phase"),
            (_, Some(from)) => assert!(uniform_ckpt.ends_with(from), "{}: {from:?}", c.name),
            (_, None) => panic!("{} is not fine-tuned from uniform", c.name),
        }
    }
}

#[test]
fn the_shipped_baseline_set_has_a_finished_policy_for_each_configuration() {
    let promptable_dir = models().join("objectnav-codebook");
    assert!(
        config(&promptable_dir).init_from.is_some(),
        "the promptable policy has two phases"
    );
    let set = models().join("prioritized-embclip");
    // uniform's first phase: from scratch to the promptable policy's branch point
    let phase1_dir = set.join("uniform-phase1");
    let phase1 = config(&phase1_dir);
    assert_eq!(phase1.init_from, None);
    assert_eq!(phase1.total_steps, BRANCH_STEP);
    let phase1_ckpt = finished_checkpoint(&phase1_dir, &phase1);
    check_set(&set, TaskKind::ObjectNav, &promptable_dir, &phase1_ckpt);
}

#[test]
fn the_shipped_fleenav_baseline_set_has_a_finished_policy_for_each_configuration() {
    let promptable_dir = models().join("fleenav-codebook");
    let set = models().join("prioritized-embclip-fleenav");
    // uniform's first phase: imitation of the flee expert, on the promptable policy's budget
    let il_dir = set.join("uniform-imitation");
    let il = config(&il_dir);
    assert!(il.imitation.is_some(), "{il_dir:?} is not an imitation run");
    assert_eq!(il.init_from, None);
    let promptable_il = config(
        &models()
            .join("..")
            .join(config(&promptable_dir).init_from.unwrap())
            .join("../.."),
    );
    assert_eq!(il.total_steps, promptable_il.total_steps);
    let il_ckpt = finished_checkpoint(&il_dir, &il);
    check_set(&set, TaskKind::FleeNav, &promptable_dir, &il_ckpt);
}

#[test]
fn the_shipped_fleenav_policy_is_finished_promptable_and_warm_started_by_imitation() {
    let dir = models().join("fleenav-codebook");
    let cfg = config(&dir);
    let net = ActorCritic::load(&finished_checkpoint(&dir, &cfg), tch::Device::Cpu).unwrap();
    assert_eq!(net.config().task, TaskKind::FleeNav);
    assert_eq!(net.config().encoder, EncoderKind::Codebook);
    assert_eq!(cfg.fixed_weights, None, "trained on sampled weights");
    // its first phase: imitation of the flee expert, committed beside its run
    let from = cfg
        .init_from
        .as_ref()
        .expect("fine-tuned from the imitation phase");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let imitation = ActorCritic::load(&root.join(from), tch::Device::Cpu).unwrap();
    same_network_but_the_encoder(imitation.config(), net.config(), "imitation");
    assert_eq!(imitation.config().encoder, EncoderKind::Codebook);
    let il_run = root
        .join(from)
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    let il = config(&il_run);
    assert!(il.imitation.is_some(), "{il_run:?} is not an imitation run");
    assert!(cfg.imitation.is_none(), "the second phase is PPO");
    finished_checkpoint(&il_run, &il);
    // the whole two-phase budget is the ObjectNav policy's
    assert_eq!(il.total_steps + cfg.total_steps, 2_999_808);
}
