//! Forward + backward throughput of candidate policy sizes (how the `cpu` preset was chosen).
//!
//! For each candidate: one PPO-style pass over a `T × B` rollout (the whole network from
//! stored `u8` images to logits and values, a scalar loss, backward), repeated, giving
//! train frames/s = T·B / seconds per pass; and rollout inference (one step for B envs, no
//! gradients), giving act frames/s. Usage: `cargo run --release --no-default-features
//! --features tch --example policy_speed [threads] [T] [B]` (defaults 2, 32, 8).

use promptnav::policy::{
    ActorCritic, ConvLayer, EncoderKind, NetConfig, PolicyInput, Preset, TrunkConfig,
};
use promptnav::task::TaskKind;
use std::time::Instant;
use tch::{Device, Kind, Tensor};

fn conv(out_channels: i64, kernel: i64) -> ConvLayer {
    ConvLayer {
        out_channels,
        kernel,
        stride: 2,
    }
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("arguments are numbers"))
        .collect();
    let threads = args.first().copied().unwrap_or(2);
    let t = args.get(1).copied().unwrap_or(32) as i64;
    let b = args.get(2).copied().unwrap_or(8) as i64;
    tch::set_num_threads(threads as i32);
    let candidates: Vec<(&str, i64, Vec<ConvLayer>, i64)> = vec![
        ("paper", 224, Vec::new(), 512),
        (
            "128/4L/256",
            128,
            vec![conv(16, 5), conv(32, 3), conv(64, 3), conv(64, 3)],
            256,
        ),
        (
            "96/4L/256",
            96,
            vec![conv(16, 5), conv(32, 3), conv(64, 3), conv(64, 3)],
            256,
        ),
        (
            "64/3L/256",
            64,
            vec![conv(16, 5), conv(32, 3), conv(64, 3)],
            256,
        ),
        (
            "64/4L/256",
            64,
            vec![conv(16, 5), conv(32, 3), conv(64, 3), conv(64, 3)],
            256,
        ),
        (
            "64/4L/128",
            64,
            vec![conv(16, 5), conv(32, 3), conv(64, 3), conv(64, 3)],
            128,
        ),
        (
            "48/3L/128",
            48,
            vec![conv(16, 5), conv(32, 3), conv(64, 3)],
            128,
        ),
    ];
    println!("threads {threads}, T {t}, B {b}");
    println!("| candidate | input | grid | flat | GRU | params | train frames/s | act frames/s |");
    for (name, size, layers, gru) in candidates {
        let mut cfg = NetConfig::preset(Preset::Paper, TaskKind::ObjectNav, EncoderKind::Codebook);
        if !layers.is_empty() {
            cfg.preset = Preset::Custom;
            cfg.image_size = size;
            cfg.trunk = TrunkConfig::Cnn {
                layers,
                normalisation: promptnav::policy::CLIP_NORMALISATION,
            };
            cfg.gru_hidden = gru;
        }
        let net = ActorCritic::new(&cfg, Device::Cpu, 0).expect("valid candidate");
        let visual = Tensor::randint(255, &[t, b, 3, size, size], (Kind::Uint8, Device::Cpu));
        let goal = Tensor::randint(16, &[t, b], (Kind::Int64, Device::Cpu));
        let weights = Tensor::full(&[t, b, 5], 0.2, (Kind::Float, Device::Cpu));
        let prev = Tensor::zeros(&[t, b], (Kind::Int64, Device::Cpu));
        let start = Tensor::zeros(&[t, b], (Kind::Float, Device::Cpu));
        let input = PolicyInput {
            visual: &visual,
            goal: Some(&goal),
            weights: &weights,
            prev_action: &prev,
            start: &start,
        };
        let pass = || {
            let out = net.forward(&input, &net.initial_hidden(b as usize));
            let loss = out.logits.mean(Kind::Float) + out.values.mean(Kind::Float);
            loss.backward();
        };
        pass();
        let reps = 3;
        let t0 = Instant::now();
        for _ in 0..reps {
            pass();
        }
        let secs = t0.elapsed().as_secs_f64() / reps as f64;
        let one = |x: &Tensor| x.narrow(0, 0, 1);
        let (v1, g1, w1, p1, s1) = (
            one(&visual),
            one(&goal),
            one(&weights),
            one(&prev),
            one(&start),
        );
        let step = PolicyInput {
            visual: &v1,
            goal: Some(&g1),
            weights: &w1,
            prev_action: &p1,
            start: &s1,
        };
        let act_reps = 20;
        let t1 = Instant::now();
        for _ in 0..act_reps {
            tch::no_grad(|| net.forward(&step, &net.initial_hidden(b as usize)));
        }
        let act = (act_reps * b) as f64 / t1.elapsed().as_secs_f64();
        let (_, g) = cfg.feature_map();
        println!(
            "| {name} | {size} | {g} | {} | {gru} | {} | {:.0} | {act:.0} |",
            cfg.visual_width(),
            net.num_parameters(),
            (t * b) as f64 / secs
        );
    }
}
