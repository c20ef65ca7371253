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

#[cfg(test)]
mod tests {
    use crate::house::assets::AssetLibrary;
    use crate::house::generate::{stream_rng, Draft};
    use crate::house::roomspec::sample_room_spec;
    use crate::house::spec::HouseConfig;

    #[test]
    fn about_a_third_of_houses_share_one_wall_colour() {
        let lib = AssetLibrary::builtin();
        // 10-room houses: rooms drawing their own colours almost never all agree by chance
        let config = HouseConfig {
            rooms_min: 10,
            rooms_max: 10,
            ..HouseConfig::default()
        };
        let (mut shared_wall, mut shared_floor, mut n) = (0, 0, 0);
        for seed in 0..300u64 {
            let tree = sample_room_spec(config.layout, 10, 10, &mut stream_rng(seed, 0));
            let Ok(tree) = tree else { panic!("no spec") };
            let mut rng = stream_rng(seed, 1);
            let Ok(mut d) = Draft::structure("t", seed, 0, &config, lib, &tree, &mut rng) else {
                continue;
            };
            d.paint(&mut rng);
            n += 1;
            let r = &d.spec.rooms;
            shared_wall += usize::from(r.iter().all(|x| x.wall_rgba == r[0].wall_rgba));
            shared_floor += usize::from(r.iter().all(|x| x.floor_rgba == r[0].floor_rgba));
            assert!(r
                .iter()
                .all(|x| x.wall_rgba[3] == 1.0 && x.floor_rgba[3] == 1.0));
        }
        let (pw, pf) = (
            shared_wall as f64 / n as f64,
            shared_floor as f64 / n as f64,
        );
        assert!((0.27..0.43).contains(&pw), "{pw}");
        assert!((0.09..0.21).contains(&pf), "{pf}");
    }
}
