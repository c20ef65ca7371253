//! Navigation tasks: objectives and weights (ObjectNav, FleeNav).

pub mod terms;
pub mod weights;

pub use weights::{Objective, TaskKind, Weights, WeightsError};
