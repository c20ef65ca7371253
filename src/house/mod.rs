//! Procedural ProcTHOR-like houses: the `HouseSpec` data model, the asset library, the
//! generator (one module per stage), the static wall geometry, the navigation grid,
//! visibility and validity checks. Pure Rust: nothing here knows MuJoCo.
//!
//! Entry points: [`generate::generate`] (seed + [`HouseConfig`] + [`assets::AssetLibrary`] →
//! [`HouseSpec`]), [`geometry::static_boxes`], [`navgrid::NavGrid::build`],
//! [`validate::check`], [`summary::summarize`].

pub mod assets;
pub mod boundary;
pub mod config;
pub mod doors;
pub mod fixture;
#[cfg(test)]
mod fixtures;
pub mod floor_objects;
pub mod floorplan;
pub mod generate;
pub mod geometry;
pub mod io;
pub mod lights;
pub mod materials;
pub mod navgrid;
mod placement;
pub mod ray;
pub mod roomspec;
pub mod small_objects;
pub mod spec;
pub mod start;
pub mod summary;
pub mod validate;
pub mod visibility;
pub mod wall_objects;
pub mod walls;
pub mod windows;

pub use assets::{AssetError, AssetLibrary};
pub use config::HouseError;
pub use generate::{bench_generate, generate, generate_with_grid};
pub use geometry::{part_aabb, static_boxes, StaticBox};
pub use navgrid::{DistanceField, NavGrid};
pub use spec::*;
pub use summary::summarize;
pub use validate::{Invalid, ValidityReport};

/// The 16 ObjectNav target categories (ProcTHOR / Promptable Behaviors: RoboTHOR's 12 plus
/// Habitat 2022's Bed, Chair, Sofa, Toilet), sorted; the position is the official goal index.
pub const TARGET_CATEGORIES: [&str; 16] = [
    "AlarmClock",
    "Apple",
    "BaseballBat",
    "BasketBall",
    "Bed",
    "Bowl",
    "Chair",
    "GarbageCan",
    "HousePlant",
    "Laptop",
    "Mug",
    "Sofa",
    "SprayBottle",
    "Television",
    "Toilet",
    "Vase",
];

/// Whether `category` is one of the 16 [`TARGET_CATEGORIES`].
pub fn is_target(category: &str) -> bool {
    TARGET_CATEGORIES.binary_search(&category).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_are_sorted_unique_and_recognised() {
        assert!(TARGET_CATEGORIES.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(TARGET_CATEGORIES[0], "AlarmClock");
        assert_eq!(TARGET_CATEGORIES[15], "Vase");
        assert!(TARGET_CATEGORIES.iter().all(|t| is_target(t)));
        assert!(!is_target("DiningTable") && !is_target("mug"));
    }
}
