//! The encoder network ([`EncoderNet`]): the trunk (the policy's kind of stride-2 CNN) and its
//! presence, cell and depth heads, their losses, and the trunk and heads traced to TorchScript
//! with their weights baked in.

use super::frames::FrameTensors;
use super::{LossWeights, PretrainConfig, PretrainError};
use crate::policy::trunk::{build_convs, conv_stack, normalise};
use crate::policy::{ConvLayer, Normalisation, CLIP_NORMALISATION};
use tch::nn::{self, Module};
use tch::{Device, Kind, Reduction, Tensor};

/// The trunk and its three heads.
#[derive(Debug)]
pub struct EncoderNet {
    pub(super) vs: nn::VarStore,
    convs: Vec<nn::Conv2D>,
    presence: nn::Linear,
    cells: nn::Conv2D,
    depth: nn::Conv2D,
    pub(super) norm: Normalisation,
    layers: Vec<ConvLayer>,
    categories: i64,
}

/// The heads' outputs for a batch.
pub(super) struct Heads {
    pub(super) near: Tensor,
    pub(super) in_view: Tensor,
    pub(super) cells: Tensor,
    pub(super) depth: Tensor,
}

/// One batch's losses (scalars), weighted total first.
pub(super) struct Losses {
    pub(super) total: Tensor,
    pub(super) parts: [Tensor; 4],
}

impl EncoderNet {
    /// A freshly initialised encoder for `categories` categories and `classes` cell classes,
    /// parameters drawn from `seed`.
    pub fn new(cfg: &PretrainConfig, categories: usize, classes: usize) -> EncoderNet {
        crate::policy::seeded(cfg.seed, || {
            let vs = nn::VarStore::new(Device::Cpu);
            let root = vs.root();
            let convs = build_convs(&(&root / "trunk"), &cfg.layers);
            let c = cfg.layers.last().map_or(3, |l| l.out_channels);
            let categories = categories as i64;
            let head =
                |name: &str, out| nn::conv2d(&root / name, c, out, 1, nn::ConvConfig::default());
            let presence = nn::linear(
                &root / "presence",
                2 * c,
                2 * categories,
                Default::default(),
            );
            let cells = head("cells", classes as i64);
            let depth = head("depth", 1);
            EncoderNet {
                vs,
                convs,
                presence,
                cells,
                depth,
                norm: CLIP_NORMALISATION,
                layers: cfg.layers.clone(),
                categories,
            }
        })
    }

    /// `[B, 3, S, S] u8` → the trunk's `[B, C, g, g]` features.
    pub fn features(&self, images: &Tensor) -> Tensor {
        conv_stack(&self.convs, normalise(images, &self.norm))
    }

    pub(super) fn heads(&self, f: &Tensor) -> Heads {
        let pooled = Tensor::cat(
            &[
                f.mean_dim(&[2, 3][..], false, Kind::Float),
                f.amax(&[2, 3], false),
            ],
            1,
        );
        let p = self.presence.forward(&pooled);
        let c = self.categories;
        Heads {
            near: p.narrow(1, 0, c),
            in_view: p.narrow(1, c, c),
            cells: self.cells.forward(f),
            depth: self.depth.forward(f).squeeze_dim(1),
        }
    }

    pub(super) fn losses(&self, b: &FrameTensors, w: &LossWeights) -> Losses {
        let h = self.heads(&self.features(&b.images));
        let bce = |logits: &Tensor, target: &Tensor| {
            logits.binary_cross_entropy_with_logits::<Tensor>(target, None, None, Reduction::Mean)
        };
        let near = bce(&h.near, &b.near);
        let in_view = bce(&h.in_view, &b.in_view);
        let cells =
            h.cells
                .cross_entropy_loss::<Tensor>(&b.cells, None, Reduction::Mean, -100, 0.0);
        let depth = (h.depth.smooth_l1_loss(&b.depth, Reduction::None, 1.0) * &b.depth_mask)
            .sum(Kind::Float)
            / b.depth_mask.sum(Kind::Float).clamp_min(1.0);
        let total = &near * w.near + &in_view * w.in_view + &cells * w.cells + &depth * w.depth;
        Losses {
            total,
            parts: [near, in_view, cells, depth],
        }
    }

    /// The trunk as TorchScript: normalised `[B, 3, S, S]` float → `[B, C, g, g]`, its weights
    /// baked in as constants (so nothing in it can be trained).
    ///
    /// # Errors
    /// libtorch fails to trace.
    pub fn trace_trunk(&self, side: i64) -> Result<tch::CModule, PretrainError> {
        let weights: Vec<(Tensor, Option<Tensor>)> = self
            .convs
            .iter()
            .map(|c| {
                (
                    c.ws.detach().copy(),
                    c.bs.as_ref().map(|b| b.detach().copy()),
                )
            })
            .collect();
        let layers = self.layers.clone();
        let example = Tensor::zeros(&[1, 3, side, side], (Kind::Float, Device::Cpu));
        let module = tch::no_grad(|| {
            tch::CModule::create_by_tracing("Trunk", "forward", &[example], &mut |x| {
                let y = weights
                    .iter()
                    .zip(&layers)
                    .fold(x[0].shallow_clone(), |y, ((w, b), l)| {
                        y.conv2d(
                            w,
                            b.as_ref(),
                            &[l.stride, l.stride],
                            &[l.kernel / 2, l.kernel / 2],
                            &[1, 1],
                            1,
                        )
                        .relu()
                    });
                vec![y]
            })
        })?;
        Ok(module)
    }
}

impl EncoderNet {
    /// The presence and cell heads as TorchScript (the goal detector): the trunk's
    /// `[B, C, g, g]` features → `[B, 2·N + M·g·g]` (N "within 1 m" logits, N "in view"
    /// logits, then the M cell-class logit maps flattened class by class), weights baked in.
    ///
    /// # Errors
    /// libtorch fails to trace.
    pub fn trace_heads(&self, grid: i64) -> Result<tch::CModule, PretrainError> {
        let c = self.layers.last().map_or(3, |l| l.out_channels);
        let copy = |t: &Tensor| t.detach().copy();
        let (pw, pb) = (copy(&self.presence.ws), self.presence.bs.as_ref().map(copy));
        let (cw, cb) = (copy(&self.cells.ws), self.cells.bs.as_ref().map(copy));
        let example = Tensor::zeros(&[1, c, grid, grid], (Kind::Float, Device::Cpu));
        let module = tch::no_grad(|| {
            tch::CModule::create_by_tracing("Heads", "forward", &[example], &mut |x| {
                let f = &x[0];
                let pooled = Tensor::cat(
                    &[
                        f.mean_dim(&[2, 3][..], false, Kind::Float),
                        f.amax(&[2, 3], false),
                    ],
                    1,
                );
                let presence = pooled.linear(&pw, pb.as_ref());
                let cells = f.conv2d(&cw, cb.as_ref(), &[1, 1], &[0, 0], &[1, 1], 1);
                vec![Tensor::cat(&[presence, cells.flatten(1, -1)], 1)]
            })
        })?;
        Ok(module)
    }
}
