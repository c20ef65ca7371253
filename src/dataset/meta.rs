//! `dataset.json`: everything that, with the houses, determines a frames dataset (resolution,
//! grid, label set, seed, pose mix, shard size, house list with splits). A rerun into an
//! existing folder must match it field for field; the first field that differs is named.

use super::labels::LabelSet;
use super::DatasetError;
use crate::house::{HouseSpec, Split};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the dataset layout (`dataset.json`, shard folders, `labels.jsonl`).
pub const DATASET_SCHEMA_VERSION: u32 = 1;

/// The metadata file's name inside a dataset folder.
pub const DATASET_FILE: &str = "dataset.json";

/// The largest grid side accepted.
pub const MAX_GRID: u32 = 64;

/// What to render, as given on the command line. Defaults: 224 × 224, a 7 × 7 grid, shards of
/// 256 frames, half the frames from oracle trajectories (poses spread over whole trajectories),
/// seed 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FramesConfig {
    /// Frame width (pixels).
    pub width: u32,
    /// Frame height (pixels).
    pub height: u32,
    /// Cell map side G (cells per row and column).
    pub grid: u32,
    /// Number of frames.
    pub count: u64,
    /// Frames per shard (the last shard may hold fewer).
    pub shard_size: u32,
    /// Run seed.
    pub seed: u64,
    /// Fraction of frames posed along oracle trajectories, in [0, 1]; the rest are uniformly
    /// random reachable lattice poses.
    pub oracle_fraction: f64,
    /// When positive, oracle frames come only from the last `oracle_tail` distinct poses of
    /// each trajectory (the approach to the goal, where the target is within reach), so more
    /// episodes are rolled out per frame; 0 (the default, and what a `dataset.json` without
    /// the field means): poses spread over whole trajectories.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub oracle_tail: u32,
}

fn is_zero(x: &u32) -> bool {
    *x == 0
}

impl Default for FramesConfig {
    fn default() -> Self {
        FramesConfig {
            width: 224,
            height: 224,
            grid: 7,
            count: 1024,
            shard_size: 256,
            seed: 0,
            oracle_fraction: 0.5,
            oracle_tail: 0,
        }
    }
}

impl FramesConfig {
    /// Checks the values.
    ///
    /// # Errors
    /// [`DatasetError::Config`] naming the field: a zero count or shard size, a grid of 0,
    /// above [`MAX_GRID`] or larger than a frame side, an oracle fraction outside [0, 1].
    pub fn validate(&self) -> Result<(), DatasetError> {
        let bad = |field: &'static str, value: String, why: &str| {
            Err(DatasetError::Config {
                field,
                value,
                why: why.to_string(),
            })
        };
        if self.count == 0 {
            return bad("count", "0".into(), "must be at least 1");
        }
        if self.shard_size == 0 {
            return bad("shard size", "0".into(), "must be at least 1");
        }
        if self.width == 0 || self.height == 0 || self.width > 8192 || self.height > 8192 {
            return bad(
                "size",
                format!("{}x{}", self.width, self.height),
                "each side must be 1..=8192",
            );
        }
        if self.grid == 0 || self.grid > MAX_GRID || self.grid > self.width.min(self.height) {
            return bad(
                "grid",
                self.grid.to_string(),
                &format!(
                    "must be 1..={MAX_GRID} and at most the smaller frame side ({})",
                    self.width.min(self.height)
                ),
            );
        }
        if !(0.0..=1.0).contains(&self.oracle_fraction) {
            return bad(
                "oracle fraction",
                self.oracle_fraction.to_string(),
                "must be in [0, 1]",
            );
        }
        Ok(())
    }

    /// Number of shards.
    pub fn num_shards(&self) -> usize {
        self.count.div_ceil(u64::from(self.shard_size)) as usize
    }

    /// Global frame indices of shard `k`.
    pub fn shard_frames(&self, k: usize) -> std::ops::Range<u64> {
        let s = u64::from(self.shard_size);
        let start = (k as u64 * s).min(self.count);
        start..(start + s).min(self.count)
    }
}

/// One house of the dataset.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HouseEntry {
    /// House id (its spec is `<houses dir>/<id>.json`).
    pub id: String,
    /// The house's split (its generator config), so training can hold out val/test houses.
    pub split: Split,
    /// FNV-1a hash of the spec's canonical JSON (16 hex digits): a changed house is noticed.
    pub hash: String,
}

impl HouseEntry {
    /// The entry of a house spec.
    pub fn of(spec: &HouseSpec) -> HouseEntry {
        let json = crate::house::io::to_json(spec);
        HouseEntry {
            id: spec.id.clone(),
            split: spec.config.split,
            hash: format!("{:016x}", crate::hash::fnv1a(json.as_bytes())),
        }
    }
}

/// The contents of `dataset.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetMeta {
    /// Must equal [`DATASET_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// What was rendered.
    pub config: FramesConfig,
    /// Distance (m, x–y, robot to AABB) under which a seen object counts as `near`.
    pub near_distance_m: f64,
    /// Class names.
    pub labels: LabelSet,
    /// Houses in frame order (frame i comes from house ⌊i · H / N⌋).
    pub houses: Vec<HouseEntry>,
}

impl DatasetMeta {
    /// The metadata of a new dataset.
    ///
    /// # Errors
    /// A bad config value, or no houses.
    pub fn new(
        config: FramesConfig,
        labels: LabelSet,
        houses: Vec<HouseEntry>,
    ) -> Result<DatasetMeta, DatasetError> {
        config.validate()?;
        if houses.is_empty() {
            return Err(DatasetError::Config {
                field: "house list",
                value: "[]".into(),
                why: "at least one house is needed".into(),
            });
        }
        Ok(DatasetMeta {
            schema_version: DATASET_SCHEMA_VERSION,
            config,
            near_distance_m: crate::house::visibility::VISIBILITY_DISTANCE_M,
            labels,
            houses,
        })
    }

    /// Reads `<dir>/dataset.json`.
    ///
    /// # Errors
    /// [`DatasetError::NotDataset`] when it is missing, unreadable, not this layout or of
    /// another schema version.
    pub fn read(dir: &Path) -> Result<DatasetMeta, DatasetError> {
        let path = dir.join(DATASET_FILE);
        let not = |why: String| DatasetError::NotDataset {
            path: path.display().to_string(),
            why,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| not(e.to_string()))?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| not(e.to_string()))?;
        let version = value.get("schema_version").and_then(|v| v.as_u64());
        if version != Some(u64::from(DATASET_SCHEMA_VERSION)) {
            return Err(not(format!(
                "schema_version is {}, this build reads {DATASET_SCHEMA_VERSION}",
                version.map_or("missing".to_string(), |v| v.to_string())
            )));
        }
        let meta: DatasetMeta = serde_path_to_error::deserialize(value)
            .map_err(|e| not(format!("{}: {}", e.path(), e.inner())))?;
        meta.config
            .validate()
            .map_err(|e| not(format!("config: {e}")))?;
        Ok(meta)
    }

    /// The JSON text of `dataset.json`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("metadata serializes") + "\n"
    }

    /// The first field in which `self` (a folder's metadata) and `run` differ, as
    /// (field, the folder's value, the run's value).
    pub fn first_difference(&self, run: &DatasetMeta) -> Option<(&'static str, String, String)> {
        let (a, b) = (&self.config, &run.config);
        let size = |c: &FramesConfig| format!("{}x{}", c.width, c.height);
        let scalar = [
            (
                "schema version",
                self.schema_version.to_string(),
                run.schema_version.to_string(),
            ),
            ("resolution", size(a), size(b)),
            ("grid", a.grid.to_string(), b.grid.to_string()),
        ];
        let later = [
            ("seed", a.seed.to_string(), b.seed.to_string()),
            ("count", a.count.to_string(), b.count.to_string()),
            (
                "shard size",
                a.shard_size.to_string(),
                b.shard_size.to_string(),
            ),
            (
                "oracle fraction",
                a.oracle_fraction.to_string(),
                b.oracle_fraction.to_string(),
            ),
            (
                "oracle tail",
                a.oracle_tail.to_string(),
                b.oracle_tail.to_string(),
            ),
            (
                "near distance",
                self.near_distance_m.to_string(),
                run.near_distance_m.to_string(),
            ),
        ];
        let differs =
            |list: [(&'static str, String, String); 3]| list.into_iter().find(|(_, x, y)| x != y);
        differs(scalar)
            .or_else(|| label_difference(&self.labels, &run.labels))
            .or_else(|| later.into_iter().find(|(_, x, y)| x != y))
            .or_else(|| house_difference(&self.houses, &run.houses))
    }

    /// Checks that the dataset in `dir` (whose metadata is `self`) is the one `want`
    /// describes.
    ///
    /// # Errors
    /// [`DatasetError::Mismatch`] naming `dir`'s `dataset.json` and the first field that
    /// differs, with both values.
    pub fn require(&self, dir: &Path, want: &DatasetMeta) -> Result<(), DatasetError> {
        match self.first_difference(want) {
            None => Ok(()),
            Some((field, folder, run)) => Err(DatasetError::Mismatch {
                path: dir.join(DATASET_FILE).display().to_string(),
                field,
                folder,
                run,
            }),
        }
    }
}

fn label_difference(a: &LabelSet, b: &LabelSet) -> Option<(&'static str, String, String)> {
    let n = a.num_classes().max(b.num_classes());
    let first = (0..n).find(|&k| a.class_name(k) != b.class_name(k));
    // the same names split differently between categories and structure differ in the counts
    if first.is_none() && a.num_categories() == b.num_categories() {
        return None;
    }
    let describe = |l: &LabelSet| {
        let counts = format!(
            "{} categories + {} structure classes",
            l.num_categories(),
            l.structure.len()
        );
        match first {
            Some(k) => match l.class_name(k) {
                Some(name) => format!("{counts}, class {k} = '{name}'"),
                None => format!("{counts}, no class {k}"),
            },
            None => counts,
        }
    };
    Some(("label set", describe(a), describe(b)))
}

fn house_difference(a: &[HouseEntry], b: &[HouseEntry]) -> Option<(&'static str, String, String)> {
    if a.len() != b.len() {
        return Some((
            "house list",
            format!("{} houses", a.len()),
            format!("{} houses", b.len()),
        ));
    }
    let show = |h: &HouseEntry| format!("{} ({}, hash {})", h.id, h.split.name(), h.hash);
    a.iter()
        .zip(b)
        .find(|(x, y)| x != y)
        .map(|(x, y)| ("house list", show(x), show(y)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::assets::AssetLibrary;

    fn meta() -> DatasetMeta {
        let houses = vec![HouseEntry::of(&crate::house::fixture::single_room())];
        DatasetMeta::new(
            FramesConfig {
                width: 96,
                height: 64,
                ..FramesConfig::default()
            },
            LabelSet::from_library(AssetLibrary::builtin()),
            houses,
        )
        .unwrap()
    }

    #[test]
    fn the_first_differing_field_is_named_with_both_values() {
        let a = meta();
        assert_eq!(a.first_difference(&a.clone()), None);
        let mut b = a.clone();
        b.config.width = 224;
        b.config.seed = 9;
        assert_eq!(
            a.first_difference(&b),
            Some(("resolution", "96x64".into(), "224x64".into()))
        );
        let mut b = a.clone();
        b.config.grid = 5;
        assert_eq!(a.first_difference(&b).unwrap().0, "grid");
        let mut b = a.clone();
        b.labels.categories[20] = "Unicorn".into();
        let (field, x, y) = a.first_difference(&b).unwrap();
        assert_eq!(field, "label set");
        assert!(
            x.contains("class 20") && y.contains("'Unicorn'"),
            "{x} / {y}"
        );
        let mut b = a.clone();
        b.labels.categories.pop();
        assert_eq!(a.first_difference(&b).unwrap().0, "label set");
        let mut b = a.clone();
        b.config.oracle_fraction = 0.25;
        assert_eq!(
            a.first_difference(&b),
            Some(("oracle fraction", "0.5".into(), "0.25".into()))
        );
        let mut b = a.clone();
        b.config.oracle_tail = 4;
        assert_eq!(
            a.first_difference(&b),
            Some(("oracle tail", "0".into(), "4".into()))
        );
        let mut b = a.clone();
        b.houses[0].split = Split::Val;
        let (field, x, y) = a.first_difference(&b).unwrap();
        assert_eq!(field, "house list");
        assert!(x.contains("train") && y.contains("val"), "{x} / {y}");
    }

    #[test]
    fn metadata_round_trips_and_bad_values_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let a = meta();
        std::fs::write(dir.path().join(DATASET_FILE), a.to_json()).unwrap();
        assert_eq!(DatasetMeta::read(dir.path()).unwrap(), a);
        // datasets made before `oracle_tail` existed have no such field: they read as 0
        assert!(!a.to_json().contains("oracle_tail"));
        let mut tail = a.clone();
        tail.config.oracle_tail = 6;
        std::fs::write(dir.path().join(DATASET_FILE), tail.to_json()).unwrap();
        assert_eq!(DatasetMeta::read(dir.path()).unwrap().config.oracle_tail, 6);
        std::fs::write(dir.path().join(DATASET_FILE), a.to_json()).unwrap();
        let mut b = a.clone();
        b.config.grid = 9;
        let e = a.require(dir.path(), &b).unwrap_err().to_string();
        assert!(
            e.contains("dataset.json: grid differs") && e.contains('9'),
            "{e}"
        );
        assert!(a.require(dir.path(), &a).is_ok());
        for (cfg, field) in [
            (
                FramesConfig {
                    grid: 0,
                    ..FramesConfig::default()
                },
                "grid",
            ),
            (
                FramesConfig {
                    width: 5,
                    ..FramesConfig::default()
                },
                "grid",
            ),
            (
                FramesConfig {
                    oracle_fraction: 1.5,
                    ..FramesConfig::default()
                },
                "oracle fraction",
            ),
            (
                FramesConfig {
                    count: 0,
                    ..FramesConfig::default()
                },
                "count",
            ),
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        let c = FramesConfig {
            count: 10,
            shard_size: 4,
            ..FramesConfig::default()
        };
        assert_eq!(c.num_shards(), 3);
        assert_eq!(c.shard_frames(2), 8..10);
    }
}
