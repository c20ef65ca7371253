//! `promptnav pretrain`: train the visual trunk on a frames dataset's labels and save it frozen
//! (format: `pretrain` module doc).

use super::{bad, progress};
use crate::dataset::Dataset;
use crate::error::ClassifyExt;
use crate::pretrain::{parse_layers, pretrain, save, Augment, PretrainConfig};
use std::path::PathBuf;

/// Arguments of `pretrain`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Training frames (a `promptnav dataset frames` folder).
    #[arg(long)]
    frames: PathBuf,
    /// Held-out frames (validation houses) for the report; same size, grid and label set.
    #[arg(long)]
    val: Option<PathBuf>,
    /// Early-stop frames (other houses than --val's): the epoch with the lowest loss on them
    /// is kept. Same size, grid and label set.
    #[arg(long, value_name = "DIR")]
    early_stop: Option<PathBuf>,
    /// With --early-stop, stop after this many epochs without a new lowest early-stop loss
    /// (0: run every epoch).
    #[arg(long, default_value_t = 0, requires = "early_stop")]
    patience: usize,
    /// Training-frame augmentation: none, or colour[=X] and/or shift[=X] (colour jitter
    /// strength, default 0.3; largest shift as a fraction of the side, default 0.0625, at
    /// most 0.125), e.g. --augment colour,shift. Held-out frames are never augmented.
    #[arg(long, default_value = "none")]
    augment: String,
    /// Output folder (trunk.pt, encoder.json, report.md); must not hold an encoder yet.
    #[arg(long)]
    out: PathBuf,
    /// Passes over the training frames.
    #[arg(long)]
    epochs: Option<usize>,
    /// Frames per gradient step.
    #[arg(long)]
    batch: Option<usize>,
    /// Adam learning rate.
    #[arg(long)]
    lr: Option<f64>,
    /// Seed (initial parameters, batch order, mirroring).
    #[arg(long)]
    seed: Option<u64>,
    /// Trunk convolutions, e.g. 32k5s2,64k3s2,128k3s2,128k3s2 (channels, kernel, stride).
    #[arg(long)]
    layers: Option<String>,
    /// libtorch threads (0: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `pretrain`.
pub fn run(a: Args) -> crate::cli::Result<()> {
    let d = PretrainConfig::default();
    let cfg = PretrainConfig {
        seed: a.seed.unwrap_or(d.seed),
        epochs: a.epochs.unwrap_or(d.epochs),
        batch_size: a.batch.unwrap_or(d.batch_size),
        learning_rate: a.lr.unwrap_or(d.learning_rate),
        layers: match &a.layers {
            Some(t) => parse_layers(t)?,
            None => d.layers.clone(),
        },
        threads: a.threads.unwrap_or(d.threads),
        augment: Augment::parse(&a.augment)?,
        patience: a.patience,
        ..d
    };
    cfg.validate()?;
    if a.out.join(crate::pretrain::ENCODER_FILE).exists() {
        return Err(bad(format!(
            "{}: already holds an encoder; choose another --out (nothing was overwritten)",
            a.out.display()
        )));
    }
    let train = Dataset::open(&a.frames).classify()?;
    let open = |p: &Option<PathBuf>| p.as_deref().map(Dataset::open).transpose().classify();
    let val = open(&a.val)?;
    let early_stop = open(&a.early_stop)?;
    let pb = progress(1, a.quiet, "batches");
    let mut hook = |done: usize, all: usize, loss: f64| {
        pb.set_length(all as u64);
        pb.set_position(done as u64);
        pb.set_message(format!("loss {loss:.3}"));
    };
    let mut result = pretrain(&cfg, &train, val.as_ref(), early_stop.as_ref(), &mut hook)?;
    pb.finish_and_clear();
    save(&mut result, &a.out)?;
    let m = &result.meta;
    println!(
        "trunk {0}x{0} → {1}×{2}×{2}, {3} frames, {4} epochs in {5:.0} s → {6}",
        m.image_size,
        m.channels,
        m.grid,
        m.train_frames.frames,
        m.config.epochs,
        m.wall_s,
        a.out.display()
    );
    let loss = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.4}"));
    for r in &m.history {
        println!(
            "epoch {:>3}: train loss {:.4}, held-out loss {}, early-stop loss {}, {:.0} \
             frames/s{}",
            r.epoch,
            r.train_loss,
            loss(r.val_loss),
            loss(r.early_stop_loss),
            r.frames_per_s,
            if m.chosen_epoch == Some(r.epoch) {
                " (kept)"
            } else {
                ""
            }
        );
    }
    if let Some(r) = &m.report {
        println!("held out ({} frames): {}", r.frames, r.summary());
    }
    Ok(())
}
