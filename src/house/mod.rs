//! Procedural ProcTHOR-like houses: the `HouseSpec` data model, generation, validity checks and
//! the navigation grid. Pure Rust: nothing here knows MuJoCo.

pub mod fixture;
pub mod geometry;
pub mod io;
pub mod spec;

pub use spec::*;
