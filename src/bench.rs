//! Speed benchmarks behind `promptnav bench` and `benches/speed.rs`: house generation +
//! compilation, RGB/depth/segmentation frames per second, physics steps per second, and the
//! Python `mujoco.Renderer` peer on the same MJCF from the same camera in the same run.
//! Results are one flat JSON object; see the README for the keys.

use crate::house::{assets::AssetLibrary, generate::generate, HouseConfig, HouseSpec};
use crate::mjcf::{emit, robot::Robot, EmitOptions, Quality};
use crate::render::camera::{Renderer, View};
use crate::sim::World;
use mujoco_rs::prelude::MjModel;
use rayon::prelude::*;
use serde_json::{json, Map, Value};
use std::time::Instant;

/// How much work each measurement does.
#[derive(Debug, Clone, Copy)]
pub struct BenchOptions {
    /// Houses generated and compiled for `houses_per_s`.
    pub houses: u32,
    /// Frames per render measurement.
    pub frames: u32,
    /// Physics steps measured.
    pub physics_steps: u32,
    /// Whether to run the Python peer (needs python3 and PyPI to make its venv).
    pub python: bool,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            houses: 400,
            frames: 600,
            physics_steps: 200_000,
            python: true,
        }
    }
}

/// `n` typical 5-room houses (train split, seeds derived from 0).
pub fn typical_houses(n: u32) -> Vec<HouseSpec> {
    let lib = AssetLibrary::builtin();
    let config = HouseConfig {
        rooms_min: 5,
        rooms_max: 5,
        ..HouseConfig::default()
    };
    (0..n)
        .map(|i| {
            let seed = crate::seeding::derive(0, "bench-house", i as u64);
            generate(&format!("bench-{i:05}"), seed, &config, &lib).expect("default config generates")
        })
        .collect()
}

fn fps(frames: u32, mut f: impl FnMut()) -> f64 {
    for _ in 0..10 {
        f();
    }
    let t = Instant::now();
    for _ in 0..frames {
        f();
    }
    frames as f64 / t.elapsed().as_secs_f64()
}

fn python_fps(xml: &str, frames: u32) -> Option<f64> {
    let dir = tempfile_dir()?;
    let path = dir.join("bench-house.xml");
    std::fs::write(&path, xml).ok()?;
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/bench_python.sh");
    let out = std::process::Command::new("bash")
        .arg(script)
        .arg(&path)
        .args(["224", "224", &frames.to_string()])
        .output()
        .ok()?;
    let _ = std::fs::remove_dir_all(&dir);
    if !out.status.success() {
        eprintln!("bench: python peer failed: {}", String::from_utf8_lossy(&out.stderr).trim());
        return None;
    }
    let v: Value = serde_json::from_slice(&out.stdout).ok()?;
    v["fps"].as_f64()
}

fn tempfile_dir() -> Option<std::path::PathBuf> {
    let d = std::env::temp_dir().join(format!("promptnav-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d).ok()?;
    Some(d)
}

fn round(v: f64) -> Value {
    json!((v * 10.0).round() / 10.0)
}

/// Runs every measurement; `log` receives a line per result.
pub fn run(opts: &BenchOptions, log: &dyn Fn(&str)) -> Map<String, Value> {
    let mut out = Map::new();
    let robot = Robot::builtin();
    let lib = AssetLibrary::builtin();
    let threads = rayon::current_num_threads();
    out.insert("threads".into(), json!(threads));

    // houses generated + emitted + compiled per second, default config (1–10 rooms), all cores
    let config = HouseConfig::default();
    let t = Instant::now();
    let objects: usize = (0..opts.houses)
        .into_par_iter()
        .map(|i| {
            let seed = crate::seeding::derive(1, "bench-gen", i as u64);
            let h = generate(&format!("house-{i:05}"), seed, &config, &lib).expect("generates");
            let xml = emit(&h, &robot, &EmitOptions::default());
            MjModel::from_xml_string(&xml).expect("compiles");
            h.objects.len()
        })
        .sum();
    let hps = opts.houses as f64 / t.elapsed().as_secs_f64();
    out.insert("houses_per_s".into(), round(hps));
    out.insert("houses_mean_objects".into(), round(objects as f64 / opts.houses as f64));
    log(&format!("houses_per_s = {hps:.1} ({threads} threads, 1–10 rooms)"));

    // rendering on typical 5-room houses, one thread
    let houses = typical_houses(3);
    let worlds: Vec<World> = houses
        .iter()
        .map(|h| World::build(h.clone(), &robot, &EmitOptions::default()).expect("compiles"))
        .collect();
    let ngeom: f64 = worlds.iter().map(|w| w.model.ffi().ngeom as f64).sum::<f64>() / 3.0;
    out.insert("typical_house_geoms".into(), round(ngeom));
    for (key, (w, h), kind) in [
        ("render_rgb_224_fps", (224, 224), 0),
        ("render_rgb_400x300_fps", (400, 300), 0),
        ("render_depth_224_fps", (224, 224), 1),
        ("render_seg_224_fps", (224, 224), 2),
    ] {
        let per_frame = opts.frames / worlds.len() as u32;
        let mut total = 0.0;
        for world in &worlds {
            let mut d = world.make_data();
            let mut r = Renderer::new(&world.model, w, h).expect("EGL renderer");
            let mut seg = Vec::new();
            total += fps(per_frame, || match kind {
                0 => {
                    r.rgb(&mut d, View::Robot).expect("render");
                }
                1 => {
                    r.depth(&mut d, View::Robot).expect("render");
                }
                _ => r.segmentation(&mut d, View::Robot, &mut seg).expect("render"),
            });
        }
        let v = total / worlds.len() as f64;
        out.insert(key.into(), round(v));
        log(&format!("{key} = {v:.1}"));
    }

    // physics: the robot driving in circles in a typical house
    let world = &worlds[0];
    let mut d = world.make_data();
    d.ctrl_mut()[world.ids.actuators[0]] = 5.0;
    d.ctrl_mut()[world.ids.actuators[1]] = 3.0;
    let t = Instant::now();
    for _ in 0..opts.physics_steps {
        d.step();
    }
    let sps = opts.physics_steps as f64 / t.elapsed().as_secs_f64();
    out.insert("physics_steps_per_s".into(), round(sps));
    log(&format!("physics_steps_per_s = {sps:.0}"));

    // the Python peer on the same MJCF, same camera, same size
    let (mut py_default, mut py_same) = (Value::Null, Value::Null);
    if opts.python {
        let ours = emit(&houses[0], &robot, &EmitOptions::default());
        let default = emit(
            &houses[0],
            &robot,
            &EmitOptions {
                quality: Quality::MujocoDefault,
                ..EmitOptions::default()
            },
        );
        let mut ours_fps = {
            let mut d = worlds[0].make_data();
            let mut r = Renderer::new(&worlds[0].model, 224, 224).expect("EGL renderer");
            fps(opts.frames, || {
                r.rgb(&mut d, View::Robot).expect("render");
            })
        };
        if let Some(p) = python_fps(&default, opts.frames / 4) {
            py_default = round(p);
            out.insert("speedup_vs_python_default".into(), json!((ours_fps / p * 100.0).round() / 100.0));
        }
        if let Some(p) = python_fps(&ours, opts.frames) {
            py_same = round(p);
            out.insert("speedup_vs_python_same".into(), json!((ours_fps / p * 100.0).round() / 100.0));
        }
        ours_fps = (ours_fps * 10.0).round() / 10.0;
        out.insert("rust_same_house_224_fps".into(), json!(ours_fps));
        log(&format!("python_default_224_fps = {py_default}, python_same_224_fps = {py_same}, ours on that house = {ours_fps}"));
    }
    out.insert("python_default_224_fps".into(), py_default);
    out.insert("python_same_224_fps".into(), py_same);
    out
}
