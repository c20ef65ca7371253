//! Stage 7: lights (ProcTHOR's `lights.py` and `skyboxes.py`): one directional sun, tinted by
//! a time of day (midday, golden hour, blue hour), and one warm point light 0.2 m under the
//! wall top per room, at the room cell nearest to the room's centroid. MuJoCo's classic
//! renderer lights at most 8 lights, so at most `config.max_lights` lights are emitted in
//! total: when there are more rooms, the largest rooms (ties: lower id) get the point lights
//! and the others rely on the sun.

use rand::Rng;

use super::generate::Draft;
use super::geometry::{polygon_area, polygon_bounds};
use super::spec::Light;

/// Warm point-light colour (ProcTHOR).
pub const POINT_COLOR: [f32; 3] = [1.0, 0.855, 0.722];
/// Distance of a point light under the wall top (m).
const POINT_BELOW_TOP_M: f64 = 0.2;

impl Draft<'_> {
    /// Adds the sun and the point lights.
    pub(crate) fn place_lights(&mut self, rng: &mut impl Rng) {
        // time of day: sun colour and point-light intensity
        let (sun, point) = match rng.random_range(0..3) {
            0 => ([1.0, 0.98, 0.94], 0.45),
            1 => ([1.0, 0.82, 0.68], 0.75),
            _ => ([0.45, 0.50, 0.62], 0.75),
        };
        let az = rng.random_range(0.0..std::f64::consts::TAU);
        let el = rng.random_range(40f64..70.0).to_radians();
        let dir = [-el.cos() * az.cos(), -el.cos() * az.sin(), -el.sin()];
        let b = self
            .spec
            .rooms
            .iter()
            .map(|r| polygon_bounds(&r.polygon))
            .fold(
                [
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                ],
                |a, q| {
                    [
                        a[0].min(q[0]),
                        a[1].min(q[1]),
                        a[2].max(q[2]),
                        a[3].max(q[3]),
                    ]
                },
            );
        let (cx, cy) = (0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]));
        let reach = 10.0;
        self.spec.lights.push(Light {
            directional: true,
            pos: [
                cx - dir[0] * reach,
                cy - dir[1] * reach,
                self.spec.wall_height_m - dir[2] * reach,
            ],
            dir,
            diffuse: sun,
            room: None,
        });
        let slots = self.config.max_lights.saturating_sub(1) as usize;
        let mut by_area: Vec<(f64, u32)> = self
            .spec
            .rooms
            .iter()
            .map(|r| (polygon_area(&r.polygon), r.id))
            .collect();
        by_area.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut lit: Vec<u32> = by_area.iter().take(slots).map(|a| a.1).collect();
        lit.sort_unstable();
        let z = self.spec.wall_height_m - POINT_BELOW_TOP_M;
        for id in lit {
            let p = self.room_light_point(id);
            self.spec.lights.push(Light {
                directional: false,
                pos: [p[0], p[1], z],
                dir: [0.0, 0.0, -1.0],
                diffuse: POINT_COLOR.map(|c| c * point),
                room: Some(id),
            });
        }
    }

    /// Centre of the room's cell nearest to the centroid of its cells (m).
    fn room_light_point(&self, id: u32) -> [f64; 2] {
        let s = self.cell_m;
        let cells: Vec<[f64; 2]> = (0..self.plan.cells.len())
            .filter(|&c| self.plan.cells[c] == id)
            .map(|c| {
                [
                    ((c % self.plan.nx) as f64 + 0.5) * s,
                    ((c / self.plan.nx) as f64 + 0.5) * s,
                ]
            })
            .collect();
        let n = cells.len().max(1) as f64;
        let m = cells
            .iter()
            .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
        let d = |p: &[f64; 2]| (p[0] - m[0]).hypot(p[1] - m[1]);
        cells
            .into_iter()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
            .unwrap_or(m)
    }
}
