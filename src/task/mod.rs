//! Navigation tasks: objectives and weights (ObjectNav, FleeNav).

pub mod action;
pub mod episode;
pub mod episode_set;
pub mod expert;
pub mod metrics;
pub mod nav;
pub mod reward;
pub mod sampling;
pub mod splits;
pub mod terms;
pub mod weights;

pub use action::Action;
pub use reward::RewardVec;
pub use weights::{Objective, TaskKind, Weights, WeightsError};
