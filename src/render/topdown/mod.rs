//! Top-down maps of a [`HouseSpec`]: a pure-Rust raster image, no GPU, with optional trajectory
//! overlays (for evaluation plots and trajectory videos).
//!
//! What is drawn, bottom to top: room floors tinted by room type; objects as their world AABB
//! footprint, coloured by a stable per-category colour, larger ones first so that small objects
//! on surfaces stay visible, targets framed; walls as thick dark bands with their openings
//! (doors with a leaf and swing arc, frames with jambs, open walls as a dotted line, windows as
//! a light-blue bar, the exterior door as a closed bar); the start pose as a ring with an arrow;
//! trajectories as polylines with pose markers, an arrowhead at the end and red crosses at
//! collisions; object labels; and, below the map, a legend of trajectories (and optionally room
//! types).
//!
//! The image's y axis points down while the world's points up: world +y is image up. The
//! mapping between the two is [`MapFrame`], which depends only on the house and the style, so
//! every frame of a trajectory video over one house has the same geometry.

mod frame;
mod labels;
mod legend;
mod objects;
mod overlays;
mod palette;
mod style;
#[cfg(test)]
mod tests;
mod walls;

pub use frame::MapFrame;
pub use overlays::Trajectory;
pub use palette::{category_colour, trajectory_colour, TopDownColours};
pub use style::{TopDownStyle, DEFAULT_PX_PER_M, MAX_SIDE_PX, PX_PER_M_RANGE};

use image::{Rgb, RgbImage};

use crate::house::HouseSpec;
use crate::render::raster::{self, Px};
use labels::{draw_labels, place_labels};
use legend::{draw_legend, layout_legend, legend_entries};
use objects::{draw_objects, objects_by_size};
use overlays::{draw_cross, draw_start, draw_trajectory, overlay_colour, Marks};
use walls::draw_walls;

/// Draws the top-down map of `house` with `overlays` on top.
///
/// The image is [`MapFrame::new`]`(house, style)` wide and its map height tall, plus a legend
/// strip below the map when there are overlays (or `style.room_legend` is set and the house
/// has rooms). A house of 15 m × 15 m at 40 px/m takes a few milliseconds.
pub fn render_topdown(
    house: &HouseSpec,
    overlays: &[Trajectory],
    style: &TopDownStyle,
) -> RgbImage {
    let frame = MapFrame::new(house, style);
    let colours = &style.colours;
    let legend = legend_entries(house, overlays, style);
    let legend_layout = layout_legend(&legend, frame.width_px(), style.label_scale);
    let height = frame.map_height_px().saturating_add(legend_layout.height);
    let mut img = RgbImage::from_pixel(frame.width_px(), height, Rgb(colours.background));

    // floors
    for room in &house.rooms {
        let pts: Vec<Px> = room
            .polygon
            .iter()
            .map(|&p| frame.world_to_pixel(p))
            .collect();
        raster::fill_polygon(&mut img, &pts, colours.room(room.room_type));
    }

    let objects = objects_by_size(house);
    draw_objects(&mut img, &frame, &objects, style);
    draw_walls(&mut img, &frame, house, colours);
    let marks = Marks::new(style.mark_scale);
    draw_start(&mut img, &frame, house, &marks, colours.start);
    for (i, trajectory) in overlays.iter().enumerate() {
        let c = overlay_colour(overlays, i);
        draw_trajectory(&mut img, &frame, trajectory, &marks, c);
    }
    for trajectory in overlays {
        for &c in &trajectory.collisions {
            let p = frame.world_to_pixel(c);
            draw_cross(&mut img, p, &marks, colours.collision, colours.halo);
        }
    }
    if style.labels {
        draw_labels(&mut img, &place_labels(&frame, &objects, style), style);
    }
    draw_legend(
        &mut img,
        frame.map_height_px(),
        &legend,
        &legend_layout,
        &marks,
        style,
    );
    img
}
