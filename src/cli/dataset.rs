//! `promptnav dataset frames`: robot-camera frames with labels from segmentation and depth,
//! for pretraining the visual encoder (format: `dataset` module doc).

use super::episodes::house_files;
use super::{bad, progress};
use crate::dataset::{
    prepare, write_shards, DatasetError, DatasetMeta, FramesConfig, HouseEntry, LabelSet, Stats,
};
use crate::env::bank::HouseBank;
use crate::error::ClassifyExt;
use crate::house::assets::AssetLibrary;
use crate::house::io::load_spec;
use crate::mjcf::robot::Robot;
use crate::render::frames::parse_size;
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `dataset`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand, Debug)]
enum Command {
    /// Render labelled frames (category presence within 1 m and in view, per-cell class map,
    /// coarse depth) from random reachable poses and oracle trajectories; sharded, resumable.
    Frames(FramesArgs),
}

/// Arguments of `dataset frames`.
#[derive(clap::Args, Debug)]
struct FramesArgs {
    /// Folder of generated houses (`house-*.json`).
    #[arg(long)]
    houses: PathBuf,
    /// Number of frames.
    #[arg(long)]
    count: u64,
    /// Frame size WxH.
    #[arg(long, default_value = "224x224")]
    size: String,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder (a rerun with the same arguments resumes it).
    #[arg(long)]
    out: PathBuf,
    /// Cells per side of the class map and coarse depth.
    #[arg(long, default_value_t = 7)]
    grid: u32,
    /// Frames per shard.
    #[arg(long, default_value_t = 256)]
    shard_size: u32,
    /// Fraction of frames posed along oracle trajectories (the rest: random reachable poses).
    #[arg(long, default_value_t = 0.5)]
    oracle_fraction: f64,
    /// Take oracle frames only from the last N distinct poses of each trajectory (the approach
    /// to the goal: more frames with the target within reach, one oracle episode per N
    /// frames); 0: poses spread over whole trajectories.
    #[arg(long, default_value_t = 0)]
    oracle_tail: u32,
    /// Asset library the houses were generated with; it defines the label set (default: the
    /// built-in library).
    #[arg(long)]
    assets: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `dataset`.
pub fn run(a: Args) -> crate::cli::Result<()> {
    match a.command {
        Command::Frames(f) => frames(f),
    }
}

fn frames(a: FramesArgs) -> crate::cli::Result<()> {
    let (width, height) = parse_size(&a.size).map_err(bad)?;
    let config = FramesConfig {
        width,
        height,
        grid: a.grid,
        count: a.count,
        shard_size: a.shard_size,
        seed: a.seed,
        oracle_fraction: a.oracle_fraction,
        oracle_tail: a.oracle_tail,
    };
    config.validate().classify()?;
    let labels = match &a.assets {
        Some(p) => LabelSet::from_library(&AssetLibrary::from_path(p).classify()?),
        None => LabelSet::from_library(AssetLibrary::builtin()),
    };
    let files = house_files(&a.houses)?;
    let houses: Vec<HouseEntry> = files
        .par_iter()
        .map(|f| {
            let spec = load_spec(f)?;
            let stem = f.file_stem().map(|s| s.to_string_lossy().into_owned());
            if stem.as_deref() != Some(spec.id.as_str()) {
                return Err(bad(format!(
                    "{}: holds house '{}'; a house file must be named <id>.json",
                    f.display(),
                    spec.id
                )));
            }
            Ok(HouseEntry::of(&spec))
        })
        .collect::<crate::cli::Result<_>>()?;
    let meta = DatasetMeta::new(config, labels, houses).classify()?;
    let todo = prepare(&a.out, &meta).map_err(|e| match e {
        DatasetError::Mismatch { .. } => bad(format!(
            "{e} (write to another --out, or rerun with the arguments that folder was made with)"
        )),
        other => other.into(),
    })?;
    let todo_frames: u64 = todo
        .iter()
        .map(|&k| config.shard_frames(k).end - config.shard_frames(k).start)
        .sum();
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let bank = HouseBank::from_dir(&a.houses, Robot::builtin());
    let pb = progress(todo_frames, a.quiet, "frames");
    let t = std::time::Instant::now();
    let written = write_shards(&a.out, &meta, &bank, &todo, threads, &|| pb.inc(1));
    pb.finish_and_clear();
    let written = written.classify()?;
    let secs = t.elapsed().as_secs_f64();
    let stats = Stats::collect(&a.out, &meta).classify()?;
    stats.write(&a.out).classify()?;
    let shards = config.num_shards();
    println!(
        "{} frames in {shards} shards ({} written, {} already complete) at {width}x{height}, \
         grid {g}x{g}, into {}",
        stats.frames,
        todo.len(),
        shards - todo.len(),
        a.out.display(),
        g = config.grid,
    );
    println!(
        "rendered {written} frames in {secs:.2} s ({:.1} frames/s, {threads} threads)",
        written as f64 / secs.max(1e-9)
    );
    let count = |m: &std::collections::BTreeMap<String, u64>| {
        m.iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "poses: {}; splits: {}",
        count(&stats.sources),
        count(&stats.splits)
    );
    println!(
        "{:<16} {:>8} {:>8} {:>8}",
        "category", "in view", "<= 1 m", "cells"
    );
    let mut unseen = 0;
    for c in &stats.categories {
        if c.in_view == 0 {
            unseen += 1;
            continue;
        }
        println!(
            "{:<16} {:>8} {:>8} {:>8}",
            c.name, c.in_view, c.near, c.cells
        );
    }
    let structure: Vec<String> = stats
        .structure
        .iter()
        .map(|s| format!("{} {}", s.name, s.cells))
        .collect();
    println!(
        "{unseen} categories never in view; cells: {}",
        structure.join(", ")
    );
    Ok(())
}
