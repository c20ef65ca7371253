//! Stage 9: objects hanging on walls (ProcTHOR's `wall_objects.py`): a wall TV with the
//! category's `wall_mount` probability when the room has no TV yet, then for every hanging
//! category (paintings, mirrors) a number of instances drawn from its `count_probs`.
//!
//! A hanging object lies flat on a wall of its room, never over a door, frame, open wall or
//! window (nor within 0.1 m of one along the wall), clear of open door leaves, at least 0.1 m from the room's corners,
//! its bottom at least 0.1 m above the floor objects in front of it and never below 1.0 m
//! (so it never blocks the robot), its top 0.15 m under the wall top. The height inside that
//! band comes from a Beta(12, 12) draw (ProcTHOR), the band capped so the centre stays near
//! eye height when there is room. Paintings (`unique_per_house`) do not repeat a look.

use rand::Rng;
use rand_distr::{Beta, Distribution};

use super::generate::{Draft, ObjMeta};
use super::geometry::{overlaps_3d, overlaps_xy, part_aabb, parts_aabb, WallFrame};
use super::placement::{
    footprint_half, instantiate, room_edges, sample_look, yaw_of, Look, POSE_TRIES, TOL_M,
};
use super::spec::{Aabb, PlacementKind};
use super::validate::on_floor;

/// Lowest bottom edge of a hanging object (m).
pub const HANG_MIN_BOTTOM_M: f64 = 1.0;
/// Free wall kept above a hanging object (m).
const HANG_TOP_GAP_M: f64 = 0.15;
/// Preferred highest centre of a hanging object (m).
const HANG_MAX_CENTER_M: f64 = 1.7;
/// Distance kept from openings and room corners along the wall (m).
const HANG_SIDE_GAP_M: f64 = 0.1;
/// Gap between the wall face and a hanging object's back (m).
const HANG_WALL_GAP_M: f64 = 0.005;
/// Depth in front of the wall within which floor objects push a hanging object up (m).
const HANG_FRONT_M: f64 = 0.7;

/// Draws an index from a probability table.
fn sample_count(probs: &[f64], rng: &mut impl Rng) -> usize {
    let mut u = rng.random::<f64>();
    for (k, &p) in probs.iter().enumerate() {
        if u < p {
            return k;
        }
        u -= p;
    }
    probs.len().saturating_sub(1)
}

impl Draft<'_> {
    /// Hangs wall TVs, paintings and mirrors in every room.
    pub(crate) fn place_wall_objects(&mut self, rng: &mut impl Rng) {
        let lib = self.lib;
        for r in 0..self.spec.rooms.len() {
            let room = self.spec.rooms[r].id;
            let rt = self.spec.rooms[r].room_type;
            for c in 0..lib.categories().len() {
                let cat = lib.category_at(c);
                let p = cat.wall_mount[super::assets::room_index(rt)];
                if p > 0.0 && self.count_in_room(room, c) == 0 && rng.random::<f64>() < p {
                    self.hang(r, c, rng);
                }
            }
            for c in 0..lib.categories().len() {
                let cat = lib.category_at(c);
                if cat.placement != PlacementKind::Hanging
                    || cat.count_probs.is_empty()
                    || cat.weight(rt) == 0
                {
                    continue;
                }
                for _ in 0..sample_count(&cat.count_probs, rng) {
                    self.hang(r, c, rng);
                }
            }
        }
    }

    /// Tries to hang one object of category `cat` in room index `r`.
    fn hang(&mut self, r: usize, cat: usize, rng: &mut impl Rng) -> bool {
        let lib = self.lib;
        let category = lib.category_at(cat);
        let choices = category.variants_for(self.config.split, &[PlacementKind::Hanging]);
        if choices.is_empty() {
            return false;
        }
        // a look not used yet in this house, for unique categories
        let mut pick: Option<(usize, Look)> = None;
        for _ in 0..8 {
            let vi = choices[rng.random_range(0..choices.len())];
            let look = sample_look(category, &category.variants[vi], rng);
            if !category.unique_per_house || !self.used_looks.contains(&(cat, vi, look.palette)) {
                pick = Some((vi, look));
                break;
            }
        }
        let Some((vi, look)) = pick else {
            return false;
        };
        let v = &category.variants[vi];
        let room = self.spec.rooms[r].id;
        let half_t = 0.5 * self.spec.wall_thickness_m;
        let height = v.bounds.max[2] * look.scale;
        let top_limit = self.spec.wall_height_m - HANG_TOP_GAP_M - height;
        let edges = room_edges(&self.spec.rooms[r].polygon);
        let total: f64 = edges.iter().map(|e| e.len).sum();
        for _ in 0..POSE_TRIES {
            let mut u = rng.random::<f64>() * total;
            let Some(e) = edges.iter().find(|e| {
                let hit = u < e.len;
                u -= e.len;
                hit
            }) else {
                continue;
            };
            let yaw = yaw_of(e.normal);
            let h = footprint_half(v, look.scale, yaw);
            let ax = e.axis();
            let m = half_t + HANG_SIDE_GAP_M + h[ax];
            let (lo, hi) = (e.a[ax].min(e.b[ax]) + m, e.a[ax].max(e.b[ax]) - m);
            if lo > hi {
                continue;
            }
            let mut c = [0.0; 2];
            c[ax] = rng.random_range(lo..=hi);
            c[1 - ax] = e.a[1 - ax] + e.normal[1 - ax] * (half_t + HANG_WALL_GAP_M + h[1 - ax]);
            // floor objects in front of the span push the bottom up
            let mut front = Aabb {
                min: [c[0] - h[0], c[1] - h[1], 0.0],
                max: [c[0] + h[0], c[1] + h[1], 0.0],
            };
            for k in 0..2 {
                if e.normal[k] > 0.5 {
                    front.max[k] += HANG_FRONT_M;
                } else if e.normal[k] < -0.5 {
                    front.min[k] -= HANG_FRONT_M;
                }
            }
            let below = self
                .spec
                .objects
                .iter()
                .filter(|o| on_floor(o.placement) && overlaps_xy(&o.aabb, &front, TOL_M))
                .map(|o| o.aabb.max[2] + 0.1)
                .fold(HANG_MIN_BOTTOM_M, f64::max);
            if below > top_limit {
                continue;
            }
            let band_hi = (HANG_MAX_CENTER_M - 0.5 * height).max(below).min(top_limit);
            let z =
                below + (band_hi - below) * Beta::new(12.0, 12.0).map_or(0.5, |b| b.sample(rng));
            let parts = instantiate(v, &look, yaw, [c[0], c[1], z]);
            let Some(bb) = parts_aabb(&parts) else {
                continue;
            };
            if !self.inside_room(room, &bb) || !self.clear_of_openings(&bb) {
                continue;
            }
            let mut door_parts = self.spec.doors.iter().flat_map(|d| &d.parts);
            if self
                .spec
                .objects
                .iter()
                .any(|o| overlaps_3d(&o.aabb, &bb, TOL_M))
                || door_parts.any(|p| overlaps_3d(&part_aabb(p), &bb, TOL_M))
            {
                continue;
            }
            if category.unique_per_house {
                self.used_looks.insert((cat, vi, look.palette));
            }
            self.add_object(
                ObjMeta {
                    category: cat,
                    variant: vi,
                },
                room,
                PlacementKind::Hanging,
                None,
                [c[0], c[1], z],
                yaw,
                parts,
                None,
            );
            return true;
        }
        false
    }

    /// Whether `b` keeps `HANG_SIDE_GAP_M` along the wall from every opening of any kind.
    fn clear_of_openings(&self, b: &Aabb) -> bool {
        let reach = 0.5 * self.spec.wall_thickness_m + 0.3;
        self.spec.walls.iter().all(|w| {
            let f = WallFrame::of(w);
            w.openings.iter().all(|o| {
                let zone = f.slab(
                    [
                        o.offset_m - HANG_SIDE_GAP_M,
                        o.offset_m + o.width_m + HANG_SIDE_GAP_M,
                    ],
                    [-reach, reach],
                    [0.0, self.spec.wall_height_m],
                );
                !overlaps_xy(b, &zone, TOL_M)
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn count_draws_follow_the_table() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let probs = [0.05, 0.1, 0.5, 0.25, 0.1];
        let mut hist = [0usize; 5];
        for _ in 0..20000 {
            hist[sample_count(&probs, &mut rng)] += 1;
        }
        for (k, &p) in probs.iter().enumerate() {
            let f = hist[k] as f64 / 20000.0;
            assert!((f - p).abs() < 0.015, "{k}: {f} vs {p}");
        }
    }
}
