//! Pretraining on hand-made tensors: average precision by hand, mirroring moves the labels
//! with the pixels, augmentation is seeded, moves/recolours pixels but no label and never
//! reaches held-out frames, early stopping keeps the lowest-loss epoch, a tiny run lowers its
//! loss and learns a presence label, the traced trunk computes exactly what the trained trunk
//! does, and the shipped `encoder.json` (made before augmentation) still reads.

use super::fit::train_batch;
use super::*;
use crate::policy::trunk::normalise;
use crate::policy::CLIP_NORMALISATION;
use rand::Rng;
use tch::{Device, Kind, Tensor};

#[test]
fn average_precision_matches_a_hand_computation() {
    // ranks 1..4 hold labels T F T F: AP = (1/1 + 2/3) / 2
    let ap = average_precision(&[0.9, 0.8, 0.7, 0.6], &[true, false, true, false]).unwrap();
    assert!((ap - (1.0 + 2.0 / 3.0) / 2.0).abs() < 1e-12, "{ap}");
    // a perfect ranking scores 1 whatever the order of the input
    let ap = average_precision(&[0.1, 0.9, 0.2, 0.8], &[false, true, false, true]).unwrap();
    assert_eq!(ap, 1.0);
    // the worst ranking of 1 positive among 4 scores 1/4
    let ap = average_precision(&[0.9, 0.8, 0.7, 0.1], &[false, false, false, true]).unwrap();
    assert!((ap - 0.25).abs() < 1e-12);
    assert_eq!(average_precision(&[0.5, 0.4], &[false, false]), None);
}

#[test]
fn layers_parse_and_configs_are_checked() {
    let l = parse_layers("32k5s2, 64k3s1").unwrap();
    assert_eq!(
        l,
        vec![
            ConvLayer {
                out_channels: 32,
                kernel: 5,
                stride: 2
            },
            ConvLayer {
                out_channels: 64,
                kernel: 3,
                stride: 1
            }
        ]
    );
    let e = parse_layers("32k5s2,64x3").unwrap_err().to_string();
    assert!(e.contains("64x3"), "{e}");
    let d = PretrainConfig::default();
    assert_eq!(
        d.feature_map(64),
        (128, 4),
        "the cpu preset's 128 × 4 × 4 map"
    );
    d.validate().unwrap();
    let bad = PretrainConfig {
        learning_rate: f64::NAN,
        ..d.clone()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("learning_rate"));
    let bad = PretrainConfig {
        layers: vec![],
        ..d
    };
    assert!(bad.validate().unwrap_err().to_string().contains("layers"));
}

/// `n` 16 × 16 frames on a dark noisy background; frame i has a red 6 × 6 square in its left
/// half when i is even (category 0 near and in view; the left cells of a 2 × 2 grid are class
/// 0, the others class 2 = "floor"), else a blue one on the right (category 1, right cells
/// class 1). Depth is 1 m on the square's cells and 2 m elsewhere.
fn squares(n: i64) -> FrameTensors {
    let mut rgb = vec![0u8; (n * 16 * 16 * 3) as usize];
    let (mut near, mut cells, mut depth) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..n {
        let left = i % 2 == 0;
        for y in 0..16i64 {
            for x in 0..16i64 {
                let p = ((i * 256 + y * 16 + x) * 3) as usize;
                let noise = ((i * 7919 + y * 31 + x * 17) % 40) as u8;
                rgb[p..p + 3].copy_from_slice(&[noise, noise, noise]);
                let x0 = if left { 1 } else { 9 };
                if (5..11).contains(&y) && (x0..x0 + 6).contains(&x) {
                    let c = if left { [220, 20, 20] } else { [20, 20, 220] };
                    rgb[p..p + 3].copy_from_slice(&c);
                }
            }
        }
        near.extend(if left { [1.0f32, 0.0] } else { [0.0, 1.0] });
        let (cat, side) = if left {
            (0, [true, false])
        } else {
            (1, [false, true])
        };
        for _row in 0..2 {
            for &on in &side {
                cells.push(if on { cat } else { 2i64 });
                depth.push(if on { 1.0f32 } else { 2.0 });
            }
        }
    }
    let near = Tensor::of_slice(&near).view([n, 2]);
    FrameTensors {
        images: Tensor::of_slice(&rgb)
            .view([n, 16, 16, 3])
            .permute(&[0, 3, 1, 2])
            .contiguous(),
        in_view: near.copy(),
        near,
        cells: Tensor::of_slice(&cells).view([n, 2, 2]),
        depth: Tensor::of_slice(&depth).view([n, 2, 2]),
        depth_mask: Tensor::ones(&[n, 2, 2], (Kind::Float, Device::Cpu)),
    }
}

fn tiny_config() -> PretrainConfig {
    PretrainConfig {
        seed: 5,
        epochs: 30,
        batch_size: 16,
        learning_rate: 3e-3,
        layers: parse_layers("8k3s2,16k3s2,16k3s2").unwrap(),
        threads: 1,
        ..PretrainConfig::default()
    }
}

#[test]
fn mirroring_moves_the_cell_labels_with_the_pixels() {
    let data = squares(2);
    let index = Tensor::of_slice(&[0i64, 1]);
    let b = data.batch(&index, Some(&Tensor::of_slice(&[true, false])));
    assert!(b.images.get(0).equal(&data.images.get(0).flip(&[2])));
    assert!(
        b.images.get(1).equal(&data.images.get(1)),
        "unflipped frame kept"
    );
    // frame 0's square (class 0) moved from the left column of cells to the right one
    assert_eq!(
        Vec::<i64>::from(b.cells.get(0).flatten(0, -1)),
        vec![2, 0, 2, 0]
    );
    assert_eq!(
        Vec::<i64>::from(b.cells.get(1).flatten(0, -1)),
        vec![2, 1, 2, 1]
    );
    assert!(b.near.equal(&data.near), "presence does not move");
}

#[test]
fn a_tiny_run_lowers_its_loss_and_learns_presence() {
    tch::set_num_threads(1);
    let cfg = tiny_config();
    cfg.validate().unwrap();
    let (data, held_out) = (squares(64), squares(16));
    let net = EncoderNet::new(&cfg, 2, 3);
    let before = metrics::mean_loss(&net, &held_out, &cfg.loss_weights);
    let report = HeldOut {
        report: Some(&held_out),
        early_stop: None,
    };
    let fitted = fit(&net, &cfg, &data, report, &mut |_, _, _| {}).unwrap();
    assert_eq!(
        fitted.chosen_epoch, None,
        "no early-stop frames, nothing chosen"
    );
    let history = fitted.history;
    let after = history.last().unwrap().val_loss.unwrap();
    assert!(after < 0.3 * before, "held-out loss {before} → {after}");
    assert!(history.last().unwrap().train_loss < history[0].train_loss);
    let labels = LabelSet {
        categories: vec!["Red".into(), "Blue".into()],
        structure: vec!["Floor".into()],
    };
    let r = metrics::evaluate(&net, &held_out, &labels);
    assert_eq!(r.near_map, 1.0, "{r:?}");
    assert!(r.cell_accuracy > 0.9, "{r:?}");
    assert!(r.depth_mae_m < 0.3, "{r:?}");
    // the same seed trains the same parameters
    let again = EncoderNet::new(&cfg, 2, 3);
    let history2 = fit(&again, &cfg, &data, report, &mut |_, _, _| {})
        .unwrap()
        .history;
    assert_eq!(
        history.last().unwrap().train_loss,
        history2.last().unwrap().train_loss
    );
}

#[test]
fn the_traced_trunk_computes_what_the_trained_trunk_does() {
    tch::set_num_threads(1);
    let cfg = tiny_config();
    let net = EncoderNet::new(&cfg, 2, 3);
    let images = squares(4).images;
    let want = tch::no_grad(|| net.features(&images));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(TRUNK_FILE);
    net.trace_trunk(16).unwrap().save(&path).unwrap();
    let module = tch::CModule::load(&path).unwrap();
    assert!(
        module.named_parameters().unwrap().is_empty(),
        "weights are constants, nothing to train"
    );
    let got = module
        .forward_ts(&[normalise(&images, &CLIP_NORMALISATION)])
        .unwrap();
    assert_eq!(got.size(), vec![4, 16, 2, 2]);
    let diff = (&got - &want).abs().max().double_value(&[]);
    assert!(diff < 1e-5, "traced and trained trunks differ by {diff}");
}

#[test]
fn the_traced_heads_compute_what_the_trained_heads_do() {
    tch::set_num_threads(1);
    let cfg = tiny_config();
    let net = EncoderNet::new(&cfg, 2, 3);
    let images = squares(4).images;
    let (features, want) = tch::no_grad(|| {
        let f = net.features(&images);
        let h = net.heads(&f);
        let want = Tensor::cat(&[h.near, h.in_view, h.cells.flatten(1, -1)], 1);
        (f, want)
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(HEADS_FILE);
    net.trace_heads(2).unwrap().save(&path).unwrap();
    let module = tch::CModule::load(&path).unwrap();
    assert!(module.named_parameters().unwrap().is_empty());
    let got = module.forward_ts(&[&features]).unwrap();
    // 2 near + 2 in view + 3 classes × 2 × 2 cells
    assert_eq!(got.size(), vec![4, 2 + 2 + 3 * 4]);
    let diff = (&got - &want).abs().max().double_value(&[]);
    assert!(diff < 1e-5, "traced and trained heads differ by {diff}");
}

fn same(a: &FrameTensors, b: &FrameTensors) -> bool {
    a.images.equal(&b.images)
        && a.near.equal(&b.near)
        && a.in_view.equal(&b.in_view)
        && a.cells.equal(&b.cells)
        && a.depth.equal(&b.depth)
        && a.depth_mask.equal(&b.depth_mask)
}

fn copy(a: &FrameTensors) -> FrameTensors {
    FrameTensors {
        images: a.images.copy(),
        near: a.near.copy(),
        in_view: a.in_view.copy(),
        cells: a.cells.copy(),
        depth: a.depth.copy(),
        depth_mask: a.depth_mask.copy(),
    }
}

fn chacha(seed: u64) -> rand_chacha::ChaCha8Rng {
    rand::SeedableRng::seed_from_u64(seed)
}

#[test]
fn augment_flags_parse_and_bad_strengths_are_refused() {
    assert_eq!(Augment::parse("none").unwrap(), Augment::default());
    assert!(Augment::parse("none").unwrap().is_off());
    let a = Augment::parse("colour, shift").unwrap();
    assert_eq!(
        (a.colour, a.shift),
        (augment::DEFAULT_COLOUR, augment::DEFAULT_SHIFT)
    );
    assert_eq!(
        a.max_shift_px(64),
        4,
        "the recipe moves a 64-px frame ≤ 4 px"
    );
    let a = Augment::parse("shift=0.125,color=0.1").unwrap();
    assert_eq!((a.colour, a.shift), (0.1, 0.125));
    for bad in ["blur", "shift=0.2", "colour=1", "colour=x", "none=1", ""] {
        let e = Augment::parse(bad).unwrap_err().to_string();
        assert!(e.contains("augment"), "{bad}: {e}");
    }
    let cfg = PretrainConfig {
        augment: Augment {
            colour: -0.1,
            shift: 0.0,
        },
        ..PretrainConfig::default()
    };
    assert!(cfg.validate().unwrap_err().to_string().contains("augment"));
}

#[test]
fn augmentation_is_seeded_changes_pixels_and_no_label() {
    let data = squares(16);
    let chunk: Vec<i64> = (0..16).collect();
    let cfg = PretrainConfig {
        flip: false,
        augment: Augment {
            colour: 0.3,
            shift: 0.125,
        },
        ..tiny_config()
    };
    let before = copy(&data);
    let plain = data.batch(&Tensor::of_slice(&chunk), None);
    let a = train_batch(&data, &chunk, &cfg, 16, &mut chacha(7));
    let b = train_batch(&data, &chunk, &cfg, 16, &mut chacha(7));
    let c = train_batch(&data, &chunk, &cfg, 16, &mut chacha(8));
    assert!(same(&a, &b), "the same seed draws the same augmentation");
    assert!(!a.images.equal(&c.images), "another seed draws another one");
    assert!(!a.images.equal(&plain.images), "pixels change");
    assert_eq!(a.images.kind(), Kind::Uint8);
    let labels_kept = FrameTensors {
        images: plain.images.shallow_clone(),
        ..a
    };
    assert!(same(&labels_kept, &plain), "no label moves");
    assert!(same(&data, &before), "the source frames are not changed");

    // colour alone keeps every pixel's place: frames stay bright where they were bright
    // (at strength 0.2 the red square stays above 100 and the dark background below)
    let colour = PretrainConfig {
        augment: Augment {
            colour: 0.2,
            shift: 0.0,
        },
        ..cfg.clone()
    };
    let j = train_batch(&data, &chunk, &colour, 16, &mut chacha(7));
    let red = |t: &Tensor| t.get(0).get(0).ge(100);
    assert!(
        red(&j.images).equal(&red(&plain.images)),
        "the square stays put"
    );
    assert!(!j.images.equal(&plain.images));

    // a shift moves the picture by whole pixels and repeats the edge into the gap
    let mut shifted = Jitter::NONE;
    (shifted.dx, shifted.dy) = (2, -1);
    let img = plain.images.narrow(0, 0, 2);
    let out = augment::apply(&img, &[shifted, Jitter::NONE]);
    assert!(
        out.get(1).equal(&img.get(1)),
        "Jitter::NONE changes nothing"
    );
    let at = |t: &Tensor, y: i64, x: i64| Vec::<u8>::from(t.get(0).select(1, y).select(1, x));
    for (y, x) in [(0, 0), (5, 7), (14, 15), (15, 2)] {
        let (sy, sx) = ((y + 1).min(15), (x - 2).max(0));
        assert_eq!(at(&out, y, x), at(&img, sy, sx), "pixel ({y}, {x})");
    }
}

#[test]
fn without_augmentation_a_batch_and_the_draws_are_as_before() {
    let data = squares(8);
    let chunk = [3i64, 0, 5, 6];
    let cfg = tiny_config();
    assert!(cfg.augment.is_off());
    let mut rng = chacha(3);
    let b = train_batch(&data, &chunk, &cfg, 16, &mut rng);
    // the draws of the mirroring-only recipe: one coin per frame, nothing else
    let mut legacy = chacha(3);
    let flips: Vec<bool> = chunk.iter().map(|_| legacy.random_bool(0.5)).collect();
    let want = data.batch(&Tensor::of_slice(&chunk), Some(&Tensor::of_slice(&flips)));
    assert!(same(&b, &want));
    assert_eq!(rng.random::<u64>(), legacy.random::<u64>());
}

#[test]
fn mirroring_still_mirrors_the_cells_of_augmented_frames() {
    let data = squares(32);
    let chunk: Vec<i64> = (0..32).collect();
    let cfg = PretrainConfig {
        augment: Augment {
            colour: 0.2,
            shift: 0.0,
        },
        ..tiny_config()
    };
    let b = train_batch(&data, &chunk, &cfg, 16, &mut chacha(11));
    let mut mirrored = 0;
    for i in 0..32 {
        let (cells, original) = (b.cells.get(i), data.cells.get(i));
        let red = |t: &Tensor| t.get(i).get(0).ge(100).to_kind(Kind::Int64);
        let (now, was) = (red(&b.images), red(&data.images));
        if cells.equal(&original) {
            assert!(now.equal(&was), "frame {i}: cells kept, pixels moved");
        } else {
            assert!(cells.equal(&original.flip(&[1])), "frame {i}");
            assert!(now.equal(&was.flip(&[1])), "frame {i}: pixels mirrored too");
            mirrored += 1;
        }
    }
    assert!((8..=24).contains(&mirrored), "{mirrored} of 32 mirrored");
}

#[test]
fn held_out_frames_are_never_augmented() {
    tch::set_num_threads(1);
    let cfg = PretrainConfig {
        epochs: 2,
        augment: Augment {
            colour: 0.5,
            shift: 0.125,
        },
        ..tiny_config()
    };
    let (data, held_out, stop) = (squares(32), squares(16), squares(8));
    let (held_before, stop_before) = (copy(&held_out), copy(&stop));
    let net = EncoderNet::new(&cfg, 2, 3);
    let sets = HeldOut {
        report: Some(&held_out),
        early_stop: Some(&stop),
    };
    let fitted = fit(&net, &cfg, &data, sets, &mut |_, _, _| {}).unwrap();
    assert!(same(&held_out, &held_before) && same(&stop, &stop_before));
    // the losses recorded are those of the frames as they are, with the kept parameters
    let kept = fitted.chosen_epoch.unwrap();
    let row = &fitted.history[kept - 1];
    let w = &cfg.loss_weights;
    assert_eq!(
        row.early_stop_loss.unwrap(),
        metrics::mean_loss(&net, &stop, w)
    );
    assert_eq!(
        row.val_loss.unwrap(),
        metrics::mean_loss(&net, &held_out, w)
    );
}

/// `squares(n)` with the presence labels of the two categories swapped: the better a trunk
/// learns `squares`, the worse it does here.
fn swapped(n: i64) -> FrameTensors {
    let s = squares(n);
    FrameTensors {
        near: s.near.flip(&[1]),
        in_view: s.in_view.flip(&[1]),
        ..s
    }
}

fn stop_losses(history: &[EpochRow]) -> Vec<f64> {
    history.iter().map(|r| r.early_stop_loss.unwrap()).collect()
}

#[test]
fn early_stopping_keeps_the_epoch_with_the_lowest_early_stop_loss() {
    tch::set_num_threads(1);
    let cfg = PretrainConfig {
        epochs: 12,
        patience: 3,
        ..tiny_config()
    };
    let (data, held_out, stop) = (squares(64), squares(16), swapped(16));
    let net = EncoderNet::new(&cfg, 2, 3);
    let sets = HeldOut {
        report: Some(&held_out),
        early_stop: Some(&stop),
    };
    let fitted = fit(&net, &cfg, &data, sets, &mut |_, _, _| {}).unwrap();
    let losses = stop_losses(&fitted.history);
    let lowest = losses.iter().copied().fold(f64::INFINITY, f64::min);
    let kept = fitted.chosen_epoch.unwrap();
    assert_eq!(losses[kept - 1], lowest, "{losses:?}");
    assert!(
        losses[..kept - 1].iter().all(|&l| l > lowest),
        "the first lowest"
    );
    // the early-stop loss rises once the squares are learnt: the run stops `patience` epochs
    // after the kept one, well before its 12 epochs, and the report's loss kept falling
    assert_eq!(fitted.history.len(), kept + 3, "{losses:?}");
    assert!(fitted.history.len() < 12, "{losses:?}");
    // the parameters are the kept epoch's, not the last one's
    let now = metrics::mean_loss(&net, &stop, &cfg.loss_weights);
    assert_eq!(now, lowest);
    assert_ne!(now, *losses.last().unwrap());
    // without patience every epoch runs, and the choice is the same
    let all = PretrainConfig { patience: 0, ..cfg };
    let again = EncoderNet::new(&all, 2, 3);
    let fitted2 = fit(&again, &all, &data, sets, &mut |_, _, _| {}).unwrap();
    assert_eq!(fitted2.history.len(), 12);
    let losses2 = stop_losses(&fitted2.history);
    assert_eq!(
        losses2[..kept + 3],
        losses[..],
        "the same run up to the stop"
    );
    let lowest2 = losses2.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(losses2[fitted2.chosen_epoch.unwrap() - 1], lowest2);
}

#[test]
fn the_shipped_encoder_json_from_before_augmentation_still_reads() {
    let meta = EncoderMeta::read(&shipped_encoder().unwrap()).unwrap();
    assert_eq!(
        meta.config.augment,
        Augment::default(),
        "no augmentation then"
    );
    assert_eq!(meta.config.patience, 0);
    assert_eq!(
        (meta.chosen_epoch, meta.early_stop_frames.as_ref()),
        (None, None)
    );
    assert!(meta.history.iter().all(|r| r.early_stop_loss.is_none()));
    assert_eq!(meta.history.len(), meta.config.epochs);
    // and what this build writes reads back the same
    let json = serde_json::to_string(&meta).unwrap();
    assert_eq!(serde_json::from_str::<EncoderMeta>(&json).unwrap(), meta);
}

#[test]
fn the_shipped_v2_encoder_keeps_its_lowest_early_stop_epoch_and_matches_its_file() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/encoder-cpu-v2");
    let meta = EncoderMeta::read(&dir).unwrap();
    let hash = |file| {
        let bytes = std::fs::read(dir.join(file)).unwrap();
        crate::hash::fnv1a_hex(&bytes)
    };
    assert_eq!(meta.trunk_fnv1a, hash(TRUNK_FILE));
    // the goal heads that `train --goal-detector` reads ship beside the trunk
    assert_eq!(meta.heads_fnv1a.as_deref(), Some(hash(HEADS_FILE).as_str()));
    assert_eq!((meta.image_size, meta.channels, meta.grid), (64, 128, 4));
    assert!(!meta.config.augment.is_off());
    let losses = stop_losses(&meta.history);
    let lowest = losses.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(losses[meta.chosen_epoch.unwrap() - 1], lowest);
    let (report, stop) = (meta.val_frames.unwrap(), meta.early_stop_frames.unwrap());
    assert_ne!(report.seed, stop.seed, "{report:?} / {stop:?}");
}
