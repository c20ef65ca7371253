//! The sub-reward terms, each a small stateful measure with the official code's semantics
//! (`docs/rewards.md`, resolutions in `docs/decisions.md#rewards`): reset at episode start,
//! updated once per step after the action. Pure: they see positions, lattice points and
//! visibility sets, never MuJoCo.

use std::collections::BTreeSet;

/// Time efficiency: a constant penalty per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeEfficiency {
    /// Reward per step (default −0.01).
    pub per_step: f64,
}

impl Default for TimeEfficiency {
    fn default() -> Self {
        TimeEfficiency { per_step: -0.01 }
    }
}

impl TimeEfficiency {
    /// This step's reward.
    pub fn update(&self) -> f64 {
        self.per_step
    }
}

/// Path efficiency, released-code variant (`docs/rewards.md#path-efficiency`,
/// `docs/decisions.md#path-efficiency-formula`): reward only a new closest
/// distance, `max(D*_{t−1} − d_t, 0)`, then `D* = min(D*, d_t)`. The episode sum is
/// `d_0 − min_t d_t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathEfficiencyBest {
    best: f64,
}

impl PathEfficiencyBest {
    /// Starts at distance `d0`.
    pub fn reset(d0: f64) -> Self {
        PathEfficiencyBest { best: d0 }
    }

    /// This step's reward for distance `d` after the step.
    pub fn update(&mut self, d: f64) -> f64 {
        let r = (self.best - d).max(0.0);
        self.best = self.best.min(d);
        r
    }
}

/// Path efficiency, geodesic variant: `clip(d_{t−1} − d_t, −s_t, s_t)` with `s_t` the
/// horizontal displacement of this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathEfficiencyGeodesic {
    prev: f64,
}

impl PathEfficiencyGeodesic {
    /// Starts at distance `d0`.
    pub fn reset(d0: f64) -> Self {
        PathEfficiencyGeodesic { prev: d0 }
    }

    /// This step's reward for distance `d` after a step that moved `moved_m`.
    pub fn update(&mut self, d: f64, moved_m: f64) -> f64 {
        let r = (self.prev - d).clamp(-moved_m, moved_m);
        self.prev = d;
        r
    }
}

/// House exploration: +`reward` for each newly visited reachable lattice point (the agent's
/// position snapped to the nearest lattice point); the start point counts as visited.
#[derive(Debug, Clone, PartialEq)]
pub struct HouseExploration {
    visited: BTreeSet<usize>,
    /// Reward per new lattice point (default 0.1).
    pub reward: f64,
}

impl HouseExploration {
    /// Starts with `start` (the start position's lattice index) visited.
    pub fn reset(start: Option<usize>, reward: f64) -> Self {
        HouseExploration {
            visited: start.into_iter().collect(),
            reward,
        }
    }

    /// This step's reward when the agent's snapped lattice index is `at`.
    pub fn update(&mut self, at: Option<usize>) -> f64 {
        match at {
            Some(i) if self.visited.insert(i) => self.reward,
            _ => 0.0,
        }
    }

    /// Lattice points visited so far.
    pub fn visited(&self) -> usize {
        self.visited.len()
    }
}

/// The safety term's reachability part (`docs/rewards.md#reachability-term`): an occupancy matrix
/// over the bounding box of the reachable lattice (cell = 1 where no lattice point maps to it) and
/// a window of ±`half` cells around the agent clipped to the matrix; [`reachability_penalty`] turns
/// the count of unreachable cells into the reward.
#[derive(Debug, Clone, PartialEq)]
pub struct Reachability {
    origin: [f64; 2],
    step: f64,
    rows: usize,
    cols: usize,
    blocked: Vec<bool>,
    /// Window half-width in cells (6: ±1.5 m at 0.25 m).
    pub half: usize,
}

/// The reachability penalty: `−scale · n` when more than `threshold` of the window's cells are
/// unreachable and no goal is near (the official values are 55 and 0.005), else 0.
pub fn reachability_penalty(n: usize, threshold: usize, scale: f64, goal_near: bool) -> f64 {
    if n > threshold && !goal_near {
        -scale * n as f64
    } else {
        0.0
    }
}

impl Reachability {
    /// Builds the matrix from reachable lattice points spaced `step` metres apart.
    pub fn new(lattice: &[[f64; 2]], step: f64) -> Self {
        let (mut x0, mut y0, mut x1, mut y1) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for p in lattice {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        if lattice.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        // lattice coordinates are rounded, not truncated (docs/decisions.md#safety-window-indexing)
        let rows = ((x1 - x0) / step).round() as usize + 1;
        let cols = ((y1 - y0) / step).round() as usize + 1;
        let mut blocked = vec![true; rows * cols];
        for p in lattice {
            let i = ((p[0] - x0) / step).round() as usize;
            let j = ((p[1] - y0) / step).round() as usize;
            blocked[i * cols + j] = false;
        }
        Reachability {
            origin: [x0, y0],
            step,
            rows,
            cols,
            blocked,
            half: 6,
        }
    }

    /// Unreachable cells in the window around (x, y), clipped to the matrix.
    pub fn unreachable_around(&self, x: f64, y: f64) -> usize {
        let i = ((x - self.origin[0]) / self.step).round() as i64;
        let j = ((y - self.origin[1]) / self.step).round() as i64;
        let h = self.half as i64;
        let mut n = 0;
        for a in (i - h).max(0)..=(i + h).min(self.rows as i64 - 1) {
            for b in (j - h).max(0)..=(j + h).min(self.cols as i64 - 1) {
                n += self.blocked[a as usize * self.cols + b as usize] as usize;
            }
        }
        n
    }
}

/// Object exploration (`docs/decisions.md#object-exploration-universe`): `reward · n_new / N` over
/// the `N` non-structural objects of the house, counting an object once, the first step it is
/// visible; objects visible at the start count as seen.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectExploration {
    seen: BTreeSet<usize>,
    total: usize,
    /// Reward for seeing every object (default 4.0).
    pub reward: f64,
}

impl ObjectExploration {
    /// Starts with `visible` (object indices visible at the start) seen, out of `total`.
    pub fn reset(visible: &[usize], total: usize, reward: f64) -> Self {
        ObjectExploration {
            seen: visible.iter().copied().collect(),
            total,
            reward,
        }
    }

    /// This step's reward given the objects visible now.
    pub fn update(&mut self, visible: &[usize]) -> f64 {
        let new = visible.iter().filter(|&&i| self.seen.insert(i)).count();
        if self.total == 0 {
            0.0
        } else {
            self.reward * new as f64 / self.total as f64
        }
    }

    /// Objects seen so far.
    pub fn seen(&self) -> usize {
        self.seen.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_efficiency_sums_to_d0_minus_min_distance() {
        let ds = [3.0, 2.5, 2.7, 1.9, 2.2, 1.95, 1.0, 1.4];
        let mut pe = PathEfficiencyBest::reset(3.2);
        let total: f64 = ds.iter().map(|&d| pe.update(d)).sum();
        assert!((total - (3.2 - 1.0)).abs() < 1e-12);
        let mut pe = PathEfficiencyBest::reset(3.2);
        assert_eq!(pe.update(3.5), 0.0, "never negative");
    }

    #[test]
    fn geodesic_path_efficiency_is_clipped_by_the_move() {
        let mut pe = PathEfficiencyGeodesic::reset(5.0);
        assert!((pe.update(4.5, 0.25) - 0.25).abs() < 1e-12);
        assert!((pe.update(4.6, 0.25) + 0.1).abs() < 1e-12);
        assert_eq!(pe.update(4.0, 0.0), 0.0, "a rotation earns nothing");
    }

    #[test]
    fn revisiting_lattice_points_gives_no_exploration_reward() {
        let mut he = HouseExploration::reset(Some(0), 0.1);
        let path = [Some(0), Some(1), Some(2), Some(1), Some(0), None, Some(3)];
        let r: Vec<f64> = path.iter().map(|&p| he.update(p)).collect();
        assert_eq!(r, vec![0.0, 0.1, 0.1, 0.0, 0.0, 0.0, 0.1]);
        assert_eq!(he.visited(), 4);
    }

    fn lattice(x0: f64, y0: f64, nx: usize, ny: usize) -> Vec<[f64; 2]> {
        (0..nx)
            .flat_map(|i| (0..ny).map(move |j| [x0 + 0.25 * i as f64, y0 + 0.25 * j as f64]))
            .collect()
    }

    #[test]
    fn tight_corner_triggers_the_reachability_penalty_open_room_does_not() {
        // an open 5 m × 5 m room: 21 × 21 lattice points, all reachable
        let open = Reachability::new(&lattice(0.0, 0.0, 21, 21), 0.25);
        assert_eq!(open.unreachable_around(2.5, 2.5), 0);
        assert_eq!(
            reachability_penalty(open.unreachable_around(2.5, 2.5), 55, 0.005, false),
            0.0
        );
        // an L-shaped set: the 21 × 21 box with its 15 × 15 top-right block unreachable
        let l: Vec<[f64; 2]> = lattice(0.0, 0.0, 21, 21)
            .into_iter()
            .filter(|p| !(p[0] > 1.4 && p[1] > 1.4))
            .collect();
        let r = Reachability::new(&l, 0.25);
        // at the inner corner (1.25, 1.25) the window [0, 2.75]² holds cells 6..=11 in both
        // axes unreachable: 6 × 6 = 36 ≤ 55, no penalty
        assert_eq!(r.unreachable_around(1.25, 1.25), 36);
        assert_eq!(reachability_penalty(36, 55, 0.005, false), 0.0);
        // in the narrow arm at (0.25, 4.5): x cells 0..=7 clipped, y cells 12..=20 (clipped
        // at 20): unreachable where x ≥ 6 → 2 × 9 = 18
        assert_eq!(r.unreachable_around(0.25, 4.5), 18);
        // a 1-wide corridor along x: the window is 13 × 13 = 169 cells with 13 reachable,
        // but clipped to the 1-row matrix → 0; pad it with a blocked band instead
        let mut corridor = lattice(0.0, 0.0, 21, 1);
        corridor.push([0.0, 3.0]);
        let c = Reachability::new(&corridor, 0.25);
        // matrix 21 × 13; window at (2.5, 0) covers rows 4..=16 (13) × cols 0..=6 (7) = 91
        // cells, 13 reachable → 78 > 55 → −0.39
        assert_eq!(c.unreachable_around(2.5, 0.0), 78);
        assert!((reachability_penalty(78, 55, 0.005, false) + 0.39).abs() < 1e-12);
        assert_eq!(
            reachability_penalty(78, 55, 0.005, true),
            0.0,
            "a goal near suspends it"
        );
        assert!((reachability_penalty(56, 55, 0.005, false) + 0.28).abs() < 1e-12);
        assert_eq!(
            reachability_penalty(55, 55, 0.005, false),
            0.0,
            "threshold is strict"
        );
    }

    #[test]
    fn an_object_coming_into_view_pays_4_over_n_once() {
        let mut oe = ObjectExploration::reset(&[0], 10, 4.0);
        assert_eq!(oe.update(&[0]), 0.0, "visible at the start");
        assert!((oe.update(&[0, 3]) - 0.4).abs() < 1e-12);
        assert_eq!(oe.update(&[3]), 0.0);
        assert!((oe.update(&[5, 6]) - 0.8).abs() < 1e-12);
        assert_eq!(oe.seen(), 4);
    }
}
