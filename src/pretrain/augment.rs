//! Augmentation of training frames (never of held-out or early-stop frames): per-frame colour
//! jitter and small translations, drawn from the run's seeded generator after the mirroring
//! draw, so a run is the same on every machine and a run without augmentation draws exactly
//! what it drew before augmentation existed.
//!
//! * **colour**: brightness, contrast (around the frame's mean grey) and saturation (towards
//!   the pixel's grey) factors drawn from `[1 − colour, 1 + colour]`, a gain per channel from
//!   `[1 − colour/2, 1 + colour/2]`; no label changes.
//! * **shift**: the picture moves by whole pixels `dx, dy` drawn from `[−m, m]`,
//!   `m = round(shift · S)`, the edge rows/columns repeated into the gap. Labels stay as they
//!   are: the recipe's `shift` (1/16) moves a 64×64 frame by at most 4 px, a quarter of a
//!   16-px cell of the 4 × 4 label grid (the same at 96×96 with 6 × 6 cells), so every cell
//!   still holds at least three quarters of its own columns (rows) and its majority class and
//!   mean depth change only where it straddles a boundary; presence can only be wrong for an
//!   object seen solely in the outer `m` pixels. Larger shifts are refused (`validate`).

use super::PretrainError;
use rand::Rng;
use serde::{Deserialize, Serialize};
use tch::{Kind, Tensor};

/// The largest `shift` accepted: an eighth of the frame (half a cell of a 4 × 4 grid).
pub const MAX_SHIFT: f64 = 0.125;

/// Strength of each training-frame augmentation (0: off). The default is all off, which is
/// also what an `encoder.json` made before augmentation existed means.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Augment {
    /// Colour jitter strength, in [0, 1).
    pub colour: f64,
    /// Largest translation as a fraction of the frame side, in [0, [`MAX_SHIFT`]].
    pub shift: f64,
}

/// The recipe's colour strength (`--augment colour`).
pub const DEFAULT_COLOUR: f64 = 0.3;
/// The recipe's shift (`--augment shift`): 4 px of a 64-px frame.
pub const DEFAULT_SHIFT: f64 = 0.0625;

/// One frame's drawn augmentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jitter {
    /// Brightness factor.
    pub brightness: f64,
    /// Contrast factor around the frame's mean grey.
    pub contrast: f64,
    /// Saturation factor (0 would be grey).
    pub saturation: f64,
    /// Gain of each channel.
    pub gain: [f64; 3],
    /// Rightward shift (pixels).
    pub dx: i64,
    /// Downward shift (pixels).
    pub dy: i64,
}

impl Jitter {
    /// No change.
    pub const NONE: Jitter = Jitter {
        brightness: 1.0,
        contrast: 1.0,
        saturation: 1.0,
        gain: [1.0; 3],
        dx: 0,
        dy: 0,
    };
}

impl Augment {
    /// Whether nothing is augmented.
    pub fn is_off(&self) -> bool {
        self.colour == 0.0 && self.shift == 0.0
    }

    /// Checks both strengths.
    ///
    /// # Errors
    /// [`PretrainError::Config`] for a strength out of range.
    pub fn validate(&self) -> Result<(), PretrainError> {
        let bad = |why: &str| {
            Err(PretrainError::Config {
                field: "augment",
                value: format!("{self:?}"),
                why: why.into(),
            })
        };
        if !(0.0..1.0).contains(&self.colour) {
            return bad("colour must be in [0, 1)");
        }
        if !(0.0..=MAX_SHIFT).contains(&self.shift) {
            return bad("shift must be in [0, 0.125] (an eighth of the frame)");
        }
        Ok(())
    }

    /// Parses `--augment`: `none`, or a comma-separated list of `colour` and `shift`, each
    /// optionally `=STRENGTH` (defaults [`DEFAULT_COLOUR`], [`DEFAULT_SHIFT`]).
    ///
    /// # Errors
    /// [`PretrainError::Config`] naming the item that does not parse, or a bad strength.
    pub fn parse(text: &str) -> Result<Augment, PretrainError> {
        let mut a = Augment::default();
        for item in text.split(',').map(str::trim) {
            let (name, value) = match item.split_once('=') {
                Some((n, v)) => (n.trim(), Some(v.trim())),
                None => (item, None),
            };
            let bad = || PretrainError::Config {
                field: "augment",
                value: item.to_string(),
                why: "expected none, or colour[=X] and/or shift[=X], comma-separated".into(),
            };
            let strength = |default: f64| match value {
                Some(v) => v.parse::<f64>().map_err(|_| bad()),
                None => Ok(default),
            };
            match name {
                "none" if value.is_none() => {}
                "colour" | "color" => a.colour = strength(DEFAULT_COLOUR)?,
                "shift" => a.shift = strength(DEFAULT_SHIFT)?,
                _ => return Err(bad()),
            }
        }
        a.validate()?;
        Ok(a)
    }

    /// The largest shift in pixels on a `side`-pixel frame.
    pub fn max_shift_px(&self, side: i64) -> i64 {
        (self.shift * side as f64).round() as i64
    }

    /// Draws one frame's augmentation for a `side`-pixel frame (nothing is drawn for a
    /// strength of 0).
    pub fn draw<R: Rng>(&self, side: i64, rng: &mut R) -> Jitter {
        let mut j = Jitter::NONE;
        if self.colour > 0.0 {
            let c = self.colour;
            let mut factor = |half: f64| 1.0 + rng.random_range(-half..=half);
            j.brightness = factor(c);
            j.contrast = factor(c);
            j.saturation = factor(c);
            j.gain = [factor(c / 2.0), factor(c / 2.0), factor(c / 2.0)];
        }
        let m = self.max_shift_px(side);
        if m > 0 {
            j.dx = rng.random_range(-m..=m);
            j.dy = rng.random_range(-m..=m);
        }
        j
    }
}

/// `[B, 3, H, W] u8` frames with frame i augmented by `jitters[i]` (a new tensor; `images` is
/// not changed).
pub fn apply(images: &Tensor, jitters: &[Jitter]) -> Tensor {
    let size = images.size();
    let (b, h, w) = (size[0], size[2], size[3]);
    assert_eq!(b as usize, jitters.len(), "one jitter per frame");
    let mut out = images.shallow_clone();
    if jitters.iter().any(|j| j.dx != 0 || j.dy != 0) {
        // source row/column of every output pixel, clamped: the edges are repeated
        let source = |len: i64, by: fn(&Jitter) -> i64| {
            let shifts: Vec<i64> = jitters.iter().map(by).collect();
            (Tensor::arange(len, tch::kind::INT64_CPU).view([1, len])
                - Tensor::of_slice(&shifts).view([b, 1]))
            .clamp(0, len - 1)
        };
        let rows = source(h, |j| j.dy)
            .view([b, 1, h, 1])
            .expand(&[b, 3, h, w], false);
        let cols = source(w, |j| j.dx)
            .view([b, 1, 1, w])
            .expand(&[b, 3, h, w], false);
        out = out.gather(2, &rows, false).gather(3, &cols, false);
    }
    let colour = |f: fn(&Jitter) -> f64| {
        Tensor::of_slice(&jitters.iter().map(|j| f(j) as f32).collect::<Vec<_>>())
            .view([b, 1, 1, 1])
    };
    if jitters
        .iter()
        .any(|j| j.brightness != 1.0 || j.contrast != 1.0 || j.saturation != 1.0)
        || jitters.iter().any(|j| j.gain != [1.0; 3])
    {
        let x = out.to_kind(Kind::Float) / 255.0;
        let luma = Tensor::of_slice(&[0.299f32, 0.587, 0.114]).view([1, 3, 1, 1]);
        let grey = (&x * luma).sum_dim_intlist(&[1][..], true, Kind::Float);
        let x = &grey + (&x - &grey) * colour(|j| j.saturation);
        let mean = grey.mean_dim(&[1, 2, 3][..], true, Kind::Float);
        let x = &mean + (x - &mean) * colour(|j| j.contrast);
        let gains: Vec<f32> = jitters
            .iter()
            .flat_map(|j| j.gain.map(|g| (g * j.brightness) as f32))
            .collect();
        let x = x * Tensor::of_slice(&gains).view([b, 3, 1, 1]);
        out = (x.clamp(0.0, 1.0) * 255.0).round().to_kind(Kind::Uint8);
    }
    out
}
