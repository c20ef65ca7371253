//! `promptnav eval`, `merge` and `rollout` end to end on a hand-made house: the oracle
//! succeeds and the random agent does not in the produced tables, and the records carry the
//! failure flags behind the breakdown (the oracle reaches every goal); shard + merge equals the
//! unsharded run; an interrupted run resumes to the same records; bad input is refused.

use super::run;
use promptnav::eval::record::read_records;
use promptnav::house::{fixture, io::to_json, Pose};
use promptnav::task::episode::{episodes_jsonl, Episode, EPISODE_SCHEMA_VERSION};
use promptnav::task::nav::FailureMode;
use promptnav::task::TaskKind;
use std::path::Path;

/// Writes the fixture house, a three-episode ObjectNav `episodes.jsonl` and a two-episode
/// FleeNav `flee.jsonl` into `dir`.
pub(super) fn setup(dir: &Path) {
    let mut h = super::two_rooms_with_vase();
    fixture::with_box(
        &mut h,
        "Mug",
        1,
        0.6,
        2.5,
        0.0,
        [0.1, 0.1, 0.5],
        [0.9, 0.9, 0.2, 1.0],
    );
    std::fs::write(dir.join("fixture-two-rooms.json"), to_json(&h)).unwrap();
    let ep = |i: usize, target: &str, goal: &str, x: f64, y: f64, yaw: f64| Episode {
        schema_version: EPISODE_SCHEMA_VERSION,
        id: format!("ep-{i}"),
        task: TaskKind::ObjectNav,
        house: "fixture-two-rooms".into(),
        start: Pose {
            x,
            y,
            yaw_deg: yaw,
            pitch_deg: 30.0,
        },
        target: Some(target.into()),
        goal_ids: vec![goal.into()],
        shortest_path_l2: 0.0,
        shortest_path_geodesic: None,
    };
    let eps = vec![
        ep(0, "Vase", "obj_0000", 1.0, 0.6, 90.0),
        ep(1, "Mug", "obj_0001", 3.0, 1.0, 0.0),
        ep(2, "Vase", "obj_0000", 2.0, 2.0, 180.0),
    ];
    std::fs::write(dir.join("episodes.jsonl"), episodes_jsonl(&eps)).unwrap();
    let flee: Vec<Episode> = eps[..2]
        .iter()
        .map(|e| Episode {
            id: e.id.replace("ep", "flee"),
            task: TaskKind::FleeNav,
            target: None,
            goal_ids: vec![],
            ..e.clone()
        })
        .collect();
    std::fs::write(dir.join("flee.jsonl"), episodes_jsonl(&flee)).unwrap();
}

fn sorted_records(path: &Path) -> Vec<String> {
    let mut v: Vec<String> = read_records(path)
        .unwrap()
        .records
        .iter()
        .map(|r| serde_json::to_string(r).unwrap())
        .collect();
    v.sort();
    v
}

const BASE: [&str; 9] = [
    "eval",
    "--policy",
    "oracle",
    "--policy",
    "random",
    "--episodes",
    "episodes.jsonl",
    "--size",
    "64x64",
];

#[test]
fn eval_tables_show_the_oracle_succeeding_and_random_failing() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut args = BASE.to_vec();
    args.extend(["--configs", "paper", "--out", "run", "--quiet"]);
    let (code, out, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("run/table.json")).unwrap())
            .unwrap();
    let text = table.to_string();
    assert!(out.contains("oracle") && out.contains("random"), "{out}");
    let recs = read_records(&dir.path().join("run/records.jsonl"))
        .unwrap()
        .records;
    assert_eq!(recs.len(), 2 * 6 * 3, "policies × paper configs × episodes");
    let rate = |p: &str| {
        let r: Vec<_> = recs.iter().filter(|r| r.policy == p).collect();
        r.iter().map(|r| r.success).sum::<f64>() / r.len() as f64
    };
    assert!(rate("oracle") >= 0.99, "oracle success {}", rate("oracle"));
    assert!(rate("random") <= 0.2, "random success {}", rate("random"));
    assert!(text.contains("uniform"));
    // every ObjectNav record carries the four failure flags; the oracle reaches the goal in
    // every episode, and its breakdown is all success
    for r in &recs {
        let o = r
            .outcome()
            .unwrap_or_else(|| panic!("no failure flags: {r:?}"));
        if r.policy == "oracle" {
            assert!(o.goal_seen && o.goal_reached, "{r:?}");
            assert_eq!(r.failure_mode(), Some(FailureMode::Success), "{r:?}");
        }
    }
    let rows = table["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2 * 6);
    for row in rows {
        let f = &row["failures"];
        let shares: Vec<(&str, f64)> = f["shares"]
            .as_array()
            .unwrap_or_else(|| panic!("no breakdown: {row}"))
            .iter()
            .map(|s| (s["mode"].as_str().unwrap(), s["mean"].as_f64().unwrap()))
            .collect();
        assert_eq!(shares.len(), FailureMode::ALL.len());
        assert!(
            (shares.iter().map(|s| s.1).sum::<f64>() - 1.0).abs() < 1e-9,
            "{row}"
        );
        if row["policy"] == "oracle" {
            assert_eq!(f["oracle_stop_success"]["mean"], 1.0, "{row}");
            assert_eq!(shares[0], ("success", 1.0), "{row}");
        }
    }
    // the printed comparison shows the oracle-stop success and the breakdown
    assert!(
        out.contains("Oracle-stop Success") && out.contains("## Failure breakdown"),
        "{out}"
    );
    let summary = std::fs::read_to_string(dir.path().join("run/summary.md")).unwrap();
    assert!(
        summary.contains("| Oracle-stop Success | Stopped wrong |"),
        "{summary}"
    );
    for f in ["table.md", "table.csv", "summary.md", "morl.md"] {
        assert!(dir.path().join("run").join(f).exists(), "{f} missing");
    }
    // a custom episode file is named by its hash in every record and table
    let label = promptnav::task::splits::custom_label(
        &std::fs::read(dir.path().join("episodes.jsonl")).unwrap(),
    );
    assert!(recs.iter().all(|r| r.split == label));
    assert_eq!(table["split"], label.as_str());
    assert!(
        summary.contains(&format!("Episodes: `{label}`.")),
        "{summary}"
    );
    assert!(out.contains(&format!("Episodes: `{label}`.")), "{out}");
    // trajectory pictures: the oracle's filmstrip shows the target's red box, the map its path
    let pics = dir.path().join("run/pictures");
    let film = image::open(pics.join("ep-0-oracle-film.png"))
        .unwrap()
        .to_rgb8();
    assert!(
        film.pixels()
            .any(|p| p.0 == promptnav::render::film::TARGET_BOX),
        "no target box"
    );
    let gif = std::fs::read(pics.join("ep-0-oracle.gif")).unwrap();
    assert_eq!(&gif[..6], b"GIF89a");
    let map = image::open(pics.join("ep-0-oracle-map.png"))
        .unwrap()
        .to_rgb8();
    assert!(map.width() > 100 && map.height() > 50);
    if let Ok(keep) = std::env::var("PROMPTNAV_KEEP_PICTURES") {
        for f in ["ep-0-oracle-film.png", "ep-0-oracle-map.png"] {
            std::fs::copy(pics.join(f), std::path::Path::new(&keep).join(f)).unwrap();
        }
    }
}

#[test]
fn shards_merge_to_the_unsharded_run_and_resume_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let go = |extra: &[&str]| {
        let mut args = BASE.to_vec();
        args.extend(["--configs", "all", "--quiet"]);
        args.extend(extra);
        let (code, _, err) = run(&args, dir.path());
        assert_eq!(code, 0, "{err}");
    };
    go(&["--out", "full"]);
    go(&["--out", "s0", "--shard", "0/2"]);
    go(&["--out", "s1", "--shard", "1/2"]);
    let (code, merged_out, err) = run(&["merge", "s0", "s1", "--out", "merged"], dir.path());
    assert_eq!(code, 0, "{err}");
    let full = std::fs::read_to_string(dir.path().join("full/table.json")).unwrap();
    let merged = std::fs::read_to_string(dir.path().join("merged/table.json")).unwrap();
    assert!(
        full == merged,
        "merged shards differ from the unsharded run"
    );
    assert!(merged_out.contains("oracle"));
    // resume: keep the first 10 records and half a line, then rerun
    let text = std::fs::read_to_string(dir.path().join("full/records.jsonl")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::create_dir_all(dir.path().join("resumed")).unwrap();
    std::fs::copy(
        dir.path().join("full/shard.json"),
        dir.path().join("resumed/shard.json"),
    )
    .unwrap();
    let mut partial = lines[..10].join("\n");
    partial.push('\n');
    partial.push_str(&lines[10][..lines[10].len() / 2]);
    std::fs::write(dir.path().join("resumed/records.jsonl"), partial).unwrap();
    go(&["--out", "resumed"]);
    let (a, b) = (
        sorted_records(&dir.path().join("resumed/records.jsonl")),
        sorted_records(&dir.path().join("full/records.jsonl")),
    );
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the resumed run's records differ");
    // another run that shares a policy takes its records instead of playing them again:
    // `random` alone, reusing the full run, plays nothing and keeps the same records
    let reuse = [
        "eval",
        "--policy",
        "random",
        "--episodes",
        "episodes.jsonl",
        "--size",
        "64x64",
        "--configs",
        "all",
        "--reuse",
        "full",
        "--out",
        "reused",
    ];
    let (code, _, err) = run(&reuse, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("reused 33 records from full"), "{err}");
    assert!(err.contains("ran 0 episodes (33 already done)"), "{err}");
    let only_random = |path: &str| -> Vec<String> {
        sorted_records(&dir.path().join(path))
            .into_iter()
            .filter(|r| r.contains("\"policy\":\"random\""))
            .collect()
    };
    assert_eq!(
        only_random("reused/records.jsonl"),
        only_random("full/records.jsonl")
    );
    // but not from a run with another seed, and not another episode list
    let mut seeded = reuse.to_vec();
    let last = seeded.len() - 1;
    seeded[last] = "reseeded";
    seeded.extend(["--seed", "5"]);
    let (code, _, err) = run(&seeded, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("reused 0 records from full"), "{err}");
    let mut flee = reuse.to_vec();
    flee[4] = "flee.jsonl";
    flee[last] = "flee-reused";
    flee.extend(["--task", "fleenav"]);
    let (code, _, err) = run(&flee, dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--reuse full") && err.contains("task"),
        "{err}"
    );
    // missing and overlapping shards are refused
    let (code, _, err) = run(&["merge", "s0", "--out", "m2"], dir.path());
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = run(&["merge", "s0", "s0", "s1", "--out", "m3"], dir.path());
    assert_eq!(code, 2, "{err}");
}

#[test]
fn eval_and_rollout_refuse_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "eval",
                "--policy",
                "random",
                "--episodes",
                "episodes.jsonl",
                "--configs",
                "bogus",
                "--out",
                "x",
            ],
            "bogus",
        ),
        (
            vec![
                "eval",
                "--policy",
                "random",
                "--episodes",
                "episodes.jsonl",
                "--task",
                "fleenav",
                "--out",
                "x",
            ],
            "objectnav episode",
        ),
        (
            vec![
                "eval",
                "--policy",
                "random",
                "--episodes",
                "episodes.jsonl",
                "--shard",
                "2/2",
                "--out",
                "x",
            ],
            "0 <= I < N",
        ),
        (
            vec![
                "eval",
                "--policy",
                "ckpt.ot",
                "--episodes",
                "episodes.jsonl",
                "--out",
                "x",
            ],
            "ckpt.ot",
        ),
        (
            vec![
                "rollout",
                "--agent",
                "random",
                "--episodes",
                "episodes.jsonl",
                "--weights",
                "1,2",
                "--out",
                "r.jsonl",
            ],
            "need 5 entries",
        ),
        (
            vec![
                "rollout",
                "--agent",
                "random",
                "--episodes",
                "episodes.jsonl",
                "--weights",
                "1,1,NaN,1,1",
                "--out",
                "r.jsonl",
            ],
            "not a finite number",
        ),
        (
            vec![
                "rollout",
                "--agent",
                "random",
                "--episodes",
                "nope.jsonl",
                "--out",
                "r.jsonl",
            ],
            "nope.jsonl",
        ),
    ];
    for (args, msg) in cases {
        let (code, _, err) = run(&args, dir.path());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(msg), "{args:?}: {err}");
    }
    assert!(!dir.path().join("r.jsonl").exists());
    let (code, out, err) = run(
        &[
            "rollout",
            "--agent",
            "oracle",
            "--episodes",
            "episodes.jsonl",
            "--size",
            "48x48",
            "--out",
            "r.jsonl",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote 3 records"));
    let recs = read_records(&dir.path().join("r.jsonl")).unwrap().records;
    assert!(recs
        .iter()
        .all(|r| r.success == 1.0 && r.sub_rewards.len() == 5));
}

/// Issue 15: `episodes --houses DIR --out FILE` with FILE outside DIR, then `rollout
/// --episodes FILE`. Episodes name their houses by id (habitat's scene ids), so without
/// `--houses` the rollout is refused before it runs (exit 2, nothing written) with an error
/// naming the missing house file and `--houses`, which `episodes` already suggested; with
/// `--houses DIR` it plays, and its records name the episode file by its hash.
#[test]
fn episodes_written_away_from_their_houses_play_with_houses() {
    let dir = tempfile::tempdir().unwrap();
    let ok = |args: &[&str]| {
        let (code, out, err) = run(args, dir.path());
        assert_eq!(code, 0, "{args:?}: {err}");
        out
    };
    ok(&[
        "generate",
        "--count",
        "1",
        "--rooms",
        "1..1",
        "--no-maps",
        "--out",
        "gen",
        "--quiet",
    ]);
    std::fs::create_dir_all(dir.path().join("eps")).unwrap();
    let out = ok(&[
        "episodes",
        "--houses",
        "gen",
        "--task",
        "objectnav",
        "--out",
        "eps/val.jsonl",
    ]);
    assert!(out.contains("pass --houses gen"), "{out}");
    let rollout = |extra: &[&str]| {
        let mut args = vec![
            "rollout",
            "--agent",
            "oracle",
            "--episodes",
            "eps/val.jsonl",
            "--size",
            "48x48",
            "--out",
            "r.jsonl",
            "--quiet",
        ];
        args.extend(extra);
        run(&args, dir.path())
    };
    let (code, _, err) = rollout(&[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("eps/house-00000.json") && err.contains("pass --houses"),
        "{err}"
    );
    assert!(!dir.path().join("r.jsonl").exists());
    let (code, out, err) = rollout(&["--houses", "gen"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote 1 records"), "{out}");
    let label = promptnav::task::splits::custom_label(
        &std::fs::read(dir.path().join("eps/val.jsonl")).unwrap(),
    );
    let recs = read_records(&dir.path().join("r.jsonl")).unwrap().records;
    assert!(recs.iter().all(|r| r.split == label), "{recs:?}");
    // episodes written beside their houses need no hint
    let out = ok(&[
        "episodes",
        "--houses",
        "gen",
        "--task",
        "objectnav",
        "--out",
        "gen/val.jsonl",
    ]);
    assert!(!out.contains("--houses"), "{out}");
}

#[test]
fn split_versions_other_than_the_current_one_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let v = promptnav::task::splits::get("val-mini").unwrap().version;
    let asked = format!("val-mini@{}", v + 1);
    let (code, _, err) = run(
        &[
            "rollout",
            "--agent",
            "random",
            "--episodes",
            &asked,
            "--out",
            "r.jsonl",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&asked) && err.contains(&format!("val-mini@{v}")),
        "{err}"
    );
    assert!(!dir.path().join("splits").exists() && !dir.path().join("r.jsonl").exists());
}

/// `eval` of `BASE` on the paper configurations into `out`, with `flag value`.
fn eval_with(dir: &std::path::Path, flag: &str, value: &str, out: &str) -> (i32, String, String) {
    let mut args = BASE.to_vec();
    args.extend(["--configs", "paper", "--out", out, "--quiet", flag, value]);
    run(&args, dir)
}

/// A temporary folder with `eval_with(flag, value, out)` run into it for each `(out, value)`,
/// and a reader of each folder's records.
fn evals_with(
    flag: &'static str,
    runs: [(&str, &str); 2],
) -> (
    tempfile::TempDir,
    impl Fn(&str) -> Vec<promptnav::eval::record::EpisodeRecord>,
) {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    for (out, value) in runs {
        let (code, _, err) = eval_with(dir.path(), flag, value, out);
        assert_eq!(code, 0, "{flag} {value}: {err}");
    }
    let root = dir.path().to_path_buf();
    let records = move |out: &str| {
        read_records(&root.join(out).join("records.jsonl"))
            .unwrap()
            .records
    };
    (dir, records)
}

#[test]
fn kinematic_mode_teleports_on_the_lattice_and_never_resumes_a_physics_run() {
    let (dir, records) = evals_with("--action-mode", [("kin", "kinematic"), ("phys", "physics")]);
    let go = |out: &str, mode: &str| eval_with(dir.path(), "--action-mode", mode, out);
    // each step's x–y displacement: a kinematic move is exactly 0.25 m or nothing, a
    // physical one never quite
    let steps = |out: &str| -> Vec<f64> {
        records(out)
            .iter()
            .flat_map(|r| {
                r.trajectory
                    .windows(2)
                    .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let on_lattice = |d: f64| d < 1e-9 || (d - 0.25).abs() < 1e-9;
    let kin = steps("kin");
    assert!(
        kin.iter().any(|&d| d > 0.2),
        "the kinematic oracle never moved"
    );
    assert!(kin.iter().all(|&d| on_lattice(d)), "{kin:?}");
    assert!(steps("phys").iter().any(|&d| !on_lattice(d)));
    // the oracle still reaches every goal when actions teleport
    for r in records("kin").iter().filter(|r| r.policy == "oracle") {
        assert_eq!(r.success, 1.0, "{r:?}");
    }
    // the folder says how it was played, so the other mode cannot resume into it
    let meta = std::fs::read_to_string(dir.path().join("kin/shard.json")).unwrap();
    assert!(meta.contains("\"action_mode\": \"kinematic\""), "{meta}");
    let (code, _, err) = go("kin", "physics");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("action_mode"), "{err}");
}

#[test]
fn the_fast_physics_is_recorded_and_never_resumes_a_reference_run() {
    let (dir, records) = evals_with("--physics", [("fast", "fast"), ("ref", "reference")]);
    let go = |out: &str, physics: &str| eval_with(dir.path(), "--physics", physics, out);
    let (fast, reference) = (records("fast"), records("ref"));
    assert_eq!(fast.len(), reference.len());
    // the oracle reaches every goal under both, along trajectories that are not the same
    for r in fast.iter().filter(|r| r.policy == "oracle") {
        assert_eq!(r.success, 1.0, "{r:?}");
    }
    let paths = |rs: &[promptnav::eval::record::EpisodeRecord]| -> Vec<Vec<[f64; 4]>> {
        rs.iter().map(|r| r.trajectory.clone()).collect()
    };
    assert_ne!(paths(&fast), paths(&reference));
    // the folder says which physics played it; a reference run's says nothing
    let meta =
        |out: &str| std::fs::read_to_string(dir.path().join(out).join("shard.json")).unwrap();
    assert!(
        meta("fast").contains("\"physics\": \"fast\""),
        "{}",
        meta("fast")
    );
    assert!(!meta("ref").contains("physics"), "{}", meta("ref"));
    for (out, other) in [("fast", "reference"), ("ref", "fast")] {
        let (code, _, err) = go(out, other);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("physics"), "{err}");
    }
}
