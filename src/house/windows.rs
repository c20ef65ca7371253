//! Stage 5: windows (ProcTHOR's `wall_objects.py`, window part): only in bedrooms, kitchens and
//! living rooms, on walls facing outside that have no door, at most one per wall; 0, 1 or 2
//! attempts per room with p = 0.125, 0.375, 0.5; the wall drawn by length. A window is a hole
//! 0.8–2.0 m wide and 0.9–1.4 m high, centred on half of min(wall height, 3 m) but never with
//! its bottom under [`WINDOW_MIN_BOTTOM_M`], so it can never be passed.

use rand::Rng;

use super::generate::Draft;
use super::geometry::WallFrame;
use super::spec::{Opening, OpeningKind, RoomType};

/// Lowest window sill above the floor (m).
pub const WINDOW_MIN_BOTTOM_M: f64 = 0.85;
/// Narrowest window (m).
const WINDOW_MIN_W_M: f64 = 0.8;
/// Widest window (m).
const WINDOW_MAX_W_M: f64 = 2.0;
/// Wall kept between a window and the wall ends, beyond the half thickness (m).
const WINDOW_END_M: f64 = 0.15;
/// Wall kept above a window (m).
const WINDOW_TOP_GAP_M: f64 = 0.2;

impl Draft<'_> {
    /// Cuts the windows.
    pub(crate) fn place_windows(&mut self, rng: &mut impl Rng) {
        let t = self.spec.wall_thickness_m;
        let height = self.spec.wall_height_m;
        for r in 0..self.spec.rooms.len() {
            let room = &self.spec.rooms[r];
            if room.room_type == RoomType::Bathroom {
                continue;
            }
            let id = room.id;
            let u = rng.random::<f64>();
            let attempts = if u < 0.125 {
                0
            } else if u < 0.5 {
                1
            } else {
                2
            };
            for _ in 0..attempts {
                let need = WINDOW_MIN_W_M + t + 2.0 * WINDOW_END_M;
                let cands: Vec<(usize, f64)> = self
                    .spec
                    .walls
                    .iter()
                    .enumerate()
                    .filter(|(_, w)| {
                        w.openings.is_empty()
                            && w.rooms.contains(&None)
                            && w.rooms.contains(&Some(id))
                    })
                    .map(|(k, w)| (k, WallFrame::of(w).len))
                    .filter(|&(_, len)| len >= need)
                    .collect();
                let total: f64 = cands.iter().map(|c| c.1).sum();
                let mut pick = rng.random::<f64>() * total;
                let Some(&(k, len)) = cands.iter().find(|c| {
                    let hit = pick < c.1;
                    pick -= c.1;
                    hit
                }) else {
                    break;
                };
                let width = rng.random_range(
                    WINDOW_MIN_W_M..=WINDOW_MAX_W_M.min(len - t - 2.0 * WINDOW_END_M),
                );
                let lo = 0.5 * t + WINDOW_END_M;
                let offset = rng.random_range(lo..=(len - lo - width).max(lo));
                let h = rng
                    .random_range(0.9..=1.4f64)
                    .min(height - WINDOW_TOP_GAP_M - WINDOW_MIN_BOTTOM_M);
                let bottom = (0.5 * height.min(3.0) - 0.5 * h).max(WINDOW_MIN_BOTTOM_M);
                let top = (bottom + h).min(height - WINDOW_TOP_GAP_M);
                self.spec.walls[k].openings.push(Opening {
                    kind: OpeningKind::Window,
                    offset_m: offset,
                    width_m: width,
                    bottom_m: bottom,
                    top_m: top,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::house::assets::AssetLibrary;
    use crate::house::generate::{stream_rng, Draft};
    use crate::house::geometry::WallFrame;
    use crate::house::roomspec::sample_room_spec;
    use crate::house::spec::{HouseConfig, OpeningKind, RoomType};

    #[test]
    fn windows_sit_high_on_free_outside_walls_of_dry_rooms() {
        let lib = AssetLibrary::builtin();
        let config = HouseConfig {
            wall_height_m: None,
            ..HouseConfig::default()
        };
        let mut windows = 0;
        for seed in 0..80u64 {
            let tree = sample_room_spec(config.layout, 1, 10, &mut stream_rng(seed, 0));
            let Ok(tree) = tree else { panic!("no spec") };
            let mut rng = stream_rng(seed, 1);
            let Ok(mut d) = Draft::structure("t", seed, 0, &config, lib, &tree, &mut rng) else {
                continue;
            };
            d.place_doors(&mut rng);
            d.place_windows(&mut rng);
            for w in &d.spec.walls {
                let f = WallFrame::of(w);
                for o in w.openings.iter().filter(|o| o.kind == OpeningKind::Window) {
                    windows += 1;
                    assert_eq!(w.openings.len(), 1, "a window never shares its wall");
                    assert!(w.rooms.contains(&None));
                    let room = w
                        .rooms
                        .iter()
                        .flatten()
                        .map(|&id| d.spec.rooms[id as usize - 1].room_type)
                        .next();
                    assert_ne!(room, Some(RoomType::Bathroom));
                    assert!(
                        o.bottom_m >= super::WINDOW_MIN_BOTTOM_M
                            && o.top_m <= d.spec.wall_height_m - 0.2 + 1e-9
                    );
                    assert!(o.top_m - o.bottom_m >= 0.5 && (0.8..=2.0).contains(&o.width_m));
                    assert!(
                        o.offset_m >= 0.5 * d.spec.wall_thickness_m
                            && o.offset_m + o.width_m <= f.len
                    );
                }
            }
        }
        assert!(windows > 100, "{windows}");
    }
}
