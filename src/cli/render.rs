//! `promptnav render`: one frame from a house spec, or a batch from a JSONL jobs file.

use super::{bad, progress};
use crate::error::ClassifyExt;
use crate::mjcf::robot::Robot;
use crate::render::frames::parse_size;
use crate::render::job::{pose_from, read_jobs, render_to_file, run_batch, Job, Kind, Scene};
use anyhow::Context;
use std::path::PathBuf;

/// Arguments of `render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// House spec JSON to render (single frame).
    #[arg(long, conflicts_with = "jobs", required_unless_present = "jobs")]
    house: Option<PathBuf>,
    /// Robot pose X,Y,YAW_DEG[,PITCH_DEG] (default: the house's start pose).
    #[arg(long, allow_hyphen_values = true)]
    pose: Option<String>,
    /// Frame size WxH.
    #[arg(long, default_value = "224x224")]
    size: String,
    /// Frame kind: rgb, depth (16-bit PNG, mm) or seg (colour per object + JSON legend).
    #[arg(long, default_value = "rgb")]
    kind: String,
    /// Batch jobs file (JSONL, one frame per line; see `render::job`).
    #[arg(long)]
    jobs: Option<PathBuf>,
    /// Output PNG (single frame) or output folder (batch).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads for batches (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Robot URDF (default: the built-in LoCoBot-like robot).
    #[arg(long)]
    robot: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `render`.
pub fn run(a: Args) -> crate::cli::Result<()> {
    let robot = match &a.robot {
        Some(p) => Robot::from_path(p)?,
        None => Robot::builtin(),
    };
    if let Some(jobs_file) = &a.jobs {
        std::fs::create_dir_all(&a.out)
            .with_context(|| format!("cannot create output folder {}", a.out.display()))?;
        let jobs = read_jobs(jobs_file, &a.out).classify()?;
        let threads = a
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        let pb = progress(jobs.len() as u64, a.quiet, "render");
        let t = std::time::Instant::now();
        let n = run_batch(&jobs, threads, &robot, &|| pb.inc(1))?;
        pb.finish_and_clear();
        let s = t.elapsed().as_secs_f64();
        println!(
            "rendered {n} frames from {} houses in {s:.2} s ({:.1} frames/s, {threads} threads) into {}",
            jobs.iter().map(|j| &j.house).collect::<std::collections::BTreeSet<_>>().len(),
            n as f64 / s.max(1e-9),
            a.out.display()
        );
        return Ok(());
    }
    let house = a
        .house
        .clone()
        .expect("clap requires --house without --jobs");
    let size = parse_size(&a.size).map_err(bad)?;
    let kind = Kind::parse(&a.kind)
        .ok_or_else(|| bad(format!("--kind '{}' is not rgb, depth or seg", a.kind)))?;
    let pose = a
        .pose
        .as_deref()
        .map(|p| {
            let v: Result<Vec<f64>, _> = p.split(',').map(|x| x.trim().parse::<f64>()).collect();
            v.map_err(|_| format!("--pose '{p}' is not X,Y,YAW_DEG[,PITCH_DEG]"))
                .and_then(|v| pose_from(&v))
        })
        .transpose()
        .map_err(bad)?;
    let mut scene = Scene::load(&house, &robot)?;
    let job = Job {
        house,
        pose,
        size,
        kind,
        out: a.out.clone(),
    };
    render_to_file(&mut scene, &job)?;
    println!("wrote {}", a.out.display());
    Ok(())
}
