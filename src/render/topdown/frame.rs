//! [`MapFrame`]: the mapping between world x–y (m) and the map's pixels, which depends only on
//! the house and the style.

use super::style::{TopDownStyle, DEFAULT_PX_PER_M, MAX_SIDE_PX, PX_PER_M_RANGE};
use crate::house::HouseSpec;

/// The mapping between world x–y (m) and pixel coordinates of a map, and the map's size.
///
/// Pixel coordinates are continuous: pixel `(i, j)` covers `[i, i + 1) × [j, j + 1)`, x to the
/// right, y down. The house's bounds (rooms, walls with their thickness, objects, start pose)
/// plus the margin make up the map; a legend, when there is one, lies below it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapFrame {
    /// World x at the left edge of the house bounds.
    min_x: f64,
    /// World y at the top edge of the house bounds.
    max_y: f64,
    /// Scale actually used.
    px_per_m: f64,
    /// Margin actually used.
    margin_px: u32,
    /// Image width.
    width_px: u32,
    /// Height of the map part of the image (without the legend).
    map_height_px: u32,
}

impl MapFrame {
    /// The frame for drawing `house` with `style`: image width `ceil(w · s) + 2 · margin` and map
    /// height `ceil(h · s) + 2 · margin` for house bounds `w × h` metres at scale `s` (at least
    /// one pixel of map). A house without any finite coordinate gets a 1 m × 1 m frame at the
    /// origin.
    pub fn new(house: &HouseSpec, style: &TopDownStyle) -> MapFrame {
        let [min_x, min_y, max_x, max_y] = house_bounds(house).unwrap_or([0.0, 0.0, 1.0, 1.0]);
        let margin_px = style.margin_px.min(MAX_SIDE_PX / 4);
        let requested = if style.px_per_m.is_finite() {
            style.px_per_m.clamp(PX_PER_M_RANGE[0], PX_PER_M_RANGE[1])
        } else {
            DEFAULT_PX_PER_M
        };
        let (w_m, h_m) = (max_x - min_x, max_y - min_y);
        let room = f64::from(MAX_SIDE_PX - 2 * margin_px);
        let px_per_m = requested.min(room / w_m.max(h_m).max(f64::MIN_POSITIVE));
        let side = |m: f64| ((m * px_per_m).ceil().clamp(1.0, room) as u32) + 2 * margin_px;
        MapFrame {
            min_x,
            max_y,
            px_per_m,
            margin_px,
            width_px: side(w_m),
            map_height_px: side(h_m),
        }
    }

    /// Continuous pixel coordinates of world point (x, y) in metres.
    pub fn world_to_pixel(&self, p: [f64; 2]) -> [f64; 2] {
        let m = f64::from(self.margin_px);
        [
            m + (p[0] - self.min_x) * self.px_per_m,
            m + (self.max_y - p[1]) * self.px_per_m,
        ]
    }

    /// World point (x, y) in metres at continuous pixel coordinates `p`; the inverse of
    /// [`MapFrame::world_to_pixel`]. The centre of pixel `(i, j)` is `[i + 0.5, j + 0.5]`.
    pub fn pixel_to_world(&self, p: [f64; 2]) -> [f64; 2] {
        let m = f64::from(self.margin_px);
        [
            self.min_x + (p[0] - m) / self.px_per_m,
            self.max_y - (p[1] - m) / self.px_per_m,
        ]
    }

    /// Scale in pixels per metre (the style's, clamped, or less if the house is huge).
    pub fn px_per_m(&self) -> f64 {
        self.px_per_m
    }

    /// Image width in pixels.
    pub fn width_px(&self) -> u32 {
        self.width_px
    }

    /// Height in pixels of the map part of the image; a legend adds rows below it.
    pub fn map_height_px(&self) -> u32 {
        self.map_height_px
    }
}

/// Smallest x–y box `[min_x, min_y, max_x, max_y]` holding every finite coordinate of the
/// house's rooms, walls (with half their thickness), objects and start pose.
fn house_bounds(house: &HouseSpec) -> Option<[f64; 4]> {
    let half = finite_or_zero(house.wall_thickness_m).max(0.0) * 0.5;
    let rooms = house.rooms.iter().flat_map(|r| r.polygon.iter().copied());
    let walls = house.walls.iter().flat_map(|w| {
        [w.a, w.b]
            .into_iter()
            .flat_map(move |p| [[p[0] - half, p[1] - half], [p[0] + half, p[1] + half]])
    });
    let objects = house.objects.iter().flat_map(|o| {
        [
            [o.aabb.min[0], o.aabb.min[1]],
            [o.aabb.max[0], o.aabb.max[1]],
        ]
    });
    let start = std::iter::once([house.start_pose.x, house.start_pose.y]);
    rooms
        .chain(walls)
        .chain(objects)
        .chain(start)
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .fold(None, |acc, p| {
            let [x0, y0, x1, y1] = acc.unwrap_or([p[0], p[1], p[0], p[1]]);
            Some([x0.min(p[0]), y0.min(p[1]), x1.max(p[0]), y1.max(p[1])])
        })
}

/// `v`, or 0 when it is not finite.
pub(super) fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}
