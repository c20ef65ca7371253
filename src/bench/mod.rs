//! Speed benchmarks behind `promptnav bench` and `benches/speed.rs`: house generation +
//! compilation, RGB/depth/segmentation frames per second, physics steps per second, and the
//! Python `mujoco.Renderer` peer on the same MJCF from the same camera in the same run.
//! Results are one flat JSON object; see the README for the keys.

use crate::house::{assets::AssetLibrary, generate::generate, HouseConfig, HouseSpec};
use crate::mjcf::{emit, robot::Robot, EmitOptions, Physics, Quality};
use crate::render::camera::{Renderer, View};
use crate::render::cull::RoomCulling;
use crate::sim::World;
use mujoco_rs::prelude::MjModel;
use rayon::prelude::*;
use serde_json::{json, Map, Value};
use std::time::Instant;

pub mod soak;

/// How much work each measurement does.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Houses generated and compiled for `houses_per_s`.
    pub houses: u32,
    /// Frames per render measurement.
    pub frames: u32,
    /// Physics steps measured.
    pub physics_steps: u32,
    /// Whether to run the Python peer (needs python3 and PyPI to make its venv).
    pub python: bool,
    /// Env steps of each PPO throughput run (rounded to whole 16 × 32 updates, at least 2).
    pub train_steps: u64,
    /// Run only these sections ([`SECTIONS`]); `None`: all of them.
    pub only: Option<Vec<String>>,
}

/// The benchmark's sections, in the order they run: house generation, rendering, physics,
/// the Python peer, env steps, PPO training throughput, evaluation throughput.
pub const SECTIONS: [&str; 7] = [
    "houses", "render", "physics", "python", "env", "train", "eval",
];

impl BenchOptions {
    /// Whether section `name` runs.
    pub fn wants(&self, name: &str) -> bool {
        debug_assert!(SECTIONS.contains(&name));
        self.only
            .as_ref()
            .is_none_or(|o| o.iter().any(|x| x == name))
    }
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            houses: 400,
            frames: 600,
            physics_steps: 200_000,
            python: true,
            train_steps: 16 * 32 * 6,
            only: None,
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
            generate(&format!("bench-{i:05}"), seed, &config, lib)
                .expect("default config generates")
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

fn python_fps(xml: &str, side: u32, frames: u32) -> Option<f64> {
    let dir = tempfile_dir()?;
    let path = dir.join("bench-house.xml");
    std::fs::write(&path, xml).ok()?;
    let script = crate::io::locate(std::path::Path::new("scripts/bench_python.sh")).ok()?;
    let out = std::process::Command::new("bash")
        .arg(script)
        .arg(&path)
        .args([side.to_string(), side.to_string(), frames.to_string()])
        .output()
        .ok()?;
    let _ = std::fs::remove_dir_all(&dir);
    if !out.status.success() {
        eprintln!(
            "bench: python peer failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return None;
    }
    let v: Value = serde_json::from_slice(&out.stdout).ok()?;
    v["fps"].as_f64()
}

/// The machine's CPU model (`/proc/cpuinfo`'s first `model name`), so that a results file
/// says what it was measured on.
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines().find_map(|l| {
                l.strip_prefix("model name")
                    .map(|v| v.trim_start_matches([' ', '\t', ':']).trim().to_string())
            })
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The share of CPU time the hypervisor took from this machine (`steal`) between two readings
/// of `/proc/stat`, or `None` where either reading has no `cpu` line or no time passed. On a
/// shared VM that share makes the same work run slower, so a results file says how much
/// there was while it was measured.
pub fn cpu_steal_share(before: &str, after: &str) -> Option<f64> {
    // user nice system idle iowait irq softirq steal (guest time is inside user and nice)
    let ticks = |stat: &str| -> Option<(u64, u64)> {
        let line = stat.lines().find(|l| l.starts_with("cpu "))?;
        let v: Vec<u64> = line
            .split_whitespace()
            .skip(1)
            .take(8)
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        (v.len() == 8).then(|| (v[7], v.iter().sum()))
    };
    let ((s0, t0), (s1, t1)) = (ticks(before)?, ticks(after)?);
    (t1 > t0).then(|| s1.saturating_sub(s0) as f64 / (t1 - t0) as f64)
}

fn tempfile_dir() -> Option<std::path::PathBuf> {
    let d = std::env::temp_dir().join(format!("promptnav-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d).ok()?;
    Some(d)
}

fn round(v: f64) -> Value {
    json!((v * 10.0).round() / 10.0)
}

/// The sections that draw frames with EGL (everything but house generation, bare physics and
/// the Python peer, which opens its own context).
const EGL_SECTIONS: [&str; 4] = ["render", "env", "train", "eval"];

/// Runs every measurement; `log` receives a line per result.
///
/// # Errors
/// A section that renders is wanted and no EGL device opens a context (checked once, before
/// anything is measured).
pub fn run(
    opts: &BenchOptions,
    log: &dyn Fn(&str),
) -> Result<Map<String, Value>, crate::render::camera::RenderError> {
    let mut out = Map::new();
    let robot = Robot::builtin();
    let lib = AssetLibrary::builtin();
    let threads = rayon::current_num_threads();
    out.insert("threads".into(), json!(threads));
    out.insert("cpu".into(), json!(cpu_model()));

    // typical 5-room houses (rendering, physics, env steps); EGL is checked on them before
    // anything is measured
    let houses = typical_houses(3);
    let worlds: Vec<World> = houses
        .iter()
        .map(|h| World::build(h.clone(), &robot, &EmitOptions::default()).expect("compiles"))
        .collect();
    let ngeom: f64 = worlds
        .iter()
        .map(|w| w.model.ffi().ngeom as f64)
        .sum::<f64>()
        / 3.0;
    out.insert("typical_house_geoms".into(), round(ngeom));
    if EGL_SECTIONS.iter().any(|s| opts.wants(s)) {
        Renderer::new(&worlds[0].model, 8, 8)?;
    }

    if opts.wants("houses") {
        // houses generated + emitted + compiled per second, default config (1–10 rooms), all cores
        let config = HouseConfig::default();
        let t = Instant::now();
        let objects: usize = (0..opts.houses)
            .into_par_iter()
            .map(|i| {
                let seed = crate::seeding::derive(1, "bench-gen", i as u64);
                let h = generate(&format!("house-{i:05}"), seed, &config, lib).expect("generates");
                let xml = emit(&h, &robot, &EmitOptions::default());
                MjModel::from_xml_string(&xml).expect("compiles");
                h.objects.len()
            })
            .sum();
        let hps = opts.houses as f64 / t.elapsed().as_secs_f64();
        out.insert("houses_per_s".into(), round(hps));
        out.insert(
            "houses_mean_objects".into(),
            round(objects as f64 / opts.houses as f64),
        );
        log(&format!(
            "houses_per_s = {hps:.1} ({threads} threads, 1–10 rooms)"
        ));
    }

    if opts.wants("render") {
        for (key, (w, h), kind) in [
            ("render_rgb_224_fps", (224, 224), 0),
            // the same frames with frustum culling off: what culling gains, in this run
            ("render_rgb_224_fps_unculled", (224, 224), 3),
            // with room and portal culling too (the envs' setting): what it adds, in this run
            ("render_rgb_224_fps_rooms", (224, 224), 4),
            ("render_rgb_64_fps", (64, 64), 0),
            ("render_rgb_64_fps_unculled", (64, 64), 3),
            ("render_rgb_64_fps_rooms", (64, 64), 4),
            ("render_rgb_400x300_fps", (400, 300), 0),
            ("render_depth_224_fps", (224, 224), 1),
            ("render_seg_224_fps", (224, 224), 2),
        ] {
            let per_frame = opts.frames / worlds.len() as u32;
            let mut total = 0.0;
            for world in &worlds {
                let mut d = world.make_data();
                let mut r = Renderer::new(&world.model, w, h).expect("EGL renderer");
                r.set_frustum_culling(kind != 3);
                if kind == 4 {
                    r.set_room_culling(RoomCulling::new(world));
                }
                let mut seg = Vec::new();
                total += fps(per_frame, || match kind {
                    0 | 3 | 4 => {
                        r.rgb(&mut d, View::Robot).expect("render");
                    }
                    1 => {
                        r.depth(&mut d, View::Robot).expect("render");
                    }
                    _ => r
                        .segmentation(&mut d, View::Robot, &mut seg)
                        .expect("render"),
                });
            }
            let v = total / worlds.len() as f64;
            out.insert(key.into(), round(v));
            log(&format!("{key} = {v:.1}"));
        }
        // what the culling keeps, as geoms drawn per robot frame over random poses (a count,
        // the same on any machine): frustum culling alone, and with room and portal culling
        let (drawn, drawn_rooms) = geoms_drawn(&worlds, 20);
        out.insert("render_geoms_drawn_per_frame".into(), round(drawn));
        out.insert(
            "render_geoms_drawn_per_frame_rooms".into(),
            round(drawn_rooms),
        );
        log(&format!(
            "render_geoms_drawn_per_frame = {drawn:.1}, with room culling {drawn_rooms:.1}"
        ));
    }

    // physics: the robot driving in circles in a typical house
    if opts.wants("physics") {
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
    }

    // the Python peer on the same MJCF, same camera, same size: 224×224 (the paper's frames)
    // and 64×64 (the training frames), each against ours on that house in the same run
    let (mut py_default, mut py_same) = (Value::Null, Value::Null);
    let mut py_same_64 = Value::Null;
    if opts.python && opts.wants("python") {
        let ours = emit(&houses[0], &robot, &EmitOptions::default());
        let default = emit(
            &houses[0],
            &robot,
            &EmitOptions {
                quality: Quality::MujocoDefault,
                ..EmitOptions::default()
            },
        );
        let ours_fps = |side: u32| {
            let mut d = worlds[0].make_data();
            let mut r = Renderer::new(&worlds[0].model, side, side).expect("EGL renderer");
            let f = fps(opts.frames, || {
                r.rgb(&mut d, View::Robot).expect("render");
            });
            (f * 10.0).round() / 10.0
        };
        let (ours_224, ours_64) = (ours_fps(224), ours_fps(64));
        if let Some(p) = python_fps(&default, 224, opts.frames / 4) {
            py_default = round(p);
            out.insert(
                "speedup_vs_python_default".into(),
                json!((ours_224 / p * 100.0).round() / 100.0),
            );
        }
        if let Some(p) = python_fps(&ours, 224, opts.frames) {
            py_same = round(p);
            out.insert(
                "speedup_vs_python_same".into(),
                json!((ours_224 / p * 100.0).round() / 100.0),
            );
        }
        if let Some(p) = python_fps(&ours, 64, opts.frames) {
            py_same_64 = round(p);
            out.insert(
                "speedup_vs_python_same_64".into(),
                json!((ours_64 / p * 100.0).round() / 100.0),
            );
        }
        out.insert("rust_same_house_224_fps".into(), json!(ours_224));
        out.insert("rust_same_house_64_fps".into(), json!(ours_64));
        log(&format!("python_default_224_fps = {py_default}, python_same_224_fps = {py_same}, ours on that house = {ours_224}; python_same_64_fps = {py_same_64}, ours = {ours_64}"));
    }
    if opts.wants("python") {
        out.insert("python_default_224_fps".into(), py_default);
        out.insert("python_same_224_fps".into(), py_same);
        out.insert("python_same_64_fps".into(), py_same_64);
    }
    if opts.wants("env") {
        env_steps(opts, &houses, &robot, &mut out, log);
    }
    #[cfg(feature = "tch")]
    if opts.wants("train") {
        train_throughput(opts, &houses, &robot, &mut out, log);
    }
    #[cfg(feature = "tch")]
    if opts.wants("eval") {
        eval_throughput(&houses, &robot, &mut out, log);
    }
    Ok(out)
}

/// Four ObjectNav episodes per house, sampled the official way.
fn bench_episodes(houses: &[HouseSpec]) -> Vec<crate::task::episode::Episode> {
    use crate::task::episode::HouseContext;
    use crate::task::sampling::sample;
    use crate::task::TaskKind;
    let mut counts = [0; 16];
    let mut rng = crate::seeding::rng(0, "bench-episodes", 0);
    houses
        .iter()
        .flat_map(|h| {
            sample(
                &HouseContext::new(h.clone()),
                TaskKind::ObjectNav,
                4,
                "bench",
                &mut counts,
                &mut rng,
            )
        })
        .collect()
}

/// Training throughput of the `cpu` preset (16 threaded envs, the official PPO settings) on
/// typical houses: PPO fine-tuning the shipped promptable policy (`train_frames_per_s`), the
/// same with kinematic actions (`train_frames_per_s_kinematic`), PPO with the trunk trained from
/// scratch (`train_frames_per_s_scratch`), and the imitation phase with the pretrained trunk,
/// goal-perception heads and the explorer labelling every step (`imitation_frames_per_s`): env
/// frames per second end to end after a warm-up update, and the rollout / update split.
///
/// The PPO rows start from the shipped checkpoint ([`shipped_promptable`], recorded as
/// `train_policy`) because an untrained network samples End in one step of six: its episodes
/// end after a few steps, so its rows measure mostly resets, not the 60–180-step episodes of a
/// real run. `_scratch` has no such checkpoint (its trunk is trained), so its episodes stay
/// short; without the shipped model every row falls back to an untrained network.
#[cfg(feature = "tch")]
fn train_throughput(
    opts: &BenchOptions,
    houses: &[HouseSpec],
    robot: &Robot,
    out: &mut Map<String, Value>,
    log: &dyn Fn(&str),
) {
    use crate::env::bank::HouseBank;
    use crate::env::nav::EnvConfig;
    use crate::env::threaded::ThreadedVecEnv;
    use crate::policy::EncoderKind;
    use crate::task::TaskKind;
    use crate::train::{train, Flow, PpoConfig, TrainOptions, UpdateReport};

    let episodes = bench_episodes(houses);
    let n = 16;
    let updates = (opts.train_steps / (n as u64 * 32)).max(2);
    use crate::task::action::Mode;
    let shipped = shipped_promptable().and_then(|ckpt| {
        crate::policy::checkpoint::read_json::<crate::policy::NetConfig>(
            &ckpt.join(crate::policy::checkpoint::NETWORK_FILE),
        )
        .ok()
        .map(|net| (ckpt, net))
    });
    out.insert(
        "train_policy".into(),
        json!(if shipped.is_some() {
            "shipped promptable policy"
        } else {
            "untrained cpu-preset network"
        }),
    );
    let (reference, fast) = (Physics::Reference, Physics::Fast);
    let cases = [
        ("train_", "", true, false, Mode::Dynamic, reference),
        ("train_", "_scratch", false, false, Mode::Dynamic, reference),
        // the same PPO on AI2-THOR's teleporting actions (`train --action-mode kinematic`)
        (
            "train_",
            "_kinematic",
            true,
            false,
            Mode::Kinematic,
            reference,
        ),
        // and under the fast physics profile (`train --physics fast`)
        ("train_", "_fast", true, false, Mode::Dynamic, fast),
        ("imitation_", "", true, true, Mode::Dynamic, reference),
    ];
    for (phase, suffix, pretrained, imitation, mode, physics) in cases {
        let from_shipped = shipped.as_ref().filter(|_| pretrained && !imitation);
        // a shipped encoder that cannot be found is reported by `cpu_net` below, by its path
        let trunk =
            pretrained.then(|| crate::pretrain::shipped_encoder().unwrap_or_else(|e| e.path));
        let built = match from_shipped {
            Some((_, net)) => Ok(net.clone()),
            None => crate::pretrain::cpu_net(
                TaskKind::ObjectNav,
                EncoderKind::Codebook,
                trunk.as_deref(),
            )
            .map(|mut net| {
                net.aux_heads = imitation;
                net
            }),
        };
        let net = match built {
            Ok(net) => net,
            Err(e) => {
                log(&format!("{phase}frames_per_s{suffix}: skipped ({e})"));
                continue;
            }
        };
        let side = net.image_size as u32;
        let bank = HouseBank::from_specs(houses.to_vec(), robot.clone())
            .and_then(|b| b.with_physics(physics))
            .expect("typical houses compile");
        let env_cfg = EnvConfig {
            width: side,
            height: side,
            mode,
            ..EnvConfig::default()
        };
        let il = imitation.then(crate::train::ImitationConfig::default);
        let mut venv = match &il {
            Some(il) => {
                let expert = il.expert;
                let make: crate::env::threaded::ExpertFactory = std::sync::Arc::new(move || {
                    Box::new(crate::agents::ExplorerAgent::new(expert))
                });
                ThreadedVecEnv::with_expert(n, bank, TaskKind::ObjectNav, env_cfg, make)
            }
            None => ThreadedVecEnv::new(n, bank, TaskKind::ObjectNav, env_cfg),
        };
        let cfg = PpoConfig {
            num_envs: n,
            total_steps: updates * n as u64 * 32,
            rollout_lengths: vec![32],
            stage_boundaries: vec![],
            checkpoint_interval: 1_000_000,
            imitation: il,
            init_from: from_shipped.map(|(ckpt, _)| ckpt.clone()),
            ..PpoConfig::default()
        };
        let dir = std::env::temp_dir().join(format!(
            "promptnav-bench-{phase}{}{suffix}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        let mut rows: Vec<(f64, f64, f64)> = Vec::new();
        let mut last_step = 0.0;
        let mut hook = |r: &UpdateReport| {
            let get = |k: &str| r.metrics.get(k).copied().unwrap_or(0.0);
            let step = r.global_step as f64;
            rows.push((
                step - last_step,
                get("timing/rollout_s"),
                get("timing/update_s"),
            ));
            last_step = step;
            Flow::Continue
        };
        let mut pool = |_env: usize, _index: u64, seed: u64| {
            episodes
                [(crate::seeding::derive(seed, "bench-train", 0) % episodes.len() as u64) as usize]
                .clone()
        };
        let opts_train = TrainOptions {
            out_dir: dir.clone(),
            resume: false,
            restart_episodes: false,
        };
        let result = train(&cfg, &net, &mut venv, &mut pool, &opts_train, &mut hook);
        let _ = std::fs::remove_dir_all(&dir);
        if let Err(e) = result {
            log(&format!("{phase}frames_per_s{suffix}: failed ({e})"));
            continue;
        }
        // the first update warms up (allocations, EGL contexts, oneDNN kernels)
        let (frames, roll, upd) = rows
            .iter()
            .skip(1)
            .fold((0.0, 0.0, 0.0), |a, r| (a.0 + r.0, a.1 + r.1, a.2 + r.2));
        let fps = frames / (roll + upd).max(1e-9);
        out.insert(format!("{phase}frames_per_s{suffix}"), round(fps));
        out.insert(
            format!("{phase}rollout_share{suffix}"),
            json!(((roll / (roll + upd).max(1e-9)) * 1000.0).round() / 1000.0),
        );
        out.insert(
            format!("{phase}update_ms_per_frame{suffix}"),
            json!((upd / frames.max(1.0) * 1e5).round() / 100.0),
        );
        log(&format!(
            "{phase}frames_per_s{suffix} = {fps:.1} ({n} envs, {side}x{side}, rollout {:.0} % of the time, update {:.2} ms per frame)",
            100.0 * roll / (roll + upd).max(1e-9),
            upd / frames.max(1.0) * 1e3
        ));
    }
}

/// The shipped promptable policy's newest checkpoint (`models/objectnav-codebook`), if this
/// build can find it.
#[cfg(feature = "tch")]
fn shipped_promptable() -> Option<std::path::PathBuf> {
    let run = crate::io::locate(std::path::Path::new(
        "models/objectnav-codebook/network.json",
    ))
    .ok()?;
    Some(crate::agents::PolicyAgent::checkpoint_dir(run.parent()?))
}

/// The `cpu`-preset policy `eval` plays: the shipped promptable checkpoint when there is one
/// ([`shipped_promptable`]), else a freshly initialised network of the same shape (the same
/// cost per step) saved into `dir`.
#[cfg(feature = "tch")]
fn bench_policy(dir: &std::path::Path) -> Result<(std::path::PathBuf, &'static str), String> {
    use crate::policy::{ActorCritic, EncoderKind};
    use crate::task::TaskKind;
    if let Some(ckpt) = shipped_promptable() {
        return Ok((ckpt, "shipped promptable policy"));
    }
    let trunk = crate::pretrain::shipped_encoder().map_err(|e| e.to_string())?;
    let cfg = crate::pretrain::cpu_net(TaskKind::ObjectNav, EncoderKind::Codebook, Some(&trunk))
        .map_err(|e| e.to_string())?;
    let net = ActorCritic::new(&cfg, tch::Device::Cpu, 1).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    net.save(dir).map_err(|e| e.to_string())?;
    Ok((dir.to_path_buf(), "untrained cpu-preset network"))
}

/// Evaluation throughput as `promptnav eval` runs it (episodes in parallel on every core, one
/// libtorch thread each): the paper's six configurations × the bench episodes with the `cpu`
/// policy ([`bench_policy`]), in episodes per minute and env steps per second.
#[cfg(feature = "tch")]
fn eval_throughput(
    houses: &[HouseSpec],
    robot: &Robot,
    out: &mut Map<String, Value>,
    log: &dyn Fn(&str),
) {
    use crate::env::bank::HouseBank;
    use crate::env::nav::EnvConfig;
    use crate::eval::configs::{paper, WeightConfig};
    use crate::eval::run::{jobs, run_jobs, AgentFactory};
    use crate::task::TaskKind;

    struct Policy(std::path::PathBuf);
    impl AgentFactory for Policy {
        fn policies(&self) -> Vec<String> {
            vec!["policy".into()]
        }
        fn make(
            &self,
            policy: &str,
            _config: &WeightConfig,
        ) -> Result<Box<dyn crate::agents::Agent>, String> {
            crate::agents::PolicyAgent::load(&self.0, TaskKind::ObjectNav, policy)
                .map(|a| Box::new(a) as Box<dyn crate::agents::Agent>)
                .map_err(|e| e.to_string())
        }
    }
    let dir = std::env::temp_dir().join(format!("promptnav-bench-eval-{}", std::process::id()));
    let run = |physics: Physics| -> Result<(f64, f64, &'static str), String> {
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        let (ckpt, what) = bench_policy(&dir.join("policy"))?;
        let factory = Policy(ckpt);
        let episodes = bench_episodes(houses);
        let configs = paper(TaskKind::ObjectNav);
        let all = jobs(&factory.policies(), &configs, &episodes);
        let bank = HouseBank::from_specs(houses.to_vec(), robot.clone())
            .and_then(|b| b.with_physics(physics))
            .map_err(|e| e.to_string())?;
        let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
        tch::set_num_threads(1);
        let records = dir.join("records.jsonl");
        let t = Instant::now();
        let n = run_jobs(
            &all,
            "bench",
            TaskKind::ObjectNav,
            &bank,
            EnvConfig {
                width: 64,
                height: 64,
                ..EnvConfig::default()
            },
            &factory,
            0,
            threads,
            &records,
            &|| {},
        )
        .map_err(|e| e.to_string())?;
        let secs = t.elapsed().as_secs_f64();
        let recs = crate::eval::record::read_records(&records).map_err(|e| e.to_string())?;
        let steps: f64 = recs
            .records
            .iter()
            .map(|r| f64::from(r.episode_length))
            .sum();
        Ok((n as f64 / secs * 60.0, steps / secs, what))
    };
    // the fast physics profile (`eval --physics fast`) on the same work
    for (physics, suffix) in [(Physics::Reference, ""), (Physics::Fast, "_fast")] {
        let result = run(physics);
        let _ = std::fs::remove_dir_all(&dir);
        match result {
            Ok((epm, sps, what)) => {
                out.insert(format!("eval_episodes_per_min{suffix}"), round(epm));
                out.insert(format!("eval_steps_per_s{suffix}"), round(sps));
                log(&format!("eval_episodes_per_min{suffix} = {epm:.1}, eval_steps_per_s{suffix} = {sps:.1} ({what}, 64x64, every core, {physics:?} physics)"));
            }
            Err(e) => log(&format!("eval_episodes_per_min{suffix}: skipped ({e})")),
        }
    }
}

/// Mean geoms drawn per 64×64 robot frame over `per_world` seeded random poses (in a room,
/// any heading, a pitch of the action lattice) of each world: with frustum culling alone, and
/// with room culling as well.
fn geoms_drawn(worlds: &[World], per_world: usize) -> (f64, f64) {
    use rand::{Rng, SeedableRng};
    let (mut plain, mut rooms, mut frames) = (0, 0, 0);
    for (i, w) in worlds.iter().enumerate() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(i as u64);
        let mut a = Renderer::new(&w.model, 64, 64).expect("EGL renderer");
        let mut b = Renderer::new(&w.model, 64, 64).expect("EGL renderer");
        b.set_room_culling(RoomCulling::new(w));
        let mut d = w.make_data();
        let [x0, y0, x1, y1] = w.house.bounds();
        let mut n = 0;
        while n < per_world {
            let (x, y) = (rng.random_range(x0..x1), rng.random_range(y0..y1));
            if w.house.room_containing(x, y).is_none() {
                continue;
            }
            n += 1;
            let pose = crate::house::Pose {
                x,
                y,
                yaw_deg: rng.random_range(0.0..360.0),
                pitch_deg: [-30.0, 0.0, 30.0][rng.random_range(0..3)],
            };
            w.set_pose(&mut d, pose);
            a.rgb(&mut d, View::Robot).expect("render");
            b.rgb(&mut d, View::Robot).expect("render");
            plain += a.drawn();
            rooms += b.drawn();
            frames += 1;
        }
    }
    let f = frames.max(1) as f64;
    (plain as f64 / f, rooms as f64 / f)
}

/// Full ObjectNav steps (dynamic action + RGB + visibility + rewards) with random actions on
/// typical houses: one env at 224×224 and at `TRAIN_SIZE`, with the split of time, and a
/// threaded vector env on every core.
fn env_steps(
    opts: &BenchOptions,
    houses: &[HouseSpec],
    robot: &Robot,
    out: &mut Map<String, Value>,
    log: &dyn Fn(&str),
) {
    use crate::env::bank::HouseBank;
    use crate::env::nav::{EnvConfig, NavEnv};
    use crate::env::threaded::ThreadedVecEnv;
    use crate::sim::Mode;
    use crate::task::TaskKind;

    let bank =
        HouseBank::from_specs(houses.to_vec(), robot.clone()).expect("typical houses compile");
    let episodes = bench_episodes(houses);
    let steps = opts.frames as usize;
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let workloads = 4 * cores;
    let fast = bank
        .clone()
        .with_physics(Physics::Fast)
        .expect("typical houses compile");
    for (key, size, mode, bank) in [
        ("objectnav_steps_per_s_224", 224, Mode::Dynamic, &bank),
        (
            "objectnav_steps_per_s_train",
            TRAIN_SIZE,
            Mode::Dynamic,
            &bank,
        ),
        // AI2-THOR's teleporting actions (`--action-mode kinematic`) on the same work
        (
            "objectnav_steps_per_s_train_kinematic",
            TRAIN_SIZE,
            Mode::Kinematic,
            &bank,
        ),
        // the fast physics profile (`--physics fast`) on the same work
        (
            "objectnav_steps_per_s_train_fast",
            TRAIN_SIZE,
            Mode::Dynamic,
            &fast,
        ),
    ] {
        let cfg = EnvConfig {
            width: size,
            height: size,
            mode,
            ..EnvConfig::default()
        };
        let mut env = NavEnv::new(bank.clone(), TaskKind::ObjectNav, cfg);
        let sps = single_rate(&mut env, &episodes, workloads, steps / workloads);
        out.insert(key.into(), round(sps));
        let tm = env.timings();
        let per = |v: f64| json!((v / tm.steps as f64 * 1e5).round() / 100.0);
        if size == 224 {
            out.insert("objectnav_step_ms_physics_224".into(), per(tm.physics_s));
            out.insert("objectnav_step_ms_render_224".into(), per(tm.render_s));
            out.insert(
                "objectnav_step_ms_visibility_224".into(),
                per(tm.visibility_s),
            );
            out.insert("objectnav_step_ms_rewards_224".into(), per(tm.rewards_s));
        }
        log(&format!("{key} = {sps:.1} (physics {:.2} ms, render {:.2} ms, visibility {:.2} ms, rewards {:.2} ms per step)",
            tm.physics_s / tm.steps as f64 * 1e3, tm.render_s / tm.steps as f64 * 1e3,
            tm.visibility_s / tm.steps as f64 * 1e3, tm.rewards_s / tm.steps as f64 * 1e3));
    }
    // the vec env as the trainer runs it (more envs than cores, 4 per core), and one per core
    for (n, key) in [
        (workloads, "objectnav_vec_steps_per_s_224"),
        (cores, "objectnav_vec_1x_steps_per_s_224"),
    ] {
        let rounds = steps / n;
        // the baseline: one env doing the very same work (workloads 0..n, `rounds` steps each)
        let mut env = NavEnv::new(bank.clone(), TaskKind::ObjectNav, EnvConfig::default());
        let one = single_rate(&mut env, &episodes, n, rounds);
        let mut v = ThreadedVecEnv::new(n, bank.clone(), TaskKind::ObjectNav, EnvConfig::default());
        let sps = vec_steps(&mut v, &episodes, rounds);
        out.insert(key.into(), round(sps));
        out.insert(format!("{key}_envs"), json!(n));
        out.insert(format!("{key}_one_env_same_work"), round(one));
        out.insert(
            format!("{key}_speedup"),
            json!((sps / one * 100.0).round() / 100.0),
        );
        log(&format!(
            "{key} = {sps:.1} ({n} envs on {cores} cores; one env on the same work {one:.1}: {:.2}x)",
            sps / one
        ));
    }
}

/// Bench workload `i`: episode `i` (cycling) and its own stream of random non-End actions
/// (so episodes run long); an env resets to the same episode when it ends.
fn workload_actions(i: usize) -> impl FnMut() -> crate::task::Action {
    use rand::Rng;
    let mut rng = crate::seeding::rng(0, "bench-actions", i as u64);
    move || crate::task::Action::ALL[[0, 0, 1, 2, 4, 5][rng.random_range(0..6)]]
}

/// Steps/s of one env doing workloads `0..n` in turn, `rounds` steps each (resets untimed).
fn single_rate(
    env: &mut crate::env::nav::NavEnv,
    episodes: &[crate::task::episode::Episode],
    n: usize,
    rounds: usize,
) -> f64 {
    use crate::env::Env;
    let mut busy = 0.0;
    for i in 0..n {
        let ep = &episodes[i % episodes.len()];
        let mut action = workload_actions(i);
        env.reset(ep, 0).expect("reset");
        for _ in 0..rounds {
            let t = Instant::now();
            let s = env.step(action()).expect("step");
            busy += t.elapsed().as_secs_f64();
            if s.terminated || s.truncated {
                env.reset(ep, 0).expect("reset");
            }
        }
    }
    (n * rounds) as f64 / busy.max(1e-9)
}

/// Steps/s of a vector env whose env `i` does workload `i`, stepped in lock-step for `rounds`
/// rounds (resets untimed).
fn vec_steps(
    v: &mut dyn crate::env::VectorEnv<Episode = crate::task::episode::Episode>,
    episodes: &[crate::task::episode::Episode],
    rounds: usize,
) -> f64 {
    use crate::task::{TaskKind, Weights};
    let n = v.num_envs();
    let mut streams: Vec<_> = (0..n).map(workload_actions).collect();
    let ep = |i: usize| &episodes[i % episodes.len()];
    for i in 0..n {
        v.reset(i, ep(i), Weights::uniform(TaskKind::ObjectNav), 0)
            .expect("reset");
    }
    let mut busy = 0.0;
    for _ in 0..rounds.max(1) {
        let acts: Vec<_> = streams.iter_mut().map(|a| a()).collect();
        let t = Instant::now();
        let res = v.step(&acts).expect("step");
        busy += t.elapsed().as_secs_f64();
        for (i, s) in res.iter().enumerate() {
            if s.terminated || s.truncated {
                v.reset(i, ep(i), Weights::uniform(TaskKind::ObjectNav), 0)
                    .expect("reset");
            }
        }
    }
    (rounds.max(1) * n) as f64 / busy.max(1e-9)
}

/// The training resolution of the `cpu` preset used for `objectnav_steps_per_s_train`.
pub const TRAIN_SIZE: u32 = 64;

#[cfg(test)]
mod tests {
    use super::cpu_steal_share;

    #[test]
    fn steal_share_is_the_steal_ticks_over_all_ticks_between_two_readings() {
        let before = "cpu  100 0 50 800 10 0 0 40 0 0\ncpu0 50 0 25 400 5 0 0 20 0 0\n";
        // 200 more ticks, 50 of them stolen
        let after = "cpu  160 0 60 880 10 0 0 90 0 0\ncpu0 90 0 35 445 5 0 0 45 0 0\n";
        assert_eq!(cpu_steal_share(before, after), Some(0.25));
        assert_eq!(cpu_steal_share(before, before), None, "no time passed");
        assert_eq!(cpu_steal_share("intr 5\n", after), None, "no cpu line");
        assert_eq!(
            cpu_steal_share("cpu  1 2 3\n", after),
            None,
            "a kernel without steal"
        );
    }
}
