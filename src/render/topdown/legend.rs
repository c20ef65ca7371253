//! The legend strip below the map: the room types present (if asked), each trajectory, and the
//! collision mark, laid out in rows that wrap at the image's width.

use image::RgbImage;

use super::overlays::{draw_cross, overlay_colour, Marks, Trajectory};
use super::palette::RIM_SHADE;
use super::style::TopDownStyle;
use crate::house::{HouseSpec, RoomType};
use crate::render::font;
use crate::render::raster;

/// What a legend entry shows before its text.
enum Swatch {
    /// A filled square (room tints).
    Fill([u8; 3]),
    /// A line with a dot (trajectories).
    Line([u8; 3]),
    /// A collision cross.
    Cross,
}

/// One legend entry.
pub(super) struct LegendEntry {
    /// The sample drawn.
    swatch: Swatch,
    /// The text beside it.
    text: String,
}

/// Legend entries: room types present (if asked), each trajectory, and the collision mark if
/// any trajectory collided; none when text is hidden (`label_scale` 0).
pub(super) fn legend_entries(
    house: &HouseSpec,
    overlays: &[Trajectory],
    style: &TopDownStyle,
) -> Vec<LegendEntry> {
    let mut entries = Vec::new();
    if style.label_scale == 0 {
        return entries;
    }
    if style.room_legend {
        for t in RoomType::ALL {
            if house.rooms.iter().any(|r| r.room_type == t) {
                entries.push(LegendEntry {
                    swatch: Swatch::Fill(style.colours.room(t)),
                    text: t.name().to_string(),
                });
            }
        }
    }
    for (i, t) in overlays.iter().enumerate() {
        entries.push(LegendEntry {
            swatch: Swatch::Line(overlay_colour(overlays, i)),
            text: t.label.clone(),
        });
    }
    if overlays.iter().any(|t| !t.collisions.is_empty()) {
        entries.push(LegendEntry {
            swatch: Swatch::Cross,
            text: "collision".to_string(),
        });
    }
    entries
}

/// Where legend entries go: each entry's top-left corner relative to the legend's top-left,
/// and the legend's height (0 without entries).
pub(super) struct LegendLayout {
    /// Top-left corner of each entry.
    origins: Vec<[i64; 2]>,
    /// Height of the legend strip in pixels.
    pub(super) height: u32,
}

/// Smallest legend swatch side in pixels (it grows with the text).
const SWATCH_PX: i64 = 14;
/// Padding around and between legend entries in pixels.
const LEGEND_PAD: i64 = 8;

/// Side of a legend swatch in pixels for text at `scale`.
fn swatch_px(scale: u32) -> i64 {
    SWATCH_PX.max(i64::from(font::text_height(scale)) + 4)
}

/// Lays entries out left to right in rows that wrap at `width` pixels.
pub(super) fn layout_legend(entries: &[LegendEntry], width: u32, scale: u32) -> LegendLayout {
    if entries.is_empty() {
        return LegendLayout {
            origins: Vec::new(),
            height: 0,
        };
    }
    let swatch = swatch_px(scale);
    let row_h = swatch + LEGEND_PAD / 2;
    let (mut x, mut y) = (LEGEND_PAD, LEGEND_PAD / 2);
    let mut origins = Vec::with_capacity(entries.len());
    for e in entries {
        let w = swatch + LEGEND_PAD + i64::from(font::text_width(&e.text, scale));
        if x > LEGEND_PAD && x + w > i64::from(width) - LEGEND_PAD {
            x = LEGEND_PAD;
            y += row_h;
        }
        origins.push([x, y]);
        x += w + 2 * LEGEND_PAD;
    }
    let height = y + row_h + LEGEND_PAD / 2;
    LegendLayout {
        origins,
        height: u32::try_from(height).unwrap_or(u32::MAX),
    }
}

/// Draws the legend entries at their laid-out places below the map (`top` = map height).
pub(super) fn draw_legend(
    img: &mut RgbImage,
    top: u32,
    entries: &[LegendEntry],
    layout: &LegendLayout,
    marks: &Marks,
    style: &TopDownStyle,
) {
    let colours = &style.colours;
    let scale = style.label_scale;
    let swatch = swatch_px(scale);
    for (e, o) in entries.iter().zip(&layout.origins) {
        let (x, y) = (o[0] as f64, f64::from(top) + o[1] as f64);
        let s = swatch as f64;
        let mid = [x + 0.5 * s, y + 0.5 * s];
        match e.swatch {
            Swatch::Fill(c) => {
                raster::fill_rect_rimmed(
                    img,
                    [x, y],
                    [x + s, y + s],
                    c,
                    raster::shade(c, RIM_SHADE),
                );
            }
            Swatch::Line(c) => {
                let (a, b) = ([x + 1.0, mid[1]], [x + s - 1.0, mid[1]]);
                raster::stroke_segment(img, a, b, marks.line, c);
                raster::stroke_segment(img, mid, mid, marks.dot, c);
            }
            Swatch::Cross => draw_cross(img, mid, marks, colours.collision, colours.halo),
        }
        let text_top = y + 0.5 * (s - f64::from(font::CAP_HEIGHT * scale));
        let (Ok(tx), Ok(ty)) = (
            i32::try_from(o[0] + swatch + LEGEND_PAD),
            i32::try_from(text_top.round() as i64),
        ) else {
            continue;
        };
        font::draw_text(img, tx, ty, &e.text, colours.text, scale);
    }
}
