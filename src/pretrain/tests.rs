//! Pretraining on hand-made tensors: average precision by hand, mirroring moves the labels
//! with the pixels, a tiny run lowers its loss and learns a presence label, and the traced
//! trunk computes exactly what the trained trunk does.

use super::*;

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
    let history = fit(&net, &cfg, &data, Some(&held_out), &mut |_, _, _| {}).unwrap();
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
    let history2 = fit(&again, &cfg, &data, Some(&held_out), &mut |_, _, _| {}).unwrap();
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
