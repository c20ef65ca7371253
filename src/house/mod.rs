//! Procedural ProcTHOR-like houses: the `HouseSpec` data model, generation, validity checks and
//! the navigation grid. Pure Rust: nothing here knows MuJoCo.

pub mod assets;
pub mod config;
pub mod doors;
#[cfg(test)]
mod fixtures;
pub mod geometry;
pub mod navgrid;
pub mod ray;
pub mod spec;
pub mod summary;
pub mod validate;
pub mod visibility;

pub use config::HouseError;
pub use geometry::{part_aabb, static_boxes, StaticBox};
pub use navgrid::{DistanceField, NavGrid};
pub use spec::*;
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
