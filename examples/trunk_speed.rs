//! Forward cost of pretrained trunks (`trunk.pt` of encoder folders): frames per second of the
//! traced trunk on a batch of normalised frames, no gradients, on a given number of threads —
//! what the policy pays per environment step. Usage: `cargo run --release --example
//! trunk_speed -- [--threads N] [--batch B] DIR...` (defaults 1 thread, batch 16).

use promptnav::pretrain::{EncoderMeta, TRUNK_FILE};
use std::path::PathBuf;
use std::time::Instant;
use tch::{Device, Kind, Tensor};

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut threads, mut batch, mut dirs) = (1, 16i64, Vec::new());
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
            _ => dirs.push(PathBuf::from(a)),
        }
    }
    assert!(!dirs.is_empty(), "give at least one encoder folder");
    tch::set_num_threads(threads);
    println!("threads {threads}, batch {batch}");
    println!("| encoder | input | output | ms per batch | frames/s |\n|---|---|---|---|---|");
    for dir in dirs {
        let meta = EncoderMeta::read(&dir).expect("an encoder folder");
        let module = tch::CModule::load(dir.join(TRUNK_FILE)).expect("a TorchScript trunk");
        let s = meta.image_size;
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
            "| {} | {s}x{s} | {}x{g}x{g} | {:.2} | {:.0} |",
            dir.display(),
            meta.channels,
            secs * 1e3,
            batch as f64 / secs,
            g = meta.grid
        );
    }
}
