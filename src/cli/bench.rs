//! `promptnav bench`: the speed benchmarks, printed and optionally written as one flat JSON
//! object.

use super::bad;
use crate::bench::soak::{soak, soak_keys, SoakOptions};
use crate::bench::{run as run_bench, BenchOptions, SECTIONS};
use std::path::PathBuf;

/// Arguments of `bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Write the results as one flat JSON object to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// A shorter run (fewer houses, frames and steps), for a quick look.
    #[arg(long)]
    quick: bool,
    /// Skip the Python mujoco.Renderer peer.
    #[arg(long)]
    no_python: bool,
    /// Run only these sections (comma separated: houses, render, physics, python, env,
    /// train, eval); with --json, the keys they measure are updated in the existing file and
    /// the others kept.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Instead of the speed sections, a soak: random non-End actions through a threaded
    /// vector env on generated houses (40 by default) in physics mode, counting NaN observations or
    /// rewards, poses outside every room and MuJoCo warnings, and sampling the resident size
    /// (`soak_*` keys; with --json they are merged into the existing file).
    #[arg(long, conflicts_with_all = ["only", "quick", "no_python"])]
    soak: bool,
    /// The soak's env steps (all envs together).
    #[arg(long, value_name = "N", default_value_t = 200_000, requires = "soak")]
    soak_steps: u64,
    /// The soak's envs.
    #[arg(long, value_name = "N", default_value_t = 8, requires = "soak")]
    soak_envs: usize,
    /// The soak's generated houses (four episodes each). Fewer houses let every env meet all
    /// of them early, so what is left of the memory curve is growth with steps alone.
    #[arg(long, value_name = "N", default_value_t = 40, requires = "soak")]
    soak_houses: u32,
    /// After each resident-size sample of the soak, return the allocator's free pages to the
    /// system (glibc's malloc_trim) and sample again (`soak_rss_trimmed_*` keys): what that
    /// curve keeps is live memory, while the plain curve also holds memory freed but kept
    /// for reuse.
    #[arg(long, requires = "soak")]
    soak_trim: bool,
    /// The soak's physics profile (`soak_physics` key): `reference` or `fast`.
    #[arg(long, value_enum, default_value_t, requires = "soak")]
    soak_physics: crate::mjcf::Physics,
}

/// Runs `bench`.
pub fn run(a: Args) -> crate::cli::Result<()> {
    let mut opts = BenchOptions::default();
    if a.quick {
        opts.houses = 60;
        opts.frames = 120;
        opts.physics_steps = 20_000;
        opts.train_steps = 16 * 32 * 3;
    }
    opts.python = !a.no_python;
    if let Some(s) = a.only.iter().find(|s| !SECTIONS.contains(&s.as_str())) {
        return Err(bad(format!(
            "--only {s}: not a section (one of {})",
            SECTIONS.join(", ")
        )));
    }
    if !a.only.is_empty() {
        opts.only = Some(a.only.clone());
    }
    let log = |line: &str| eprintln!("bench: {line}");
    let stat = || std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let stat_before = stat();
    let mut results = if a.soak {
        if a.soak_steps == 0 || a.soak_envs == 0 || a.soak_houses == 0 {
            return Err(bad(
                "--soak-steps, --soak-envs and --soak-houses must be at least 1",
            ));
        }
        let so = SoakOptions {
            steps: a.soak_steps,
            envs: a.soak_envs,
            houses: a.soak_houses,
            trim: a.soak_trim,
            physics: a.soak_physics,
            ..SoakOptions::default()
        };
        let counts = soak(&so, &log).map_err(|e| anyhow::anyhow!("soak: {e}"))?;
        soak_keys(&so, &counts)
    } else {
        run_bench(&opts, &log)?
    };
    // how much CPU time the hypervisor took while it ran (absent where /proc/stat is not)
    if let Some(share) = crate::bench::cpu_steal_share(&stat_before, &stat()) {
        results.insert(
            "cpu_steal_share".into(),
            ((share * 1000.0).round() / 1000.0).into(),
        );
    }
    // the process settings the figures depend on, "" where unset: what llvmpipe rasterised
    // with (`rasterise_on_rendering_thread`; the Python peer inherits it) and libgomp's spin
    // count (`TRAINING_OMP_SPIN_COUNT`)
    for (key, var) in [
        (
            "llvmpipe_threads",
            crate::render::camera::RASTERISER_THREADS_VAR,
        ),
        ("gomp_spincount", crate::cli::OMP_SPIN_VAR),
    ] {
        results.insert(key.into(), std::env::var(var).unwrap_or_default().into());
    }
    if let (Some(path), true) = (&a.json, a.soak || !a.only.is_empty()) {
        if let Ok(text) = std::fs::read_to_string(path) {
            let mut old: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text)
                .map_err(|e| {
                bad(format!(
                    "{}: not a bench results object: {e}",
                    path.display()
                ))
            })?;
            old.append(&mut results);
            results = old;
        }
    }
    let text = serde_json::to_string_pretty(&results)? + "\n";
    if let Some(path) = &a.json {
        crate::io::write_atomic(path, text.as_bytes())?;
        eprintln!("bench: wrote {}", path.display());
    }
    print!("{text}");
    Ok(())
}
