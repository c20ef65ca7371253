//! `promptnav episodes`: sample a fixed episode list from a folder of generated houses.

use super::bad;
use crate::house::io::load_spec;
use crate::task::episode::{episodes_jsonl, HouseContext};
use crate::task::sampling::sample_set;
use crate::task::TaskKind;
use anyhow::Context;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Arguments of `episodes`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of generated houses (`house-*.json`).
    #[arg(long)]
    houses: PathBuf,
    /// The task.
    #[arg(long, value_enum)]
    task: crate::cli::TaskArg,
    /// Episodes per house.
    #[arg(long, default_value_t = 1)]
    per_house: usize,
    /// Seed of the sampler.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Id prefix (e.g. the split name).
    #[arg(long, default_value = "ep")]
    prefix: String,
    /// Output JSONL file. Episodes name their houses by id only: `eval`, `rollout`, `train`
    /// and `infer` read the house files from the episodes file's folder unless given
    /// `--houses`.
    #[arg(long)]
    out: PathBuf,
}

/// The `house-*.json` files of a folder, sorted.
pub fn house_files(dir: &Path) -> crate::cli::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read houses folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "json")
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("house-"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(bad(format!("{}: no house-*.json files", dir.display())));
    }
    Ok(files)
}

/// Samples `per_house` episodes in every house of `dir`, class-balanced across the whole set.
pub fn sample_dir(
    dir: &Path,
    task: TaskKind,
    per_house: usize,
    seed: u64,
    prefix: &str,
) -> crate::cli::Result<Vec<crate::task::episode::Episode>> {
    let files = house_files(dir)?;
    let contexts: Vec<HouseContext> = files
        .par_iter()
        .map(|f| Ok(HouseContext::new(load_spec(f)?)))
        .collect::<crate::cli::Result<_>>()?;
    Ok(sample_set(&contexts, task, per_house, seed, prefix))
}

/// Whether `file` lies directly in folder `dir` (where a command that is given `file` and
/// no `--houses` looks for the houses).
fn same_folder(dir: &Path, file: &Path) -> bool {
    let parent = file.parent().filter(|p| !p.as_os_str().is_empty());
    let parent = parent.unwrap_or(Path::new("."));
    match (dir.canonicalize(), parent.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Runs `episodes`.
pub fn run(a: Args) -> crate::cli::Result<()> {
    let task = TaskKind::from(a.task);
    if a.per_house == 0 {
        return Err(bad("--per-house must be at least 1"));
    }
    let eps = sample_dir(&a.houses, task, a.per_house, a.seed, &a.prefix)?;
    crate::io::write_atomic(&a.out, episodes_jsonl(&eps).as_bytes())?;
    println!(
        "wrote {} {} episodes to {}",
        eps.len(),
        task.name(),
        a.out.display()
    );
    if !same_folder(&a.houses, &a.out) {
        println!(
            "their houses are not beside that file: pass --houses {} when playing them",
            a.houses.display()
        );
    }
    Ok(())
}
