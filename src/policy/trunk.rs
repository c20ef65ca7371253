//! The visual trunk and the image pipeline in front of it.
//!
//! [`prepare_images`] turns frames into what the rollout buffer stores for a from-scratch CNN:
//! `[B, 3, S, S] u8`, resized with bilinear interpolation (aspect not kept, as the official
//! `ScaleBothSides`) and flipped left–right for mirrored episodes. The CNN normalises
//! (`/255`, then `(x − mean) / std`) inside its forward pass, so the rollout and the PPO update
//! see the same input. A pretrained trunk runs once per env step on the same pipeline and the
//! buffer stores its `[B, C, g, g]` features instead.

use super::config::{NetConfig, Normalisation, TrunkConfig};
use super::PolicyError;
use crate::env::Obs;
use tch::nn::{self, Module};
use tch::{Device, Kind, Tensor};

/// Frames → `[B, 3, S, S] u8`, resized to `size` and mirrored where `mirror[i]`.
///
/// # Errors
/// [`PolicyError::BadObs`] when a frame's buffer does not match its width and height.
pub(crate) fn prepare_images(
    obs: &[&Obs],
    mirror: &[bool],
    size: i64,
    device: Device,
) -> Result<Tensor, PolicyError> {
    assert_eq!(obs.len(), mirror.len(), "one mirror flag per observation");
    let mut out = Vec::with_capacity(obs.len());
    for (index, (o, &flip)) in obs.iter().zip(mirror).enumerate() {
        if o.width == 0 || o.height == 0 || o.rgb.len() != o.width * o.height * 3 {
            return Err(PolicyError::BadObs {
                index,
                why: format!(
                    "RGB buffer of {} bytes for a {}x{} frame",
                    o.rgb.len(),
                    o.width,
                    o.height
                ),
            });
        }
        let hwc = Tensor::of_slice(&o.rgb).view([o.height as i64, o.width as i64, 3]);
        let mut chw = hwc.permute(&[2, 0, 1]).unsqueeze(0).to_device(device);
        if o.height as i64 != size || o.width as i64 != size {
            chw = chw
                .to_kind(Kind::Float)
                .upsample_bilinear2d(&[size, size], false, None, None)
                .round()
                .clamp(0.0, 255.0)
                .to_kind(Kind::Uint8);
        }
        if flip {
            chw = chw.flip(&[3]);
        }
        out.push(chw);
    }
    Ok(Tensor::cat(&out, 0))
}

/// The convolutions of a from-scratch CNN trunk (`conv0`, `conv1`, … under `p`; padding
/// `kernel / 2`), shared with the encoder pretraining.
pub(crate) fn build_convs(p: &nn::Path, layers: &[super::ConvLayer]) -> Vec<nn::Conv2D> {
    let mut c_in = 3;
    layers
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let conv = nn::conv2d(
                p / format!("conv{i}"),
                c_in,
                l.out_channels,
                l.kernel,
                nn::ConvConfig {
                    stride: l.stride,
                    padding: l.kernel / 2,
                    ..Default::default()
                },
            );
            c_in = l.out_channels;
            conv
        })
        .collect()
}

/// Normalised input → feature map: each convolution followed by a ReLU.
pub(crate) fn conv_stack(convs: &[nn::Conv2D], x: Tensor) -> Tensor {
    convs.iter().fold(x, |x, c| c.forward(&x).relu())
}

/// `[B, 3, S, S] u8` → normalised float.
pub(crate) fn normalise(images: &Tensor, n: &Normalisation) -> Tensor {
    let dev = images.device();
    let to = |v: [f64; 3]| {
        Tensor::of_slice(&v.map(|x| x as f32))
            .view([1, 3, 1, 1])
            .to_device(dev)
    };
    (images.to_kind(Kind::Float) / 255.0 - to(n.mean)) / to(n.std)
}

/// Runs a frozen module on `[B, 3, S, S] u8` images, without gradients.
fn run_frozen(
    module: &tch::CModule,
    norm: &Normalisation,
    images: &Tensor,
) -> Result<Tensor, PolicyError> {
    tch::no_grad(|| {
        module
            .forward_ts(&[normalise(images, norm)])
            .map_err(PolicyError::torch("running the pretrained trunk"))
    })
}

/// The from-scratch CNN or the frozen module.
#[derive(Debug)]
pub(crate) enum Trunk {
    /// Convolutions (ReLU after each), trained with the network.
    Cnn {
        /// The layers.
        convs: Vec<nn::Conv2D>,
        /// Input normalisation.
        norm: Normalisation,
    },
    /// A frozen TorchScript module.
    Pretrained {
        /// The module (eval mode).
        module: tch::CModule,
        /// Input normalisation.
        norm: Normalisation,
        /// Expected output `[channels, grid, grid]`.
        shape: [i64; 3],
        /// Its frozen heads, if the encoder folder has them.
        detector: Option<Detector>,
    },
}

/// Reads a TorchScript file, checks it against the hash a config recorded (`field` names that
/// record in the error; a config without one gets it filled in), and loads it in eval mode.
fn load_frozen(
    path: &std::path::Path,
    recorded: &mut Option<String>,
    field: &str,
    device: Device,
) -> Result<tch::CModule, PolicyError> {
    let found = crate::io::locate(path)?;
    let bytes = std::fs::read(&found).map_err(|error| crate::io::IoError { path: found, error })?;
    let hash = crate::hash::fnv1a_hex(&bytes);
    if let Some(r) = recorded {
        if *r != hash {
            return Err(PolicyError::BadConfig {
                field: field.into(),
                value: r.clone(),
                why: format!("{} now hashes to {hash}: a different file", path.display()),
            });
        }
    }
    *recorded = Some(hash);
    let mut module = tch::CModule::load_data_on_device(&mut bytes.as_slice(), device)
        .map_err(PolicyError::torch(format!("loading {}", path.display())))?;
    module.set_eval();
    Ok(module)
}

/// A pretrained encoder's frozen heads, read for the episode's target (see
/// [`super::DetectorConfig`]).
#[derive(Debug)]
pub(crate) struct Detector {
    module: tch::CModule,
    /// Category index in the heads' order of each ObjectNav target (official order).
    index: Tensor,
    /// Categories N, cell classes M, grid side g.
    n: i64,
    m: i64,
    g: i64,
}

impl Detector {
    /// Loads the heads of `d` and checks them on `features` (the trunk's output on a probe).
    fn load(
        d: &mut super::DetectorConfig,
        features: &Tensor,
        device: Device,
    ) -> Result<Detector, PolicyError> {
        let module = load_frozen(
            &d.path,
            &mut d.file_fnv1a,
            "trunk.detector.file_fnv1a",
            device,
        )?;
        let (n, m, g) = (d.categories.len() as i64, d.classes, features.size()[2]);
        let mut index = Vec::with_capacity(crate::house::TARGET_CATEGORIES.len());
        for t in crate::house::TARGET_CATEGORIES {
            match d.categories.iter().position(|c| c == t) {
                Some(k) if (k as i64) < m => index.push(k as i64),
                _ => {
                    return Err(PolicyError::BadConfig {
                        field: "trunk.detector.categories".into(),
                        value: format!("{} categories", d.categories.len()),
                        why: format!("the ObjectNav target {t} is not among the first {m} classes"),
                    })
                }
            }
        }
        let out = tch::no_grad(|| module.forward_ts(&[features]))
            .map_err(PolicyError::torch("running the detector"))?;
        if out.size()[1..] != [2 * n + m * g * g] {
            return Err(PolicyError::BadConfig {
                field: "trunk.detector".into(),
                value: format!("{n} categories, {m} classes"),
                why: format!(
                    "{} gives {:?} for a {g}x{g} feature map",
                    d.path.display(),
                    out.size()
                ),
            });
        }
        Ok(Detector {
            module,
            index: Tensor::of_slice(&index).to_device(device),
            n,
            m,
            g,
        })
    }

    /// `[B, C, g, g]` features and `[B]` ObjectNav targets → `[B, 2 + g²]`: the target's
    /// "within 1 m" and "in view" logits and its cell-logit map, without gradients.
    pub(crate) fn read(&self, features: &Tensor, targets: &Tensor) -> Tensor {
        tch::no_grad(|| {
            let out = self
                .module
                .forward_ts(&[features])
                .expect("the detector ran on a probe of this shape");
            let k = self.index.index_select(0, targets).unsqueeze(1);
            let near = out.gather(1, &k, false);
            let in_view = out.gather(1, &(&k + self.n), false);
            let gg = self.g * self.g;
            let cells = out
                .narrow(1, 2 * self.n, self.m * gg)
                .view([-1, self.m, gg])
                .gather(1, &k.unsqueeze(2).expand(&[-1, 1, gg], false), false)
                .squeeze_dim(1);
            Tensor::cat(&[near, in_view, cells], 1)
        })
    }
}

impl Trunk {
    /// Builds the trunk; a pretrained one is loaded from its file and checked: output shape,
    /// and the file hash when the config records one (else it is filled in).
    ///
    /// # Errors
    /// The TorchScript file is missing, unreadable, differs from the recorded hash, or gives
    /// another output shape than configured.
    pub(crate) fn new(p: &nn::Path, cfg: &mut NetConfig) -> Result<Trunk, PolicyError> {
        let image_size = cfg.image_size;
        match &mut cfg.trunk {
            TrunkConfig::Cnn {
                layers,
                normalisation,
            } => Ok(Trunk::Cnn {
                convs: build_convs(p, layers),
                norm: *normalisation,
            }),
            TrunkConfig::Pretrained {
                path,
                channels,
                grid,
                normalisation,
                file_fnv1a,
                detector,
            } => {
                let module = load_frozen(path, file_fnv1a, "trunk.file_fnv1a", p.device())?;
                let probe =
                    Tensor::zeros(&[1, 3, image_size, image_size], (Kind::Uint8, p.device()));
                let got = run_frozen(&module, normalisation, &probe)?;
                if got.size()[1..] != [*channels, *grid, *grid] {
                    return Err(PolicyError::BadConfig {
                        field: "trunk".into(),
                        value: format!("channels {channels}, grid {grid}"),
                        why: format!(
                            "{} maps a {image_size}x{image_size} image to {:?}",
                            path.display(),
                            got.size()
                        ),
                    });
                }
                let detector = match detector {
                    Some(d) => Some(Detector::load(d, &got, p.device())?),
                    None => None,
                };
                Ok(Trunk::Pretrained {
                    module,
                    norm: *normalisation,
                    shape: [*channels, *grid, *grid],
                    detector,
                })
            }
        }
    }

    /// The frozen detector, for a pretrained trunk that has one.
    pub(crate) fn detector(&self) -> Option<&Detector> {
        match self {
            Trunk::Pretrained { detector, .. } => detector.as_ref(),
            Trunk::Cnn { .. } => None,
        }
    }

    /// For a pretrained trunk: `[B, 3, S, S] u8` images → `[B, C, g, g]` features, without
    /// gradients. For a CNN: `None` (its input is the images themselves).
    ///
    /// # Errors
    /// The module fails on the input.
    pub(crate) fn frozen_features(&self, images: &Tensor) -> Result<Option<Tensor>, PolicyError> {
        match self {
            Trunk::Cnn { .. } => Ok(None),
            Trunk::Pretrained { module, norm, .. } => run_frozen(module, norm, images).map(Some),
        }
    }

    /// What the network stores per step, as `[B, …]`: images for a CNN, features for a
    /// pretrained trunk. Exposed for shape checks.
    pub(crate) fn stored_shape(cfg: &NetConfig) -> Vec<i64> {
        match &cfg.trunk {
            TrunkConfig::Cnn { .. } => vec![3, cfg.image_size, cfg.image_size],
            TrunkConfig::Pretrained { channels, grid, .. } => vec![*channels, *grid, *grid],
        }
    }

    /// Stored input `[B, …]` → feature map `[B, C, g, g]` (the CNN runs here, with gradients;
    /// pretrained features pass through).
    pub(crate) fn forward(&self, stored: &Tensor) -> Tensor {
        match self {
            Trunk::Cnn { convs, norm } => conv_stack(convs, normalise(stored, norm)),
            Trunk::Pretrained { shape, .. } => {
                debug_assert_eq!(stored.size()[1..], shape[..]);
                stored.shallow_clone()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::config::{EncoderKind, Preset, CLIP_NORMALISATION};
    use crate::task::TaskKind;

    fn frame(w: usize, h: usize) -> Obs {
        let mut rgb = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            for x in 0..w {
                rgb.extend_from_slice(&[(x * 10) as u8, (y * 10) as u8, 7]);
            }
        }
        Obs {
            depth: Vec::new(),
            rgb,
            width: w,
            height: h,
            target: Some(3),
        }
    }

    #[test]
    fn images_are_resized_mirrored_and_checked() {
        tch::set_num_threads(1);
        let a = frame(8, 6);
        let same = prepare_images(&[&frame(4, 4)], &[false], 4, Device::Cpu).unwrap();
        assert_eq!(same.size(), vec![1, 3, 4, 4]);
        assert_eq!(same.int64_value(&[0, 0, 2, 3]), 30, "no resize: red = 10·x");
        assert_eq!(same.int64_value(&[0, 1, 2, 3]), 20, "green = 10·y");
        let both = prepare_images(&[&a, &a], &[false, true], 16, Device::Cpu).unwrap();
        assert_eq!(both.size(), vec![2, 3, 16, 16]);
        assert_eq!(both.kind(), Kind::Uint8);
        assert!(both.get(1).equal(&both.get(0).flip(&[2])), "mirrored copy");
        let mut bad = frame(4, 4);
        bad.rgb.pop();
        let e = prepare_images(&[&a, &bad], &[false, false], 4, Device::Cpu).unwrap_err();
        assert!(e.to_string().starts_with("observation 1"), "{e}");
    }

    #[test]
    fn cnn_trunks_give_the_configured_feature_maps() {
        tch::set_num_threads(1);
        for preset in [Preset::Paper, Preset::Cpu] {
            let mut cfg = NetConfig::preset(preset, TaskKind::ObjectNav, EncoderKind::Codebook);
            let vs = nn::VarStore::new(Device::Cpu);
            let trunk =
                crate::policy::seeded(0, || Trunk::new(&(vs.root() / "trunk"), &mut cfg)).unwrap();
            let s = cfg.image_size;
            let x = Tensor::zeros(&[2, 3, s, s], (Kind::Uint8, Device::Cpu));
            assert!(trunk.frozen_features(&x).unwrap().is_none());
            let (c, g) = cfg.feature_map();
            assert_eq!(trunk.forward(&x).size(), vec![2, c, g, g], "{preset:?}");
            assert_eq!(Trunk::stored_shape(&cfg), vec![3, s, s]);
        }
    }

    #[test]
    fn normalisation_uses_the_recorded_statistics() {
        let x = Tensor::full(&[1, 3, 1, 1], 255, (Kind::Uint8, Device::Cpu));
        let y: Vec<f32> = Vec::from(&normalise(&x, &CLIP_NORMALISATION));
        for (c, &v) in y.iter().enumerate() {
            let expect = (1.0 - CLIP_NORMALISATION.mean[c]) / CLIP_NORMALISATION.std[c];
            assert!((f64::from(v) - expect).abs() < 1e-5);
        }
    }
}
