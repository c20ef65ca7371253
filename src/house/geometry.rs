//! Static geometry derived from a `HouseSpec`: wall boxes cut around their openings.

use super::spec::{Aabb, HouseSpec, OpeningKind};

/// One axis-aligned static box (a piece of wall).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticBox {
    /// Id of the wall it belongs to.
    pub owner: String,
    /// World-frame box.
    pub aabb: Aabb,
    /// Colour.
    pub rgba: [f32; 4],
}

/// Cuts every wall into boxes around its openings. Walls are extended by half their thickness
/// at both ends so that corners close.
pub fn static_boxes(house: &HouseSpec) -> Vec<StaticBox> {
    let t = house.wall_thickness_m;
    let h = house.wall_height_m;
    let mut out = Vec::new();
    for wall in &house.walls {
        let colour = wall
            .rooms
            .iter()
            .flatten()
            .find_map(|id| house.rooms.iter().find(|r| r.id == *id))
            .map(|r| r.wall_rgba)
            .unwrap_or([0.8, 0.8, 0.8, 1.0]);
        let horizontal = (wall.b[1] - wall.a[1]).abs() < 1e-9;
        let (lo, hi) = if horizontal {
            (wall.a[0].min(wall.b[0]), wall.a[0].max(wall.b[0]))
        } else {
            (wall.a[1].min(wall.b[1]), wall.a[1].max(wall.b[1]))
        };
        let fixed = if horizontal { wall.a[1] } else { wall.a[0] };
        // offsets are measured from `a`
        let from_a = |o: f64| {
            let start = if horizontal { wall.a[0] } else { wall.a[1] };
            if (start - lo).abs() < 1e-9 {
                lo + o
            } else {
                hi - o
            }
        };
        let mut push = |s0: f64, s1: f64, z0: f64, z1: f64| {
            if s1 - s0 < 1e-6 || z1 - z0 < 1e-6 {
                return;
            }
            let aabb = if horizontal {
                Aabb {
                    min: [s0, fixed - t / 2.0, z0],
                    max: [s1, fixed + t / 2.0, z1],
                }
            } else {
                Aabb {
                    min: [fixed - t / 2.0, s0, z0],
                    max: [fixed + t / 2.0, s1, z1],
                }
            };
            out.push(StaticBox {
                owner: wall.id.clone(),
                aabb,
                rgba: colour,
            });
        };
        let mut holes: Vec<(f64, f64, f64, f64, OpeningKind)> = wall
            .openings
            .iter()
            .map(|o| {
                let p = from_a(o.offset_m);
                let q = from_a(o.offset_m + o.width_m);
                (p.min(q), p.max(q), o.bottom_m, o.top_m, o.kind)
            })
            .collect();
        holes.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut cursor = lo - t / 2.0;
        for (s0, s1, bottom, top, kind) in holes {
            push(cursor, s0, 0.0, h);
            if kind != OpeningKind::Open {
                push(s0, s1, top, h);
                push(s0, s1, 0.0, bottom);
            }
            cursor = s1;
        }
        push(cursor, hi + t / 2.0, 0.0, h);
    }
    out
}
