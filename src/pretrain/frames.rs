//! A frames dataset as tensors ([`FrameTensors`]): every complete shard loaded at once, and the
//! batches training and evaluation take from it, mirrored where asked (labels with the pixels).

use super::PretrainError;
use crate::dataset::{Dataset, Shard};
use tch::{Kind, Tensor};

/// A whole frames dataset as tensors (`N` frames, `C` categories, `G × G` cells).
#[derive(Debug)]
pub struct FrameTensors {
    /// `[N, 3, H, W] u8`.
    pub images: Tensor,
    /// Visible within 1 m, `[N, C] f32` multi-hot.
    pub near: Tensor,
    /// In view at any distance, `[N, C] f32` multi-hot.
    pub in_view: Tensor,
    /// Cell classes, `[N, G, G] i64`.
    pub cells: Tensor,
    /// Mean cell depth (m), `[N, G, G] f32`.
    pub depth: Tensor,
    /// 1 where at least half of a cell's pixels have a valid depth, `[N, G, G] f32`.
    pub depth_mask: Tensor,
}

impl FrameTensors {
    /// Every complete shard of `ds`, in shard order.
    ///
    /// # Errors
    /// A damaged shard, or a dataset without a complete shard.
    pub fn load(ds: &Dataset) -> Result<FrameTensors, PretrainError> {
        let shards = ds.complete_shards()?;
        if shards.is_empty() {
            return Err(PretrainError::Shape {
                path: ds.dir.clone(),
                why: "no complete shard (run `promptnav dataset frames` first)".into(),
            });
        }
        let parts = shards
            .iter()
            .map(|&k| ds.read_shard(k).map(|s| Self::from_shard(&s, ds)))
            .collect::<Result<Vec<_>, _>>()?;
        let cat = |f: fn(&FrameTensors) -> &Tensor| {
            Tensor::cat(&parts.iter().map(f).collect::<Vec<_>>(), 0)
        };
        Ok(FrameTensors {
            images: cat(|p| &p.images),
            near: cat(|p| &p.near),
            in_view: cat(|p| &p.in_view),
            cells: cat(|p| &p.cells),
            depth: cat(|p| &p.depth),
            depth_mask: cat(|p| &p.depth_mask),
        })
    }

    fn from_shard(s: &Shard, ds: &Dataset) -> FrameTensors {
        let n = s.len() as i64;
        let c = ds.meta.labels.num_categories() as i64;
        let g = i64::from(ds.meta.config.grid);
        let grid = |v: &[f32]| Tensor::of_slice(v).view([n, g, g]);
        let cells: Vec<i64> = s.cells.iter().map(|&x| i64::from(x)).collect();
        let valid = grid(&s.depth_valid);
        FrameTensors {
            images: Tensor::of_slice(&s.rgb)
                .view([n, s.height as i64, s.width as i64, 3])
                .permute(&[0, 3, 1, 2])
                .contiguous(),
            near: Tensor::of_slice(&s.near).view([n, c]).to_kind(Kind::Float),
            in_view: Tensor::of_slice(&s.in_view)
                .view([n, c])
                .to_kind(Kind::Float),
            cells: Tensor::of_slice(&cells).view([n, g, g]),
            depth: grid(&s.depth_m),
            depth_mask: valid.ge(0.5).to_kind(Kind::Float),
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.images.size()[0] as usize
    }

    /// Whether there is no frame.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The frames at `index` (a `[B] i64` tensor), mirrored where `flip` (`[B] bool`) is set.
    pub(super) fn batch(&self, index: &Tensor, flip: Option<&Tensor>) -> FrameTensors {
        let pick = |t: &Tensor| t.index_select(0, index);
        let b = FrameTensors {
            images: pick(&self.images),
            near: pick(&self.near),
            in_view: pick(&self.in_view),
            cells: pick(&self.cells),
            depth: pick(&self.depth),
            depth_mask: pick(&self.depth_mask),
        };
        let Some(flip) = flip else { return b };
        let mirror = |t: &Tensor| {
            let shape: Vec<i64> = std::iter::once(-1)
                .chain(std::iter::repeat_n(1, t.dim() - 1))
                .collect();
            let last = t.dim() as i64 - 1;
            t.flip(&[last]).where_self(&flip.view(&shape[..]), t)
        };
        FrameTensors {
            images: mirror(&b.images),
            cells: mirror(&b.cells),
            depth: mirror(&b.depth),
            depth_mask: mirror(&b.depth_mask),
            ..b
        }
    }
}
