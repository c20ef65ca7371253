//! Walls as thick bands with their openings: doors with a leaf and swing arc, frames with
//! jambs, open walls as a dotted line, windows as a light bar, the exterior door as a closed bar.

use image::RgbImage;

use super::frame::{finite_or_zero, MapFrame};
use super::palette::TopDownColours;
use crate::house::{HouseSpec, OpeningKind, Wall};
use crate::render::raster::{self, Px};

/// A wall's centre line as a start point, unit direction, left normal and length (m).
struct WallLine {
    /// End `a`.
    a: [f64; 2],
    /// Unit vector from `a` to `b`.
    u: [f64; 2],
    /// `u` turned 90° counter-clockwise.
    n: [f64; 2],
    /// Length (m).
    len: f64,
}

impl WallLine {
    /// The wall's line, or `None` when it has no finite, positive length.
    fn new(wall: &Wall) -> Option<WallLine> {
        let d = [wall.b[0] - wall.a[0], wall.b[1] - wall.a[1]];
        let len = d[0].hypot(d[1]);
        (len.is_finite() && len > 0.0).then(|| {
            let u = [d[0] / len, d[1] / len];
            WallLine {
                a: wall.a,
                u,
                n: [-u[1], u[0]],
                len,
            }
        })
    }

    /// The point `s` metres along the wall, offset `t` metres along its left normal.
    fn at(&self, s: f64, t: f64) -> [f64; 2] {
        [
            self.a[0] + s * self.u[0] + t * self.n[0],
            self.a[1] + s * self.u[1] + t * self.n[1],
        ]
    }

    /// Fills the band from `s0` to `s1` along the wall, `half` metres either side of it.
    fn fill_band(
        &self,
        img: &mut RgbImage,
        frame: &MapFrame,
        s0: f64,
        s1: f64,
        half: f64,
        c: [u8; 3],
    ) {
        let corners = [
            self.at(s0, -half),
            self.at(s1, -half),
            self.at(s1, half),
            self.at(s0, half),
        ];
        let pts: Vec<Px> = corners.iter().map(|&p| frame.world_to_pixel(p)).collect();
        raster::fill_polygon(img, &pts, c);
    }
}

/// Draws every wall: the solid parts (windows included), then each opening's mark.
pub(super) fn draw_walls(
    img: &mut RgbImage,
    frame: &MapFrame,
    house: &HouseSpec,
    colours: &TopDownColours,
) {
    let px = 1.0 / frame.px_per_m(); // one pixel in metres
    let half = (0.5 * finite_or_zero(house.wall_thickness_m)).max(px);
    for wall in &house.walls {
        let Some(line) = WallLine::new(wall) else {
            continue;
        };
        // openings as [start, end] along the wall, clamped and in order
        let mut spans: Vec<(OpeningKind, f64, f64)> = wall
            .openings
            .iter()
            .filter(|o| o.offset_m.is_finite() && o.width_m.is_finite())
            .map(|o| {
                let s0 = o.offset_m.clamp(0.0, line.len);
                (o.kind, s0, (o.offset_m + o.width_m).clamp(s0, line.len))
            })
            .collect();
        spans.sort_by(|a, b| a.1.total_cmp(&b.1));

        // solid parts: everything but the passable openings; outer ends reach the corners
        let mut cursor = 0.0;
        let mut solid = Vec::new();
        for &(kind, s0, s1) in &spans {
            if kind != OpeningKind::Window {
                if s0 > cursor {
                    solid.push((cursor, s0));
                }
                cursor = f64::max(cursor, s1);
            }
        }
        if cursor < line.len {
            solid.push((cursor, line.len));
        }
        for (s0, s1) in solid {
            let lo = if s0 <= 0.0 { -half } else { s0 };
            let hi = if s1 >= line.len { line.len + half } else { s1 };
            line.fill_band(img, frame, lo, hi, half, colours.wall);
        }

        for &(kind, s0, s1) in &spans {
            match kind {
                OpeningKind::Door => {
                    let side = door_side(house, wall, &line, 0.5 * (s0 + s1));
                    draw_door(img, frame, &line, s0, s1, side, colours.door);
                }
                OpeningKind::Frame => {
                    let jamb = (0.06_f64).max(2.0 * px).min(0.5 * (s1 - s0));
                    line.fill_band(img, frame, s0, s0 + jamb, half, colours.frame);
                    line.fill_band(img, frame, s1 - jamb, s1, half, colours.frame);
                }
                OpeningKind::Open => {
                    let step = 6.0 * px;
                    let dots = ((s1 - s0) / step).floor() as usize;
                    for i in 0..=dots {
                        let s = s0 + 0.5 * ((s1 - s0) - dots as f64 * step) + i as f64 * step;
                        let p = frame.world_to_pixel(line.at(s, 0.0));
                        raster::stroke_segment(img, p, p, 1.0, colours.open_wall);
                    }
                }
                OpeningKind::Window => {
                    line.fill_band(img, frame, s0, s1, (0.4 * half).max(px), colours.window);
                }
                OpeningKind::ExteriorDoor => {
                    line.fill_band(img, frame, s0, s1, 0.6 * half, colours.exterior_door);
                }
            }
        }
    }
}

/// Which side of the wall (+1: its left normal, −1: the other) a door swings into: the side of
/// the first of the wall's rooms found beside the door, else +1.
fn door_side(house: &HouseSpec, wall: &Wall, line: &WallLine, s: f64) -> f64 {
    let probe = 0.3;
    for id in wall.rooms.iter().flatten() {
        let Some(room) = house.rooms.iter().find(|r| r.id == *id) else {
            continue;
        };
        for side in [1.0, -1.0] {
            let [x, y] = line.at(s, side * probe);
            if crate::house::geometry::point_in_polygon(&room.polygon, x, y) {
                return side;
            }
        }
    }
    1.0
}

/// A door from `s0` (the hinge) to `s1` along the wall: the open leaf at right angles to the
/// wall on `side`, and the quarter arc its edge sweeps.
fn draw_door(
    img: &mut RgbImage,
    frame: &MapFrame,
    line: &WallLine,
    s0: f64,
    s1: f64,
    side: f64,
    c: [u8; 3],
) {
    let w = s1 - s0;
    let hinge = frame.world_to_pixel(line.at(s0, 0.0));
    let leaf = frame.world_to_pixel(line.at(s0, side * w));
    raster::stroke_segment(img, hinge, leaf, 1.0, c);
    let arc: Vec<Px> = (0..=16)
        .map(|i| {
            let t = std::f64::consts::FRAC_PI_2 * f64::from(i) / 16.0;
            let p = line.at(s0 + w * t.cos(), side * w * t.sin());
            frame.world_to_pixel(p)
        })
        .collect();
    raster::stroke_polyline(img, &arc, 0.5, c);
}
