//! `promptnav train` end to end on the fixture house: a short run writes a checkpoint that
//! `eval --policy` plays into a table, `--resume` on a finished run does not retrain, a
//! fixed-weight run is usable as a `baseline:DIR` and can be fine-tuned from, and bad input
//! exits 2.

use super::cli_eval::setup;
use super::run;
use std::path::Path;

const TRAIN: [&str; 10] = [
    "train",
    "--task",
    "objectnav",
    "--episodes",
    "episodes.jsonl",
    "--steps",
    "64",
    "--envs",
    "2",
    "--quiet",
];

fn checkpoints(run_dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(run_dir.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn train_writes_a_checkpoint_that_eval_plays_and_resume_keeps() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut args = TRAIN.to_vec();
    args.extend(["--out", "run"]);
    let (code, out, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("1 updates"), "{out}");
    let run_dir = dir.path().join("run");
    let ckpts = checkpoints(&run_dir);
    assert_eq!(ckpts.len(), 1, "{ckpts:?}");
    let ckpt = run_dir.join("checkpoints").join(&ckpts[0]);
    assert!(ckpt.join("network.json").exists() && ckpt.join("model.ot").exists());
    let metrics = std::fs::read_to_string(run_dir.join("metrics.csv")).unwrap();

    // resuming a finished run trains nothing more
    args.push("--resume");
    let (code, _, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    assert_eq!(checkpoints(&run_dir), ckpts);
    assert_eq!(
        std::fs::read_to_string(run_dir.join("metrics.csv")).unwrap(),
        metrics
    );
    // by default the network runs the shipped pretrained trunk, frozen, recorded by its path
    let net = std::fs::read_to_string(run_dir.join("network.json")).unwrap();
    assert!(
        net.contains("\"pretrained\"") && net.contains("models/encoder-cpu/trunk.pt"),
        "{net}"
    );
    // without --resume the run directory is refused
    let (code, _, err) = run(&args[..args.len() - 1], dir.path());
    assert_eq!(code, 2, "{err}");

    // the checkpoint plays every paper configuration
    let ckpt_arg = ckpt.to_string_lossy().into_owned();
    let eval = [
        "eval",
        "--policy",
        &ckpt_arg,
        "--episodes",
        "episodes.jsonl",
        "--configs",
        "paper",
        "--size",
        "64x64",
        "--pictures",
        "0",
        "--out",
        "ev",
        "--quiet",
    ];
    let (code, out, err) = run(&eval, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(dir.path().join("ev/table.md").exists());
    assert!(out.contains("uniform"), "{out}");
    // a checkpoint for another task is refused
    let mut flee = eval.to_vec();
    flee.extend(["--task", "fleenav"]);
    let (code, _, err) = run(&flee, dir.path());
    assert_eq!(code, 2, "{err}");
}

#[test]
fn a_fixed_weight_run_is_a_baseline_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut args = TRAIN.to_vec();
    args.extend(["--fixed-weights", "1,1,1,1,1", "--out", "base/uniform"]);
    let (code, _, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let net = std::fs::read_to_string(dir.path().join("base/uniform/network.json")).unwrap();
    assert!(net.contains("\"none\""), "{net}");
    // a prioritised policy fine-tuned from it records the checkpoint it started from
    let mut tune = TRAIN.to_vec();
    tune.extend([
        "--fixed-weights",
        "10,1,1,1,1",
        "--init-from",
        "base/uniform",
    ]);
    tune.extend(["--out", "tuned/TE x10"]);
    let (code, _, err) = run(&tune, dir.path());
    assert_eq!(code, 0, "{err}");
    let config = std::fs::read_to_string(dir.path().join("tuned/TE x10/config.toml")).unwrap();
    let source = checkpoints(&dir.path().join("base/uniform")).pop().unwrap();
    assert!(
        config.contains(&format!(
            "init_from = \"base/uniform/checkpoints/{source}\""
        )),
        "{config}"
    );
    std::fs::write(
        dir.path().join("configs.json"),
        r#"[{"name": "uniform", "weights": [0.2, 0.2, 0.2, 0.2, 0.2]}]"#,
    )
    .unwrap();
    let (code, out, err) = run(
        &[
            "eval",
            "--policy",
            "baseline:base",
            "--episodes",
            "episodes.jsonl",
            "--configs",
            "configs.json",
            "--size",
            "64x64",
            "--pictures",
            "0",
            "--out",
            "ev",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Prioritized EmbCLIP"), "{out}");
}

#[test]
fn train_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let cases: [(&[&str], &str); 5] = [
        (&["--init-from", "nowhere"], "init-from nowhere"),
        (&["--encoder", "bogus"], "bogus"),
        (&["--fixed-weights", "1,2"], "fixed-weights"),
        (&["--fixed-weights", "1,1,nan,1,1"], "fixed-weights"),
        (&["--set", "no_such_key=1"], "no_such_key"),
    ];
    for (extra, wants) in cases {
        let mut args = TRAIN.to_vec();
        args.extend(extra);
        args.extend(["--out", "x"]);
        let (code, _, err) = run(&args, dir.path());
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(wants), "{extra:?}: {err}");
    }
}
