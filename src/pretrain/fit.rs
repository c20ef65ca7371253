//! Fitting the encoder: Adam over shuffled batches with per-frame mirroring and augmentation,
//! the held-out and early-stop losses after every epoch, and the early-stopping rule that keeps
//! the parameters of the epoch with the lowest early-stop loss.

use super::augment::{self, Jitter};
use super::frames::FrameTensors;
use super::metrics;
use super::net::EncoderNet;
use super::{EpochRow, PretrainConfig, PretrainError};
use rand::seq::SliceRandom;
use rand::Rng;
use tch::nn::{self, OptimizerConfig};
use tch::Tensor;

/// The frames evaluated after every epoch (neither is ever augmented).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct HeldOut<'a> {
    /// The report's frames: their loss is recorded, never used to choose.
    pub(super) report: Option<&'a FrameTensors>,
    /// The frames whose loss chooses the epoch kept.
    pub(super) early_stop: Option<&'a FrameTensors>,
}

/// What [`fit`] hands back.
#[derive(Debug)]
pub(super) struct Fitted {
    /// One row per epoch run.
    pub(super) history: Vec<EpochRow>,
    /// The epoch whose parameters `net` holds at the end (with early-stop frames).
    pub(super) chosen_epoch: Option<usize>,
}

/// The epoch with the lowest early-stop loss so far, with a detached copy of its parameters.
struct Best {
    loss: f64,
    epoch: usize,
    params: Vec<(String, Tensor)>,
}

impl Best {
    fn of(vs: &nn::VarStore, loss: f64, epoch: usize) -> Best {
        let params = vs
            .variables()
            .into_iter()
            .map(|(k, v)| (k, v.detach().copy()))
            .collect();
        Best {
            loss,
            epoch,
            params,
        }
    }

    /// Puts the saved parameters back into `vs`; returns the epoch.
    fn restore(self, vs: &nn::VarStore) -> usize {
        let now = vs.variables();
        tch::no_grad(|| {
            for (name, value) in &self.params {
                now[name].shallow_clone().copy_(value);
            }
        });
        self.epoch
    }
}

/// Trains `net` on `data` for up to `cfg.epochs` epochs (Adam, shuffled batches, per-frame
/// mirroring and [`augment`]ation), taking the held-out losses after each; with early-stop
/// frames, keeps the parameters of the epoch with the lowest early-stop loss (the earlier one
/// on a tie) and stops after `cfg.patience` epochs without a new lowest.
///
/// # Errors
/// libtorch cannot build the optimiser.
pub(super) fn fit(
    net: &EncoderNet,
    cfg: &PretrainConfig,
    data: &FrameTensors,
    held_out: HeldOut<'_>,
    progress: &mut dyn FnMut(usize, usize, f64),
) -> Result<Fitted, PretrainError> {
    let mut opt = nn::Adam::default().build(&net.vs, cfg.learning_rate)?;
    let mut rng = crate::seeding::rng(cfg.seed, "pretrain", 0);
    let n = data.len();
    let side = data.images.size()[3];
    let per_epoch = n.div_ceil(cfg.batch_size);
    let mut history = Vec::with_capacity(cfg.epochs);
    let mut best: Option<Best> = None;
    for epoch in 1..=cfg.epochs {
        let t0 = std::time::Instant::now();
        let mut order: Vec<i64> = (0..n as i64).collect();
        order.shuffle(&mut rng);
        let (mut sum, mut parts) = (0.0, [0.0; 4]);
        for (b, chunk) in order.chunks(cfg.batch_size).enumerate() {
            let batch = train_batch(data, chunk, cfg, side, &mut rng);
            let l = net.losses(&batch, &cfg.loss_weights);
            opt.backward_step(&l.total);
            sum += l.total.double_value(&[]);
            for (acc, p) in parts.iter_mut().zip(&l.parts) {
                *acc += p.double_value(&[]);
            }
            progress(
                (epoch - 1) * per_epoch + b + 1,
                cfg.epochs * per_epoch,
                sum / (b + 1) as f64,
            );
        }
        let secs = t0.elapsed().as_secs_f64();
        let loss = |v: &FrameTensors| metrics::mean_loss(net, v, &cfg.loss_weights);
        let val_loss = held_out.report.map(loss);
        let early_stop_loss = held_out.early_stop.map(loss);
        history.push(EpochRow {
            epoch,
            train_loss: sum / per_epoch as f64,
            train_parts: parts.map(|p| p / per_epoch as f64),
            val_loss,
            early_stop_loss,
            frames_per_s: n as f64 / secs.max(1e-9),
        });
        let Some(l) = early_stop_loss else { continue };
        if best.as_ref().is_none_or(|b| l < b.loss) {
            best = Some(Best::of(&net.vs, l, epoch));
        }
        let since = epoch - best.as_ref().map_or(epoch, |b| b.epoch);
        if cfg.patience > 0 && since >= cfg.patience {
            break;
        }
    }
    let chosen_epoch = best.map(|b| b.restore(&net.vs));
    Ok(Fitted {
        history,
        chosen_epoch,
    })
}

/// The training batch of the frames `chunk`: mirrored with probability ½ each (when
/// `cfg.flip`), then augmented (when `cfg.augment` is on); the draws come from `rng` in that
/// order, nothing drawn for what is off.
pub(super) fn train_batch<R: Rng>(
    data: &FrameTensors,
    chunk: &[i64],
    cfg: &PretrainConfig,
    side: i64,
    rng: &mut R,
) -> FrameTensors {
    let flips: Vec<bool> = chunk
        .iter()
        .map(|_| cfg.flip && rng.random_bool(0.5))
        .collect();
    let flip = Tensor::of_slice(&flips);
    let batch = data.batch(&Tensor::of_slice(chunk), Some(&flip));
    if cfg.augment.is_off() {
        return batch;
    }
    let jitters: Vec<Jitter> = chunk.iter().map(|_| cfg.augment.draw(side, rng)).collect();
    FrameTensors {
        images: augment::apply(&batch.images, &jitters),
        ..batch
    }
}
