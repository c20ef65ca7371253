//! Writing a frames dataset: [`prepare`] checks or creates the folder and lists the shards
//! still to do; [`write_shards`] renders them in parallel, one shard at a time per worker
//! thread (each with its own renderers and its own `NavEnv` for the oracle rollouts), and
//! writes each shard as soon as it is complete.
//!
//! Seeds: a random frame's pose comes from (run seed, frame index); the oracle episodes of a
//! block (one house's frames within a shard) from (run seed, the block's first frame), so a
//! shard is the same whichever thread renders it and whether or not a run was interrupted.

use super::camera::FrameCamera;
use super::meta::{DatasetMeta, FramesConfig, DATASET_FILE};
use super::poses::{along_trajectory, blocks, random_pose, wants_oracle, Block, PoseSource};
use super::shard::{is_temporary, shard_complete, write_shard, FrameRecord};
use super::DatasetError;
use crate::agents::OracleAgent;
use crate::env::bank::{HouseBank, LoadedHouse};
use crate::env::nav::{EnvConfig, NavEnv};
use crate::env::play;
use crate::house::Pose;
use crate::io::{write_atomic, IoError};
use crate::seeding::{derive, rng};
use crate::sim::Mode;
use crate::task::sampling::sample;
use crate::task::{TaskKind, Weights};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// Consecutive failed episode draws after which a block's remaining oracle frames are posed at
/// random (a house whose targets cannot be reached from any sampled start).
const MAX_FAILED_DRAWS: u32 = 8;

/// Checks or creates the dataset folder `out` for `meta` and returns the shards still to
/// render. A new folder gets `dataset.json`; an existing dataset must match `meta`; temporary
/// shard folders of an interrupted run are removed (one run per folder at a time).
///
/// # Errors
/// [`DatasetError::Mismatch`] naming the first field in which the folder's `dataset.json`
/// differs; [`DatasetError::NotDataset`] for a non-empty folder without one (or with one this
/// build cannot read); [`DatasetError::Damaged`] for an incomplete shard folder; I/O errors.
pub fn prepare(out: &Path, meta: &DatasetMeta) -> Result<Vec<usize>, DatasetError> {
    let io = |error| IoError {
        path: out.to_path_buf(),
        error,
    };
    std::fs::create_dir_all(out).map_err(io)?;
    let mut others = Vec::new();
    for entry in std::fs::read_dir(out).map_err(io)? {
        let entry = entry.map_err(io)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if is_temporary(&name) {
            let path = entry.path();
            std::fs::remove_dir_all(&path).map_err(|error| IoError { path, error })?;
        } else if name != DATASET_FILE {
            others.push(name);
        }
    }
    let meta_path = out.join(DATASET_FILE);
    if meta_path.exists() {
        DatasetMeta::read(out)?.require(out, meta)?;
    } else if let Some(name) = others.iter().min() {
        return Err(DatasetError::NotDataset {
            path: out.display().to_string(),
            why: format!("it has no {DATASET_FILE} but is not empty (it holds {name})"),
        });
    } else {
        write_atomic(&meta_path, meta.to_json().as_bytes())?;
    }
    let mut todo = Vec::new();
    for k in 0..meta.config.num_shards() {
        if !shard_complete(out, meta, k)? {
            todo.push(k);
        }
    }
    Ok(todo)
}

/// Renders and writes `shards` of the dataset in `out` (prepared by [`prepare`]) on `threads`
/// workers; `tick` is called after every frame. Returns the number of frames written.
///
/// # Errors
/// The first failing shard's error (shards already written stay written).
pub fn write_shards(
    out: &Path,
    meta: &DatasetMeta,
    bank: &HouseBank,
    shards: &[usize],
    threads: usize,
    tick: &(dyn Fn() + Sync),
) -> Result<u64, DatasetError> {
    let cfg = meta.config;
    let env_cfg = EnvConfig {
        width: cfg.width,
        height: cfg.height,
        mode: Mode::Kinematic,
        ..EnvConfig::default()
    };
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let results: Vec<Result<u64, DatasetError>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads.clamp(1, shards.len().max(1)))
            .map(|_| {
                s.spawn(|| -> Result<u64, DatasetError> {
                    let mut env = NavEnv::new(bank.clone(), TaskKind::ObjectNav, env_cfg);
                    let mut written = 0;
                    while !stop.load(Ordering::Relaxed) {
                        let Some(&k) = shards.get(next.fetch_add(1, Ordering::Relaxed)) else {
                            break;
                        };
                        let frames = render_shard(meta, bank, &mut env, k, tick)
                            .and_then(|f| {
                                write_shard(out, k, &f, cfg.width, cfg.height)?;
                                Ok(f.len() as u64)
                            })
                            .inspect_err(|_| stop.store(true, Ordering::Relaxed))?;
                        written += frames;
                    }
                    Ok(written)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("dataset worker panicked"))
            .collect()
    });
    let mut total = 0;
    for r in results {
        total += r?;
    }
    Ok(total)
}

/// The frames of shard `k` with their records, in frame order.
fn render_shard(
    meta: &DatasetMeta,
    bank: &HouseBank,
    env: &mut NavEnv,
    k: usize,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<(FrameRecord, Vec<u8>)>, DatasetError> {
    let cfg = &meta.config;
    let mut out = Vec::with_capacity(cfg.shard_frames(k).count());
    for block in blocks(cfg, meta.houses.len(), k) {
        let entry = &meta.houses[block.house];
        let house = bank.get(&entry.id)?;
        let poses = block_poses(meta, &house, env, &block)?;
        let mut camera =
            FrameCamera::new(house.clone(), &meta.labels, cfg.width, cfg.height, cfg.grid)?;
        for (index, (pose, source, target)) in block.frames.clone().zip(poses) {
            let (rgb, labels) = camera.capture(pose)?;
            let record = FrameRecord {
                index,
                house: entry.id.clone(),
                split: entry.split,
                source,
                target,
                pose: [pose.x, pose.y, pose.yaw_deg, pose.pitch_deg],
                labels,
            };
            out.push((record, rgb));
            tick();
        }
    }
    debug_assert!(out.iter().map(|(r, _)| r.index).eq(cfg.shard_frames(k)));
    Ok(out)
}

/// The pose of every frame of a block, with its source and (oracle) target: oracle frames take
/// poses along oracle trajectories toward sampled ObjectNav targets, the others (and oracle
/// frames of a house where no episode can be drawn) uniformly random lattice poses.
fn block_poses(
    meta: &DatasetMeta,
    house: &Arc<LoadedHouse>,
    env: &mut NavEnv,
    block: &Block,
) -> Result<Vec<(Pose, PoseSource, Option<String>)>, DatasetError> {
    let cfg = &meta.config;
    let id = &house.ctx.spec.id;
    let wanted = block
        .frames
        .clone()
        .filter(|&i| wants_oracle(i, cfg.oracle_fraction))
        .count();
    let mut oracle = oracle_poses(house, env, cfg, block.frames.start, wanted)?.into_iter();
    let lattice = house.ctx.nav.lattice();
    block
        .frames
        .clone()
        .map(|i| {
            if wants_oracle(i, cfg.oracle_fraction) {
                if let Some((pose, target)) = oracle.next() {
                    return Ok((pose, PoseSource::Oracle, Some(target)));
                }
            }
            let pose = random_pose(lattice, &mut rng(cfg.seed, "frames-random-pose", i))
                .ok_or_else(|| DatasetError::NoPoses { house: id.clone() })?;
            Ok((pose, PoseSource::Random, None))
        })
        .collect()
}

/// Up to `wanted` poses along oracle ObjectNav trajectories in `house` (the last
/// `cfg.oracle_tail` poses of each when that is positive), with each one's target category,
/// from the episodes seeded by (seed, `first`).
fn oracle_poses(
    house: &Arc<LoadedHouse>,
    env: &mut NavEnv,
    cfg: &FramesConfig,
    first: u64,
    wanted: usize,
) -> Result<Vec<(Pose, String)>, DatasetError> {
    let seed = cfg.seed;
    let mut draws = rng(seed, "frames-oracle", first);
    let weights = Weights::uniform(TaskKind::ObjectNav);
    let mut counts = [0; 16];
    let mut out = Vec::with_capacity(wanted);
    let (mut episode, mut failed) = (0u64, 0);
    while out.len() < wanted && failed < MAX_FAILED_DRAWS {
        let Some(ep) = sample(
            &house.ctx,
            TaskKind::ObjectNav,
            1,
            "frames",
            &mut counts,
            &mut draws,
        )
        .pop() else {
            failed += 1;
            continue;
        };
        failed = 0;
        let target = ep.target.clone().unwrap_or_default();
        let s = derive(derive(seed, "frames-rollout", first), "episode", episode);
        episode += 1;
        play(env, &mut OracleAgent::default(), &weights, &ep, s).map_err(|error| {
            DatasetError::Env {
                house: house.ctx.spec.id.clone(),
                error,
            }
        })?;
        for pose in along_trajectory(
            env.trajectory(),
            wanted - out.len(),
            cfg.oracle_tail as usize,
        ) {
            out.push((pose, target.clone()));
        }
    }
    Ok(out)
}
