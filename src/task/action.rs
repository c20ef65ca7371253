//! The official six discrete actions (MoveAhead, RotateLeft, RotateRight, End, LookUp,
//! LookDown), in the official index order.

use serde::{Deserialize, Serialize};

/// How actions are carried out (by `crate::sim`; named here so that configs and run metadata
/// can say it in builds without the simulator).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Physically simulated wheels and tilt (default).
    #[default]
    Dynamic,
    /// Teleport with a swept collision check (AI2-THOR semantics).
    Kinematic,
}

/// The official six actions, in the official index order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Action {
    /// Move 0.25 m forward.
    MoveAhead = 0,
    /// Turn 30° left (counter-clockwise).
    RotateLeft = 1,
    /// Turn 30° right.
    RotateRight = 2,
    /// Declare the episode done.
    End = 3,
    /// Tilt the camera 30° up.
    LookUp = 4,
    /// Tilt the camera 30° down.
    LookDown = 5,
}

impl Action {
    /// All actions in index order.
    pub const ALL: [Action; 6] = [
        Action::MoveAhead,
        Action::RotateLeft,
        Action::RotateRight,
        Action::End,
        Action::LookUp,
        Action::LookDown,
    ];

    /// The action with index `i` (0..6).
    pub fn from_index(i: usize) -> Option<Action> {
        Action::ALL.get(i).copied()
    }

    /// Index in the official order.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The mirrored action (RotateLeft ↔ RotateRight), for mirroring augmentation.
    pub fn mirrored(self) -> Action {
        match self {
            Action::RotateLeft => Action::RotateRight,
            Action::RotateRight => Action::RotateLeft,
            a => a,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_indices_follow_the_official_order() {
        for (i, a) in Action::ALL.iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(Action::from_index(i), Some(*a));
        }
        assert_eq!(Action::from_index(6), None);
        assert_eq!(Action::RotateLeft.mirrored(), Action::RotateRight);
        assert_eq!(Action::MoveAhead.mirrored(), Action::MoveAhead);
    }
}
