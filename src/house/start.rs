//! Stage 11: the stored start pose (ProcTHOR's `agent.py`): rooms in random order; in the
//! first room that has one, the point of the 0.25 m world lattice inside the room that is
//! farthest from every obstacle (clearances above 1.5 m count as equal; at least the robot radius plus 0.1 m); yaw a random multiple
//! of 90°, camera pitch 30° down.

use rand::seq::SliceRandom;
use rand::Rng;

use super::generate::Draft;
use super::geometry::{point_in_polygon, polygon_bounds, xy_distance_sq};
use super::navgrid::{obstacles, LATTICE_STEP_M};
use super::spec::{Aabb, Pose};

/// Extra free radius required around the start, beyond the robot radius (m).
const START_MARGIN_M: f64 = 0.1;
/// Clearance above which all candidate points count as equally free (m).
const CLEARANCE_CAP_M: f64 = 1.5;

impl Draft<'_> {
    /// Sets `spec.start_pose`.
    ///
    /// # Errors
    /// A message if no room has a free enough lattice point.
    pub(crate) fn place_start(&mut self, rng: &mut impl Rng) -> Result<(), String> {
        let blocks = obstacles(&self.spec);
        let need = self.config.robot_radius_m + START_MARGIN_M;
        let mut order: Vec<usize> = (0..self.spec.rooms.len()).collect();
        order.shuffle(rng);
        for r in order {
            let poly = &self.spec.rooms[r].polygon;
            let b = polygon_bounds(poly);
            // clearance beyond `CLEARANCE_CAP_M` does not matter: only nearby obstacles count
            let near: Vec<&Aabb> = blocks
                .iter()
                .filter(|o| {
                    o.max[0] > b[0] - CLEARANCE_CAP_M
                        && o.min[0] < b[2] + CLEARANCE_CAP_M
                        && o.max[1] > b[1] - CLEARANCE_CAP_M
                        && o.min[1] < b[3] + CLEARANCE_CAP_M
                })
                .collect();
            let step = LATTICE_STEP_M;
            let mut best: Option<(f64, [f64; 2])> = None;
            for j in (b[1] / step).ceil() as i64..=(b[3] / step).floor() as i64 {
                for i in (b[0] / step).ceil() as i64..=(b[2] / step).floor() as i64 {
                    let p = [i as f64 * step, j as f64 * step];
                    if !point_in_polygon(poly, p[0], p[1]) {
                        continue;
                    }
                    let clear = near
                        .iter()
                        .map(|o| xy_distance_sq(o, p[0], p[1]))
                        .fold(CLEARANCE_CAP_M * CLEARANCE_CAP_M, f64::min)
                        .sqrt();
                    if best.is_none_or(|(c, _)| clear > c) {
                        best = Some((clear, p));
                    }
                }
            }
            if let Some((_, p)) = best.filter(|(c, _)| *c >= need) {
                self.spec.start_pose = Pose {
                    x: p[0],
                    y: p[1],
                    yaw_deg: 90.0 * rng.random_range(0..4) as f64,
                    pitch_deg: 30.0,
                };
                return Ok(());
            }
        }
        Err("no free start pose".into())
    }
}
