//! Built-in evaluation splits (`assets/splits.toml`): a name fixes a house set (generator
//! seed, size, asset split, room range, layout family) and an episode sampler, so `val`,
//! `test` and `robothor-like` episode sets are reproducible from a name. `materialise`
//! generates the houses and samples the episodes into a folder once, and reuses them after.

use super::episode::{episodes_jsonl, read_episodes, Episode, HouseContext};
use super::sampling::sample;
use super::TaskKind;
use crate::house::assets::AssetLibrary;
use crate::house::generate::generate;
use crate::house::io::{load_spec, to_json};
use crate::house::{HouseConfig, LayoutFamily, Split};
use rayon::prelude::*;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The built-in definitions.
pub const SPLITS_TOML: &str = include_str!("../../assets/splits.toml");

/// One split definition.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplitDef {
    /// What it is.
    pub description: String,
    /// Number of houses.
    pub houses: u32,
    /// Base seed of the houses (house i uses `seeding::derive(seed, "house", i)`, as
    /// `promptnav generate`).
    pub house_seed: u64,
    /// Asset split (`train`, `val`, `test`).
    pub asset_split: Split,
    /// Room range.
    pub rooms: [u32; 2],
    /// Layout family (`procthor`, `robothor-like`).
    pub layout: LayoutFamily,
    /// Episodes per house.
    pub episodes_per_house: usize,
    /// Seed of the episode sampler.
    pub episode_seed: u64,
}

impl SplitDef {
    /// The generator configuration of the split's houses.
    pub fn house_config(&self) -> HouseConfig {
        let base = match self.layout {
            LayoutFamily::Procthor => HouseConfig::default(),
            LayoutFamily::RobothorLike => HouseConfig::robothor_like(),
        };
        HouseConfig {
            rooms_min: self.rooms[0],
            rooms_max: self.rooms[1],
            split: self.asset_split,
            layout: self.layout,
            ..base
        }
    }
}

/// Why a split could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SplitError {
    /// No split of that name.
    #[error("unknown episode split '{name}' (built-in: {known})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// Generating or reading failed.
    #[error("split {name}: {why}")]
    Failed {
        /// Split name.
        name: String,
        /// What went wrong.
        why: String,
    },
}

/// All built-in splits by name.
///
/// # Panics
/// Never in practice: the built-in file is checked by the test suite.
pub fn builtin() -> BTreeMap<String, SplitDef> {
    toml::from_str(SPLITS_TOML).expect("assets/splits.toml is valid")
}

/// The built-in split `name`.
///
/// # Errors
/// An unknown name.
pub fn get(name: &str) -> Result<SplitDef, SplitError> {
    let all = builtin();
    all.get(name).cloned().ok_or_else(|| SplitError::Unknown {
        name: name.to_string(),
        known: all.keys().cloned().collect::<Vec<_>>().join(", "),
    })
}

/// Generates the houses of split `name` into `dir/houses` and samples its `task` episodes into
/// `dir/episodes-<task>.jsonl`, reusing what is already there. Returns (houses folder,
/// episodes).
///
/// # Errors
/// An unknown name, or generation / writing failed.
pub fn materialise(
    name: &str,
    task: TaskKind,
    dir: &Path,
) -> Result<(PathBuf, Vec<Episode>), SplitError> {
    let def = get(name)?;
    let fail = |why: String| SplitError::Failed {
        name: name.to_string(),
        why,
    };
    let houses = dir.join("houses");
    std::fs::create_dir_all(&houses).map_err(|e| fail(format!("{}: {e}", houses.display())))?;
    let cfg = def.house_config();
    let lib = AssetLibrary::builtin();
    let specs: Vec<crate::house::HouseSpec> = (0..def.houses)
        .into_par_iter()
        .map(|i| {
            let id = format!("house-{i:05}");
            let path = houses.join(format!("{id}.json"));
            if let Ok(spec) = load_spec(&path) {
                return Ok(spec);
            }
            let seed = crate::seeding::derive(def.house_seed, "house", i as u64);
            let spec = generate(&id, seed, &cfg, lib).map_err(|e| fail(e.to_string()))?;
            crate::io::write_atomic(&path, to_json(&spec).as_bytes())
                .map_err(|e| fail(e.to_string()))?;
            Ok(spec)
        })
        .collect::<Result<_, SplitError>>()?;
    let file = dir.join(format!("episodes-{}.jsonl", task.name()));
    if let Ok(eps) = read_episodes(&file) {
        return Ok((houses, eps));
    }
    let contexts: Vec<HouseContext> = specs.into_par_iter().map(HouseContext::new).collect();
    let mut counts = [0u32; 16];
    let mut rng = crate::seeding::rng(def.episode_seed, "episodes", 0);
    let eps: Vec<Episode> = contexts
        .iter()
        .flat_map(|c| sample(c, task, def.episodes_per_house, name, &mut counts, &mut rng))
        .collect();
    crate::io::write_atomic(&file, episodes_jsonl(&eps).as_bytes())
        .map_err(|e| fail(e.to_string()))?;
    Ok((houses, eps))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_splits_parse_and_validate() {
        let all = builtin();
        for name in ["val", "test", "robothor-like", "val-mini", "train-easy"] {
            let d = &all[name];
            d.house_config().validate().unwrap();
            assert!(d.houses > 0 && d.episodes_per_house > 0);
        }
        assert_eq!(
            all["val"].houses as usize * all["val"].episodes_per_house,
            200
        );
        assert!(matches!(get("nope"), Err(SplitError::Unknown { .. })));
    }

    #[test]
    fn materialising_is_reproducible_and_reused() {
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let (_, ea) = materialise("val-mini", TaskKind::ObjectNav, a.path()).unwrap();
        let (hb, eb) = materialise("val-mini", TaskKind::ObjectNav, b.path()).unwrap();
        assert_eq!(ea, eb);
        assert!(ea.len() >= 20, "{} episodes", ea.len());
        assert_eq!(
            std::fs::read(hb.join("house-00003.json")).unwrap(),
            std::fs::read(a.path().join("houses/house-00003.json")).unwrap()
        );
        // the second call reuses the files
        let (_, again) = materialise("val-mini", TaskKind::ObjectNav, a.path()).unwrap();
        assert_eq!(again, ea);
    }
}
