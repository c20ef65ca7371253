//! Stage 6: wall and floor colours (ProcTHOR's `materials.py` with solid colours from the
//! library's palettes): with p = 0.35 every room shares one wall colour, else each room draws
//! its own; with p = 0.15 every room shares one floor colour, else each draws its own.

use rand::Rng;

use super::generate::Draft;

/// Probability that all rooms share one wall colour.
pub const SHARED_WALL_P: f64 = 0.35;
/// Probability that all rooms share one floor colour.
pub const SHARED_FLOOR_P: f64 = 0.15;

/// A random colour of a palette as RGBA.
fn pick(list: &[[f32; 3]], rng: &mut impl Rng) -> [f32; 4] {
    let c = list[rng.random_range(0..list.len())];
    [c[0], c[1], c[2], 1.0]
}

impl Draft<'_> {
    /// Colours the walls and floors.
    pub(crate) fn paint(&mut self, rng: &mut impl Rng) {
        let m = self.lib.materials();
        let shared_wall = (rng.random::<f64>() < SHARED_WALL_P).then(|| pick(&m.wall_colors, rng));
        let shared_floor =
            (rng.random::<f64>() < SHARED_FLOOR_P).then(|| pick(&m.floor_colors, rng));
        for room in &mut self.spec.rooms {
            room.wall_rgba = shared_wall.unwrap_or_else(|| pick(&m.wall_colors, rng));
            room.floor_rgba = shared_floor.unwrap_or_else(|| pick(&m.floor_colors, rng));
        }
    }
}
