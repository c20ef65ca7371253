//! Object labels: placed so that no two overlap (targets first and always), abbreviated when
//! long, drawn with a halo.

use image::RgbImage;

use super::frame::MapFrame;
use super::objects::{is_target, object_rect};
use super::style::TopDownStyle;
use crate::house::ObjectSpec;
use crate::render::font;

/// A label's box in pixels: left, top, right, bottom (exclusive).
type LabelBox = [i64; 4];

/// Whether two label boxes share any pixel.
fn boxes_overlap(a: &LabelBox, b: &LabelBox) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// `name` if it fits in `max_chars` characters, else its first `max_chars − 1` characters and a
/// full stop (at least one character and the stop).
fn abbreviate(name: &str, max_chars: usize) -> String {
    if name.chars().count() <= max_chars {
        return name.to_string();
    }
    let mut short: String = name
        .chars()
        .take(max_chars.saturating_sub(1).max(1))
        .collect();
    short.push('.');
    short
}

/// A label to draw: its text, the top-left corner of its text, and whether it is a target's.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Label {
    /// Text (the category, perhaps abbreviated).
    pub(super) text: String,
    /// Left edge of the text in pixels.
    pub(super) x: i32,
    /// Top edge of the text in pixels.
    pub(super) y: i32,
    /// Whether the object is a target.
    pub(super) target: bool,
}

/// Places a label per object: targets first and always, then the others largest first. A label
/// goes on its footprint when it fits there (overhanging by at most a character a side), else
/// above, below, right or left of it, at the first of these places whose box (halo and a small
/// gap included) overlaps no label placed before; a non-target label with no free place is
/// skipped, a target's takes its first place. Names longer than the footprint's width plus two characters (and more than eight characters)
/// are abbreviated.
pub(super) fn place_labels(
    frame: &MapFrame,
    objects: &[&ObjectSpec],
    style: &TopDownStyle,
) -> Vec<Label> {
    let scale = style.label_scale;
    if scale == 0 {
        return Vec::new();
    }
    let advance = f64::from(font::ADVANCE * scale);
    let cap = f64::from(font::CAP_HEIGHT * scale);
    let gap = f64::from(scale) + 1.0;
    let pad = 1 + i64::from(scale);
    let (targets, others): (Vec<&ObjectSpec>, Vec<&ObjectSpec>) =
        objects.iter().partition(|o| is_target(o, style));
    let mut boxes: Vec<LabelBox> = Vec::new();
    let mut labels = Vec::new();
    for (o, target) in targets
        .iter()
        .map(|o| (o, true))
        .chain(others.iter().map(|o| (o, false)))
    {
        let [a, b] = object_rect(frame, o);
        let budget = (b[0] - a[0] + 2.0 * advance).max(8.0 * advance);
        let text = abbreviate(&o.category, (budget / advance) as usize);
        let (tw, th) = (font::text_width(&text, scale), font::text_height(scale));
        let (w, h) = (f64::from(tw), f64::from(th));
        let (cx, cy) = (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]));
        let fits = w <= b[0] - a[0] + 2.0 * advance && cap + 2.0 <= b[1] - a[1];
        let inside = [cx - 0.5 * w, cy - 0.5 * cap];
        let beside = [
            [cx - 0.5 * w, a[1] - gap - h],
            [cx - 0.5 * w, b[1] + gap],
            [b[0] + gap, cy - 0.5 * cap],
            [a[0] - gap - w, cy - 0.5 * cap],
        ];
        let candidates: Vec<(i32, i32, LabelBox)> = fits
            .then_some(inside)
            .into_iter()
            .chain(beside)
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .filter_map(|[x, y]| {
                let (x, y) = (x.round() as i64, y.round() as i64);
                let bx = [
                    x - pad,
                    y - 1,
                    x + i64::from(tw) + pad,
                    y + i64::from(th) + 1,
                ];
                Some((i32::try_from(x).ok()?, i32::try_from(y).ok()?, bx))
            })
            .collect();
        let free = candidates
            .iter()
            .find(|(_, _, bx)| !boxes.iter().any(|p| boxes_overlap(p, bx)));
        let Some(&(x, y, bx)) = free.or(candidates.first().filter(|_| target)) else {
            continue;
        };
        boxes.push(bx);
        labels.push(Label { text, x, y, target });
    }
    labels
}

/// Draws placed labels with a halo, targets in the target colour.
pub(super) fn draw_labels(img: &mut RgbImage, labels: &[Label], style: &TopDownStyle) {
    let colours = &style.colours;
    for l in labels {
        let colour = if l.target {
            colours.target
        } else {
            colours.text
        };
        font::draw_text_with_halo(
            img,
            l.x,
            l.y,
            &l.text,
            colour,
            colours.halo,
            style.label_scale,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn abbreviations_keep_short_names_and_cut_long_ones() {
        assert_eq!(abbreviate("Mug", 8), "Mug");
        assert_eq!(abbreviate("ArmChair", 8), "ArmChair");
        assert_eq!(abbreviate("Refrigerator", 8), "Refrige.");
        assert_eq!(abbreviate("Refrigerator", 1), "R.");
        assert_eq!(abbreviate("", 0), "");
    }
}
