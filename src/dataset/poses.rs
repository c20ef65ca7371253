//! Which pose each frame is rendered from (see the module doc of [`super`]): the frame → house
//! map, the oracle/random split, uniformly random reachable lattice poses, and the choice of
//! poses along an oracle trajectory.

use super::meta::FramesConfig;
use crate::house::Pose;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Camera pitches of random poses (degrees, positive looking down): the robot's four tilts.
pub const PITCHES_DEG: [f64; 4] = [-30.0, 0.0, 30.0, 60.0];

/// Where a frame's pose came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PoseSource {
    /// A uniformly random reachable lattice pose.
    Random,
    /// A pose along an oracle ObjectNav trajectory.
    Oracle,
}

/// The house (index into the sorted house list) frame `frame` of `count` comes from.
pub fn house_of(frame: u64, count: u64, houses: usize) -> usize {
    (u128::from(frame) * houses as u128 / u128::from(count.max(1))) as usize
}

/// Whether frame `frame` is posed along an oracle trajectory: exactly ⌊N·f⌋ of the first N
/// frames are, spread evenly.
pub fn wants_oracle(frame: u64, fraction: f64) -> bool {
    ((frame + 1) as f64 * fraction).floor() > (frame as f64 * fraction).floor()
}

/// A run of consecutive frames of one shard that come from one house.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Block {
    /// House index.
    pub house: usize,
    /// Global frame indices.
    pub frames: Range<u64>,
}

/// The blocks of shard `shard`, in frame order.
pub fn blocks(cfg: &FramesConfig, houses: usize, shard: usize) -> Vec<Block> {
    let mut out: Vec<Block> = Vec::new();
    for i in cfg.shard_frames(shard) {
        let h = house_of(i, cfg.count, houses);
        match out.last_mut() {
            Some(b) if b.house == h => b.frames.end = i + 1,
            _ => out.push(Block {
                house: h,
                frames: i..i + 1,
            }),
        }
    }
    out
}

/// A uniformly random pose on `lattice` (reachable points): yaw a multiple of 30°, pitch one
/// of [`PITCHES_DEG`]; `None` for an empty lattice.
pub fn random_pose<R: Rng>(lattice: &[[f64; 2]], rng: &mut R) -> Option<Pose> {
    let mut pose = crate::task::sampling::random_lattice_pose(lattice, rng)?;
    pose.pitch_deg = PITCHES_DEG[rng.random_range(0..PITCHES_DEG.len())];
    Some(pose)
}

/// Up to `n` poses of a trajectory (`[x, y, yaw_deg, pitch_deg]` per step): its distinct
/// consecutive poses — only the last `tail` of them when `tail` is positive (the approach to
/// the goal) — all of them when there are at most `n`, else `n` spread evenly over them with
/// the last (where the oracle sees its goal) always included.
pub fn along_trajectory(trajectory: &[[f64; 4]], n: usize, tail: usize) -> Vec<Pose> {
    let mut distinct: Vec<[f64; 4]> = Vec::with_capacity(trajectory.len());
    for p in trajectory {
        if distinct.last() != Some(p) {
            distinct.push(*p);
        }
    }
    if tail > 0 && distinct.len() > tail {
        distinct.drain(..distinct.len() - tail);
    }
    let len = distinct.len();
    let picks: Vec<usize> = if n >= len {
        (0..len).collect()
    } else {
        (0..n).rev().map(|j| len - 1 - j * len / n).collect()
    };
    picks
        .into_iter()
        .map(|k| {
            let [x, y, yaw_deg, pitch_deg] = distinct[k];
            Pose {
                x,
                y,
                yaw_deg,
                pitch_deg,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn frames_map_to_houses_in_even_contiguous_runs() {
        let h: Vec<usize> = (0..10).map(|i| house_of(i, 10, 3)).collect();
        assert_eq!(h, vec![0, 0, 0, 0, 1, 1, 1, 2, 2, 2]);
        // more houses than frames: every frame its own house, spread over the list
        let h: Vec<usize> = (0..3).map(|i| house_of(i, 3, 9)).collect();
        assert_eq!(h, vec![0, 3, 6]);
    }

    #[test]
    fn the_oracle_fraction_is_exact_and_spread() {
        let n = |f: f64, count: u64| (0..count).filter(|&i| wants_oracle(i, f)).count();
        assert_eq!(n(0.5, 100), 50);
        assert_eq!(n(0.25, 100), 25);
        assert_eq!(n(0.0, 100), 0);
        assert_eq!(n(1.0, 100), 100);
        let half: Vec<bool> = (0..4).map(|i| wants_oracle(i, 0.5)).collect();
        assert_eq!(half, vec![false, true, false, true]);
    }

    #[test]
    fn shards_split_into_one_block_per_house() {
        let cfg = FramesConfig {
            count: 10,
            shard_size: 4,
            ..FramesConfig::default()
        };
        // houses by frame: 0 0 0 0 | 1 1 1 2 | 2 2
        assert_eq!(
            blocks(&cfg, 3, 1),
            vec![
                Block {
                    house: 1,
                    frames: 4..7
                },
                Block {
                    house: 2,
                    frames: 7..8
                }
            ]
        );
        assert_eq!(blocks(&cfg, 3, 2).len(), 1);
    }

    #[test]
    fn random_poses_are_lattice_points_with_allowed_angles() {
        let lattice = [[1.0, 1.5], [1.25, 1.5]];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut pitches = std::collections::BTreeSet::new();
        for _ in 0..200 {
            let p = random_pose(&lattice, &mut rng).unwrap();
            assert!(lattice.contains(&[p.x, p.y]));
            assert!(p.yaw_deg % 30.0 == 0.0 && (0.0..360.0).contains(&p.yaw_deg));
            pitches.insert(p.pitch_deg as i64);
        }
        assert_eq!(
            pitches.into_iter().collect::<Vec<_>>(),
            vec![-30, 0, 30, 60]
        );
        assert_eq!(random_pose(&[], &mut rng), None);
    }

    #[test]
    fn trajectory_poses_skip_repeats_keep_the_last_and_can_keep_only_the_tail() {
        let t: Vec<[f64; 4]> = (0..10).map(|i| [i as f64, 0.0, 0.0, 30.0]).collect();
        let xs = |v: Vec<Pose>| v.iter().map(|p| p.x).collect::<Vec<_>>();
        assert_eq!(xs(along_trajectory(&t, 3, 0)), vec![3.0, 6.0, 9.0]);
        assert_eq!(xs(along_trajectory(&t, 1, 0)), vec![9.0]);
        assert_eq!(along_trajectory(&t, 20, 0).len(), 10);
        // a tail keeps only the approach to the goal, spread over it when n is smaller
        assert_eq!(xs(along_trajectory(&t, 20, 4)), vec![6.0, 7.0, 8.0, 9.0]);
        assert_eq!(xs(along_trajectory(&t, 2, 4)), vec![7.0, 9.0]);
        assert_eq!(
            along_trajectory(&t, 20, 30).len(),
            10,
            "a tail longer than the path"
        );
        // a failed move repeats the pose: it is taken once
        let t = [[0.0; 4], [0.0; 4], [1.0, 0.0, 0.0, 0.0]];
        assert_eq!(xs(along_trajectory(&t, 5, 0)), vec![0.0, 1.0]);
        assert_eq!(xs(along_trajectory(&t, 5, 1)), vec![1.0]);
    }
}
