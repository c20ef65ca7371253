//! `promptnav train` end to end on the fixture house: a short run writes a checkpoint that
//! `eval --policy` plays into a table, `--resume` on a finished run does not retrain, a
//! fixed-weight run is usable as a `baseline:DIR` and can be fine-tuned from, the imitation
//! phase learns from the explorer and hands over to PPO with a critic warm-up, and bad input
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

/// `eval` of `policies` on the fixture's episodes at 64×64 into `ev`, without pictures.
fn eval_args<'a>(policies: &[&'a str], configs: &'a str) -> Vec<&'a str> {
    let mut args = vec!["eval"];
    for p in policies {
        args.extend(["--policy", p]);
    }
    args.extend([
        "--episodes",
        "episodes.jsonl",
        "--configs",
        configs,
        "--size",
        "64x64",
        "--pictures",
        "0",
        "--out",
        "ev",
        "--quiet",
    ]);
    args
}

/// Writes `uniform.json`, one uniform ObjectNav configuration, into `dir`; returns its name.
fn write_uniform(dir: &Path) -> &'static str {
    let uniform = r#"[{"name": "uniform", "weights": [0.2, 0.2, 0.2, 0.2, 0.2]}]"#;
    std::fs::write(dir.join("uniform.json"), uniform).unwrap();
    "uniform.json"
}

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
    // nor in the other action mode: the run's config says it trained with physics
    let mut kinematic = args.clone();
    kinematic.extend(["--action-mode", "kinematic"]);
    let (code, _, err) = run(&kinematic, dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("action_mode"), "{err}");
    // nor under the other physics
    let mut fast = args.clone();
    fast.extend(["--physics", "fast"]);
    let (code, _, err) = run(&fast, dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("physics"), "{err}");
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
    let eval = eval_args(&[&ckpt_arg], "paper");
    let (code, out, err) = run(&eval, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(dir.path().join("ev/table.md").exists());
    assert!(out.contains("uniform"), "{out}");
}

#[test]
fn a_checkpoint_of_one_task_is_refused_by_the_other_tasks_eval() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut objectnav = TRAIN.to_vec();
    objectnav.extend(["--out", "objectnav"]);
    let mut fleenav: Vec<&str> = TRAIN
        .iter()
        .map(|a| match *a {
            "objectnav" => "fleenav",
            "episodes.jsonl" => "flee.jsonl",
            a => a,
        })
        .collect();
    fleenav.extend(["--out", "fleenav"]);
    for args in [&objectnav, &fleenav] {
        let (code, _, err) = run(args, dir.path());
        assert_eq!(code, 0, "{err}");
    }
    // `eval` of the run `policy` on `task`'s own episodes, into its own folder
    let eval = |policy: &str, task: &str| {
        let (episodes, out) = if task == "fleenav" {
            ("flee.jsonl", "ev-fleenav")
        } else {
            ("episodes.jsonl", "ev-objectnav")
        };
        let args: Vec<&str> = eval_args(&[policy], "paper")
            .into_iter()
            .map(|a| match a {
                "episodes.jsonl" => episodes,
                "ev" => out,
                a => a,
            })
            .chain(["--task", task])
            .collect();
        run(&args, dir.path())
    };
    // each checkpoint on the other task's episodes: the episodes are right for the task, so
    // what is refused is the checkpoint, named with both tasks
    for (policy, task) in [("objectnav", "fleenav"), ("fleenav", "objectnav")] {
        let (code, _, err) = eval(policy, task);
        assert_eq!(code, 2, "{policy} on {task}: {err}");
        assert!(
            err.contains(&format!("{policy}/checkpoints")) && err.contains(task),
            "{policy} on {task}: {err}"
        );
        assert!(!err.contains("episode"), "{policy} on {task}: {err}");
    }
    // and each plays its own task
    for task in ["objectnav", "fleenav"] {
        let (code, _, err) = eval(task, task);
        assert_eq!(code, 0, "{task}: {err}");
    }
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
    let configs = write_uniform(dir.path());
    let (code, out, err) = run(&eval_args(&["baseline:base"], configs), dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Prioritized EmbCLIP"), "{out}");
}

#[test]
fn imitation_then_ppo_with_goal_heads_and_a_critic_warmup() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut il = TRAIN.to_vec();
    il.extend([
        "--imitation",
        "--aux-heads",
        "--set",
        "imitation.teacher_forcing_steps=32",
        "--set",
        "imitation.anneal_steps=32",
        "--set",
        "rollout_lengths=[16]",
        "--set",
        "stage_boundaries=[]",
        "--out",
        "il",
    ]);
    let (code, _, err) = run(&il, dir.path());
    assert_eq!(code, 0, "{err}");
    let config = std::fs::read_to_string(dir.path().join("il/config.toml")).unwrap();
    assert!(
        config.contains("[imitation]") && config.contains("teacher_forcing_steps = 32"),
        "{config}"
    );
    assert!(config.contains("[imitation.expert]"), "{config}");
    let net = std::fs::read_to_string(dir.path().join("il/network.json")).unwrap();
    assert!(net.contains("\"aux_heads\": true"), "{net}");
    // the explorer labelled every step of the real env; the heads were scored on its labels
    let rows = promptnav::train::metrics::read_rows(&dir.path().join("il")).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["imitation/teacher_forcing"], 1.0);
    assert_eq!(rows[0]["imitation/expert_share"], 1.0);
    assert_eq!(rows[1]["imitation/teacher_forcing"], 1.0);
    assert!(
        rows[0].contains_key("losses/imitation") && rows[0].contains_key("aux/ap_goal_in_view")
    );
    // resumed with another expert: refused, naming the field
    let mut other = il.clone();
    other.extend(["--resume", "--set", "imitation.expert.sight_m=1.0"]);
    let (code, _, err) = run(&other, dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("sight_m"), "{err}");
    // PPO from the imitation checkpoint, its critic first
    let mut ppo = TRAIN.to_vec();
    ppo.extend([
        "--aux-heads",
        "--init-from",
        "il",
        "--set",
        "critic_warmup.critic_only_steps=32",
        "--set",
        "critic_warmup.ramp_steps=64",
        "--out",
        "ppo",
    ]);
    let (code, _, err) = run(&ppo, dir.path());
    assert_eq!(code, 0, "{err}");
    let rows = promptnav::train::metrics::read_rows(&dir.path().join("ppo")).unwrap();
    assert_eq!(rows[0]["charts/actor_lr_scale"], 0.0);
    assert!(rows[0].contains_key("losses/aux"));
    // both phases on one curve, PPO's steps after imitation's
    let curves = [
        "curves",
        "--run",
        "il+ppo=recipe",
        "--run",
        "il",
        "--steps",
        "128",
        "--window",
        "1",
        "--out",
        "c.png",
    ];
    let (code, out, err) = run(&curves, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("| recipe | 128 |") && out.contains("| il | 64 |"),
        "{out}"
    );
    // gated on its own "End would succeed" head at 0.999999, the policy never calls End here
    let configs = write_uniform(dir.path());
    let eval = |policy: &[&str]| run(&eval_args(policy, configs), dir.path());
    let (gate, head) = ("ppo@end-gate=0.999999", "ppo@end-head=0.000001");
    let (code, _, err) = eval(&["ppo", gate, head]);
    assert_eq!(code, 0, "{err}");
    let records = std::fs::read_to_string(dir.path().join("ev/records.jsonl")).unwrap();
    let of = |policy: &str| -> Vec<serde_json::Value> {
        records
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|r| r["policy"] == policy)
            .collect()
    };
    let gated = of(gate);
    assert!(!gated.is_empty());
    for r in &gated {
        assert_eq!(r["success"].as_f64(), Some(0.0), "{r}");
        assert_eq!(r["stopped_wrong"], false, "{r}");
    }
    // with the head deciding End at 0.000001, every episode ends with End on its first step
    let headed = of(head);
    assert!(!headed.is_empty());
    for r in &headed {
        assert_eq!(r["episode_length"], 1, "{r}");
        assert_eq!(r["actions"], serde_json::json!([3]), "{r}");
    }
    for (bad, rule) in [
        ("ppo@end-gate=2", "end gate"),
        ("ppo@end-gate=often", "end gate"),
        ("ppo@end-head=1", "end head"),
        ("ppo@end-head=x", "end head"),
    ] {
        let (code, _, err) = eval(&["ppo", bad]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(bad) && err.contains(rule), "{err}");
    }
    // a fine-tune without the heads does not fit the imitation network
    let mut blind = TRAIN.to_vec();
    blind.extend(["--init-from", "il", "--out", "blind"]);
    let (code, _, err) = run(&blind, dir.path());
    assert_ne!(code, 0);
    assert!(err.contains("aux_heads"), "{err}");
}

#[test]
fn train_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let cases: [(&[&str], &str); 19] = [
        (&["--init-from", "nowhere"], "init-from nowhere"),
        (
            &["--imitation", "--set", "imitation.epochs=0"],
            "imitation.epochs",
        ),
        (
            &["--imitation", "--set", "imitation.expert.sight_m=-1"],
            "imitation.expert.sight_m",
        ),
        (&["--encoder", "bogus"], "bogus"),
        (&["--fixed-weights", "1,2"], "fixed-weights"),
        (&["--fixed-weights", "1,1,nan,1,1"], "fixed-weights"),
        (&["--set", "no_such_key=1"], "no_such_key"),
        // the label's radius lies inside the success radius
        (&["--set", "end_label_radius_m=1.2"], "end_label_radius_m"),
        (&["--set", "end_label_radius_m=0"], "end_label_radius_m"),
        // FleeNav's label threshold is a share of the furthest distance
        (
            &["--set", "end_label_flee_fraction=1.5"],
            "end_label_flee_fraction",
        ),
        (
            &["--set", "end_label_flee_fraction=nan"],
            "end_label_flee_fraction",
        ),
        // a prompt mixture's shares are finite, non-negative and sum to 1
        (&["--set", "prompts.dirichlet=-0.5"], "prompts.dirichlet"),
        (&["--set", "prompts.dirichlet=nan"], "prompts.dirichlet"),
        (&["--set", "prompts.dirichlet=0.5"], "sum to 1"),
        (
            &[
                "--set",
                "prompts.factors=[10]",
                "--set",
                "prompts.factor_shares=[0.5, 0.5]",
            ],
            "prompts.factor_shares",
        ),
        // the critic is scalar or vector, and a fresh critic needs a source
        (&["--critic", "both"], "critic"),
        (&["--reinit-critic"], "init-from"),
        // a curriculum stage no episode fits (the fixture's house has one room)
        (
            &[
                "--set",
                "curriculum.rooms=[[4, 10]]",
                "--set",
                "curriculum.boundaries=[]",
            ],
            "curriculum stage 0",
        ),
        (
            &[
                "--set",
                "curriculum.rooms=[[1, 3], [1, 10]]",
                "--set",
                "curriculum.boundaries=[]",
            ],
            "curriculum.boundaries",
        ),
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

#[test]
fn an_ablation_run_resumed_with_another_encoder_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let with = |encoder: &'static str, extra: &[&'static str]| {
        let mut args = TRAIN.to_vec();
        args.extend(["--encoder", encoder, "--out", "lookup"]);
        args.extend(extra);
        args
    };
    let (code, _, err) = run(&with("lookup", &[]), dir.path());
    assert_eq!(code, 0, "{err}");
    let ckpt = dir.path().join("lookup/checkpoints");
    let before = checkpoints(&dir.path().join("lookup"));
    let model = |name: &str| std::fs::read(ckpt.join(name).join("model.ot")).unwrap();
    let saved = model(&before[0]);
    // scripts/train-ablation.sh resumes each run folder: one of another encoder is refused,
    // naming the field and both values, and left as it was
    let (code, _, err) = run(&with("raw", &["--resume"]), dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("encoder") && err.contains("lookup") && err.contains("raw"),
        "{err}"
    );
    assert_eq!(checkpoints(&dir.path().join("lookup")), before);
    assert_eq!(model(&before[0]), saved);
    // the same encoder resumes (a finished run: nothing to train)
    let (code, _, err) = run(&with("lookup", &["--resume"]), dir.path());
    assert_eq!(code, 0, "{err}");
}

#[test]
fn an_eval_folder_of_a_retrained_checkpoint_at_the_same_path_is_not_resumed() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    for (out, seed) in [("run", "seed=1"), ("other", "seed=2")] {
        let mut args = TRAIN.to_vec();
        args.extend(["--set", seed, "--out", out]);
        let (code, _, err) = run(&args, dir.path());
        assert_eq!(code, 0, "{err}");
    }
    let eval = eval_args(&["run"], "paper");
    let (code, _, err) = run(&eval, dir.path());
    assert_eq!(code, 0, "{err}");
    let records = std::fs::read(dir.path().join("ev/records.jsonl")).unwrap();
    // the same checkpoint again: the finished folder is resumed (nothing left to run)
    let (code, _, err) = run(&eval, dir.path());
    assert_eq!(code, 0, "{err}");
    // "run" retrained: its newest checkpoint now holds other parameters
    let newest = |d: &str| {
        dir.path()
            .join(d)
            .join("checkpoints")
            .join(checkpoints(&dir.path().join(d)).pop().unwrap())
    };
    std::fs::copy(
        newest("other").join("model.ot"),
        newest("run").join("model.ot"),
    )
    .unwrap();
    let (code, _, err) = run(&eval, dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("holds another run") && err.contains("policy_fingerprints"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(dir.path().join("ev/records.jsonl")).unwrap(),
        records
    );
}

#[test]
fn the_previous_action_and_the_gru_size_are_network_options_a_fine_tune_must_match() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut args = TRAIN.to_vec();
    args.extend([
        "--prev-action",
        "--gru-hidden",
        "24",
        "--advisor",
        "--out",
        "run",
    ]);
    let (code, _, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let net: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("run/network.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(net["prev_action_embedding"], true, "{net}");
    assert_eq!(net["gru_hidden"], 24, "{net}");
    assert_eq!(net["advisor_head"], true, "{net}");
    // the checkpoint plays with its own sizes
    let configs = write_uniform(dir.path());
    let (code, _, err) = run(&eval_args(&["run"], configs), dir.path());
    assert_eq!(code, 0, "{err}");
    // a fine-tune with another GRU, or without the embedding or ADVISOR's actor, is refused,
    // naming the field
    for (other, field) in [
        (
            vec!["--prev-action", "--gru-hidden", "32", "--advisor"],
            "gru_hidden",
        ),
        (
            vec!["--gru-hidden", "24", "--advisor"],
            "prev_action_embedding",
        ),
        (vec!["--prev-action", "--gru-hidden", "24"], "advisor_head"),
    ] {
        let mut tune = TRAIN.to_vec();
        tune.extend(other);
        tune.extend(["--init-from", "run", "--out", "tuned"]);
        let (code, _, err) = run(&tune, dir.path());
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(field), "{field}: {err}");
    }
    // ADVISOR's weighting on a network without its actor is bad input, naming the field
    let mut advisor = TRAIN.to_vec();
    advisor.extend(["--set", "bc.advisor_alpha=10", "--out", "no-advisor"]);
    let (code, _, err) = run(&advisor, dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bc.advisor_alpha") && err.contains("--advisor"),
        "{err}"
    );
    assert!(!dir.path().join("no-advisor").exists());
    // the critic is a network option too: a vector-critic run records it, and a fine-tune
    // from the scalar-critic run with it is refused unless it starts its critic afresh
    let mut vector = TRAIN.to_vec();
    vector.extend([
        "--prev-action",
        "--gru-hidden",
        "24",
        "--advisor",
        "--critic",
        "vector",
        "--init-from",
        "run",
    ]);
    let mut refused = vector.clone();
    refused.extend(["--out", "vector-refused"]);
    let (code, _, err) = run(&refused, dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("critic"), "{err}");
    assert!(!dir.path().join("vector-refused/checkpoints").exists());
    vector.extend(["--reinit-critic", "--out", "vector"]);
    let (code, _, err) = run(&vector, dir.path());
    assert_eq!(code, 0, "{err}");
    let net: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("vector/network.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(net["critic"], "vector", "{net}");
    std::fs::remove_dir_all(dir.path().join("ev")).unwrap();
    let (code, _, err) = run(&eval_args(&["vector"], configs), dir.path());
    assert_eq!(code, 0, "{err}");
    // and a GRU of no size is bad input
    let mut zero = TRAIN.to_vec();
    zero.extend(["--gru-hidden", "0", "--out", "zero"]);
    let (code, _, err) = run(&zero, dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("gru_hidden"), "{err}");
    assert!(!dir.path().join("zero").exists());
}

#[test]
fn a_curriculum_run_moves_to_its_next_stage_at_its_boundary() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    // two updates of 2 envs × 32 steps; the second stage starts at env step 64
    let mut args = TRAIN.to_vec();
    args[6] = "128";
    args.extend([
        "--set",
        "curriculum.rooms=[[2, 2], [1, 10]]",
        "--set",
        "curriculum.boundaries=[64]",
        "--out",
        "run",
    ]);
    let (code, _, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let stages: Vec<f64> = std::fs::read_to_string(dir.path().join("run/metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let row: serde_json::Value = serde_json::from_str(l).unwrap();
            row["charts/curriculum_stage"].as_f64().unwrap()
        })
        .collect();
    assert_eq!(stages, vec![0.0, 1.0]);
    let cfg = std::fs::read_to_string(dir.path().join("run/config.toml")).unwrap();
    assert!(cfg.contains("[curriculum]"), "{cfg}");
}
