//! `promptnav pretrain` end to end: frames from two generated houses train a small trunk whose
//! held-out report is written, `train --trunk` uses it frozen, and a folder that already holds
//! an encoder, held-out frames of another size and a grid the trunk does not produce are
//! refused with exit code 2, leaving what is on disk untouched; an augmented run with
//! early-stop frames keeps (and records) its best epoch, and early-stop frames from the
//! report's houses or a bad `--augment` are refused.

use super::cli_eval::setup;
use super::run;
use promptnav::pretrain::EncoderMeta;
use std::path::Path;

const LAYERS: &str = "8k3s2,16k3s2";

/// Two generated houses in `dir/houses`, labelled 16 × 16 frames with a 4 × 4 grid in
/// `dir/frames` (32) and `dir/val` (16, another seed).
fn frames(dir: &Path) {
    super::cli_dataset::houses(dir);
    for (out, count, seed, size, grid) in [
        ("frames", "32", "1", "16x16", "4"),
        ("val", "16", "2", "16x16", "4"),
        ("val-20", "16", "2", "20x20", "4"),
        ("grid-3", "16", "2", "16x16", "3"),
    ] {
        let (code, _, err) = run(
            &[
                "dataset",
                "frames",
                "--houses",
                "houses",
                "--count",
                count,
                "--seed",
                seed,
                "--size",
                size,
                "--grid",
                grid,
                "--shard-size",
                "16",
                "--out",
                out,
                "--quiet",
            ],
            dir,
        );
        assert_eq!(code, 0, "{out}: {err}");
    }
}

fn pretrain(dir: &Path, frames: &str, val: &str, out: &str) -> (i32, String, String) {
    pretrain_with(dir, &["--frames", frames, "--val", val, "--out", out])
}

/// `pretrain` with the small test trunk, 3 epochs, and `args`.
fn pretrain_with(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let mut all = vec![
        "pretrain",
        "--epochs",
        "3",
        "--batch",
        "8",
        "--layers",
        LAYERS,
        "--threads",
        "1",
        "--quiet",
    ];
    all.extend_from_slice(args);
    run(&all, dir)
}

#[test]
fn pretrain_augments_keeps_the_best_early_stop_epoch_and_refuses_a_leaky_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    frames(d);
    // early-stop frames from the houses of the report's frames: refused
    let (code, _, err) = pretrain_with(
        d,
        &[
            "--frames",
            "frames",
            "--val",
            "val",
            "--early-stop",
            "frames",
            "--out",
            "leak",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("also in the held-out report's frames"),
        "{err}"
    );
    assert!(!d.join("leak").exists());
    for bad in [
        &["--augment", "blur"][..],
        &["--patience", "2"][..],
        &["--augment", "shift=0.5"][..],
    ] {
        let mut args = vec!["--frames", "frames", "--out", "bad"];
        args.extend_from_slice(bad);
        let (code, _, err) = pretrain_with(d, &args);
        assert_eq!(code, 2, "{bad:?}: {err}");
        assert!(!d.join("bad").exists());
    }
    let (code, out, err) = pretrain_with(
        d,
        &[
            "--frames",
            "frames",
            "--early-stop",
            "val",
            "--patience",
            "1",
            "--augment",
            "colour,shift",
            "--out",
            "enc",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(kept)"), "{out}");
    let meta = EncoderMeta::read(&d.join("enc")).unwrap();
    assert!(meta.config.augment.colour > 0.0 && meta.config.augment.shift > 0.0);
    assert_eq!(meta.early_stop_frames.as_ref().unwrap().frames, 16);
    let kept = meta.chosen_epoch.unwrap();
    let losses: Vec<f64> = meta
        .history
        .iter()
        .map(|r| r.early_stop_loss.unwrap())
        .collect();
    assert!(
        losses.iter().all(|&l| l >= losses[kept - 1]),
        "{losses:?}, kept {kept}"
    );
    let md = std::fs::read_to_string(d.join("enc/report.md")).unwrap();
    assert!(
        md.contains(&format!("Kept epoch {kept} of {}", losses.len())),
        "{md}"
    );
}

#[test]
fn pretrain_writes_a_frozen_trunk_that_train_uses_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    frames(d);
    let (code, out, err) = pretrain(d, "frames", "val", "enc");
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("trunk 16x16 → 16×4×4, 32 frames, 3 epochs"),
        "{out}"
    );
    let meta = EncoderMeta::read(&d.join("enc")).unwrap();
    assert_eq!((meta.image_size, meta.channels, meta.grid), (16, 16, 4));
    assert_eq!(meta.history.len(), 3);
    assert!(
        meta.history[2].train_loss < meta.history[0].train_loss,
        "{:?}",
        meta.history
    );
    let report = meta.report.as_ref().unwrap();
    assert_eq!(report.frames, 16);
    assert_eq!(report.categories.len(), meta.labels.categories.len());
    let md = std::fs::read_to_string(d.join("enc/report.md")).unwrap();
    assert!(md.contains("| category | target | AP ≤ 1 m"), "{md}");
    let trunk = std::fs::read(d.join("enc/trunk.pt")).unwrap();
    let json = std::fs::read(d.join("enc/encoder.json")).unwrap();

    // the policy trains on top of it, frozen: the checkpoint records it and has no trunk weights
    setup(d);
    let (code, _, err) = run(
        &[
            "train",
            "--task",
            "objectnav",
            "--episodes",
            "episodes.jsonl",
            "--steps",
            "64",
            "--envs",
            "2",
            "--trunk",
            "enc",
            "--out",
            "run",
            "--quiet",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let net = std::fs::read_to_string(d.join("run/network.json")).unwrap();
    assert!(
        net.contains("\"pretrained\"") && net.contains("\"image_size\": 16"),
        "{net}"
    );
    assert_eq!(std::fs::read(d.join("enc/trunk.pt")).unwrap(), trunk);
    // the encoder's heads are saved too, and a policy can read the target off them
    assert!(meta.heads_fnv1a.is_some());
    let detect = |trunk: &str, out: &str| {
        run(
            &[
                "train",
                "--task",
                "objectnav",
                "--episodes",
                "episodes.jsonl",
                "--steps",
                "64",
                "--envs",
                "2",
                "--trunk",
                trunk,
                "--goal-detector",
                "--out",
                out,
                "--quiet",
            ],
            d,
        )
    };
    let (code, _, err) = detect("enc", "run-detector");
    assert_eq!(code, 0, "{err}");
    let net = std::fs::read_to_string(d.join("run-detector/network.json")).unwrap();
    assert!(
        net.contains("\"goal_detector\": true") && net.contains("heads.pt"),
        "{net}"
    );
    // a trunk without heads (here: from scratch) cannot detect: a clear error
    let (code, _, err) = detect("scratch", "run-no-detector");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("goal_detector"), "{err}");

    // an existing encoder is not overwritten
    let (code, _, err) = pretrain(d, "frames", "val", "enc");
    assert_eq!(code, 2);
    assert!(err.contains("already holds an encoder"), "{err}");
    assert_eq!(std::fs::read(d.join("enc/trunk.pt")).unwrap(), trunk);
    assert_eq!(std::fs::read(d.join("enc/encoder.json")).unwrap(), json);
    // held-out frames of another size, and a label grid the trunk does not produce
    let (code, _, err) = pretrain(d, "frames", "val-20", "enc2");
    assert_eq!(code, 2);
    assert!(
        err.contains("resolution differs") && err.contains("20x20"),
        "{err}"
    );
    let (code, _, err) = pretrain(d, "grid-3", "val", "enc3");
    assert_eq!(code, 2);
    assert!(
        err.contains("the label grid is 3x3") && err.contains("--grid 4"),
        "{err}"
    );
    assert!(!d.join("enc2").exists() && !d.join("enc3").exists());
    // a trunk folder that is not an encoder
    let (code, _, err) = run(
        &[
            "train",
            "--task",
            "objectnav",
            "--episodes",
            "episodes.jsonl",
            "--steps",
            "64",
            "--trunk",
            "frames",
            "--out",
            "run2",
            "--quiet",
        ],
        d,
    );
    assert_eq!(code, 2);
    assert!(
        err.contains("--trunk") && err.contains("not a promptnav encoder"),
        "{err}"
    );
}
