//! Objects as their world AABB footprints: largest first, so that small objects on surfaces
//! stay visible, coloured per category, targets framed.

use image::RgbImage;

use super::frame::{finite_or_zero, MapFrame};
use super::palette::{category_colour, RIM_SHADE};
use super::style::TopDownStyle;
use crate::house::{HouseSpec, ObjectSpec};
use crate::render::raster::{self, Px};

/// Footprint area of an object's AABB in m² (0 when degenerate or not finite).
fn footprint_area(o: &ObjectSpec) -> f64 {
    finite_or_zero((o.aabb.max[0] - o.aabb.min[0]) * (o.aabb.max[1] - o.aabb.min[1])).max(0.0)
}

/// The house's objects, largest footprint first (ties keep the house's order).
pub(super) fn objects_by_size(house: &HouseSpec) -> Vec<&ObjectSpec> {
    let mut objects: Vec<&ObjectSpec> = house.objects.iter().collect();
    objects.sort_by(|a, b| footprint_area(b).total_cmp(&footprint_area(a)));
    objects
}

/// Whether the style marks `o` as a target (by category or id).
pub(super) fn is_target(o: &ObjectSpec, style: &TopDownStyle) -> bool {
    style.targets.iter().any(|t| *t == o.category || *t == o.id)
}

/// Smallest side of a drawn object footprint in pixels, so tiny objects stay visible.
const MIN_OBJECT_PX: f64 = 3.0;

/// Pixel rectangle `[top-left, bottom-right]` of an object's footprint, grown about its centre
/// to at least [`MIN_OBJECT_PX`] a side.
pub(super) fn object_rect(frame: &MapFrame, o: &ObjectSpec) -> [Px; 2] {
    let a = frame.world_to_pixel([o.aabb.min[0], o.aabb.max[1]]);
    let b = frame.world_to_pixel([o.aabb.max[0], o.aabb.min[1]]);
    let grow = |lo: f64, hi: f64| {
        let pad = 0.5 * (MIN_OBJECT_PX - (hi - lo)).max(0.0);
        (lo - pad, hi + pad)
    };
    let (x0, x1) = grow(a[0], b[0]);
    let (y0, y1) = grow(a[1], b[1]);
    [[x0, y0], [x1, y1]]
}

/// Fills each object's footprint (with a darker 1-pixel rim when it is big enough), then frames
/// the targets so that objects on top of them cannot hide the frame.
pub(super) fn draw_objects(
    img: &mut RgbImage,
    frame: &MapFrame,
    objects: &[&ObjectSpec],
    style: &TopDownStyle,
) {
    for o in objects {
        let [a, b] = object_rect(frame, o);
        let fill = category_colour(&o.category);
        if b[0] - a[0] >= 5.0 && b[1] - a[1] >= 5.0 {
            raster::fill_rect_rimmed(img, a, b, fill, raster::shade(fill, RIM_SHADE));
        } else {
            raster::fill_rect(img, a, b, fill);
        }
    }
    for o in objects.iter().filter(|o| is_target(o, style)) {
        let [a, b] = object_rect(frame, o);
        let (a, b) = ([a[0] - 2.0, a[1] - 2.0], [b[0] + 2.0, b[1] + 2.0]);
        raster::frame_rect(img, a, b, 2.0, style.colours.target);
    }
}
