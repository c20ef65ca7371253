//! `promptnav dataset frames` end to end on two generated houses: the reader gets back what
//! was written, the same seed gives byte-identical folders whatever the thread count, an
//! interrupted run resumes to the files of an uninterrupted one, and a folder made with other
//! settings, or bad arguments, are refused with exit code 2 naming what differs.

use super::run;
use promptnav::dataset::{Dataset, PoseSource, Stats};
use std::collections::BTreeMap;
use std::path::Path;

/// Two generated houses in `dir/houses`.
pub(super) fn houses(dir: &Path) {
    let (code, _, err) = run(
        &[
            "generate",
            "--count",
            "2",
            "--rooms",
            "1..2",
            "--out",
            "houses",
            "--no-maps",
            "--quiet",
        ],
        dir,
    );
    assert_eq!(code, 0, "{err}");
}

/// 12 frames of 40 × 30 with seed 3 in shards of 4 into `out` (`extra` may override any of
/// these); returns (exit code, stdout, stderr).
fn frames(dir: &Path, out: &str, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "dataset", "frames", "--houses", "houses", "--out", out, "--quiet",
    ];
    for (flag, value) in [
        ("--count", "12"),
        ("--size", "40x30"),
        ("--seed", "3"),
        ("--shard-size", "4"),
    ] {
        if !extra.contains(&flag) {
            args.extend([flag, value]);
        }
    }
    args.extend_from_slice(extra);
    run(&args, dir)
}

/// Every file under `dir` (relative path → bytes).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

#[test]
fn frames_are_read_back_with_their_labels_and_splits() {
    let dir = tempfile::tempdir().unwrap();
    houses(dir.path());
    let (code, out, err) = frames(dir.path(), "frames", &[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("12 frames in 3 shards (3 written, 0 already complete)"),
        "{out}"
    );
    assert!(out.contains("poses: oracle 6, random 6"), "{out}");
    let ds = Dataset::open(&dir.path().join("frames")).unwrap();
    assert_eq!(ds.complete_shards().unwrap(), vec![0, 1, 2]);
    let c = ds.meta.labels.num_categories();
    assert_eq!(&ds.meta.labels.categories[..2], &["AlarmClock", "Apple"]);
    let mut oracle_target_near = 0;
    for k in 0..3 {
        let s = ds.read_shard(k).unwrap();
        assert_eq!(s.len(), 4);
        assert_eq!(s.rgb.len(), 4 * 30 * 40 * 3);
        assert_eq!((s.near.len(), s.in_view.len()), (4 * c, 4 * c));
        assert_eq!((s.cells.len(), s.depth_m.len()), (4 * 49, 4 * 49));
        for (i, r) in s.records.iter().enumerate() {
            assert_eq!(r.index, (4 * k + i) as u64);
            // frames 0–5 come from the first house, 6–11 from the second
            let house = &ds.meta.houses[r.index as usize / 6];
            assert_eq!((&r.house, r.split), (&house.id, house.split));
            // the multi-hot rows are the records' lists
            for x in 0..c {
                let listed = r.labels.near.contains(&(x as u16));
                assert_eq!(s.near[i * c + x] == 1, listed);
            }
            assert!(r.labels.near.iter().all(|x| r.labels.in_view.contains(x)));
            // odd frames follow oracle trajectories (or fall back to random poses)
            if r.source == PoseSource::Oracle {
                assert_eq!(r.index % 2, 1);
                let t = ds
                    .meta
                    .labels
                    .categories
                    .iter()
                    .position(|n| Some(n) == r.target.as_ref());
                oracle_target_near += t.is_some_and(|t| r.labels.near.contains(&(t as u16))) as u32;
            }
        }
        let png = image::open(
            dir.path()
                .join(format!("frames/shard-{k:05}/frame-{:08}.png", 4 * k)),
        );
        assert_eq!(png.unwrap().to_rgb8().as_raw().as_slice(), s.frame(0));
    }
    // each block's oracle poses end where the oracle sees its target within 1 m
    assert!(oracle_target_near >= 1, "no oracle frame sees its target");
    let stats: Stats =
        serde_json::from_slice(&std::fs::read(dir.path().join("frames/stats.json")).unwrap())
            .unwrap();
    assert_eq!(stats.frames, 12);
    assert_eq!(stats.splits.get("train"), Some(&12));
    let cells: u64 = stats.categories.iter().map(|c| c.cells).sum::<u64>()
        + stats.structure.iter().map(|s| s.cells).sum::<u64>();
    assert_eq!(cells, 12 * 49);
    // a consumer expecting another grid is told so
    ds.check_shape(40, 30, 7, &ds.meta.labels).unwrap();
    let e = ds.check_shape(40, 30, 5, &ds.meta.labels).unwrap_err();
    assert!(e.to_string().contains("grid differs"), "{e}");
    let e = ds.check_shape(224, 224, 7, &ds.meta.labels).unwrap_err();
    assert!(e.to_string().contains("resolution differs"), "{e}");
}

#[test]
fn the_same_seed_gives_identical_bytes_and_a_resumed_run_ends_as_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    houses(dir.path());
    let (code, _, err) = frames(dir.path(), "a", &["--threads", "1"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = frames(dir.path(), "b", &["--threads", "2"]);
    assert_eq!(code, 0, "{err}");
    let a = files(&dir.path().join("a"));
    assert_eq!(a.len(), 1 + 3 * 5 + 1, "{:?}", a.keys());
    assert!(
        a == files(&dir.path().join("b")),
        "same seed, different bytes"
    );
    // an interrupted run: shard 0 written, shards 1 and 2 not, a half-written shard left behind
    let b = dir.path().join("b");
    for k in [1, 2] {
        std::fs::remove_dir_all(b.join(format!("shard-{k:05}"))).unwrap();
    }
    std::fs::remove_file(b.join("stats.json")).unwrap();
    std::fs::create_dir(b.join(".shard-00001.tmp-999")).unwrap();
    std::fs::write(b.join(".shard-00001.tmp-999/labels.jsonl"), "{").unwrap();
    let kept = b.join("shard-00000/labels.jsonl");
    let before = std::fs::metadata(&kept).unwrap().modified().unwrap();
    let (code, out, err) = frames(dir.path(), "b", &[]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(2 written, 1 already complete)"), "{out}");
    assert_eq!(
        std::fs::metadata(&kept).unwrap().modified().unwrap(),
        before
    );
    assert!(
        a == files(&b),
        "resumed run differs from the uninterrupted one"
    );
    // a complete folder: nothing to do
    let (code, out, _) = frames(dir.path(), "b", &[]);
    assert_eq!(code, 0);
    assert!(out.contains("(0 written, 3 already complete)"), "{out}");
}

#[test]
fn a_folder_made_with_other_settings_or_bad_arguments_are_refused_naming_what_differs() {
    let dir = tempfile::tempdir().unwrap();
    houses(dir.path());
    let (code, _, err) = frames(dir.path(), "f", &["--count", "4"]);
    assert_eq!(code, 0, "{err}");
    let refused = |extra: &[&str], want: &[&str]| {
        let (code, _, err) = frames(dir.path(), "f", extra);
        assert_eq!(code, 2, "{extra:?}: {err}");
        for w in want {
            assert!(err.contains(w), "{extra:?}: {err}");
        }
    };
    refused(
        &["--count", "4", "--size", "64x48"],
        &["resolution differs", "40x30", "64x48", "dataset.json"],
    );
    refused(
        &["--count", "4", "--grid", "5"],
        &["grid differs", "7", "5"],
    );
    refused(&["--count", "4", "--seed", "4"], &["seed differs"]);
    refused(&["--count", "8"], &["count differs"]);
    // a dataset made with another label set (a library without `Sofa`, say)
    let meta = dir.path().join("f/dataset.json");
    let text = std::fs::read_to_string(&meta).unwrap();
    std::fs::write(&meta, text.replace("\"Sofa\"", "\"Couch\"")).unwrap();
    refused(
        &["--count", "4"],
        &["label set differs", "'Couch'", "'Sofa'"],
    );
    std::fs::write(&meta, text).unwrap();
    // bad arguments and folders
    refused(&["--count", "4", "--grid", "0"], &["grid"]);
    refused(
        &["--count", "4", "--oracle-fraction", "1.5"],
        &["oracle fraction"],
    );
    refused(&["--count", "0"], &["count"]);
    std::fs::write(dir.path().join("notes.txt"), "mine").unwrap();
    let (code, _, err) = frames(dir.path(), ".", &["--count", "4"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a promptnav frames dataset"), "{err}");
    std::fs::create_dir(dir.path().join("empty")).unwrap();
    let (code, _, err) = run(
        &[
            "dataset", "frames", "--houses", "empty", "--count", "4", "--out", "g", "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no house-*.json"), "{err}");
}
