//! Simulation: the compiled `World` of a house, robot poses and (later) action primitives.

pub mod world;

pub use world::{GeomOwner, RobotIds, SimError, World};
