//! `promptnav generate`: procedural houses → `house-XXXXX.json` (spec), `house-XXXXX.xml`
//! (MJCF with the robot), `house-XXXXX.png` (top-down map) and `manifest.json`, in parallel.

use super::{bad, progress};
use crate::error::ClassifyExt;
use crate::house::{
    assets::AssetLibrary,
    generate::{generate_numbered, numbered_id},
    io::to_json,
    HouseConfig, LayoutFamily, Split,
};
use crate::mjcf::{emit, robot::Robot, EmitOptions};
use crate::render::topdown::{render_topdown, TopDownStyle};
use anyhow::Context;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `generate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Number of houses.
    #[arg(long)]
    count: u32,
    /// Base seed; house i uses a seed derived from (seed, i).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Room count range A..B (1..10), e.g. 1..3 or 5..5.
    #[arg(long)]
    rooms: Option<String>,
    /// Asset split: the house draws only asset variants of this split (or split-agnostic ones).
    #[arg(long, value_enum, default_value_t = Split::Train)]
    split: Split,
    /// Layout family.
    #[arg(long, value_enum, default_value_t = LayoutFamily::Procthor)]
    layout: LayoutFamily,
    /// Generator configuration TOML (fields of `HouseConfig`); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Asset library TOML (default: the built-in `assets/library.toml`).
    #[arg(long)]
    assets: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Skip the top-down PNG maps.
    #[arg(long)]
    no_maps: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// `--split` names an asset split by [`Split::name`]; clap lists the choices in `--help`.
impl clap::ValueEnum for Split {
    fn value_variants<'a>() -> &'a [Self] {
        &[Split::Train, Split::Val, Split::Test]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()))
    }
}

/// `--layout` names a layout family as house specs spell it; clap lists the choices.
impl clap::ValueEnum for LayoutFamily {
    fn value_variants<'a>() -> &'a [Self] {
        &[LayoutFamily::Procthor, LayoutFamily::RobothorLike]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(match self {
            LayoutFamily::Procthor => "procthor",
            LayoutFamily::RobothorLike => "robothor-like",
        }))
    }
}

/// One line of `manifest.json`.
#[derive(Debug, Serialize)]
struct ManifestHouse {
    id: String,
    seed: u64,
    attempt: u32,
    room_spec: String,
    rooms: usize,
    objects: usize,
    json: String,
    mjcf: String,
    map: Option<String>,
}

#[derive(Debug, Serialize)]
struct Manifest {
    schema_version: u32,
    generator: String,
    seed: u64,
    count: u32,
    config: HouseConfig,
    houses: Vec<ManifestHouse>,
}

/// Parses `A..B` (inclusive) or a single number.
pub fn parse_rooms(s: &str) -> Result<(u32, u32), String> {
    let (a, b) = match s.split_once("..") {
        Some((a, b)) => (a, b.trim_start_matches('=')),
        None => (s, s),
    };
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("--rooms '{s}': '{v}' is not a whole number"))
    };
    Ok((p(a)?, p(b)?))
}

fn config_from(a: &Args) -> crate::cli::Result<HouseConfig> {
    let mut c = match &a.config {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            toml::from_str::<HouseConfig>(&text)
                .map_err(|e| bad(format!("{}: {e}", p.display())))?
        }
        None => HouseConfig::default(),
    };
    if let Some(r) = &a.rooms {
        let (lo, hi) = parse_rooms(r).map_err(bad)?;
        c.rooms_min = lo;
        c.rooms_max = hi;
    }
    c.split = a.split;
    c.layout = a.layout;
    c.validate().classify()?;
    Ok(c)
}

/// Generates, emits and checks one house; returns its files' contents.
pub fn make_house(
    index: u32,
    seed: u64,
    config: &HouseConfig,
    lib: &AssetLibrary,
    robot: &Robot,
    maps: bool,
) -> crate::cli::Result<(crate::house::HouseSpec, String, Option<image::RgbImage>)> {
    let spec = generate_numbered(index, seed, config, lib)
        .with_context(|| format!("generating {}", numbered_id(index)))?;
    let id = &spec.id;
    let xml = emit(&spec, robot, &EmitOptions::default());
    match crate::sim::compile_check(&xml) {
        Ok(None) => {}
        Ok(Some(w)) => {
            return Err(anyhow::anyhow!("{id}: MuJoCo warns about the emitted MJCF: {w}").into())
        }
        Err(e) => return Err(anyhow::anyhow!("{id}: emitted MJCF does not compile: {e}").into()),
    }
    let map = maps.then(|| render_topdown(&spec, &[], &TopDownStyle::default()));
    Ok((spec, xml, map))
}

/// Runs `generate`.
pub fn run(a: Args) -> crate::cli::Result<()> {
    if a.count == 0 {
        return Err(bad("--count must be at least 1"));
    }
    let config = config_from(&a)?;
    let custom = match &a.assets {
        Some(p) => Some(AssetLibrary::from_path(p).classify()?),
        None => None,
    };
    let lib = custom.as_ref().unwrap_or_else(|| AssetLibrary::builtin());
    let robot = Robot::builtin();
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let pb = progress(a.count as u64, a.quiet, "generate");
    let t = std::time::Instant::now();
    let houses: Vec<ManifestHouse> = (0..a.count)
        .into_par_iter()
        .map(|i| -> crate::cli::Result<ManifestHouse> {
            let (spec, xml, map) = make_house(i, a.seed, &config, lib, &robot, !a.no_maps)?;
            let write = |name: String, bytes: &[u8]| -> crate::cli::Result<String> {
                crate::io::write_atomic(&a.out.join(&name), bytes)?;
                Ok(name)
            };
            let json = write(format!("{}.json", spec.id), to_json(&spec).as_bytes())?;
            let mjcf = write(format!("{}.xml", spec.id), xml.as_bytes())?;
            let map = match map {
                Some(img) => {
                    let name = format!("{}.png", spec.id);
                    crate::io::write_png(
                        &a.out.join(&name),
                        img.as_raw(),
                        img.width(),
                        img.height(),
                    )?;
                    Some(name)
                }
                None => None,
            };
            pb.inc(1);
            Ok(ManifestHouse {
                id: spec.id.clone(),
                seed: spec.seed,
                attempt: spec.attempt,
                room_spec: spec.room_spec.clone(),
                rooms: spec.rooms.len(),
                objects: spec.objects.len(),
                json,
                mjcf,
                map,
            })
        })
        .collect::<crate::cli::Result<_>>()?;
    pb.finish_and_clear();
    let manifest = Manifest {
        schema_version: crate::house::SCHEMA_VERSION,
        generator: format!("promptnav {}", env!("CARGO_PKG_VERSION")),
        seed: a.seed,
        count: a.count,
        config,
        houses,
    };
    let path: PathBuf = a.out.join("manifest.json");
    write_manifest(&path, &manifest)?;
    let s = t.elapsed().as_secs_f64();
    println!(
        "generated {} houses in {s:.2} s ({:.1} houses/s) into {}",
        a.count,
        a.count as f64 / s.max(1e-9),
        a.out.display()
    );
    Ok(())
}

fn write_manifest(path: &Path, m: &Manifest) -> crate::cli::Result<()> {
    let text = serde_json::to_string_pretty(m)? + "\n";
    crate::io::write_atomic(path, text.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_rooms;

    #[test]
    fn room_ranges_parse() {
        assert_eq!(parse_rooms("1..3"), Ok((1, 3)));
        assert_eq!(parse_rooms("4"), Ok((4, 4)));
        assert_eq!(parse_rooms("2..=5"), Ok((2, 5)));
        assert!(parse_rooms("a..3").is_err());
    }
}
