//! `promptnav render` end to end: single frames of each kind, batch jobs, and bad input.

use super::run;
use promptnav::house::{fixture, io::to_json};

fn house_file(dir: &std::path::Path) -> std::path::PathBuf {
    let mut h = fixture::single_room();
    fixture::with_box(
        &mut h,
        "Vase",
        1,
        3.2,
        1.5,
        0.0,
        [0.2, 0.2, 1.2],
        [0.9, 0.1, 0.1, 1.0],
    );
    let p = dir.join("house.json");
    std::fs::write(&p, to_json(&h)).unwrap();
    p
}

#[test]
fn render_writes_rgb_depth_and_seg_pngs() {
    let dir = tempfile::tempdir().unwrap();
    let house = house_file(dir.path());
    let h = house.to_str().unwrap();
    let (code, _, err) = run(
        &[
            "render", "--house", h, "--size", "64x48", "--out", "rgb.png",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let img = image::open(dir.path().join("rgb.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    let c = img.get_pixel(32, 24).0;
    assert!(c[0] > 120 && c[1] < 60, "{c:?}");
    let (code, _, err) = run(
        &["render", "--house", h, "--kind", "depth", "--out", "d.png"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let d = image::open(dir.path().join("d.png")).unwrap().to_luma16();
    // the pillar's front face is 3.0 − 1.02 = 1.98 m from the camera
    let mm = d.get_pixel(112, 112).0[0];
    assert!((1960..=2000).contains(&mm), "{mm}");
    let (code, _, err) = run(
        &[
            "render",
            "--house",
            h,
            "--kind",
            "seg",
            "--pose",
            "1,1.5,0,30",
            "--out",
            "s.png",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let legend: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("s.json")).unwrap()).unwrap();
    let cats: Vec<&str> = legend
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["category"].as_str().unwrap())
        .collect();
    assert!(
        cats.contains(&"Vase") && cats.contains(&"Floor"),
        "{cats:?}"
    );
}

#[test]
fn render_batch_jobs_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    house_file(dir.path());
    let jobs = "{\"house\": \"house.json\"}\n\
                {\"house\": \"house.json\", \"pose\": [1, 1.5, 90], \"size\": \"32x32\", \"kind\": \"depth\", \"out\": \"b.png\"}\n";
    std::fs::write(dir.path().join("jobs.jsonl"), jobs).unwrap();
    let (code, out, err) = run(
        &[
            "render",
            "--jobs",
            "jobs.jsonl",
            "--out",
            "frames",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("rendered 2 frames from 1 houses"), "{out}");
    assert!(dir.path().join("frames/frame-000001.png").exists());
    let b = image::open(dir.path().join("frames/b.png")).unwrap();
    assert_eq!((b.width(), b.height()), (32, 32));
}

#[test]
fn render_bad_input_is_a_clear_error_with_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let house = house_file(dir.path());
    let h = house.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--house", h, "--pose", "9,9,0"], "outside the house"),
        (vec!["--house", h, "--pose", "1,1.5,0,80"], "tilt range"),
        (vec!["--house", h, "--pose", "1,x,0"], "not X,Y,YAW_DEG"),
        (vec!["--house", h, "--size", "0x5"], "1..=8192"),
        (
            vec!["--house", h, "--kind", "normals"],
            "not rgb, depth or seg",
        ),
        (vec!["--house", "missing.json"], "missing.json: cannot read"),
    ];
    for (args, msg) in cases {
        let mut full = vec!["render"];
        full.extend(args.iter());
        full.extend(["--out", "x.png"]);
        let (code, _, err) = run(&full, dir.path());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(msg), "{args:?}: {err}");
        assert!(!dir.path().join("x.png").exists());
    }
    let text = std::fs::read_to_string(&house).unwrap();
    std::fs::write(dir.path().join("t.json"), &text[..text.len() / 3]).unwrap();
    let (code, _, err) = run(
        &["render", "--house", "t.json", "--out", "x.png"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(err.contains("t.json: malformed house JSON"), "{err}");
    std::fs::write(
        dir.path().join("jobs.jsonl"),
        "{\"house\": \"house.json\"}\n{\"hous\": 1}\n",
    )
    .unwrap();
    let (code, _, err) = run(
        &["render", "--jobs", "jobs.jsonl", "--out", "f"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(err.contains("jobs.jsonl:2:"), "{err}");
    assert!(!dir.path().join("f/frame-000001.png").exists());
}

#[test]
fn no_egl_device_is_a_clear_error_naming_the_packages() {
    let dir = tempfile::tempdir().unwrap();
    let house = house_file(dir.path());
    let args = [
        "render",
        "--house",
        house.to_str().unwrap(),
        "--out",
        "x.png",
    ];
    fails_without_egl(&args, dir.path());
    assert!(!dir.path().join("x.png").exists());
}

/// Runs the binary with `args` in `cwd` where libglvnd finds no EGL vendor library (no EGL
/// device at all), and checks it exits 1 naming the Debian packages, without a panic.
fn fails_without_egl(args: &[&str], cwd: &std::path::Path) {
    let out = std::process::Command::new(super::bin())
        .args(args)
        .current_dir(cwd)
        .env(
            "__EGL_VENDOR_LIBRARY_FILENAMES",
            "/nonexistent/egl_vendor.json",
        )
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("libegl1 libegl-mesa0 libgl1-mesa-dri"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bench_without_an_egl_device_exits_1_naming_the_packages() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["bench", "--quick", "--no-python", "--only", "render"];
    fails_without_egl(&[&args[..], &["--json", "bench.json"]].concat(), dir.path());
    assert!(!dir.path().join("bench.json").exists());
}

#[test]
fn bench_soak_finds_nothing_wrong_and_merges_into_the_results_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bench.json"),
        r#"{"cpu": "kept", "render_rgb_64_fps": 1.5}"#,
    )
    .unwrap();
    let args = [
        "bench",
        "--soak",
        "--soak-steps",
        "1200",
        "--soak-envs",
        "2",
        "--soak-houses",
        "3",
        "--soak-trim",
        "--json",
        "bench.json",
    ];
    let (code, _, err) = super::run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(dir.path().join("bench.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["cpu"], "kept", "{v}");
    // the binary rasterises on the rendering thread unless told otherwise
    let lp = std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "0".into());
    assert_eq!(v["llvmpipe_threads"], lp.as_str(), "{v}");
    // and runs again with a shorter OpenMP spin, unless one is set
    let spin = match (
        std::env::var("GOMP_SPINCOUNT"),
        std::env::var("OMP_WAIT_POLICY"),
    ) {
        (Ok(s), _) => s,
        (Err(_), Ok(_)) => String::new(),
        _ => promptnav::cli::TRAINING_OMP_SPIN_COUNT.into(),
    };
    assert_eq!(v["gomp_spincount"], spin.as_str(), "{v}");
    // the share of CPU time the hypervisor took while it ran
    let steal = v["cpu_steal_share"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&steal), "{v}");
    assert_eq!(v["soak_houses"], 3, "{v}");
    assert_eq!(v["soak_physics"], "reference", "{v}");
    assert_eq!(v["render_rgb_64_fps"], 1.5, "{v}");
    // 600 rounds of 2 envs: each env's first episode runs to its 500-step limit
    assert_eq!(v["soak_steps"], 1200, "{v}");
    assert_eq!(v["soak_episodes"], 2, "{v}");
    assert_eq!(v["soak_poses_checked"], 2 * 501, "{v}");
    let counts = [
        "soak_nan_observations",
        "soak_nan_rewards",
        "soak_poses_outside_rooms",
        "soak_sim_warnings",
    ];
    for key in counts {
        assert_eq!(v[key], 0, "{key}: {v}");
    }
    assert!(v["soak_rss_mib"][0][1].as_f64().unwrap() > 1.0, "{v}");
    // --soak-trim: a second sample at the same steps, right after the allocator gave its free
    // pages back, so never above the first (the env threads are idle between steps)
    let (plain, trimmed) = (
        v["soak_rss_mib"].as_array().unwrap(),
        v["soak_rss_trimmed_mib"].as_array().unwrap(),
    );
    assert_eq!(plain.len(), trimmed.len(), "{v}");
    for (p, t) in plain.iter().zip(trimmed) {
        assert_eq!(p[0], t[0], "{v}");
        assert!(
            t[1].as_f64().unwrap() <= p[1].as_f64().unwrap() + 0.5,
            "{v}"
        );
    }
    // the same soak under the fast physics profile counts nothing either
    let mut fast = args[..args.len() - 3].to_vec();
    fast.extend(["--soak-physics", "fast", "--json", "fast.json"]);
    let (code, _, err) = super::run(&fast, dir.path());
    assert_eq!(code, 0, "{err}");
    let f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("fast.json")).unwrap())
            .unwrap();
    assert_eq!(f["soak_physics"], "fast", "{f}");
    assert_eq!(f["soak_steps"], 1200, "{f}");
    for key in counts {
        assert_eq!(f[key], 0, "{key}: {f}");
    }
    // bad counts and section mixes are refused
    for bad in [
        &["bench", "--soak", "--soak-steps", "0"][..],
        &["bench", "--soak", "--soak-houses", "0"],
        &["bench", "--soak", "--only", "render"],
        &["bench", "--soak-steps", "10"],
        &["bench", "--soak-trim"],
        &["bench", "--soak-physics", "fast"],
    ] {
        let (code, _, err) = super::run(bad, dir.path());
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
    fails_without_egl(&["bench", "--soak", "--soak-steps", "10"], dir.path());
}

/// Renders `jobs.jsonl` in `dir` into `frames-NAME` with `LP_NUM_THREADS` at `threads` (unset:
/// the binary's own choice, rasterising on the rendering thread) and returns each frame's bytes
/// by file name.
fn render_jobs_with_rasteriser_threads(
    dir: &std::path::Path,
    name: &str,
    threads: Option<&str>,
) -> std::collections::BTreeMap<String, Vec<u8>> {
    let out = format!("frames-{name}");
    let mut cmd = std::process::Command::new(super::bin());
    cmd.args(["render", "--jobs", "jobs.jsonl", "--out", &out, "--quiet"])
        .current_dir(dir);
    match threads {
        Some(t) => cmd.env("LP_NUM_THREADS", t),
        None => cmd.env_remove("LP_NUM_THREADS"),
    };
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_dir(dir.join(&out))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

#[test]
fn frames_are_the_same_whether_llvmpipe_rasterises_on_its_own_threads_or_the_rendering_thread() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run(
        &[
            "generate",
            "--count",
            "1",
            "--seed",
            "3",
            "--rooms",
            "4..4",
            "--out",
            "h",
            "--no-maps",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let house = promptnav::house::io::load_spec(&dir.path().join("h/house-00000.json")).unwrap();
    let s = house.start_pose;
    let mut jobs = String::new();
    for kind in ["rgb", "depth", "seg"] {
        for size in ["64x64", "224x224", "400x300"] {
            for (k, (yaw, pitch)) in [(0.0, 0.0), (120.0, 30.0), (240.0, -30.0)]
                .iter()
                .enumerate()
            {
                jobs += &format!(
                    "{{\"house\": \"h/house-00000.json\", \"pose\": [{}, {}, {}, {pitch}], \
                     \"size\": \"{size}\", \"kind\": \"{kind}\", \"out\": \"{kind}-{size}-{k}.png\"}}\n",
                    s.x,
                    s.y,
                    s.yaw_deg + yaw
                );
            }
        }
    }
    std::fs::write(dir.path().join("jobs.jsonl"), jobs).unwrap();
    let own = render_jobs_with_rasteriser_threads(dir.path(), "own", None);
    // 3 kinds × 3 sizes × 3 poses, and a legend beside each segmentation frame
    assert_eq!(own.len(), 27 + 9, "{:?}", own.keys());
    for threads in ["1", "2"] {
        let pool = render_jobs_with_rasteriser_threads(dir.path(), threads, Some(threads));
        assert_eq!(
            pool.keys().collect::<Vec<_>>(),
            own.keys().collect::<Vec<_>>()
        );
        for (name, bytes) in &own {
            assert!(
                pool[name] == *bytes,
                "{name} differs with LP_NUM_THREADS={threads}"
            );
        }
    }
}
