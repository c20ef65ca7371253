//! Forward cost of pretrained trunks (`trunk.pt` of encoder folders): frames per second of the
//! traced trunk on a batch of normalised frames, no gradients, on a given number of threads —
//! what the policy pays per environment step. Usage: `cargo run --release --example
//! trunk_speed -- [--threads N] [--batch B] [--untrained SIDE]... [DIR]...` (defaults 1
//! thread, batch 16); `--untrained SIDE` times a freshly initialised trunk of the default
//! layers on SIDE×SIDE frames (the cost does not depend on the weights).

use promptnav::pretrain::{EncoderMeta, EncoderNet, PretrainConfig, TRUNK_FILE};
use std::path::PathBuf;
use std::time::Instant;
use tch::{Device, Kind, Tensor};

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut threads, mut batch, mut dirs, mut untrained) = (1, 16i64, Vec::new(), Vec::new());
    while let Some(a) = args.next() {
        let mut value = |name: &str| -> i64 {
            let v = args
                .next()
                .unwrap_or_else(|| panic!("{name} needs a value"));
            v.parse()
                .unwrap_or_else(|_| panic!("{name}: not a number: {v}"))
        };
        match a.as_str() {
            "--threads" => threads = value("--threads") as i32,
            "--batch" => batch = value("--batch"),
            "--untrained" => untrained.push(value("--untrained")),
            _ => dirs.push(PathBuf::from(a)),
        }
    }
    assert!(
        !(dirs.is_empty() && untrained.is_empty()),
        "give an encoder folder or --untrained SIDE"
    );
    tch::set_num_threads(threads);
    println!("threads {threads}, batch {batch}");
    println!("| encoder | input | output | ms per batch | frames/s |\n|---|---|---|---|---|");
    let cfg = PretrainConfig::default();
    let fresh = untrained.into_iter().map(|s| {
        let net = EncoderNet::new(&cfg, 2, 2);
        let (channels, grid) = cfg.feature_map(s);
        let module = net.trace_trunk(s).expect("the trunk traces");
        (
            "untrained, default layers".to_string(),
            module,
            s,
            channels,
            grid,
        )
    });
    let saved = dirs.into_iter().map(|dir| {
        let meta = EncoderMeta::read(&dir).expect("an encoder folder");
        let module = tch::CModule::load(dir.join(TRUNK_FILE)).expect("a TorchScript trunk");
        let name = dir.display().to_string();
        (name, module, meta.image_size, meta.channels, meta.grid)
    });
    for (name, module, s, channels, grid) in saved.chain(fresh) {
        let x = Tensor::randn(&[batch, 3, s, s], (Kind::Float, Device::Cpu));
        let run = || tch::no_grad(|| module.forward_ts(&[&x]).expect("the trunk runs"));
        let _ = run();
        // repeat for about 2 s (at least 5 times)
        let t0 = Instant::now();
        let mut reps = 0;
        while reps < 5 || t0.elapsed().as_secs_f64() < 2.0 {
            let _ = run();
            reps += 1;
        }
        let secs = t0.elapsed().as_secs_f64() / f64::from(reps);
        println!(
            "| {name} | {s}x{s} | {channels}x{grid}x{grid} | {:.2} | {:.0} |",
            secs * 1e3,
            batch as f64 / secs,
        );
    }
}
