//! Held-out evaluation of a pretrained encoder: average precision per category for both
//! presence labels, cell accuracy, depth error, and the Markdown report.

use super::{EncoderMeta, EncoderNet, FrameTensors, LossWeights};
use crate::dataset::LabelSet;
use crate::stats::average_precision;
use serde::{Deserialize, Serialize};
use tch::{Kind, Tensor};

/// Frames per evaluation batch.
const EVAL_BATCH: i64 = 256;

/// One category's held-out average precisions and positive counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CategoryAp {
    /// Category name.
    pub name: String,
    /// Whether it is one of the 16 ObjectNav targets.
    pub target: bool,
    /// AP of "visible within 1 m" (`None`: no positive frame).
    pub near_ap: Option<f64>,
    /// Frames where it is visible within 1 m.
    pub near_positives: usize,
    /// AP of "in view at any distance".
    pub in_view_ap: Option<f64>,
    /// Frames where it is in view.
    pub in_view_positives: usize,
}

/// The held-out report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Frames evaluated.
    pub frames: usize,
    /// Mean AP of "within 1 m" over categories with a positive.
    pub near_map: f64,
    /// Mean AP of "in view" over categories with a positive.
    pub in_view_map: f64,
    /// `near_map` over the 16 ObjectNav targets only.
    pub targets_near_map: f64,
    /// `in_view_map` over the 16 ObjectNav targets only.
    pub targets_in_view_map: f64,
    /// Fraction of cells whose class is predicted right.
    pub cell_accuracy: f64,
    /// Fraction of cells right when every cell is predicted as the most frequent class (the
    /// chance level `cell_accuracy` must beat).
    pub cell_majority_baseline: f64,
    /// Mean absolute depth error (m) over valid cells.
    pub depth_mae_m: f64,
    /// Per category.
    pub categories: Vec<CategoryAp>,
}

impl EvalReport {
    /// The headline numbers on one line.
    pub fn summary(&self) -> String {
        format!(
            "mAP ≤ 1 m {:.3} (targets {:.3}), mAP in view {:.3} (targets {:.3}), cell accuracy \
             {:.3} (majority class {:.3}), depth MAE {:.3} m",
            self.near_map,
            self.targets_near_map,
            self.in_view_map,
            self.targets_in_view_map,
            self.cell_accuracy,
            self.cell_majority_baseline,
            self.depth_mae_m
        )
    }
}

/// `data` in consecutive batches of [`EVAL_BATCH`] frames.
fn batches(data: &FrameTensors) -> impl Iterator<Item = (i64, FrameTensors)> + '_ {
    let n = data.len() as i64;
    (0..n).step_by(EVAL_BATCH as usize).map(move |start| {
        let len = EVAL_BATCH.min(n - start);
        let index = Tensor::arange_start(start, start + len, tch::kind::INT64_CPU);
        (len, data.batch(&index, None))
    })
}

/// Mean weighted loss over `data` (frame-weighted over batches), without gradients.
pub(super) fn mean_loss(net: &EncoderNet, data: &FrameTensors, w: &LossWeights) -> f64 {
    let sum: f64 = tch::no_grad(|| {
        batches(data)
            .map(|(len, b)| net.losses(&b, w).total.double_value(&[]) * len as f64)
            .sum()
    });
    sum / data.len().max(1) as f64
}

fn column(t: &Tensor, j: i64) -> Vec<f64> {
    Vec::<f64>::from(t.select(1, j).to_kind(Kind::Double))
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// The held-out report of `net` on `data`.
pub(super) fn evaluate(net: &EncoderNet, data: &FrameTensors, labels: &LabelSet) -> EvalReport {
    let (mut near, mut in_view) = (Vec::new(), Vec::new());
    let (mut right, mut cells, mut abs_err, mut valid) = (0.0, 0.0, 0.0, 0.0);
    tch::no_grad(|| {
        for (_, b) in batches(data) {
            let h = net.heads(&net.features(&b.images));
            near.push(h.near.shallow_clone());
            in_view.push(h.in_view.shallow_clone());
            let predicted = h.cells.argmax(1, false);
            right += predicted
                .eq_tensor(&b.cells)
                .to_kind(Kind::Double)
                .sum(Kind::Double)
                .double_value(&[]);
            cells += b.cells.numel() as f64;
            abs_err += ((&h.depth - &b.depth).abs() * &b.depth_mask)
                .sum(Kind::Double)
                .double_value(&[]);
            valid += b.depth_mask.sum(Kind::Double).double_value(&[]);
        }
    });
    let near = Tensor::cat(&near, 0);
    let in_view = Tensor::cat(&in_view, 0);
    let flat = data.cells.flatten(0, -1);
    let counts = flat.bincount::<Tensor>(None, labels.num_classes() as i64);
    let majority = counts.max().double_value(&[]) / flat.numel().max(1) as f64;
    let categories: Vec<CategoryAp> = labels
        .categories
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let j = j as i64;
            let truth =
                |t: &Tensor| -> Vec<bool> { column(t, j).iter().map(|&x| x > 0.5).collect() };
            let (near_truth, view_truth) = (truth(&data.near), truth(&data.in_view));
            CategoryAp {
                name: name.clone(),
                target: crate::house::is_target(name),
                near_ap: average_precision(&column(&near, j), &near_truth),
                near_positives: near_truth.iter().filter(|&&x| x).count(),
                in_view_ap: average_precision(&column(&in_view, j), &view_truth),
                in_view_positives: view_truth.iter().filter(|&&x| x).count(),
            }
        })
        .collect();
    let map = |only_targets: bool, get: fn(&CategoryAp) -> Option<f64>| {
        mean(
            categories
                .iter()
                .filter(|c| !only_targets || c.target)
                .filter_map(get),
        )
    };
    EvalReport {
        frames: data.len(),
        near_map: map(false, |c| c.near_ap),
        in_view_map: map(false, |c| c.in_view_ap),
        targets_near_map: map(true, |c| c.near_ap),
        targets_in_view_map: map(true, |c| c.in_view_ap),
        cell_accuracy: right / cells.max(1.0),
        cell_majority_baseline: majority,
        depth_mae_m: abs_err / valid.max(1.0),
        categories,
    }
}

/// `report.md`: how the encoder was made and its held-out numbers.
pub(super) fn report_markdown(meta: &EncoderMeta) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let layers: Vec<String> = meta
        .config
        .layers
        .iter()
        .map(|l| format!("{}k{}s{}", l.out_channels, l.kernel, l.stride))
        .collect();
    let _ = writeln!(s, "# Pretrained trunk\n");
    let _ = writeln!(
        s,
        "{0}x{0} RGB → {1} × {2} × {2}; layers {3}; seed {4}, up to {5} epochs, batch {6}, lr {7}; \
         {8} training frames from {9} houses (dataset seed {10}); {11:.0} s.\n",
        meta.image_size,
        meta.channels,
        meta.grid,
        layers.join(","),
        meta.config.seed,
        meta.config.epochs,
        meta.config.batch_size,
        meta.config.learning_rate,
        meta.train_frames.frames,
        meta.train_frames.houses,
        meta.train_frames.seed,
        meta.wall_s
    );
    let a = &meta.config.augment;
    let augment = match (a.colour > 0.0, a.shift > 0.0) {
        (false, false) => "none".to_string(),
        (true, false) => format!("colour {}", a.colour),
        (false, true) => format!("shift {}", a.shift),
        (true, true) => format!("colour {}, shift {}", a.colour, a.shift),
    };
    let _ = writeln!(
        s,
        "Mirroring: {}; augmentation: {augment}.\n",
        if meta.config.flip { "on" } else { "off" }
    );
    if let (Some(e), Some(epoch)) = (&meta.early_stop_frames, meta.chosen_epoch) {
        let _ = writeln!(
            s,
            "Kept epoch {epoch} of {}: the lowest loss on the early-stop frames ({} frames from \
             {} other houses, dataset seed {}; the report's own frames were not used to \
             choose).\n",
            meta.history.len(),
            e.frames,
            e.houses,
            e.seed
        );
    }
    let _ = writeln!(
        s,
        "| epoch | train loss | held-out loss | early-stop loss | frames/s |\n|---|---|---|---|---|"
    );
    let loss = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.4}"));
    for r in &meta.history {
        let kept = if meta.chosen_epoch == Some(r.epoch) {
            " (kept)"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "| {}{kept} | {:.4} | {} | {} | {:.0} |",
            r.epoch,
            r.train_loss,
            loss(r.val_loss),
            loss(r.early_stop_loss),
            r.frames_per_s
        );
    }
    let Some(r) = &meta.report else {
        return s;
    };
    let _ = writeln!(
        s,
        "\nHeld out: {} frames from {} houses with unseen asset variants: {}.\n",
        r.frames,
        meta.val_frames.as_ref().map_or(0, |v| v.houses),
        r.summary()
    );
    let _ = writeln!(
        s,
        "| category | target | AP ≤ 1 m | positives | AP in view | positives |\n|---|---|---|---|---|---|"
    );
    let ap = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.3}"));
    for c in &r.categories {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            c.name,
            if c.target { "yes" } else { "" },
            ap(c.near_ap),
            c.near_positives,
            ap(c.in_view_ap),
            c.in_view_positives
        );
    }
    s
}
