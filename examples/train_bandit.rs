//! Trains the promptable policy on the synthetic weight bandit and leaves a full run
//! directory (config, metrics CSV/JSONL, curves.png, checkpoints).
//!
//! Usage: `cargo run --release --example train_bandit [OUT_DIR] [key=value …]` (PPO config
//! overrides; defaults: 16 envs, rollouts of 8, 40 960 steps, lr 1e-2, one thread, no
//! mirroring). `resume=true` continues a run.

use promptnav::env::SyncVectorEnv;
use promptnav::policy::{ConvLayer, EncoderKind, NetConfig, Preset, TrunkConfig};
use promptnav::task::TaskKind;
use promptnav::train::synthetic::{BanditEpisode, WeightBandit};
use promptnav::train::{train, Flow, PpoConfig, TrainOptions};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let out = match args.first() {
        Some(a) if !a.contains('=') => PathBuf::from(args.remove(0)),
        _ => PathBuf::from("out/train_bandit"),
    };
    let resume = args.iter().any(|a| a == "resume=true");
    args.retain(|a| !a.starts_with("resume="));
    let defaults = "num_envs = 16\nrollout_lengths = [8]\nstage_boundaries = []\n\
                    total_steps = 40960\nlearning_rate = 0.01\nthreads = 1\nmirror = false\n";
    let overrides: Vec<&str> = args.iter().map(String::as_str).collect();
    let cfg = match PpoConfig::from_toml(defaults, "train_bandit defaults", &overrides) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut net = NetConfig::preset(Preset::Custom, TaskKind::ObjectNav, EncoderKind::Codebook);
    net.image_size = 8;
    net.trunk = TrunkConfig::Cnn {
        layers: vec![ConvLayer {
            out_channels: 8,
            kernel: 3,
            stride: 2,
        }],
        normalisation: promptnav::policy::CLIP_NORMALISATION,
    };
    (
        net.compressor_hidden,
        net.compressor_out,
        net.goal_embedding,
    ) = (16, 8, 8);
    (net.combiner_hidden, net.combiner_out, net.gru_hidden) = (16, 4, 32);
    let mut venv = SyncVectorEnv::new((0..cfg.num_envs).map(|_| WeightBandit::new(8, 2)).collect());
    let mut episodes = |env: usize, index: u64, _seed: u64| BanditEpisode {
        goal: (env + index as usize) % 16,
    };
    let opts = TrainOptions {
        out_dir: out,
        resume,
        restart_episodes: false,
    };
    let mut hook = |r: &promptnav::train::UpdateReport| {
        if r.update % 40 == 0 {
            let m = r.metrics;
            let get = |k: &str| m.get(k).copied().unwrap_or(f64::NAN);
            println!(
                "update {:4}/{} step {:6}: return {:.3} success {:.2} entropy {:.3} SPS {}",
                r.update,
                r.num_updates,
                r.global_step,
                get("charts/episodic_return"),
                get("charts/success"),
                get("losses/entropy"),
                get("charts/SPS"),
            );
        }
        Flow::Continue
    };
    match train(&cfg, &net, &mut venv, &mut episodes, &opts, &mut hook) {
        Ok(s) => {
            println!(
                "{} updates, {} steps; checkpoint {}, plot {}",
                s.updates,
                s.global_step,
                s.checkpoint.display(),
                s.plot.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
