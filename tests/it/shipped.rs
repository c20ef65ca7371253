//! The shipped models the main job evaluates: the promptable policy, and the Prioritized
//! EmbCLIP set with one finished, weight-free checkpoint per paper configuration, trained on
//! that configuration's weights (`uniform` on the promptable policy's budget, each ×10 policy
//! fine-tuned from `uniform`'s checkpoint).

use promptnav::agents::PolicyAgent;
use promptnav::eval::configs::paper;
use promptnav::policy::{ActorCritic, EncoderKind};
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

#[test]
fn the_shipped_baseline_set_has_a_finished_policy_for_each_paper_configuration() {
    let promptable_dir = models().join("objectnav-codebook");
    let promptable = config(&promptable_dir);
    let net = ActorCritic::load(
        &finished_checkpoint(&promptable_dir, &promptable),
        tch::Device::Cpu,
    )
    .unwrap();
    assert_eq!(net.config().encoder, EncoderKind::Codebook);
    let set = models().join("prioritized-embclip");
    let uniform_dir = set.join("uniform");
    let uniform_ckpt = finished_checkpoint(&uniform_dir, &config(&uniform_dir));
    for c in paper(TaskKind::ObjectNav) {
        let dir = set.join(&c.name);
        let cfg = config(&dir);
        let ckpt = finished_checkpoint(&dir, &cfg);
        let trained =
            Weights::new(TaskKind::ObjectNav, cfg.fixed_weights.as_ref().unwrap()).unwrap();
        for (a, b) in trained.as_slice().iter().zip(c.weights.as_slice()) {
            assert!((a - b).abs() < 1e-12, "{}: trained on {trained:?}", c.name);
        }
        let net = ActorCritic::load(&ckpt, tch::Device::Cpu).unwrap();
        assert_eq!(net.config().encoder, EncoderKind::None, "{}", c.name);
        assert_eq!(net.config().task, TaskKind::ObjectNav);
        match (c.name.as_str(), &cfg.init_from) {
            ("uniform", None) => assert_eq!(cfg.total_steps, promptable.total_steps),
            ("uniform", Some(from)) => panic!("uniform is fine-tuned from {from:?}"),
            (_, Some(from)) => assert!(uniform_ckpt.ends_with(from), "{}: {from:?}", c.name),
            (_, None) => panic!("{} is not fine-tuned from uniform", c.name),
        }
    }
}
