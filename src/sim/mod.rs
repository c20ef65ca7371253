//! Simulation: the compiled `World` of a house, robot poses, and the controllers that carry out
//! `task`'s discrete actions.

pub mod actions;
pub mod warnings;
pub mod world;

pub use actions::{execute, Action, ActionParams, Mode, Outcome};
pub use world::{compile_check, GeomOwner, RobotIds, SimError, World};
