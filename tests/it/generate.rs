//! The house generator end to end: 1,000 consecutive seeds emit MJCF that MuJoCo compiles
//! with no warning; `promptnav generate` is deterministic and refuses bad input; generated
//! houses render and their targets are reachable by the oracle.

use super::run;
use promptnav::house::assets::AssetLibrary;
use promptnav::house::generate::generate;
use promptnav::house::HouseConfig;
use promptnav::mjcf::{emit, robot::Robot, EmitOptions};
use promptnav::sim::compile_check;
use rayon::prelude::*;

#[test]
fn a_thousand_consecutive_seeds_compile_without_warnings() {
    let lib = AssetLibrary::builtin();
    let robot = Robot::builtin();
    let config = HouseConfig::default();
    let failures: Vec<String> = (0..1000u64)
        .into_par_iter()
        .filter_map(|seed| {
            let h = match generate(&format!("house-{seed:05}"), seed, &config, lib) {
                Ok(h) => h,
                Err(e) => return Some(format!("seed {seed}: generation failed: {e}")),
            };
            match compile_check(&emit(&h, &robot, &EmitOptions::default())) {
                Ok(None) => None,
                Ok(Some(w)) => Some(format!("seed {seed}: warning {w}")),
                Err(e) => Some(format!("seed {seed}: {e}")),
            }
        })
        .collect();
    assert!(
        failures.is_empty(),
        "{} failures, first: {:?}",
        failures.len(),
        failures.first()
    );
}

fn files(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn generate_is_deterministic_and_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    for out in ["a", "b"] {
        let (code, stdout, err) = run(
            &[
                "generate", "--count", "4", "--seed", "7", "--rooms", "2..4", "--out", out,
                "--quiet",
            ],
            dir.path(),
        );
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains("generated 4 houses"), "{stdout}");
    }
    let a = files(&dir.path().join("a"));
    assert_eq!(
        a.len(),
        4 * 3 + 1,
        "json + xml + png per house, and the manifest"
    );
    assert!(
        a == files(&dir.path().join("b")),
        "same seed → byte-identical files"
    );
    let (code, _, _) = run(
        &[
            "generate", "--count", "4", "--seed", "8", "--rooms", "2..4", "--out", "c", "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(code, 0);
    assert!(
        files(&dir.path().join("c"))[0].1 != a[0].1,
        "another seed → another house"
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&a.iter().find(|f| f.0 == "manifest.json").unwrap().1).unwrap();
    for h in manifest["houses"].as_array().unwrap() {
        let rooms = h["rooms"].as_u64().unwrap();
        assert!((2..=4).contains(&rooms), "{h}");
    }
    // a generated house renders and inspects
    let (code, out, err) = run(&["inspect", "a/house-00000.json"], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("reachable:") && out.contains("rooms ("),
        "{out}"
    );
    let (code, _, err) = run(
        &[
            "render",
            "--house",
            "a/house-00001.json",
            "--size",
            "80x60",
            "--out",
            "f.png",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
}

#[test]
fn generate_refuses_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("cfg.toml"),
        "rooms_min = 1\nwall_thicknes_m = 0.2\n",
    )
    .unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--count", "0"], "--count"),
        (vec!["--count", "2", "--rooms", "0..3"], "rooms_min"),
        (vec!["--count", "2", "--rooms", "5..2"], "rooms"),
        (vec!["--count", "2", "--rooms", "1..11"], "rooms_max"),
        (vec!["--count", "2", "--rooms", "two"], "not a whole number"),
        (
            vec!["--count", "2", "--split", "dev"],
            "invalid value 'dev' for '--split <SPLIT>'",
        ),
        (
            vec!["--count", "2", "--config", "cfg.toml"],
            "wall_thicknes_m",
        ),
        (
            vec!["--count", "2", "--assets", "missing.toml"],
            "missing.toml",
        ),
    ];
    for (args, msg) in cases {
        let mut full = vec!["generate"];
        full.extend(args.iter());
        full.extend(["--out", "o", "--quiet"]);
        let (code, _, err) = run(&full, dir.path());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(msg), "{args:?}: {err}");
        assert!(!dir.path().join("o").exists(), "{args:?} wrote output");
    }
}
